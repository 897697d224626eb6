#pragma once
// Benchmarking a pipeline of your own in a few lines, with Google Benchmark: each row is a
// pipeline over the same frames (decoded once, in memory), one frame an iteration, every
// stage timed; after the run, a report of each row's CPU time per frame, its ratio to the
// baseline row, and each stage's median. Link benchmark::benchmark.
//
//   int main(int argc, char** argv) {
//     const auto frames = otrack::bench_frames(otrack::VideoSource{"session.mp4"}, 64);
//     otrack::benchmark_pipeline("library", frames, [&](auto source) {
//       return otrack::sphere_tracker(std::move(source), camera, tool); }, {.baseline = true});
//     otrack::benchmark_pipeline("mine", frames, [&](auto source) {
//       return std::move(source) | otrack::YuvThreshold{range} | otrack::Blobs{limits} | MyPose{tool, camera}; });
//     return otrack::run_pipeline_benchmarks(argc, argv);
//   }
//
// Rows run one after another: on a noisy host, pass --benchmark_repetitions=5 (the report
// takes each row's median) and read ratios, not absolute times. bench/bench_my_pipeline.cpp
// is a worked example; docs/runtime.md says more.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <otrack/core/concepts.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/metrics/statistics.hpp>
#include <otrack/metrics/timed.hpp>
#include <otrack/sources/memory_source.hpp>

