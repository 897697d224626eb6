// What watching costs: the sphere method with the overlay's taps and a disabled overlay,
// against the same method without them (they should cost nothing measurable), and what a
// rendered 1080p frame of the synthetic scenes costs. Rows of one run, ratios printed.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>
#include <vector>

#include <otrack/viz.hpp>

#include "row_times.hpp"
#include "sphere_frames.hpp"

namespace {

using otrack_bench::run_sphere_frames;
using otrack_bench::sphere_frames;
using otrack_bench::sphere_scene;

void BM_Plain(benchmark::State& state) {
  auto p = otrack_bench::sphere_method();
  run_sphere_frames(state, p);
}

void BM_TapsAndDisabledOverlay(benchmark::State& state) {
  const auto& tool = sphere_scene().tools[0];
  const auto& cam = sphere_scene().rig[0];
  otrack::OverlayFeed feed;
  auto p = otrack::MemorySource<otrack::Bgr8>(sphere_frames()) | otrack::FrameTap{&feed} |
           otrack::HsvThreshold{tool.spheres.color} | otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} |
           otrack::BlobTap{&feed} | otrack::SpherePose{tool, cam} | otrack::Kalman{} |
           otrack::Overlay{cam, &feed, {.enabled = false, .output = otrack::OverlayOutput::memory}};
  run_sphere_frames(state, p);
}

void BM_RenderFrame(benchmark::State& state) {
  otrack::SyntheticSource source(sphere_scene());
  std::uint64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(source.render(i++ % sphere_scene().frame_count));
}

void BM_ConstructScene(benchmark::State& state) {
  for (auto _ : state) {
    otrack::SyntheticSource source(sphere_scene());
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
