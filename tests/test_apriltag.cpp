// AprilTag extraction over libapriltag, behind the same concept as ArucoExtract: ids and
// corner order as OpenCV draws the tags, accuracy against ground truth, search windows,
// no false poses while hidden, clear errors.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <string>

#include <opencv2/imgproc.hpp>

#include <otrack/apriltag.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>

#include "frame_faults.hpp"
#include "scene_score.hpp"

namespace {

using otrack_test::print_score;
using otrack_test::scene_score;
using otrack_test::SceneScore;

otrack::SceneConfig tag_scene(int id = 3) {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  scene.tools[0].name = "tag_pointer";
  scene.tools[0].aruco[0].dictionary = "DICT_APRILTAG_36h11";
  scene.tools[0].aruco[0].id = id;
  return scene;
}

auto tracker(const otrack::SceneConfig& scene, otrack::AprilTagExtractOptions xo = {}) {
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  return otrack::SyntheticSource{scene} | otrack::AprilTagExtract{tool, cam, xo} | otrack::PlanarPose{tool, cam};
}

}  // namespace

TEST_CASE("apriltag: tag36h11 at 1080p, noise sigma 2: tip median <= 0.25 mm, p95 <= 0.6 mm, no flips, no false poses") {
  const otrack::SceneConfig scene = tag_scene();
  auto p = tracker(scene) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "apriltag", "tag36h11, edge corners");
  CHECK(s.rotation_deg.max <= 5.0);
  CHECK(s.false_poses == 0);
  CHECK(otrack_test::partial_poses_within(s, 1.0));
  CHECK(s.detection_rate >= 0.95);
  CHECK(s.tip_mm.median <= 0.25);
  CHECK(s.tip_mm.p95 <= 0.6);
  CHECK(p.stage<1>().window_frames() >= 100);
  std::printf("[apriltag] windows: %zu frames from a window, %zu from the full frame\n", p.stage<1>().window_frames(),
              p.stage<1>().full_frames());
}

