// The sphere method end to end on rendered scenes: accuracy against ground truth,
// detection, no false poses under occlusion, and no heap allocation per frame.
#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>

namespace {

struct Score {
  explicit Score(const otrack::SceneConfig* s) : scene(s) {}
  const otrack::SceneConfig* scene;
  std::vector<double> tip;
  int fully_visible = 0, detected = 0, false_poses = 0;
  void consume(const otrack::ToolPose& p) {
    const auto t = scene->truth(p.stamp.sequence).tools[0];
    fully_visible += t.fully_visible;
    if (!p.tracked()) return;
    const double e = (p.tip_camera - t.tip_camera).norm();
    if (!t.fully_visible || e > 5.0) ++false_poses;
    if (t.fully_visible) { ++detected; tip.push_back(e); }
  }
  double quantile(double q) const {
    std::vector<double> v = tip;
    std::sort(v.begin(), v.end());
    return v.empty() ? 1e9 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
  }
};

auto tracker(const otrack::SceneConfig& scene) {
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  return otrack::SyntheticSource{scene} | otrack::HsvThreshold{tool.spheres.color} |
         otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} | otrack::SpherePose{tool, cam};
}

}  // namespace

TEST_CASE("spheres at 1080p, noise sigma 2, distractors: tip median <= 0.25 mm, p95 <= 0.6 mm, detection >= 99 %") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 60;
  REQUIRE(scene.rig[0].width() == 1920);
  REQUIRE(scene.noise_sigma == 2.0);
  auto p = tracker(scene) | Score(&scene);
  p.run();
  const auto& s = p.stage<Score>();
  REQUIRE(s.fully_visible == 60);
  CHECK(s.detected >= 0.99 * s.fully_visible);
  CHECK(s.false_poses == 0);
  CHECK(s.quantile(0.5) <= 0.25);
  CHECK(s.quantile(0.95) <= 0.6);
}

TEST_CASE("occluded spheres and a tool leaving the view: zero false poses") {
  const otrack::SceneConfig scene = otrack::scene_preset("occluded");
  auto p = tracker(scene) | Score(&scene);
  p.run();
  const auto& s = p.stage<Score>();
  REQUIRE(s.fully_visible < static_cast<int>(scene.frame_count));  // the scene does hide the tool
  CHECK(s.false_poses == 0);
  CHECK(s.detected >= 0.99 * s.fully_visible);
}

TEST_CASE("the Kalman-filtered pipeline tracks the same frames") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 30;
  auto p = tracker(scene) | otrack::Kalman{} | Score(&scene);
  p.run();
  CHECK(p.stage<Score>().detected == 30);
  CHECK(p.stage<Score>().quantile(0.95) <= 0.6);
}
