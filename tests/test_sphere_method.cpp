// The sphere method end to end on rendered scenes: accuracy against ground truth,
// detection, no false poses under occlusion; and its search windows
// (markers/sphere_windows.hpp): while the tool is tracked only the image around each
// predicted sphere is read, and the poses are those of the whole-frame search; a window
// that misses falls back to the frame; no false poses. (One program: both need the whole
// library and the renderer, the heaviest includes to compile.)
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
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

// ---- search windows ------------------------------------------------------------------

namespace {

struct Collect {
  std::vector<otrack::ToolPose> poses;
  void consume(const otrack::ToolPose& p) { poses.push_back(p); }
};

otrack::SphereMethodOptions whole_frames() {
  otrack::SphereMethodOptions o;
  o.windows.enabled = false;
  return o;
}

// Counts the pixels a pass classifies.
struct CountingHsv {
  const otrack::HsvThreshold* threshold;
  std::uint64_t* count;
  [[nodiscard]] bool classify(const std::uint8_t* p) const {
    ++*count;
    return threshold->classify(p);
  }
};

// A Predictor that says what it is told.
struct FixedPrediction {
  otrack::PosePrediction p;
  [[nodiscard]] std::optional<otrack::PosePrediction> predict(double) const { return p; }
};

}  // namespace

TEST_CASE("windows while tracking give the poses of the whole-frame search, to 0.01 mm") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 60;
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  auto windowed = otrack::sphere_tracker(otrack::SyntheticSource{scene}, cam, tool) | Collect{};
  auto whole = otrack::sphere_tracker(otrack::SyntheticSource{scene}, cam, tool, whole_frames()) | Collect{};
  windowed.run();
  whole.run();
  const auto& a = windowed.stage<Collect>().poses;
  const auto& b = whole.stage<Collect>().poses;
  REQUIRE(a.size() == b.size());
  std::size_t tracked = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("frame " << i);
    REQUIRE(a[i].tracked() == b[i].tracked());
    if (!a[i].tracked()) continue;
    ++tracked;
    CHECK((a[i].T_camera_tool.translation() - b[i].T_camera_tool.translation()).norm() < 0.01);
    CHECK((a[i].tip_camera - b[i].tip_camera).norm() < 0.01);
  }
  CHECK(tracked >= 59);
  const auto& blobs = windowed.stage<otrack::WindowedBlobs>();
  CHECK(blobs.window_frames() >= 55);  // all but the first frames, before Kalman predicts
  CHECK(blobs.window_frames() + blobs.whole_frames() == 60);
  CHECK(whole.stage<otrack::WindowedBlobs>().window_frames() == 0);
}

TEST_CASE("with windows, occluded spheres and a tool leaving the view give no false pose") {
  const otrack::SceneConfig scene = otrack::scene_preset("occluded");
  auto p = otrack::sphere_tracker(otrack::SyntheticSource{scene}, scene.rig[0], scene.tools[0]) |
           otrack_test::scene_score(scene);
  p.run();
  const auto s = otrack_test::print_score(p.stage<otrack_test::SceneScore>(), "spheres+windows", "occluded");
  CHECK(s.false_poses == 0);
  CHECK(s.partial_poses == 0);
  CHECK(s.detection_rate >= 0.99);
  const auto& blobs = p.stage<otrack::WindowedBlobs>();
  CHECK(blobs.window_frames() > 0);
  CHECK(blobs.whole_frames() > 0);  // the hidden spheres' windows come up empty: the frame is searched
}

TEST_CASE("a window that misses falls back to the whole frame and finds every blob") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 1;
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  otrack::SyntheticSource source(scene);
  const auto frame = source.next();
  REQUIRE(frame);
  const otrack::HsvThreshold threshold{tool.spheres.color};
  otrack::Blobs plain{otrack::sphere_blob_limits(tool, cam)};
  const auto all = plain.process_fused(*frame, threshold);
  REQUIRE(all.blobs.size() >= tool.spheres.points.size());

  const Eigen::Isometry3d truth = scene.truth(0).tools[0].T_camera_tool;
  FixedPrediction right{{.T_camera_tool = truth, .T_camera_tool_last = truth}};
  right.p.has_covariance = true;
  right.p.covariance = Eigen::Matrix<double, 6, 6>::Identity() * 1e-2;
  otrack::WindowedBlobs windowed{otrack::sphere_blob_limits(tool, cam), tool, cam};
  const auto in_windows = windowed.process_fused(*frame, threshold, right);
  CHECK(windowed.window_frames() == 1);
  CHECK(in_windows.blobs.size() >= tool.spheres.points.size());

  FixedPrediction wrong = right;  // 60 mm off: the windows hold no sphere
  wrong.p.T_camera_tool.translation() += Eigen::Vector3d(60, 0, 0);
  const auto fallback = windowed.process_fused(*frame, threshold, wrong);
  CHECK(windowed.whole_frames() == 1);
  CHECK(fallback.blobs.size() == all.blobs.size());
}

