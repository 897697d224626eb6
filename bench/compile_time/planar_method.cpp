// The planar-marker (ArUco) method alone, as a method value.
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/methods/planar_method.hpp>
#include <otrack/sources/video_source.hpp>

int main() {
  const auto camera = otrack::load_camera("camera.yaml");
  const auto tool = otrack::load_tool("marker.yaml");
  auto tracker = otrack::aruco_tracker(otrack::VideoSource{"session.mp4"}, camera, tool);
  tracker.run([](const otrack::ToolPose&) {});
}
