// The ArUco method end to end on rendered scenes: accuracy against ground truth, no flips,
// search windows and their fallback, and no false poses while the marker is hidden.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <otrack/aruco.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>

#include "scene_score.hpp"

namespace {

using otrack_test::print_score;
using otrack_test::scene_score;
using otrack_test::SceneScore;

// Extract and pose, the pose stage's last poses feeding the extractor's windows (feedback
// through the pipeline: the pose stage is the last Predictor after the extractor).
auto tracker(const otrack::SceneConfig& scene, otrack::ArucoExtractOptions xo = {}) {
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  return otrack::SyntheticSource{scene} | otrack::ArucoExtract{tool, cam, xo} | otrack::PlanarPose{tool, cam};
}

}  // namespace

TEST_CASE("aruco at 1080p, noise sigma 2: tip median <= 0.25 mm, p95 <= 0.6 mm, no flips, no false poses") {
  const otrack::SceneConfig scene = otrack::scene_preset("aruco");
  REQUIRE(scene.rig[0].width() == 1920);
  REQUIRE(scene.noise_sigma == 2.0);
  auto p = tracker(scene) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "aruco", "scene_preset(aruco), edge corners");
  CHECK(s.rotation_deg.max <= 5.0);
  CHECK(s.false_poses == 0);
  CHECK(otrack_test::partial_poses_within(s, 1.0));
  CHECK(s.detection_rate >= 0.95);
  CHECK(s.tip_mm.median <= 0.25);
  CHECK(s.tip_mm.p95 <= 0.6);
  CHECK(p.stage<1>().window_frames() > 0);
  std::printf("[aruco] windows: %zu frames from a window, %zu from the full frame\n", p.stage<1>().window_frames(),
              p.stage<1>().full_frames());
}

TEST_CASE("aruco: a tool 2x and 3x as fast as the preset, motion-blurred: edges found at mid-exposure, no false pose at 2x") {
  // A blurred edge is a ramp as wide as the streak across it; the corners sit where its
  // middle is (the edge at mid-exposure, the truth's instant) only if the edge fit reaches
  // across the ramp. With 3 px profiles alone: at 2x 13 false poses of 150 (tip median
  // 0.67 mm), at 3x 26 of 123 (1.79 mm); now 0 of 150 (0.028 mm) and 18 of 144 (0.046 mm).
  for (const double speed : {2.0, 3.0}) {
    otrack::SceneConfig scene = otrack::scene_preset("aruco");
    scene.frame_count = 150;
    scene.still.clear();
    scene.motion.time_scale = speed;
    scene.motion_blur = {true, 4, 0.5};
    auto p = tracker(scene) | scene_score(scene);
    p.run();
    const auto s = print_score(p.stage<SceneScore>(), "aruco", speed == 2.0 ? "2x speed, blurred" : "3x speed, blurred");
    CHECK(s.tip_mm.median <= 0.1);
    if (speed == 2.0) {
      CHECK(s.false_poses == 0);
      CHECK(s.tip_mm.p95 <= 0.3);
      CHECK(s.detection_rate >= 0.95);
    } else {
      CHECK(s.false_poses <= 20);
      CHECK(s.detection_rate >= 0.95);
    }
  }
}

TEST_CASE("aruco: OpenCV's own corner refinements, for comparison (printed)") {
  const otrack::SceneConfig scene = otrack::scene_preset("aruco");
  for (const auto r : {otrack::CornerRefinement::subpix, otrack::CornerRefinement::none}) {
    otrack::ArucoExtractOptions xo;
    xo.refinement = r;
    auto p = tracker(scene, xo) | scene_score(scene);
    p.run();
    const auto s = print_score(p.stage<SceneScore>(), "aruco", r == otrack::CornerRefinement::subpix ? "CORNER_REFINE_SUBPIX" : "no corner refinement");
    CHECK(s.rotation_deg.max <= 5.0);
    CHECK(s.detected > 0);
  }
}

TEST_CASE("aruco: the Kalman-filtered pipeline, its prediction driving the windows") {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  scene.frame_count = 60;
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  auto p = otrack::aruco_tracker(otrack::SyntheticSource{scene}, cam, tool) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "aruco", "with Kalman");
  CHECK(s.detected == 60);
  CHECK(s.rotation_deg.max <= 5.0);
  CHECK(s.false_poses == 0);
  CHECK(otrack_test::partial_poses_within(s, 1.0));
  CHECK(p.stage<1>().window_frames() >= 50);
}

