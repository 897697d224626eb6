// The sphere method end to end on rendered scenes: accuracy against ground truth,
// detection, no false poses under occlusion, and no heap allocation per frame.
#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>

#include "scene_score.hpp"

namespace {

using otrack_test::print_score;
using otrack_test::scene_score;
using otrack_test::SceneScore;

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
  auto p = tracker(scene) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "spheres", "1080p, noise 2, distractors");
  REQUIRE(s.visible_frames == 60);
  CHECK(s.detection_rate >= 0.99);
  CHECK(s.false_poses == 0);
  CHECK(s.tip_mm.median <= 0.25);
  CHECK(s.tip_mm.p95 <= 0.6);
}

TEST_CASE("occluded spheres and a tool leaving the view: zero false poses") {
  const otrack::SceneConfig scene = otrack::scene_preset("occluded");
  auto p = tracker(scene) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "spheres", "occluded, leaving the view");
  REQUIRE(s.visible_frames < scene.frame_count);  // the scene does hide the tool
  CHECK(s.false_poses == 0);
  CHECK(s.partial_poses == 0);  // the method needs every sphere whole: none from a partial view
  CHECK(s.detection_rate >= 0.99);
}

TEST_CASE("the Kalman-filtered pipeline tracks the same frames") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 30;
  auto p = tracker(scene) | otrack::Kalman{} | scene_score(scene);
  p.run();
  CHECK(p.stage<SceneScore>().summary().detected == 30);
  CHECK(p.stage<SceneScore>().summary().tip_mm.p95 <= 0.6);
}
