// What box tracking with experts costs per frame (docs/tracking.md): the ArUco method as a
// box detector alone, with KLT (the baseline), and with KLT and flow (the product), on the
// test's fast, blurred, partly occluded 1080p sequence; and the learned detector alone and
// in the product at 720p. Rows of one run; a row's time is a whole 60-frame run, and the
// summary prints it per frame and as a ratio to the detector alone.
//
//   build/bench/bench_box
#include <benchmark/benchmark.h>

#include <cstdio>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/aruco.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>
#include <otrack/tracking.hpp>

#include "row_times.hpp"

namespace {

constexpr std::uint64_t kFrames = 60;

otrack::SceneConfig hard_scene(bool photo_720p) {
  otrack::SceneConfig s = otrack::scene_preset("aruco");
  s.frame_count = kFrames;
  s.still.clear();
  s.motion.time_scale = 6.0;
  s.motion_blur = {true, 4, 0.5};
  otrack::Occluder disc;
  disc.frames = {30, 55};
  disc.radius = 12.0;
  s.occluders = {disc};
  if (photo_720p) {
    s.rig = {otrack::detail::preset_camera_720p()};
    s.background.image_path = "/usr/share/doc/opencv-doc/examples/data/aero1.jpg";
    s.distractors = {};
  }
  return s;
}

const std::vector<cv::Mat>& frames(bool photo_720p) {
  static const auto render = [](bool p) {
    std::vector<cv::Mat> out;
    otrack::SyntheticSource source{hard_scene(p)};
    while (auto f = source.next()) out.push_back(f->image.mat().clone());
    return out;
  };
  static const std::vector<cv::Mat> plain = render(false), photo = render(true);
  return photo_720p ? photo : plain;
}

// The learned detector, trained once over two other photographs.
const otrack::HogModel& hog_model() {
  static const otrack::HogModel model = [] {
    std::vector<otrack::HogTrainingImage> train;
    for (const char* photo : {"building.jpg", "home.jpg"}) {
      otrack::SceneConfig s = otrack::scene_preset("aruco");
      s.rig = {otrack::detail::preset_camera_720p()};
      s.background.image_path = std::string("/usr/share/doc/opencv-doc/examples/data/") + photo;
      s.distractors = {};
      s.frame_count = 60;
      otrack::SyntheticSource source{s};
      while (auto f = source.next()) {
        otrack::HogTrainingImage im;
        im.image = f->image.mat().clone();
        if (source.truth().tools[0].box) im.boxes.push_back(*source.truth().tools[0].box);
        train.push_back(std::move(im));
      }
    }
    return otrack::train_hog_detector(train);
  }();
  return model;
}

auto aruco_detector() {
  const otrack::SceneConfig s = hard_scene(false);
  const auto& tool = s.tools[0];
  const auto& cam = s.rig[0];
  return otrack::MarkerBoxDetector{otrack::chain(otrack::ArucoExtract{tool, cam}, otrack::PlanarPose{tool, cam}), cam, tool};
}

template <class Tracker>
void run_frames(benchmark::State& state, const std::vector<cv::Mat>& images, Tracker prototype) {
  std::uint64_t tracked = 0, seen = 0;
  for (auto _ : state) {
    Tracker tracker = prototype;
    for (std::uint64_t i = 0; i < images.size(); ++i) {
      cv::Mat image = images[i];  // a header: ImageView views it
      otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(image), {}};
      f.stamp.sequence = i;
      f.stamp.timestamp = static_cast<double>(i) / 30.0;
      const otrack::TrackedBox b = tracker.process(f);
      tracked += b.tracked() ? 1 : 0;
      ++seen;
    }
  }
  state.counters["boxed_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(seen);
}

void BM_ArucoDetectorAlone(benchmark::State& state) {
  run_frames(state, frames(false), otrack::BoxTracker{otrack::BoxTrackerOptions{}, aruco_detector()});
}
void BM_ArucoDetectorKlt(benchmark::State& state) {
  otrack::BoxTrackerOptions o;
  o.fusion = otrack::BoxFusion::detector_first;
  run_frames(state, frames(false), otrack::BoxTracker{o, aruco_detector(), otrack::KltBox{}});
}
void BM_ArucoProduct(benchmark::State& state) {
  run_frames(state, frames(false), otrack::BoxTracker{otrack::BoxTrackerOptions{}, aruco_detector(), otrack::KltBox{}, otrack::FlowBox{}});
}
void BM_HogDetectorAlone(benchmark::State& state) {
  run_frames(state, frames(true), otrack::BoxTracker{otrack::BoxTrackerOptions{}, otrack::HogBoxDetector{hog_model()}});
}
void BM_HogProduct(benchmark::State& state) {
  run_frames(state, frames(true),
             otrack::BoxTracker{otrack::BoxTrackerOptions{}, otrack::HogBoxDetector{hog_model()}, otrack::KltBox{}, otrack::FlowBox{}});
}

BENCHMARK(BM_ArucoDetectorAlone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ArucoDetectorKlt)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ArucoProduct)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HogDetectorAlone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HogProduct)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  (void)frames(false);  // rendered and trained before any row is timed
  (void)frames(true);
  (void)hog_model();
  RowTimes rows;
  benchmark::RunSpecifiedBenchmarks(&rows);
  const auto per_frame = [&](const char* row) { return rows.cpu(row) / static_cast<double>(kFrames); };
  const double aruco = per_frame("BM_ArucoDetectorAlone"), hog = per_frame("BM_HogDetectorAlone");
  if (aruco > 0.0)
    std::printf("\nCPU per frame, 1080p: ArUco method as detector %.2f ms, + KLT %.2f ms (%.2fx), + KLT + flow %.2f ms (%.2fx)\n",
                aruco, per_frame("BM_ArucoDetectorKlt"), per_frame("BM_ArucoDetectorKlt") / aruco,
                per_frame("BM_ArucoProduct"), per_frame("BM_ArucoProduct") / aruco);
  if (hog > 0.0)
    std::printf("CPU per frame, 720p: learned detector %.2f ms, + KLT + flow %.2f ms (%.2fx)\n", hog,
                per_frame("BM_HogProduct"), per_frame("BM_HogProduct") / hog);
  benchmark::Shutdown();
}
