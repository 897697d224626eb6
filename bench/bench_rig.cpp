// The four-camera rig method against itself on one thread and two, and against the mono
// sphere method per camera, in one run (these machines are noisy: only ratios of rows of the
// same run are compared). Frames: the jhu_rig scene's first 20 instants, 4 x 1280x720,
// rendered once; one bundle per iteration, wall time (the branches run on oneTBB). The
// recording rows read the same frames from PNG files, as otrack-track does: one iteration
// is the whole 20-bundle recording, read, decoded and tracked.
//
//   build/bench/bench_rig
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/multiview.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/sources/video_source.hpp>
#include <otrack/synth/scene.hpp>
#include <otrack/synth/scene_files.hpp>
#include <otrack/synth/synthetic_source.hpp>

#include "row_times.hpp"

namespace {

constexpr std::size_t kCameras = 4;

const otrack::SceneConfig& scene() {
  static const otrack::SceneConfig s = [] {
    otrack::SceneConfig c = otrack::scene_preset("jhu_rig");
    c.frame_count = 20;  // before the first hand (frame 20, camera 0): every camera sees the tool
    return c;
  }();
  return s;
}

// frames[c][f]: camera c's frame f.
const std::array<std::vector<cv::Mat>, kCameras>& frames() {
  static const auto f = [] {
    std::array<std::vector<cv::Mat>, kCameras> v;
    for (std::size_t c = 0; c < kCameras; ++c) {
      otrack::SyntheticSource source(scene(), static_cast<int>(c));
      while (auto frame = source.next()) v[c].push_back(frame->image.mat().clone());
    }
    return v;
  }();
  return f;
}

otrack::BgrFrame frame_of(std::size_t c, std::uint64_t i) {
  auto& f = const_cast<std::vector<cv::Mat>&>(frames()[c]);
  otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(f[i % f.size()]), {}};
  frame.stamp.sequence = i;
  frame.stamp.timestamp = static_cast<double>(i) / scene().fps;
  frame.stamp.camera_id = static_cast<int>(c);
  return frame;
}

// A rig source that never runs dry (the benchmark feeds bundles itself).
struct NoFrames {
  std::optional<otrack::BgrFrame> next() { return std::nullopt; }
};

otrack::RigSphereMethodOptions options(int threads) {
  otrack::RigSphereMethodOptions o;
  o.range = {200, 600};
  o.threads.threads = threads;
  return o;
}

// One bundle of four cameras per iteration: per-camera threshold + blobs in parallel
// branches, then correspondence, triangulation, registration and pose refinement.
template <int Threads>
void BM_RigBundle(benchmark::State& state) {
  (void)frames();  // rendered before the clock starts
  auto tracker = otrack::rig_sphere_tracker(otrack::RigSource<NoFrames, kCameras>{{}}, scene().rig, scene().tools[0],
                                            options(Threads));
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    const std::array<otrack::BgrFrame, kCameras> bundle{frame_of(0, i), frame_of(1, i), frame_of(2, i), frame_of(3, i)};
    tracker.process(bundle, [&](const otrack::ToolPose& p) { tracked += p.tracked(); });
    ++i;
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
}

// Blob bounds and coarse grid for the working range of these rows (200-600 mm).
otrack::BlobLimits limits(std::size_t c) {
  otrack::SpherePoseOptions o;
  o.min_depth_mm = 200;
  o.max_depth_mm = 600;
  return otrack::sphere_blob_limits(scene().tools[0], scene().rig[c], o);
}

// The per-camera branches alone (threshold + blobs of four cameras), without the 3D stages.
template <int Threads>
void BM_RigBlobs(benchmark::State& state) {
  (void)frames();
  const auto& tool = scene().tools[0];
  otrack::BranchArray<otrack::RigCameraBranch, kCameras> branches(
      otrack::RigCameraBranch{tool.spheres, limits(0)}, {Threads});
  std::uint64_t i = 0;
  for (auto _ : state) {
    const std::array<otrack::BgrFrame, kCameras> bundle{frame_of(0, i), frame_of(1, i), frame_of(2, i), frame_of(3, i)};
    const auto blobs = branches.process(bundle);
    benchmark::DoNotOptimize(blobs);
    ++i;
  }
}

// The 3D stages alone (correspondence to the refined pose), on the blobs of a bundle.
void BM_RigSpheresOnly(benchmark::State& state) {
  const auto& tool = scene().tools[0];
  std::vector<std::array<otrack::BlobObservations, kCameras>> blobs(frames()[0].size());
  for (std::size_t c = 0; c < kCameras; ++c) {  // one branch per camera: its colour table is built once
    otrack::RigCameraBranch branch{tool.spheres, limits(c)};
    for (std::uint64_t f = 0; f < blobs.size(); ++f) blobs[f][c] = branch.process(frame_of(c, f));
  }
  otrack::RigSpheres<> spheres{otrack::RigGeometry{scene().rig}, tool};
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    const otrack::ToolPose p = spheres.process(blobs[i++ % blobs.size()]);
    tracked += p.tracked();
    benchmark::DoNotOptimize(p);
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
}

