// The soak: a long run at a small resolution, as a tracker left on for an hour would see
// it, through the stages otrack-track runs after its source (method, CSV log, TUM
// trajectory), from frames in memory (no decoding). After warm-up, resident memory must not
// grow and a frame must not call operator new (cv::Mat buffers come from malloc through
// cv::fastMalloc and are not counted; resident memory would show them piling up).
//
//   build/bench/bench_soak [--soak_frames=100000]
//
// Prints per method: RSS after warm-up and at the end, heap allocations per frame after
// warm-up, and the share tracked. The frames are a rendered clip (spheres with distractors
// and a still span; the ArUco marker) looped, so the tool jumps back at each loop's end
// and is re-acquired: the cold-start path is soaked too.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <otrack/aruco.hpp>
#include <otrack/io/csv_log.hpp>
#include <otrack/io/tum_writer.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/metrics/process_usage.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/synth.hpp>

#include "count_allocations.hpp"

namespace {

std::uint64_t g_frames = 100000;
constexpr std::uint64_t kWarmUp = 2000;

// A preset at 640x480: the same field of view, its clip rendered once.
struct Clip {
  otrack::CameraModel camera;
  otrack::Tool tool;
  std::vector<cv::Mat> frames;
};
Clip clip(const char* preset) {
  otrack::SceneConfig cfg = otrack::scene_preset(preset);
  const otrack::CameraModel base = cfg.rig.at(0);
  const double s = 640.0 / base.width();
  otrack::CameraModel cam(640, 480, base.fx() * s, base.fy() * s, base.cx() * s, base.cy() * s);
  cam.set_distortion(base.distortion().data(), base.distortion_count());
  cfg.rig = {cam};
  Clip c{cam, cfg.tools.at(0), {}};
  otrack::SyntheticSource source(cfg);
  while (auto f = source.next()) c.frames.push_back(f->image.mat().clone());
  return c;
}

template <class MakeTracker>
void soak(benchmark::State& state, const char* preset, MakeTracker make) {
  const Clip c = clip(preset);
  const auto dir = std::filesystem::temp_directory_path();
  const std::string name = std::string("otrack_soak_") + preset;
  for (auto _ : state) {
    auto tracker = make(otrack::MemorySource<otrack::Bgr8>(c.frames, 30.0, 0), c) |
                   otrack::CsvLog(dir / (name + ".csv")) | otrack::TumWriter(dir / (name + ".tum"));
    std::uint64_t tracked = 0;
    const auto count = [&](const otrack::ToolPose& p) { tracked += p.tracked() ? 1 : 0; };
    tracker.run(count, {.max_frames = kWarmUp});
    const double rss_warm = otrack::process_rss_mib();
    const long allocations_warm = g_allocations.load();
    tracked = 0;
    const auto report = tracker.run(count, {.max_frames = g_frames - kWarmUp});
    const long allocations = g_allocations.load() - allocations_warm;
    const double rss_end = otrack::process_rss_mib();
    const double frames = static_cast<double>(std::max<std::uint64_t>(report.frames, 1));
    state.counters["rss_warm_MiB"] = rss_warm;
    state.counters["rss_end_MiB"] = rss_end;
    state.counters["rss_growth_MiB"] = rss_end - rss_warm;
    state.counters["allocs_per_frame"] = static_cast<double>(allocations) / frames;
    state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / frames;
    std::printf("soak %-7s %llu frames at 640x480: RSS %.2f MiB after warm-up, %.2f MiB at the end (%+.3f MiB); "
                "%.4f heap allocations per frame after warm-up (%ld in all); %.1f %% tracked\n",
                preset, static_cast<unsigned long long>(g_frames), rss_warm, rss_end, rss_end - rss_warm,
                static_cast<double>(allocations) / frames, allocations, 100.0 * static_cast<double>(tracked) / frames);
  }
  std::filesystem::remove(dir / (name + ".csv"));
  std::filesystem::remove(dir / (name + ".tum"));
}

void BM_SoakSpheres(benchmark::State& state) {
  soak(state, "spheres", [](auto source, const Clip& c) { return otrack::sphere_tracker(std::move(source), c.camera, c.tool); });
}

void BM_SoakAruco(benchmark::State& state) {
  soak(state, "aruco", [](auto source, const Clip& c) { return otrack::aruco_tracker(std::move(source), c.camera, c.tool); });
}

}  // namespace

BENCHMARK(BM_SoakSpheres)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_SoakAruco)->Iterations(1)->Unit(benchmark::kSecond);

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--soak_frames=", 14) == 0) g_frames = std::max<std::uint64_t>(std::strtoull(argv[i] + 14, nullptr, 10), kWarmUp + 1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