TEST_CASE("apriltag: ids and corners in ArUco's order, at the projected corners") {
  const otrack::SceneConfig scene = tag_scene();
  otrack::SyntheticSource source(scene);
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  const double h = 0.5 * tool.aruco[0].size;
  const Eigen::Vector3d object[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  for (const bool edges : {true, false}) {
    otrack::AprilTagExtractOptions xo;
    xo.edge_refinement = edges;
    otrack::AprilTagExtract extract(tool, cam, xo);
    double sum = 0.0, worst = 0.0;
    int n = 0;
    for (std::uint64_t f = 0; f < scene.frame_count; f += 6) {
      const auto frame = source.render(f);
      const auto truth = scene.truth(f).tools[0];
      const auto obs = extract.process(frame);
      REQUIRE(obs.markers.size() == 1);
      CHECK(obs.markers[0].id == 3);
      CHECK(obs.markers[0].marker == 0);
      for (std::size_t k = 0; k < 4; ++k) {
        const double e = (obs.markers[0].corners[k] - cam.project(truth.T_camera_tool * object[k])).norm();
        sum += e;
        worst = std::max(worst, e);
        ++n;
      }
    }
    std::printf("[apriltag] corners vs truth (%s): mean %.3f px, max %.3f px over %d corners\n",
                edges ? "libapriltag + edges" : "libapriltag alone", sum / n, worst, n);
    // A wrong corner order or pixel convention is off by the marker's side or by 0.5 px.
    CHECK(sum / n < (edges ? 0.08 : 0.5));
    CHECK(worst < (edges ? 0.25 : 1.5));
  }
}

TEST_CASE("apriltag: grey and colour frames give the same markers") {
  const otrack::SceneConfig scene = tag_scene();
  otrack::SyntheticSource source(scene);
  otrack::AprilTagExtract a(scene.tools[0], scene.rig[0]), b(scene.tools[0], scene.rig[0]);
  const auto colour = source.render(30);
  cv::Mat grey;
  cv::cvtColor(colour.image.mat(), grey, cv::COLOR_BGR2GRAY);
  const otrack::Frame<otrack::Gray8> g{otrack::ImageView<otrack::Gray8>::from(grey), colour.stamp};
  const auto x = a.process(colour), y = b.process(g);
  REQUIRE(x.markers.size() == 1);
  REQUIRE(y.markers.size() == 1);
  // The edge fit reads a colour frame's grey unrounded, cvtColor rounds it: a trace apart.
  for (std::size_t k = 0; k < 4; ++k) CHECK((x.markers[0].corners[k] - y.markers[0].corners[k]).norm() < 0.01);
}

TEST_CASE("apriltag: a search window gives the full frame's corners (within 0.05 px)") {
  const otrack::SceneConfig scene = tag_scene();
  otrack::SyntheticSource source(scene);
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  otrack::AprilTagExtract windowed(tool, cam), full(tool, cam);
  otrack::PlanarPose pose(tool, cam);
  double worst = 0.0;
  for (std::uint64_t f = 0; f < 40; ++f) {
    const auto frame = source.render(f);
    const auto a = windowed.process(frame, pose);  // the pose stage's prediction as feedback
    const auto b = full.process(frame);
    pose.process(a);
    REQUIRE(a.markers.size() == b.markers.size());
    for (std::size_t j = 0; j < a.markers.size(); ++j)
      for (std::size_t k = 0; k < 4; ++k) worst = std::max(worst, (a.markers[j].corners[k] - b.markers[j].corners[k]).norm());
  }
  std::printf("[apriltag] window vs full frame: worst corner difference %.4f px, %zu window frames\n", worst,
              windowed.window_frames());
  CHECK(worst <= 0.05);
  CHECK(windowed.window_frames() >= 36);
}

TEST_CASE("apriltag: occluded and out of view: zero false poses") {
  otrack::SceneConfig scene = tag_scene();
  scene.still.clear();
  otrack::Occluder disc;
  disc.frames = {20, 45};
  disc.covers = 0b1;
  disc.radius = 30.0;
  scene.occluders = {disc};
  scene.leave_view = {{70, 90}};
  auto p = tracker(scene) | scene_score(scene);
  p.run();
  const auto s = print_score(p.stage<SceneScore>(), "apriltag", "occluded + leaving the view");
  REQUIRE(s.visible_frames + 30 < scene.frame_count);
  CHECK(s.false_poses == 0);
  CHECK(otrack_test::partial_poses_within(s, 1.0));
  CHECK(s.rotation_deg.max <= 5.0);
  CHECK(s.detection_rate >= 0.95);
}

TEST_CASE("apriltag: a tag the tool does not define is dropped and counted") {
  const otrack::SceneConfig scene = tag_scene(5);  // the scene shows tag 5
  otrack::Tool tool = scene.tools[0];
  tool.aruco[0].id = 3;  // the tool is tag 3
  otrack::SyntheticSource source(scene);
  otrack::AprilTagExtract extract(tool, scene.rig[0]);
  const auto obs = extract.process(source.render(10));
  CHECK(obs.markers.empty());
  CHECK(obs.foreign == 1);
}

TEST_CASE("apriltag: a tool without AprilTag markers is refused, naming the marker and its dictionary") {
  const otrack::SceneConfig scene = otrack::scene_preset("aruco");  // DICT_4X4_50
  try {
    otrack::AprilTagExtract extract(scene.tools[0], scene.rig[0]);
    FAIL("no error");
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    CHECK_THAT(what, Catch::Contains("marker 0") && Catch::Contains("DICT_4X4_50") && Catch::Contains("ArucoExtract"));
  }
  otrack::Tool spheres = otrack::scene_preset("spheres").tools[0];
  CHECK_THROWS_WITH(otrack::AprilTagExtract(spheres, scene.rig[0]), Catch::Contains("carries no planar marker"));
}

TEST_CASE("apriltag: a bad frame mid-track is lost as bad_frame, random and odd-sized images find no pose") {
  otrack::SceneConfig scene = tag_scene();
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  otrack_test::check_bad_frame_mid_track(otrack::apriltag_tracker(otrack::SyntheticSource{scene}, cam, tool),
                                         otrack_test::rendered_frames(scene, 3));
  otrack_test::check_odd_frames(otrack::apriltag_tracker(otrack::SyntheticSource{scene}, cam, tool));
}