TEST_CASE("windows grow with the predicted uncertainty") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  const Eigen::Isometry3d T = scene.truth(0).tools[0].T_camera_tool;
  otrack::PosePrediction p{.T_camera_tool = T, .T_camera_tool_last = T};
  p.has_covariance = true;
  otrack::SphereWindows windows(tool, cam);
  const auto width_of = [&](double sigma_mm) {
    p.covariance = Eigen::Matrix<double, 6, 6>::Zero();
    p.covariance.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * sigma_mm * sigma_mm;
    REQUIRE(windows.predict(p, cam.width(), cam.height()));
    const auto& w = windows.windows().front();
    return w.x1 - w.x0;
  };
  const int narrow = width_of(0.1), wide = width_of(2.0);
  CHECK(wide > narrow + 10);
  // Far too uncertain: the windows would cover the frame, so it is searched whole.
  p.covariance.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * 400.0 * 400.0;
  CHECK_FALSE(windows.predict(p, cam.width(), cam.height()));
}

TEST_CASE("at 3840x2160 the spheres are read on sampled rows and pixels: windows give the whole-frame poses to 0.01 mm, tip median <= 0.05 mm") {
  // The "spheres" preset at 4K, same field of view: sphere_blob_limits' max_rows (48)
  // measures a sphere on every s-th row, s = its height on the coarse grid / 48; that the rows
  // are sampled is checked below by the pixels read.
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 30;
  const otrack::CameraModel base = scene.rig.at(0);
  otrack::CameraModel cam(3840, 2160, 2 * base.fx(), 2 * base.fy(), 2 * base.cx(), 2 * base.cy());
  cam.set_distortion(base.distortion().data(), base.distortion_count());
  scene.rig = {cam};
  const auto& tool = scene.tools[0];
  std::vector<cv::Mat> frames;
  for (otrack::SyntheticSource source(scene); auto f = source.next();) frames.push_back(f->image.mat().clone());
  {  // The rows are sampled: the first frame's spheres cost under half the pixels of every row.
    const otrack::HsvThreshold hsv{tool.spheres.color};
    const otrack::BgrFrame first{otrack::ImageView<otrack::Bgr8>::from(frames.front()), {}};
    otrack::BlobLimits limits = otrack::sphere_blob_limits(tool, cam);
    std::uint64_t bounded = 0, every = 0;
    const auto a = otrack::Blobs{limits}.process_fused(first, CountingHsv{&hsv, &bounded});
    limits.max_rows = 0;
    const auto b = otrack::Blobs{limits}.process_fused(first, CountingHsv{&hsv, &every});
    CHECK(a.blobs.size() == b.blobs.size());
    CHECK(2 * bounded < every);
  }
  auto windowed = otrack::sphere_tracker(otrack::MemorySource<otrack::Bgr8>(frames, scene.fps), cam, tool) |
                  otrack_test::scene_score(scene) | Collect{};
  auto whole = otrack::sphere_tracker(otrack::MemorySource<otrack::Bgr8>(frames, scene.fps), cam, tool, whole_frames()) |
               Collect{};
  windowed.run();
  whole.run();
  const auto s = print_score(windowed.stage<SceneScore>(), "spheres+windows", "3840x2160, sampled rows");
  CHECK(s.detected == 30);
  CHECK(s.false_poses == 0);
  CHECK(s.tip_mm.median <= 0.05);
  const auto& a = windowed.stage<Collect>().poses;
  const auto& b = whole.stage<Collect>().poses;
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("frame " << i);
    REQUIRE(a[i].tracked() == b[i].tracked());
    if (a[i].tracked()) CHECK((a[i].tip_camera - b[i].tip_camera).norm() < 0.01);
  }
  CHECK(windowed.stage<otrack::WindowedBlobs>().window_frames() >= 25);
}
