// After warm-up, a frame through a pipeline of real stages touches the heap zero times.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include <opencv2/imgproc.hpp>

#include <otrack/core/pipeline.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/planar/search_window.hpp>
#include <otrack/planar/track_state.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/synth.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

#include "count_allocations.hpp"

namespace {

std::vector<cv::Mat> moving_discs(int count) {
  std::vector<cv::Mat> frames;
  for (int i = 0; i < count; ++i) {
    cv::Mat bgr(480, 640, CV_8UC3, cv::Scalar(30, 30, 30));
    for (int k = 0; k < 4; ++k)
      cv::circle(bgr, {100 + 120 * k + 3 * i, 200 + 2 * i + 10 * k}, 15, cv::Scalar(0, 200, 230),
                 cv::FILLED, cv::LINE_AA);
    frames.push_back(bgr);
  }
  return frames;
}

template <class P>
long allocations_in_steady_state(P& pipeline, std::size_t& blobs_seen) {
  pipeline.run([&](const otrack::BlobObservations& o) { blobs_seen = o.blobs.size(); }, {.max_frames = 10});
  const long before = g_allocations.load();
  // run() itself may allocate nothing either: frames, stages and results live on the stack.
  pipeline.run([&](const otrack::BlobObservations& o) { blobs_seen += o.blobs.size() == 4 ? 0 : 1000; },
               {.max_frames = 100});
  return g_allocations.load() - before;
}

}  // namespace

TEST_CASE("no heap allocation per frame after warm-up: fused threshold + blobs") {
  for (int k : {1, 4}) {
    CAPTURE(k);
    auto p = otrack::MemorySource<otrack::Bgr8>(moving_discs(8), 30.0, 0) |
             otrack::HsvThreshold{{{20, 100, 100}, {35, 255, 255}}} |
             otrack::Blobs{{.min_area = 20, .decimation = k}};
    std::size_t blobs = 0;
    const long allocations = allocations_in_steady_state(p, blobs);
    REQUIRE(blobs == 4);  // the stages really found the four discs in every frame
    REQUIRE(allocations == 0);
  }
}

TEST_CASE("no heap allocation per frame after warm-up: unfused, the mask is reused") {
  struct Mask {  // a sink between them keeps the two stages apart: the mask is written
    void consume(const otrack::MaskFrame&) {}
  };
  auto p = otrack::MemorySource<otrack::Bgr8>(moving_discs(8), 30.0, 0) |
           otrack::HsvThreshold{{{20, 100, 100}, {35, 255, 255}}} | Mask{} | otrack::Blobs{{.min_area = 20}};
  std::size_t blobs = 0;
  const long allocations = allocations_in_steady_state(p, blobs);
  REQUIRE(blobs == 4);
  REQUIRE(allocations == 0);
}

namespace {
// A scene's frames, rendered before anything is counted.
std::vector<cv::Mat> sphere_frames(const otrack::SceneConfig& scene) {
  std::vector<cv::Mat> frames;
  otrack::SyntheticSource source(scene);
  while (auto f = source.next()) frames.push_back(f->image.mat().clone());
  return frames;
}
}  // namespace

TEST_CASE("no heap allocation per frame after warm-up: the whole sphere method") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 12;
  const std::vector<cv::Mat> frames = sphere_frames(scene);
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  auto p = otrack::MemorySource<otrack::Bgr8>(frames, scene.fps, 0) | otrack::HsvThreshold{tool.spheres.color} |
           otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} | otrack::SpherePose{tool, cam} | otrack::Kalman{};
  std::size_t tracked = 0;
  p.run([&](const otrack::ToolPose& pose) { tracked += pose.tracked(); }, {.max_frames = 12});
  REQUIRE(tracked == 12);
  const long before = g_allocations.load();
  p.run([&](const otrack::ToolPose& pose) { tracked += pose.tracked(); }, {.max_frames = 48});
  const long allocations = g_allocations.load() - before;
  REQUIRE(tracked == 60);  // every frame tracked: the stages did their whole work
  REQUIRE(allocations == 0);
}

TEST_CASE("no heap allocation per frame after warm-up: sphere_tracker, with its search windows") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 12;
  const std::vector<cv::Mat> frames = sphere_frames(scene);
  auto p = otrack::sphere_tracker(otrack::MemorySource<otrack::Bgr8>(frames, scene.fps, 0), scene.rig[0], scene.tools[0]);
  std::size_t tracked = 0;
  p.run([&](const otrack::ToolPose& pose) { tracked += pose.tracked(); }, {.max_frames = 12});
  const auto windowed_before = p.stage<otrack::WindowedBlobs>().window_frames();
  const long before = g_allocations.load();
  // The frames loop: windows while the motion goes on, the whole frame where it jumps back.
  p.run([&](const otrack::ToolPose& pose) { tracked += pose.tracked(); }, {.max_frames = 48});
  const long allocations = g_allocations.load() - before;
  REQUIRE(tracked == 60);
  REQUIRE(p.stage<otrack::WindowedBlobs>().window_frames() - windowed_before >= 40);
  REQUIRE(allocations == 0);
}

// The planar method's feedback path is otrack's own and allocates nothing: the predictions
// (Kalman's, the pose stage's TrackState) and the search window made from them. Its
// detector and IPPE_SQUARE are OpenCV's (cv::aruco::detectMarkers, cv::solvePnPGeneric),
// which allocate their outputs on every call, so a whole planar frame does allocate: there
// the count is printed, not asserted (docs/aruco.md).
TEST_CASE("no heap allocation per frame after warm-up: the planar method's feedback path") {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  otrack::Kalman kalman;
  otrack::TrackState history;
  otrack::SearchWindow window(tool);
  const cv::Size size(cam.width(), cam.height());
  const std::vector<otrack::FrameTruth> truths = otrack::scene_truths(scene);  // before counting
  std::size_t windows = 0;
  const auto frame = [&](std::uint64_t f) {
    const otrack::ToolTruth& t = truths[f].tools[0];
    otrack::Stamp stamp;
    stamp.sequence = f;
    stamp.timestamp = static_cast<double>(f) / scene.fps;
    const otrack::ToolPose pose = otrack::ToolPose::tracked_pose(
        stamp, t.T_camera_tool, Eigen::Vector3d::Zero(), 4, 0.1, Eigen::Matrix<double, 6, 6>::Identity() * 1e-4);
    history.update(pose);
    (void)kalman.process(pose);
    const double next = static_cast<double>(f + 1) / scene.fps;
    for (const auto& prediction : {kalman.predict(next), history.predict(next)})
      if (prediction && window.predict(*prediction, cam, size)) ++windows;
  };
  for (std::uint64_t f = 0; f < 5; ++f) frame(f);
  const long before = g_allocations.load();
  for (std::uint64_t f = 5; f < 100; ++f) frame(f);
  const long allocations = g_allocations.load() - before;
  REQUIRE(windows >= 2 * 95);  // every prediction gave a window: the path did its work
  REQUIRE(allocations == 0);
}

TEST_CASE("the counter does count: a vector push in the frame path shows up") {
  const long before = g_allocations.load();
  std::vector<int> v;
  v.push_back(1);
  REQUIRE(g_allocations.load() - before >= 1);
}

// Stages and pipelines are plain value types: no vtable anywhere on the frame path.
static_assert(!std::is_polymorphic_v<otrack::Pipeline<otrack::MemorySource<otrack::Bgr8>,
                                                      otrack::HsvThreshold, otrack::Blobs>>);