namespace otrack {

// Frames decoded once: every row reads the same pixels and none pays the decoding.
struct BenchFrames {
  std::vector<cv::Mat> images;
  double fps = 30.0;
};

// The first `max_frames` good frames of a BGR source (a VideoSource over a recording, a
// SyntheticSource over a scene). Throws std::invalid_argument when it gives none.
template <Source S>
BenchFrames bench_frames(S source, std::size_t max_frames = 64) {
  BenchFrames out;
  double first = 0.0, last = 0.0;
  while (out.images.size() < max_frames) {
    auto frame = source.next();
    if (!frame) break;
    if (frame->stamp.bad_frame || frame->image.empty()) continue;
    if (out.images.empty()) first = frame->stamp.timestamp;
    last = frame->stamp.timestamp;
    out.images.push_back(frame->image.mat().clone());
  }
  if (out.images.empty()) throw std::invalid_argument("otrack::bench_frames: the source gave no frame");
  if (out.images.size() > 1 && last > first) out.fps = static_cast<double>(out.images.size() - 1) / (last - first);
  return out;
}

struct PipelineBenchOptions {
  bool baseline = false;  // the row the others' ratios are taken against (the first such row)
};

// CPU time of the calling thread, seconds (what a row spends, whatever else the host runs).
inline double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

namespace detail {

struct BenchRowRun {
  std::int64_t iterations = 0;
  double cpu_ms_per_frame = 0.0;
  double tracked = -1.0;  // share of frames with a tracked pose; -1: the output is no pose
  std::vector<StageTiming> stages;
};

struct BenchRow {
  std::string name;
  bool baseline = false;
  std::vector<BenchRowRun> runs;  // every call of the row's function, in order
};

inline std::vector<BenchRow>& bench_rows() {
  static std::vector<BenchRow> rows;
  return rows;
}

}  // namespace detail

// Registers the Google Benchmark row `name`: `make` takes a source of `frames`
// (otrack::MemorySource<Bgr8>, looping) and returns the pipeline to measure. One frame an
// iteration; the frames and the pipeline are made before the timing starts.
template <class Make>
benchmark::internal::Benchmark* benchmark_pipeline(std::string name, const BenchFrames& frames, Make make,
                                                   PipelineBenchOptions options = {}) {
  auto& rows = detail::bench_rows();
  rows.push_back({name, options.baseline, {}});
  const std::size_t row = rows.size() - 1;
  return benchmark::RegisterBenchmark(name.c_str(), [row, &frames, make](benchmark::State& state) {
           auto pipeline = time_each_stage(make(MemorySource<Bgr8>(frames.images, frames.fps, 0)));
           using Output = typename decltype(pipeline)::output_type;
           std::uint64_t tracked = 0, frames_run = 0;
           auto& source = pipeline.template stage<0>();
           const double t0 = thread_cpu_seconds();
           for (auto _ : state) {
             auto frame = source.next();
             pipeline.process(*frame, [&](const Output& out) {
               if constexpr (std::is_same_v<Output, ToolPose>) tracked += out.tracked() ? 1 : 0;
               benchmark::DoNotOptimize(&out);
             });
             ++frames_run;
           }
           const double cpu_s = thread_cpu_seconds() - t0;
           detail::BenchRowRun run;
           run.iterations = state.iterations();
           run.cpu_ms_per_frame = frames_run > 0 ? 1e3 * cpu_s / static_cast<double>(frames_run) : 0.0;
           if constexpr (std::is_same_v<Output, ToolPose>) {
             run.tracked = frames_run > 0 ? static_cast<double>(tracked) / static_cast<double>(frames_run) : 0.0;
             state.counters["tracked"] = run.tracked;
           }
           run.stages = stage_timings(pipeline);
           detail::bench_rows()[row].runs.push_back(std::move(run));
         })
      ->Unit(benchmark::kMillisecond);
}

// After benchmark::RunSpecifiedBenchmarks(): for each row, its CPU time per frame (the median
// of its final runs: one per repetition), the ratio to the baseline row, the share tracked,
// and each stage's median per call.
inline void print_pipeline_report(std::FILE* out = stdout) {
  struct Summary {
    const detail::BenchRow* row;
    double cpu_ms;
    const detail::BenchRowRun* last;
  };
  std::vector<Summary> done;
  for (const detail::BenchRow& row : detail::bench_rows()) {
    if (row.runs.empty()) continue;  // filtered out
    // The final measurement's runs have the most iterations; warm-up calls have fewer.
    std::int64_t most = 0;
    for (const auto& r : row.runs) most = std::max(most, r.iterations);
    std::vector<double> cpu;
    const detail::BenchRowRun* last = nullptr;
    for (const auto& r : row.runs)
      if (r.iterations == most) {
        cpu.push_back(r.cpu_ms_per_frame);
        last = &r;
      }
    done.push_back({&row, summarize(cpu).median, last});
  }
  if (done.empty()) return;
  const Summary* base = nullptr;
  for (const Summary& s : done)
    if (s.row->baseline && base == nullptr) base = &s;
  std::fprintf(out, "\n%-28s %12s %14s %9s\n", "pipeline", "CPU ms/frame", base ? "/ baseline" : "", "tracked");
  for (const Summary& s : done) {
    char ratio[32] = "";
    if (base != nullptr && base->cpu_ms > 0.0) std::snprintf(ratio, sizeof ratio, "%.3f", s.cpu_ms / base->cpu_ms);
    char tracked[32] = "";
    if (s.last->tracked >= 0.0) std::snprintf(tracked, sizeof tracked, "%.1f %%", 100.0 * s.last->tracked);
    std::fprintf(out, "%-28s %12.3f %14s %9s%s\n", s.row->name.c_str(), s.cpu_ms, ratio, tracked,
                 s.row == (base ? base->row : nullptr) ? "   (baseline)" : "");
  }
  std::fprintf(out, "\nper stage, median per call (ms; a thresholder fused into its extractor is timed there):\n");
  for (const Summary& s : done) {
    std::fprintf(out, "  %s\n", s.row->name.c_str());
    for (const StageTiming& t : s.last->stages)
      if (t.duration_ms.count > 0) std::fprintf(out, "    %-24s %10.4f\n", t.name.c_str(), t.duration_ms.median);
      else std::fprintf(out, "    %-24s %10s\n", t.name.c_str(), "fused");
  }
}

// Initialize, run the registered rows (the command line's --benchmark_* flags apply),
// print the report. Returns main's exit status.
inline int run_pipeline_benchmarks(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  print_pipeline_report();
  benchmark::Shutdown();
  return 0;
}

}  // namespace otrack