TEST_CASE("aruco: detection finds id 7 only, at the projected corners") {
  const otrack::SceneConfig scene = otrack::scene_preset("aruco");
  otrack::SyntheticSource source(scene);
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  const double h = 0.5 * tool.aruco[0].size;
  const Eigen::Vector3d object[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  for (const auto r : {otrack::CornerRefinement::edges, otrack::CornerRefinement::subpix}) {
    otrack::ArucoExtractOptions xo;
    xo.refinement = r;
    otrack::ArucoExtract extract(tool, cam, xo);
    double sum = 0.0, worst = 0.0;
    int n = 0;
    for (std::uint64_t f = 0; f < scene.frame_count; f += 6) {
      const auto frame = source.render(f);
      const auto truth = scene.truth(f).tools[0];
      const auto obs = extract.process(frame);
      REQUIRE(obs.markers.size() == 1);
      CHECK(obs.markers[0].id == 7);
      CHECK(obs.markers[0].marker == 0);
      CHECK(obs.duplicates == 0);
      for (std::size_t k = 0; k < 4; ++k) {
        const double e = (obs.markers[0].corners[k] - cam.project(truth.T_camera_tool * object[k])).norm();
        sum += e;
        worst = std::max(worst, e);
        ++n;
      }
    }
    std::printf("[aruco] corners vs truth (%s): mean %.3f px, max %.3f px over %d corners\n",
                r == otrack::CornerRefinement::edges ? "edges" : "CORNER_REFINE_SUBPIX", sum / n, worst, n);
    if (r == otrack::CornerRefinement::edges) {
      CHECK(sum / n < 0.08);
      CHECK(worst < 0.25);
    }
  }
}

TEST_CASE("aruco: a search window gives the full frame's ids and corners (within 0.05 px)") {
  const otrack::SceneConfig scene = otrack::scene_preset("aruco");
  otrack::SyntheticSource source(scene);
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  for (const auto r : {otrack::CornerRefinement::subpix, otrack::CornerRefinement::edges}) {
    otrack::ArucoExtractOptions xo;
    xo.refinement = r;
    xo.full_frame = otrack::FullFrame::standard;
    otrack::ArucoExtract windowed(tool, cam, xo), full(tool, cam, xo);
    otrack::PlanarPose pose(tool, cam);
    double worst = 0.0;
    int compared = 0;
    for (std::uint64_t f = 0; f < 40; ++f) {
      const auto frame = source.render(f);
      const auto a = windowed.process(frame, pose);  // the pose stage's prediction as feedback
      const auto b = full.process(frame);
      pose.process(a);
      REQUIRE(a.markers.size() == b.markers.size());
      for (std::size_t j = 0; j < a.markers.size(); ++j) {
        CHECK(a.markers[j].id == b.markers[j].id);
        for (std::size_t k = 0; k < 4; ++k) worst = std::max(worst, (a.markers[j].corners[k] - b.markers[j].corners[k]).norm());
        ++compared;
      }
    }
    std::printf("[aruco] window vs full frame (%s): %d markers, worst corner difference %.4f px\n",
                r == otrack::CornerRefinement::edges ? "edges" : "subpix", compared, worst);
    CHECK(worst <= 0.05);
    CHECK(windowed.window_frames() >= 36);  // the rest: the guard sent a frame to the full-frame search
  }
}

TEST_CASE("aruco: when the tool jumps out of its window, the full-frame fallback finds it") {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  otrack::SyntheticSource source(scene);
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  otrack::ArucoExtract extract(tool, cam);
  otrack::PlanarPose pose(tool, cam);
  for (std::uint64_t f = 0; f < 10; ++f) REQUIRE(pose.process(extract.process(source.render(f), pose)).tracked());
  // The frame whose marker is farthest from frame 9's, handed over as the very next frame.
  const Eigen::Vector2d last = cam.project(scene.truth(9).tools[0].T_camera_tool.translation());
  std::uint64_t far = 0;
  double far_px = 0.0;
  for (std::uint64_t f = 10; f < scene.frame_count; ++f) {
    const double d = (cam.project(scene.truth(f).tools[0].T_camera_tool.translation()) - last).norm();
    if (d > far_px) { far_px = d; far = f; }
  }
  REQUIRE(far_px > 300.0);
  auto frame = source.render(far);
  const std::uint64_t truth_frame = frame.stamp.sequence;
  frame.stamp.timestamp = scene.timestamp(10);
  const auto windows_before = extract.window_frames();
  const auto obs = extract.process(frame, pose);
  CHECK(extract.window_frames() == windows_before);  // the window was tried and found nothing
  REQUIRE(obs.markers.size() == 1);
  CHECK_FALSE(obs.windowed);
  const auto p = pose.process(obs);
  REQUIRE(p.tracked());
  CHECK((p.tip_camera - scene.truth(truth_frame).tools[0].tip_camera).norm() < 1.0);
  std::printf("[aruco] jump of %.0f px: found by the full-frame fallback\n", far_px);
}

TEST_CASE("aruco: occluded and out of view: zero false poses") {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  scene.still.clear();
  otrack::Occluder disc;
  disc.frames = {20, 45};
  disc.covers = 0b1;
  disc.radius = 30.0;
  scene.occluders = {disc};
  scene.leave_view = {{70, 90}};
  auto p = tracker(scene) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "aruco", "occluded + leaving the view");
  REQUIRE(s.visible_frames + 30 < scene.frame_count);
  CHECK(s.false_poses == 0);
  CHECK(otrack_test::partial_poses_within(s, 1.0));
  CHECK(s.rotation_deg.max <= 5.0);
  CHECK(s.detection_rate >= 0.95);
}