// The scene written once, as otrack-make-scene writes it (camera c's frames in frames or frames_c).
const std::filesystem::path& recording() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / "otrack_bench_rig";
    std::filesystem::remove_all(d);
    otrack::write_scene(scene(), d);
    return d;
  }();
  return dir;
}

// The whole recording per iteration: RigSource reading the cameras' PNG files (at once
// with Threads 2), the branches, the 3D stages.
template <int Threads>
void BM_RigRecording(benchmark::State& state) {
  (void)recording();
  std::uint64_t bundles = 0, tracked = 0;
  for (auto _ : state) {
    // Opening the inputs and building the tracker (its colour table: ~0.1 s; ~0.4 s in all,
    // serial) is not the bundles' work.
    state.PauseTiming();
    auto input = [](std::size_t c) {
      const std::string sub = c == 0 ? "frames" : "frames_" + std::to_string(c);
      return otrack::VideoSource(recording() / sub / "frame_%05d.png", scene().fps, static_cast<int>(c));
    };
    otrack::RigSource rig{std::array{input(0), input(1), input(2), input(3)},
                          {.tolerance_s = 0.5 / scene().fps, .threads = Threads}};
    auto tracker = otrack::rig_sphere_tracker(std::move(rig), scene().rig, scene().tools[0], options(Threads));
    state.ResumeTiming();
    tracker.run([&](const otrack::ToolPose& p) {
      tracked += p.tracked();
      ++bundles;
    });
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(bundles, 1));
}

// The mono sphere method on camera 0's frames (its search windows on or off), per frame.
template <bool Windows>
void BM_MonoFrame(benchmark::State& state) {
  (void)frames();
  otrack::SphereMethodOptions o;
  o.range = {200, 600};
  o.windows.enabled = Windows;
  auto tracker = otrack::sphere_tracker(NoFrames{}, scene().rig[0], scene().tools[0], o);
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    tracker.process(frame_of(0, i++), [&](const otrack::ToolPose& p) { tracked += p.tracked(); });
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
}

BENCHMARK_TEMPLATE(BM_RigBundle, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_RigBundle, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_RigBlobs, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_RigBlobs, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RigSpheresOnly)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_RigRecording, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_RigRecording, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_MonoFrame, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_MonoFrame, true)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  RowTimes rows;
  benchmark::RunSpecifiedBenchmarks(&rows);
  const double one = rows.real("BM_RigBundle<1>"), two = rows.real("BM_RigBundle<2>");
  const double spheres = rows.real("BM_RigSpheresOnly");
  const double blobs1 = rows.real("BM_RigBlobs<1>"), blobs2 = rows.real("BM_RigBlobs<2>");
  const double mono = rows.real("BM_MonoFrame<false>"), mono_windows = rows.real("BM_MonoFrame<true>");
  const double rec1 = rows.real("BM_RigRecording<1>"), rec2 = rows.real("BM_RigRecording<2>");
  if (rec1 > 0 && rec2 > 0) {
    const double n = static_cast<double>(scene().frame_count);
    std::printf("\nfrom PNG files, as otrack-track: per bundle 1 thread %.3f ms, 2 threads %.3f ms: %.2fx "
                "(reading and decoding the cameras at once too)\n", rec1 / n, rec2 / n, rec1 / rec2);
  }
  if (one > 0 && two > 0 && mono > 0 && mono_windows > 0) {
    std::printf("\nfour cameras at 1280x720, wall time per bundle: 1 thread %.3f ms, 2 threads %.3f ms: %.2fx "
                "(the issue asks >= 1.7 on 2 cores)\n", one, two, one / two);
    std::printf("the per-camera branches alone: 1 thread %.3f ms, 2 threads %.3f ms: %.2fx\n", blobs1, blobs2,
                blobs1 / blobs2);
    std::printf("the 3D stages (correspondence to the refined pose): %.3f ms per bundle, %.0f %% of the 1-thread bundle\n",
                spheres, 100.0 * spheres / one);
    std::printf("per camera on 1 thread: %.3f ms; the mono method per frame %.3f ms whole-frame (ratio %.2f), %.3f ms "
                "with its search windows (ratio %.2f); > 1 means the rig is slower per camera\n",
                one / kCameras, mono, one / kCameras / mono, mono_windows, one / kCameras / mono_windows);
  }
  benchmark::Shutdown();
}
