#pragma once
// MOTT's computational metrics as a sink: frames per second over a run, the latency of every
// frame (steady clock now minus Stamp::arrival, as CsvLog measures it), and CPU use and
// resident memory of the process over time (ProcessSampler). Put it last in a pipeline, so
// the latency covers every stage before it; wrap stages in Timed<> for per-stage latency.
//
// One run is one measurement: initialize() (the pipeline's first phase) starts it afresh,
// finalize() ends it. Used outside a pipeline, the first consume() starts it.
// consume() does not allocate while the frames fit the reserved table (expected_frames).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/metrics/process_usage.hpp>
#include <otrack/metrics/statistics.hpp>
#include <otrack/metrics/timed.hpp>

namespace otrack {

struct PerformanceOptions {
  std::size_t expected_frames = 10'000;  // latencies to reserve for
  double sample_period_s = 0.1;          // CPU and memory sampled this often (0: every frame)
};

struct PerformanceSummary {
  std::uint64_t frames = 0;
  double seconds = 0.0;  // wall time of the run
  double fps = SampleStats::kNaN;
  SampleStats latency_ms;            // per frame, arrival to this sink
  std::vector<StageTiming> stages;   // per stage (Timed<> stages; see stage_timings)
  double cpu_percent = SampleStats::kNaN;  // average over the run, 100 = one core
  unsigned cpu_cores = 1;
  SampleStats cpu_percent_samples;         // over the sample intervals
  double peak_rss_mib = SampleStats::kNaN;
  std::vector<ProcessSample> samples;      // the time series
};

// Values that carry the stamp of the frame they came from (ToolPose, Frame, ...).
template <class T>
concept Stamped = requires(const T& v) {
  { v.stamp } -> std::convertible_to<const Stamp&>;
};

class PerformanceMetrics {
 public:
  using clock = std::chrono::steady_clock;

  explicit PerformanceMetrics(PerformanceOptions options = {})
      : options_(options), sampler_(options.sample_period_s) {
    latencies_ms_.reserve(options_.expected_frames);
  }

  // Starts a measurement (the storage reserved is kept).
  void initialize() { start(clock::now()); }

  template <Stamped T>
  void consume(const T& value) {
    const auto now = clock::now();
    const Stamp& stamp = value.stamp;
    if (!running_) {
      start(now);
      // Outside a pipeline, the run began when the first frame arrived (if it says when).
      if (stamp.arrival != clock::time_point{} && stamp.arrival < now) start_ = stamp.arrival;
    }
    if (stamp.arrival != clock::time_point{})
      latencies_ms_.push_back(std::chrono::duration<double, std::milli>(now - stamp.arrival).count());
    ++frames_;
    end_ = now;
    sampler_.poll(now);
  }

  // Ends the measurement with a last sample. Runs while unwinding too: must not throw.
  void finalize() noexcept {
    if (!running_) return;
    end_ = clock::now();
    running_ = false;
    try {
      sampler_.sample(end_);
    } catch (...) {  // only an allocation can fail here; the series just ends earlier
    }
  }

  [[nodiscard]] std::span<const double> latencies_ms() const { return latencies_ms_; }
  [[nodiscard]] std::span<const ProcessSample> samples() const { return sampler_.samples(); }
  [[nodiscard]] std::uint64_t frames() const { return frames_; }

  // The run so far (or the last finished run); `stages` from stage_timings(pipeline).
  [[nodiscard]] PerformanceSummary summary(std::vector<StageTiming> stages = {}) const {
    PerformanceSummary s;
    s.frames = frames_;
    s.seconds = std::chrono::duration<double>(end_ - start_).count();
    if (s.seconds > 0.0) s.fps = static_cast<double>(frames_) / s.seconds;
    s.latency_ms = summarize(latencies_ms_);
    s.stages = std::move(stages);
    s.cpu_percent = sampler_.average_cpu_percent();
    s.cpu_cores = cpu_cores();
    std::vector<double> cpu;
    cpu.reserve(sampler_.samples().size());
    for (const ProcessSample& p : sampler_.samples()) cpu.push_back(p.cpu_percent);
    s.cpu_percent_samples = summarize_in_place(cpu);
    s.peak_rss_mib = sampler_.peak_rss_mib();
    s.samples.assign(sampler_.samples().begin(), sampler_.samples().end());
    return s;
  }

 private:
  void start(clock::time_point now) {
    latencies_ms_.clear();
    frames_ = 0;
    start_ = end_ = now;
    running_ = true;
    sampler_.start(now);
  }

  PerformanceOptions options_;
  ProcessSampler sampler_;
  std::vector<double> latencies_ms_;
  std::uint64_t frames_ = 0;
  clock::time_point start_{}, end_{};
  bool running_ = false;
};
static_assert(Sink<PerformanceMetrics, ToolPose>);
static_assert(!std::is_polymorphic_v<PerformanceMetrics>);

}  // namespace otrack