TEST_CASE("aruco: a tool with two markers in two planes, rendered") {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  otrack::Tool tool = otrack::aruco_pointer_tool();
  tool.name = "two_markers";
  tool.aruco[0].T_tool_marker.translation() = Eigen::Vector3d(-32.0, 0.0, 0.0);
  otrack::ArucoMarker b = tool.aruco[0];
  b.id = 3;
  b.size = 40.0;
  b.T_tool_marker = Eigen::Isometry3d::Identity();
  b.T_tool_marker.translate(Eigen::Vector3d(34.0, 0.0, -6.0));
  b.T_tool_marker.rotate(Eigen::AngleAxisd(25.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()));
  tool.aruco.push_back(b);
  scene.tools = {tool};
  scene.frame_count = 60;
  auto p = tracker(scene) | scene_score(scene);
  std::uint64_t both = 0;
  p.run([&](const otrack::ToolPose& pose) { both += pose.tracked() && pose.markers_used == 2 ? 1 : 0; });
  const auto s = print_score(p.stage<SceneScore>(), "aruco", "two markers");
  CHECK(s.rotation_deg.max <= 5.0);
  CHECK(s.false_poses == 0);
  CHECK(otrack_test::partial_poses_within(s, 1.0));
  CHECK(s.detection_rate >= 0.95);
  CHECK(both == s.detected);
  CHECK(s.tip_mm.median <= 0.25);
}

TEST_CASE("aruco: an AprilTag tag36h11 tool (OpenCV's DICT_APRILTAG_36h11): no false poses (detection printed)") {
  // OpenCV 4.6's detector decodes this rendered tag36h11 in only part of the frames (its
  // ArUco 3 mode in 15 of 40, its default mode in none, as measured): a shortfall written
  // down in docs/aruco.md.
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  scene.frame_count = 40;
  scene.tools[0].aruco[0].dictionary = "DICT_APRILTAG_36h11";
  scene.tools[0].aruco[0].id = 3;
  auto p = tracker(scene) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "aruco", "tag36h11");
  CHECK(s.detected > 0);
  CHECK(s.rotation_deg.max <= 5.0);
  CHECK(s.false_poses == 0);
  CHECK(otrack_test::partial_poses_within(s, 1.0));
  CHECK(s.tip_mm.median <= 0.25);
}

namespace {
// A whole tracker made and returned by a function: its feedback is part of its type, so
// nothing is left pointing into the function's frame.
auto make_aruco_tracker(const otrack::SceneConfig& scene) {
  return otrack::aruco_tracker(otrack::SyntheticSource{scene}, scene.rig[0], scene.tools[0]);
}
}  // namespace

TEST_CASE("aruco: a tracker is a plain value: returned, moved into a container and out of it, and its windows still work") {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  scene.frame_count = 30;
  std::vector<decltype(make_aruco_tracker(scene))> trackers;
  trackers.push_back(make_aruco_tracker(scene));
  trackers.push_back(make_aruco_tracker(scene));
  auto moved = std::move(trackers[1]);
  for (auto* t : {&trackers[0], &moved}) {
    int tracked = 0;
    t->run([&](const otrack::ToolPose& p) { tracked += p.tracked(); });
    CHECK(tracked == 30);
    CHECK(t->stage<otrack::ArucoExtract>().window_frames() >= 25);  // the filter's prediction reached the extractor
  }
}
