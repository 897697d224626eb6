// The sphere method alone, as a method value, from the headers it needs.
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/sources/video_source.hpp>

int main() {
  const auto camera = otrack::load_camera("camera.yaml");
  const auto tool = otrack::load_tool("pointer.yaml");
  auto tracker = otrack::sphere_tracker(otrack::VideoSource{"session.mp4"}, camera, tool);
  tracker.run([](const otrack::ToolPose&) {});
}
