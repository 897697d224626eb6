// What watching costs: the sphere method with the overlay's taps and a disabled overlay,
// against the same method without them (they should cost nothing measurable), and what a
// rendered 1080p frame of the synthetic scenes costs. Rows of one run, ratios printed.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>
#include <vector>

#include <otrack/filter/kalman.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/synth/synthetic_source.hpp>
#include <otrack/threshold/hsv_threshold.hpp>
#include <otrack/viz.hpp>

#include "row_times.hpp"

namespace {

const otrack::SceneConfig& scene() {
  static const otrack::SceneConfig s = [] {
    otrack::SceneConfig c = otrack::scene_preset("spheres");
    c.frame_count = 16;
    return c;
  }();
  return s;
}

const std::vector<cv::Mat>& frames() {
  static const std::vector<cv::Mat> f = [] {
    std::vector<cv::Mat> v;
    otrack::SyntheticSource source(scene());
    while (auto frame = source.next()) v.push_back(frame->image.mat().clone());
    return v;
  }();
  return f;
}

template <class Pipeline>
void run_frames(benchmark::State& state, Pipeline& pipeline) {
  auto& f = const_cast<std::vector<cv::Mat>&>(frames());
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(f[i % f.size()]), {}};
    frame.stamp.sequence = i;
    frame.stamp.timestamp = static_cast<double>(i++) / scene().fps;
    pipeline.process(frame, [&](const otrack::ToolPose& p) { tracked += p.tracked() ? 1 : 0; });
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
}

void BM_Plain(benchmark::State& state) {
  const auto& tool = scene().tools[0];
  const auto& cam = scene().rig[0];
  auto p = otrack::MemorySource<otrack::Bgr8>(frames()) | otrack::HsvThreshold{tool.spheres.color} |
           otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} | otrack::SpherePose{tool, cam} | otrack::Kalman{};
  run_frames(state, p);
}

void BM_TapsAndDisabledOverlay(benchmark::State& state) {
  const auto& tool = scene().tools[0];
  const auto& cam = scene().rig[0];
  otrack::OverlayFeed feed;
  auto p = otrack::MemorySource<otrack::Bgr8>(frames()) | otrack::FrameTap{&feed} |
           otrack::HsvThreshold{tool.spheres.color} | otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} |
           otrack::BlobTap{&feed} | otrack::SpherePose{tool, cam} | otrack::Kalman{} |
           otrack::Overlay{cam, &feed, {.enabled = false, .output = otrack::OverlayOutput::memory}};
  run_frames(state, p);
}

void BM_RenderFrame(benchmark::State& state) {
  otrack::SyntheticSource source(scene());
  std::uint64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(source.render(i++ % scene().frame_count));
}

void BM_ConstructScene(benchmark::State& state) {
  for (auto _ : state) {
    otrack::SyntheticSource source(scene());
    benchmark::DoNotOptimize(source);
  }
}

void print_ratios(const RowTimes& rows) {
  const double plain = rows.cpu("BM_Plain"), watched = rows.cpu("BM_TapsAndDisabledOverlay");
  if (plain > 0)
    std::printf("\ntaps + disabled overlay / plain, CPU time per 1080p frame: %.3f (%.3f ms against %.3f ms)\n",
                watched / plain, watched, plain);
  std::printf("synthetic 1080p spheres: %.2f ms per rendered frame, %.0f ms to construct the scene\n",
              rows.cpu("BM_RenderFrame"), rows.cpu("BM_ConstructScene"));
}

}  // namespace

BENCHMARK(BM_Plain)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TapsAndDisabledOverlay)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ConstructScene)->Unit(benchmark::kMillisecond)->Iterations(3);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RowTimes rows;
  benchmark::RunSpecifiedBenchmarks(&rows);
  print_ratios(rows);
  benchmark::Shutdown();
}
