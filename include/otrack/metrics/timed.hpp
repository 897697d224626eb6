#pragma once
// Per-stage latency: Timed<Stage> wraps a stage, forwards what it has (next, process and
// process_fused with and without feedback, consume, classify, predict, initialize,
// finalize, its parameters) and records how long each call took. It is a plain value type like the stage it wraps: no virtual call, and no heap per
// frame while the calls fit the reserved table (expected_calls).
//
//   auto tracker = otrack::make_pipeline(otrack::timed("source", source),
//                                        otrack::timed("threshold", HsvThreshold{range}),
//                                        otrack::timed("blobs", Blobs{}), ...);
//   tracker.run();
//   for (const StageTiming& s : otrack::stage_timings(tracker)) ...
//
// Fusion is kept: a timed thresholder still classifies for a (timed) extractor's fused pass,
// whose duration the extractor then reports; the thresholder itself records no call.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <otrack/core/concepts.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/metrics/statistics.hpp>

namespace otrack {

template <class S>
class Timed {
 public:
  using clock = std::chrono::steady_clock;
  using stage_type = S;

  explicit Timed(S stage, std::string name = {}, std::size_t expected_calls = 10'000)
      : stage_(std::move(stage)), name_(std::move(name)) {
    durations_ms_.reserve(expected_calls);
  }

  // A source: the time to produce a frame (an exhausted call is not counted).
  auto next()
    requires Source<S>
  {
    const auto t0 = clock::now();
    auto frame = stage_.next();
    if (frame) record(t0);
    return frame;
  }

  template <class In>
    requires StageFor<S, In>
  decltype(auto) process(const In& in) {
    const Stopwatch watch(*this);
    return stage_.process(in);
  }

  template <class In, class Threshold>
    requires FusesWith<S, Threshold, In>
  decltype(auto) process_fused(const In& in, Threshold& threshold) {
    const Stopwatch watch(*this);
    return stage_.process_fused(in, threshold);
  }

  // With feedback (search windows): timed the same way; the predictor it reads is not.
  template <class In, class P>
    requires(Predictor<P> && requires(S& s, const In& in, const P& p) { s.process(in, p); })
  decltype(auto) process(const In& in, const P& predictor) {
    const Stopwatch watch(*this);
    return stage_.process(in, predictor);
  }

  template <class In, class Threshold, class P>
    requires FusesWithFeedback<S, Threshold, In, P>
  decltype(auto) process_fused(const In& in, Threshold& threshold, const P& predictor) {
    const Stopwatch watch(*this);
    return stage_.process_fused(in, threshold, predictor);
  }

  // A Predictor stays one (a timed Kalman still feeds the stages before it); not timed.
  [[nodiscard]] std::optional<PosePrediction> predict(double t) const
    requires Predictor<S>
  {
    return stage_.predict(t);
  }

  // Parameters by name: the wrapped stage's, under its own name.
  template <class F>
  void for_each_part(F&& f) {
    f(std::string_view{}, stage_);
  }

  // A sink (a stage with process() is timed there; the pipeline calls that one).
  template <class In>
    requires(Sink<S, In> && !StageFor<S, In>)
  void consume(const In& in) {
    const Stopwatch watch(*this);
    stage_.consume(in);
  }

  // Per pixel, inside another stage's fused pass: forwarded, never timed.
  [[nodiscard]] bool classify(const std::uint8_t* pixel) const
    requires requires(const S& s, const std::uint8_t* p) { s.classify(p); }
  {
    return stage_.classify(pixel);
  }

  void initialize()
    requires HasInitialize<S>
  {
    stage_.initialize();
  }
  void finalize()
    requires HasFinalize<S>
  {
    stage_.finalize();
  }

  [[nodiscard]] S& stage() { return stage_; }
  [[nodiscard]] const S& stage() const { return stage_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  // One entry per timed call, milliseconds, in call order.
  [[nodiscard]] std::span<const double> durations_ms() const { return durations_ms_; }
  [[nodiscard]] SampleStats stats_ms() const { return summarize(durations_ms_); }
  void reset_timing() { durations_ms_.clear(); }

 private:
  // Records on the way out, after the stage's result is built in place (no copy of it).
  struct Stopwatch {
    Timed& owner;
    clock::time_point t0 = clock::now();
    explicit Stopwatch(Timed& o) : owner(o) {}
    Stopwatch(const Stopwatch&) = delete;
    Stopwatch& operator=(const Stopwatch&) = delete;
    ~Stopwatch() { owner.record(t0); }
  };

  void record(clock::time_point t0) {
    durations_ms_.push_back(std::chrono::duration<double, std::milli>(clock::now() - t0).count());
  }

  S stage_;
  std::string name_;
  std::vector<double> durations_ms_;
};

// Wraps a stage, named for the timing table.
template <class S>
Timed<S> timed(std::string name, S stage, std::size_t expected_calls = 10'000) {
  return Timed<S>(std::move(stage), std::move(name), expected_calls);
}

template <class T>
struct is_timed : std::false_type {};
template <class S>
struct is_timed<Timed<S>> : std::true_type {};

struct StageTiming {
  std::string name;
  SampleStats duration_ms;  // per call
};

// The timings of every Timed stage of a pipeline, in pipeline order.
template <class... Stages>
std::vector<StageTiming> stage_timings(Pipeline<Stages...>& pipeline) {
  std::vector<StageTiming> out;
  std::apply(
      [&](const auto&... stage) {
        const auto add = [&](const auto& s) {
          if constexpr (is_timed<std::remove_cvref_t<decltype(s)>>::value) out.push_back({s.name(), s.stats_ms()});
        };
        (add(stage), ...);
      },
      pipeline.stages());
  return out;
}

namespace detail {

// A stage's name in the report: "source", its parameter name, its parts' ("blobs+windows"),
// or its place.
template <class S>
std::string stage_label(S& stage, std::size_t index) {
  if (index == 0) return "source";
  if constexpr (HasParameters<S>) {
    return std::string(S::stage_name);
  } else if constexpr (HasParts<S>) {
    std::string parts;
    stage.for_each_part([&](std::string_view, auto& part) {
      if constexpr (HasParameters<std::remove_cvref_t<decltype(part)>>)
        parts += (parts.empty() ? "" : "+") + std::string(std::remove_cvref_t<decltype(part)>::stage_name);
    });
    if (!parts.empty()) return parts;
  }
  return "stage " + std::to_string(index);
}

template <class... S, std::size_t... I>
auto time_each_stage(Pipeline<S...>&& pipeline, std::index_sequence<I...>) {
  return std::apply(
      [](S&... stages) {
        const auto wrap = [](std::size_t index, auto& stage) {
          using T = std::remove_cvref_t<decltype(stage)>;
          if constexpr (is_timed<T>::value) {
            return std::move(stage);  // timed already
          } else {
            std::string label = stage_label(stage, index);  // before the stage is moved from
            return timed(std::move(label), std::move(stage));
          }
        };
        return make_pipeline(wrap(I, stages)...);
      },
      pipeline.stages());
}

}  // namespace detail

// The same pipeline with each stage wrapped in otrack::Timed (named by its parameter
// prefix, "source", or "stage N"); fusion and feedback are kept.
template <class... S>
auto time_each_stage(Pipeline<S...>&& pipeline) {
  return detail::time_each_stage(std::move(pipeline), std::index_sequence_for<S...>{});
}

}  // namespace otrack
