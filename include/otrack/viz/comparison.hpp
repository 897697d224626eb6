#pragma once
// Methods compared side by side on the same input: each run is measured the same way
// (PerformanceMetrics right after the method, then a FrameRateTrace and AccuracyMetrics),
// and the runs make one report — a table, JSON and plots (comparison_plots.hpp).
//
//   otrack::ComparisonReport report{.input = "scene 'spheres'"};
//   report.methods.push_back(otrack::measure_method("fused", "HsvThreshold | Blobs (fused) | ...",
//                                                   fused_pipeline, truths));
//   std::cout << otrack::format_comparison_table(report);
//   nlohmann::json j = report;
//
// The methods run one after another, not at once: CPU and memory are the process's, so two
// methods running together could not be told apart. Give them the same frames decoded once
// (sources/decoded_frames.hpp), and none pays for decoding.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include <otrack/core/pipeline.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/metrics/accuracy.hpp>
#include <otrack/metrics/detail/text_table.hpp>
#include <otrack/metrics/performance.hpp>
#include <otrack/metrics/summary_json.hpp>
#include <otrack/metrics/timed.hpp>
#include <otrack/metrics/truth.hpp>
#include <otrack/viz/frame_rate_trace.hpp>

namespace otrack {

struct MethodRun {
  std::string name;
  std::string description;              // the stages, in words
  RunReport report;
  PerformanceSummary performance;       // fps, latency, stages, cpu, memory (with its time series)
  std::optional<AccuracySummary> accuracy;  // when the input has ground truth
  std::vector<FrameScore> scores;       // per frame, when it has (for the error plot)
  std::vector<RatePoint> fps;           // results per second over the run
  std::uint64_t tracked = 0;
};

struct ComparisonReport {
  std::string input;                    // what was tracked (scene preset, recording)
  std::uint64_t frames = 0;             // frames each method was given (0: all)
  std::vector<MethodRun> methods;
  std::vector<std::string> plots;       // the PNG files written (write_comparison_plots)
  // When the input was decoded (a scene rendered) once for all methods
  // (sources/decoded_frames.hpp): how long that took, and what it kept in memory.
  double decode_seconds = 0.0;
  double decoded_mib = 0.0;
};

// A stage that times parts of itself (a composite, such as a baseline that runs its own
// modules) reports them with stage_timings().
template <class S>
concept ReportsStageTimings = requires(const S& s) {
  { s.stage_timings() } -> std::convertible_to<std::vector<StageTiming>>;
};

// Every Timed<> stage and every stage that reports its own timings, in pipeline order.
template <class... Stages>
std::vector<StageTiming> collect_stage_timings(Pipeline<Stages...>& pipeline) {
  std::vector<StageTiming> out;
  std::apply(
      [&](const auto&... stage) {
        const auto add = [&](const auto& s) {
          using S = std::remove_cvref_t<decltype(s)>;
          if constexpr (is_timed<S>::value) {
            out.push_back({s.name(), s.stats_ms()});
            if constexpr (ReportsStageTimings<typename S::stage_type>)
              for (StageTiming& t : s.stage().stage_timings()) out.push_back(std::move(t));
          } else if constexpr (ReportsStageTimings<S>) {
            for (StageTiming& t : s.stage_timings()) out.push_back(std::move(t));
          }
        };
        (add(stage), ...);
      },
      pipeline.stages());
  return out;
}

struct MeasureOptions {
  RunLimits limits{};                    // frames / seconds per method
  PerformanceOptions performance{};      // expected frames, CPU sample period
  AccuracyOptions accuracy{};            // false-pose bounds
  double fps_window_s = 0.25;            // FPS averaged over windows this long at most
  std::function<void(std::uint64_t)> on_frame{};  // after each frame (progress); may be empty
};

namespace detail {
struct no_inspection {
  template <class P>
  void operator()(P&) const noexcept {}
};
}  // namespace detail

// Runs a pipeline whose output is a ToolPose to its end (or the limits) and measures it.
// `truths`: the truth of each frame (empty: no ground truth, no accuracy). The span must
// outlive the call. `inspect(pipeline)` is called after the run, with the measured pipeline
// (the method's stages, then the three metric sinks), to read what a stage kept.
template <class... Stages, class Inspect = detail::no_inspection>
MethodRun measure_method(std::string name, std::string description, Pipeline<Stages...> pipeline,
                         std::span<const FrameTruth> truths, const MeasureOptions& options = {},
                         Inspect&& inspect = {}) {
  static_assert(std::is_same_v<typename Pipeline<Stages...>::output_type, ToolPose>,
                "otrack::measure_method: the pipeline must end in a ToolPose (a pose stage or a filter)");
  AccuracyOptions acc = options.accuracy;
  if (acc.expected_frames == 0) acc.expected_frames = options.performance.expected_frames;
  auto measured = std::move(pipeline) | PerformanceMetrics{options.performance} |
                  FrameRateTrace{options.performance.expected_frames} |
                  AccuracyMetrics<std::span<const FrameTruth>>{truths, acc};
  std::uint64_t done = 0, tracked = 0;
  MethodRun run;
  run.report = measured.run(
      [&](const ToolPose& pose) {
        ++done;
        if (pose.tracked()) ++tracked;
        if (options.on_frame) options.on_frame(done);
      },
      options.limits);
  inspect(measured);
  run.name = std::move(name);
  run.description = std::move(description);
  run.tracked = tracked;
  // By index: the method's own stages may hold metrics of these types too.
  constexpr std::size_t kFirst = sizeof...(Stages);
  run.performance = measured.template stage<kFirst>().summary(collect_stage_timings(measured));
  const std::span<const double> times = measured.template stage<kFirst + 1>().times_s();
  // Short runs get shorter windows, so that their FPS line has a dozen points, not one.
  const double duration = times.empty() ? 0.0 : times.back();
  run.fps = fps_series(times, std::min(options.fps_window_s, std::max(0.05, duration / 12.0)));
  auto& accuracy = measured.template stage<kFirst + 2>();
  if (!truths.empty()) {
    run.accuracy = accuracy.summary();
    run.scores.assign(accuracy.frames().begin(), accuracy.frames().end());
  }
  return run;
}

// One row per method: FPS, latency median and p95, CPU, peak memory, and accuracy where
// there is a truth.
inline std::string format_comparison_table(const ComparisonReport& report) {
  using detail::fixed_text;
  bool any_truth = false;
  for (const MethodRun& m : report.methods) any_truth = any_truth || m.accuracy.has_value();
  std::vector<std::string> header{"method", "frames", "tracked", "fps", "lat med ms", "lat p95 ms", "cpu %",
                                  "peak rss MiB"};
  if (any_truth)
    for (const char* h : {"tip med mm", "tip p95 mm", "rot med deg", "detected %", "false poses"}) header.push_back(h);
  detail::TextTable t(header);
  for (const MethodRun& m : report.methods) {
    const PerformanceSummary& p = m.performance;
    std::vector<std::string> row{m.name,
                                 std::to_string(p.frames),
                                 std::to_string(m.tracked),
                                 fixed_text(p.fps, 1),
                                 fixed_text(p.latency_ms.median, 3),
                                 fixed_text(p.latency_ms.p95, 3),
                                 fixed_text(p.cpu_percent, 0),
                                 fixed_text(p.peak_rss_mib, 1)};
    if (any_truth) {
      if (m.accuracy) {
        const AccuracySummary& a = *m.accuracy;
        row.push_back(fixed_text(a.tip_mm.median, 3));
        row.push_back(fixed_text(a.tip_mm.p95, 3));
        row.push_back(fixed_text(a.rotation_deg.median, 3));
        row.push_back(std::isnan(a.detection_rate) ? "-" : fixed_text(100.0 * a.detection_rate, 1));
        row.push_back(std::to_string(a.false_poses));
      } else {
        for (int i = 0; i < 5; ++i) row.emplace_back("-");
      }
    }
    t.add(std::move(row));
  }
  return t.str();
}

// Per method and stage: median and p95 of each timed stage, ms.
inline std::string format_stage_table(const ComparisonReport& report) {
  using detail::fixed_text;
  detail::TextTable t({"method / stage", "calls", "median ms", "p95 ms", "mean ms"});
  for (const MethodRun& m : report.methods)
    for (const StageTiming& s : m.performance.stages)
      t.add({m.name + " / " + s.name, std::to_string(s.duration_ms.count), fixed_text(s.duration_ms.median, 3),
             fixed_text(s.duration_ms.p95, 3), fixed_text(s.duration_ms.mean, 3)});
  return t.str();
}

inline void to_json(nlohmann::json& j, const RatePoint& p) { j = {{"time_s", p.time_s}, {"fps", p.fps}}; }

inline void to_json(nlohmann::json& j, const MethodRun& m) {
  const PerformanceSummary& p = m.performance;
  j = {{"name", m.name},
       {"description", m.description},
       {"frames", p.frames},
       {"tracked", m.tracked},
       {"stop_reason", to_string(m.report.reason)},
       {"fps", detail::json_number(p.fps)},
       {"latency_ms", p.latency_ms},
       {"cpu_percent", detail::json_number(p.cpu_percent)},
       {"peak_rss_mib", detail::json_number(p.peak_rss_mib)},
       {"stages", p.stages},
       {"fps_series", m.fps},
       {"performance", p},
       {"accuracy", m.accuracy ? nlohmann::json(*m.accuracy) : nlohmann::json(nullptr)}};
}

inline void to_json(nlohmann::json& j, const ComparisonReport& r) {
  j = {{"input", r.input},        {"frames", r.frames},           {"cpu_cores", cpu_cores()},
       {"methods", r.methods},    {"plots", r.plots},             {"decode_seconds", r.decode_seconds},
       {"decoded_mib", r.decoded_mib}};
}

}  // namespace otrack
