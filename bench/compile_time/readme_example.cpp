// The README's first example ("A tracker is a type"), as a user's translation unit.
#include <otrack/otrack.hpp>

namespace {
void send(const Eigen::Isometry3d&, const Eigen::Vector3d&) {}
}  // namespace

int main() {
  const auto camera = otrack::load_camera("camera.yaml");
  const auto tool = otrack::load_tool("pointer.yaml");

  auto tracker = otrack::VideoSource{"session.mp4"} | otrack::HsvThreshold{tool.spheres.color} |
                 otrack::Blobs{otrack::sphere_blob_limits(tool, camera)} | otrack::SpherePose{tool, camera} |
                 otrack::Kalman{} | otrack::CsvLog{"session.csv"};

  tracker.run([](const otrack::ToolPose& pose) {
    if (pose.tracked()) send(pose.T_camera_tool, pose.tip_camera);
  });
}
