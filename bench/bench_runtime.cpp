// What the runtime layer costs a frame: the sphere method run directly, against the same
// pipeline type chosen by name from an otrack::PipelineMenu (a std::variant visited once
// per run) and tuned by name (parameters set through the pipeline's table), and against a
// run that takes a posted change before every 16 frames. Each row interleaves the two
// sides run by run over the same frames (thread CPU time), so that the host's drift falls
// on both; the ratios are printed at the end (the issue asks the named run to be within 2 %
// of the direct one).
//
//   build/bench/bench_runtime
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <variant>
#include <vector>

#include <opencv2/core/utility.hpp>

#include <otrack/bench/pipeline_benchmark.hpp>
#include <otrack/core/pipeline_menu.hpp>

#include "sphere_frames.hpp"

namespace {

constexpr std::uint64_t kFramesPerRun = 16;

// The "spheres" preset's frames at 1080p, looped: each run takes the next 16.
auto unfiltered_sphere_method() {
  const auto& tool = otrack_bench::sphere_scene().tools[0];
  const auto& cam = otrack_bench::sphere_scene().rig[0];
  return otrack::MemorySource<otrack::Bgr8>(otrack_bench::sphere_frames(), 30.0, 0) |
         otrack::HsvThreshold{tool.spheres.color} | otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} |
         otrack::SpherePose{tool, cam};
}
auto looped_sphere_method() { return unfiltered_sphere_method() | otrack::Kalman{}; }

struct Setup {};  // what a menu's entries are made from: nothing here

const auto& menu() {
  static const auto m = otrack::pipeline_menu(
      otrack::named("spheres", [](const Setup&) { return looped_sphere_method(); }),
      // Another type, so that the variant has a real choice to make.
      otrack::named("spheres-unfiltered", [](const Setup&) { return unfiltered_sphere_method(); }));
  return m;
}

// Per frame, each side of an A/B row, summed over its iterations.
struct AB {
  double a_s = 0.0, b_s = 0.0;
  std::uint64_t runs = 0;
  [[nodiscard]] double ratio() const { return a_s > 0.0 ? b_s / a_s : 0.0; }
};
AB named_ab, posted_ab;

template <class Tracker>
double timed_run(benchmark::State& state, Tracker& tracker, std::uint64_t& tracked) {
  const double t0 = otrack::thread_cpu_seconds();
  const auto report = tracker.run([&](const otrack::ToolPose& p) { tracked += p.tracked() ? 1 : 0; },
                                  {.max_frames = kFramesPerRun});
  const double t = otrack::thread_cpu_seconds() - t0;
  if (report.frames != kFramesPerRun) state.SkipWithError("a run took fewer frames than asked");
  return t;
}

// Each iteration runs the direct pipeline and the other one over the same 16 frames, in
// turn first, so that the host's drift (25 % between rows a minute apart here) falls on both.
template <class Other>
void interleaved(benchmark::State& state, Other&& other_run, AB& ab) {
  auto direct = looped_sphere_method();
  std::uint64_t tracked_direct = 0, tracked_other = 0;
  ab = {};  // the last call (Google Benchmark's final measurement) is the one reported
  for (auto _ : state) {
    // A B, then B A: whichever runs second finds the frames in cache.
    if (ab.runs % 2 == 0) {
      ab.a_s += timed_run(state, direct, tracked_direct);
      ab.b_s += other_run(tracked_other);
    } else {
      ab.b_s += other_run(tracked_other);
      ab.a_s += timed_run(state, direct, tracked_direct);
    }
    ++ab.runs;
  }
  const double frames = static_cast<double>(ab.runs * kFramesPerRun);
  state.counters["direct_ms"] = 1e3 * ab.a_s / frames;
  state.counters["other_ms"] = 1e3 * ab.b_s / frames;
  state.counters["ratio"] = ab.ratio();
  state.counters["tracked"] = static_cast<double>(tracked_other) / frames;
  if (tracked_direct != tracked_other) state.SkipWithError("the two pipelines tracked different frames");
}

// Chosen by name from the menu and tuned by name to the values it has: the same work per frame.
void BM_DirectVsNamed(benchmark::State& state) {
  auto tracker = menu().make("spheres", Setup{});
  std::visit(
      [](auto& t) {
        t.set_parameter("pose.max_rms_px", "1");
        t.set_parameter("filter.max_gap_s", "0.25");
        t.set_parameter("blobs.min_roundness", "0.6");
      },
      tracker);
  interleaved(
      state, [&](std::uint64_t& tracked) { return std::visit([&](auto& t) { return timed_run(state, t, tracked); }, tracker); },
      named_ab);
}

// A change posted before every run of 16 frames: what applying one costs, spread out.
void BM_DirectVsPosted(benchmark::State& state) {
  auto tracker = menu().make("spheres", Setup{});
  interleaved(
      state,
      [&](std::uint64_t& tracked) {
        return std::visit(
            [&](auto& t) {
              t.post_parameter("pose.max_rms_px", "1");
              return timed_run(state, t, tracked);
            },
            tracker);
      },
      posted_ab);
}

void print_ratios() {
  if (named_ab.runs > 0)
    std::printf("named and tuned by name / direct, CPU per frame: %.3f over %llu interleaved runs of %llu frames "
                "(the issue asks within 2 %%: 0.98 to 1.02)\n",
                named_ab.ratio(), static_cast<unsigned long long>(named_ab.runs),
                static_cast<unsigned long long>(kFramesPerRun));
  if (posted_ab.runs > 0)
    std::printf("a change posted every %llu frames / direct, CPU per frame: %.3f\n",
                static_cast<unsigned long long>(kFramesPerRun), posted_ab.ratio());
}

}  // namespace

BENCHMARK(BM_DirectVsNamed)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_DirectVsPosted)->Unit(benchmark::kMillisecond)->MinTime(2.0);

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  print_ratios();
  benchmark::Shutdown();
}
