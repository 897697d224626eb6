#pragma once
// A tracking pipeline is a type: Pipeline<Source, Stage...>, stages in data-flow order.
//
// Each frame flows through the stages by direct calls (no virtual dispatch, no type
// erasure, no heap). Where a thresholder is followed by an extractor that can consume its
// pixel classes (FusesWith), both run as one pass and the mask is never written.
//
// Feedback (prediction.hpp): a stage that takes a Predictor beside its input gets the last
// Predictor stage after it (a filter, or a pose stage that remembers its poses), as that
// stage stands after the previous frame. The link is resolved at compile time, by index
// into the pipeline's own tuple, so the pipeline can be moved and copied freely.

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <otrack/core/concepts.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/prediction.hpp>

namespace otrack {

struct RunLimits {
  std::uint64_t max_frames = 0;  // 0: no limit
  double max_seconds = 0.0;      // 0: no limit (wall clock)
  // Stops before the next frame once this is true: for a flag a signal handler sets (a
  // lock-free atomic store is async-signal-safe; request_stop() needs the pipeline).
  const std::atomic<bool>* stop = nullptr;
};

enum class StopReason : std::uint8_t { source_exhausted, stop_requested, frame_limit, time_limit, source_failed };

constexpr const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::source_exhausted: return "source exhausted";
    case StopReason::stop_requested: return "stop requested";
    case StopReason::frame_limit: return "frame limit";
    case StopReason::time_limit: return "time limit";
    case StopReason::source_failed: return "source failed";
  }
  return "unknown";
}

struct RunReport {
  std::uint64_t frames = 0;
  double seconds = 0.0;
  StopReason reason = StopReason::source_exhausted;
  std::string error;  // source_failed: what the source said (a camera unplugged, ...)
};

namespace detail {

// What flows on after a broken link, so one mistake gives one error, not a cascade.
struct broken_link {};

// A stage passes on what its process returns; a sink passes on its input.
template <class Next, class In>
struct link_output {
  using type = broken_link;
};
template <class Next, class In>
  requires StageFor<Next, In>
struct link_output<Next, In> {
  using type = stage_output_t<Next, In>;
};
template <class Next, class In>
  requires NeedsFeedback<Next, In>
struct link_output<Next, In> {
  using type = std::remove_cvref_t<decltype(std::declval<Next&>().process(std::declval<const In&>(),
                                                                          std::declval<const any_predictor&>()))>;
};
template <class Next, class In>
  requires(!StageFor<Next, In> && !NeedsFeedback<Next, In> && Sink<Next, In>)
struct link_output<Next, In> {
  using type = In;
};

template <class Prev, class Next, class In>
struct link {
  // To fix this: the stage `Next` named below needs `process(const In&)` (or, for a sink,
  // `consume(const In&)`), where `In` is what the stage `Prev` before it returns.
  static_assert(StageFor<Next, In> || NeedsFeedback<Next, In> || Sink<Next, In>,
                "otrack::Pipeline: broken link: stage Next cannot take the output of stage "
                "Prev (type In) as its input");
  using output = typename link_output<Next, In>::type;
};
template <class Prev, class Next>
struct link<Prev, Next, broken_link> {
  using output = broken_link;
};

template <class In, class... Stages>
struct chain;
template <class In, class Last>
struct chain<In, Last> {
  using output = In;
};
template <class In, class Prev, class Next, class... Rest>
struct chain<In, Prev, Next, Rest...> {
  using output = typename chain<typename link<Prev, Next, In>::output, Next, Rest...>::output;
};

template <class S>
struct first_is_source {
  // To fix this: the first stage of a pipeline is its source; give it
  // `std::optional<otrack::Frame<F>> next()`.
  static_assert(Source<S>, "otrack::Pipeline: the first stage S is not a Source (needs next())");
};

template <class S>
struct not_polymorphic {
  // To fix this: remove the virtual functions of S; otrack stages are plain value types.
  static_assert(!std::is_polymorphic_v<S>, "otrack::Pipeline: stage S is polymorphic (virtual)");
  static constexpr bool value = true;
};

// A stop flag that can be requested from another thread and still lets the pipeline move.
// Not copyable: a copy of a pipeline would share its stages' cv::Mat buffers.
class StopFlag {
 public:
  StopFlag() = default;
  StopFlag(StopFlag&& o) noexcept : flag_(o.flag_.load()) {}
  StopFlag& operator=(StopFlag&& o) noexcept {
    flag_.store(o.flag_.load());
    return *this;
  }
  void request() noexcept { flag_.store(true, std::memory_order_relaxed); }
  void reset() noexcept { flag_.store(false, std::memory_order_relaxed); }
  [[nodiscard]] bool requested() const noexcept { return flag_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> flag_{false};
};

template <class S>
struct source_output {
  using type = broken_link;
};
template <Source S>
struct source_output<S> {
  using type = source_frame_t<S>;
};

template <class S, bool Provided>
struct feedback_provided {
  // To fix this: the stage S named below takes only process(input, predictor), and no stage
  // after it is a Predictor: add one after it (otrack::Kalman, or a pose stage such as
  // otrack::PlanarPose), or give S a process(input) that works without feedback.
  static_assert(Provided, "otrack::Pipeline: stage S needs feedback, but no later stage is a Predictor");
  static constexpr bool value = Provided;
};

template <PixelFormat F>
void set_arrival(Frame<F>& frame, std::chrono::steady_clock::time_point t) {
  frame.stamp.arrival = t;
}
template <PixelFormat F, std::size_t N>
void set_arrival(std::array<Frame<F>, N>& bundle, std::chrono::steady_clock::time_point t) {
  for (Frame<F>& f : bundle) f.stamp.arrival = t;
}

struct ignore_result {
  template <class T>
  void operator()(const T&) const noexcept {}
};

}  // namespace detail

template <class... Stages>
class Pipeline {
  static_assert(sizeof...(Stages) >= 1, "otrack::Pipeline: a pipeline needs at least a source");
  static_assert((detail::not_polymorphic<Stages>::value && ...));

  using source_type = std::tuple_element_t<0, std::tuple<Stages...>>;
  static_assert(sizeof(detail::first_is_source<source_type>) > 0);

 public:
  using frame_type = typename detail::source_output<source_type>::type;
  // The type a run hands to its callback: the output of the last stage.
  using output_type = typename detail::chain<frame_type, Stages...>::output;

  explicit Pipeline(Stages... stages) : stages_(std::move(stages)...) {}

  template <std::size_t I>
  auto& stage() { return std::get<I>(stages_); }
  template <class S>
  S& stage() { return std::get<S>(stages_); }

  // Thread-safe: the run stops before its next frame.
  void request_stop() noexcept { stop_.request(); }

  // Parameters by name (core/parameters.hpp), "stage.param": the table points into this
  // pipeline, valid while it does not move.
  std::vector<ParameterRef> parameters() {
    std::vector<ParameterRef> out;
    std::vector<std::string> taken;
    std::apply([&](auto&... s) { (detail::collect_parameters(s, {}, taken, out), ...); }, stages_);
    return out;
  }
  // Not while it runs: applies the value now. Throws ParameterError (unknown name, not a
  // value of the parameter's type, out of range, refused by its stage).
  void set_parameter(std::string_view name, std::string_view value) {
    auto table = parameters();
    otrack::set_parameter(table, name, value);
  }
  // Thread-safe, also while it runs: checked now (name, type, range; throws ParameterError)
  // and applied before the next frame. A stage that refuses it then (parameters_changed()
  // throws) keeps its value; refused_parameters() says why.
  void post_parameter(std::string_view name, std::string_view value) {
    auto table = parameters();
    (void)parse_parameter(find_parameter(table, name), value);
    mailbox_.post(std::string(name), std::string(value));
  }
  // The posted changes refused since the last call, one message each.
  std::vector<std::string> refused_parameters() { return mailbox_.take_refused(); }

  // Runs MOTT's three phases: initialize every stage, process frames until the source is
  // exhausted or fails, a stop is requested or a limit passes, then finalize every stage
  // (also when a stage throws).
  template <class OnResult = detail::ignore_result>
  RunReport run(OnResult&& on_result = {}, RunLimits limits = {}) {
    using clock = std::chrono::steady_clock;
    std::apply([](auto&... s) { (initialize_one(s), ...); }, stages_);
    struct Finalizer {
      Pipeline* p;
      ~Finalizer() { std::apply([](auto&... s) { (finalize_one(s), ...); }, p->stages_); }
    } finalizer{this};

    RunReport report;
    const auto start = clock::now();
    auto& source = std::get<0>(stages_);
    for (;;) {
      const auto now = clock::now();
      if (stop_.requested()) { report.reason = StopReason::stop_requested; break; }
      if (mailbox_.pending()) apply_posted();
      if (limits.max_frames != 0 && report.frames >= limits.max_frames) {
        report.reason = StopReason::frame_limit;
        break;
      }
      if (limits.max_seconds > 0.0 &&
          std::chrono::duration<double>(now - start).count() >= limits.max_seconds) {
        report.reason = StopReason::time_limit;
        break;
      }
      if (limits.stop != nullptr && limits.stop->load(std::memory_order_relaxed)) {
        report.reason = StopReason::stop_requested;
        break;
      }
      // A source that throws has failed (a camera unplugged): the run ends there with what
      // it said, and everything tracked so far is finalized like any other end of input.
      // A stage that throws is not caught: that is the caller's to see.
      decltype(source.next()) frame;
      try {
        frame = source.next();
      } catch (const std::exception& e) {
        report.reason = StopReason::source_failed;
        report.error = e.what();
        break;
      }
      if (!frame) { report.reason = StopReason::source_exhausted; break; }
      detail::set_arrival(*frame, clock::now());
      step<1>(*frame, on_result);
      ++report.frames;
    }
    stop_.reset();
    report.seconds = std::chrono::duration<double>(clock::now() - start).count();
    return report;
  }

  // One frame through every stage but the source (for tests and benchmarks).
  template <class OnResult>
  void process(const frame_type& frame, OnResult&& on_result) {
    if (mailbox_.pending()) apply_posted();
    step<1>(frame, on_result);
  }

  std::tuple<Stages...>& stages() { return stages_; }

 private:
  static constexpr std::size_t kCount = sizeof...(Stages);
  template <std::size_t I>
  using stage_t = std::tuple_element_t<I, std::tuple<Stages...>>;

  void apply_posted() {
    auto table = parameters();
    for (const auto& [name, value] : mailbox_.take()) {
      try {
        otrack::set_parameter(table, name, value);
      } catch (const ParameterError& e) {
        mailbox_.refuse(e.what());
      }
    }
  }

  template <class S>
  static void initialize_one(S& s) {
    if constexpr (HasInitialize<S>) s.initialize();
  }
  template <class S>
  static void finalize_one(S& s) {
    if constexpr (HasFinalize<S>) s.finalize();
  }

  // The last stage after I that is a Predictor (kCount: none): the feedback stage I gets.
  template <std::size_t I>
  static constexpr std::size_t predictor_after() {
    std::size_t found = kCount;
    [&]<std::size_t... K>(std::index_sequence<K...>) {
      ((found = (K > I && Predictor<stage_t<K>>) ? K : found), ...);
    }(std::make_index_sequence<kCount>{});
    return found;
  }

  // Stage P, or (P == kCount: no Predictor follows) a type that is no Predictor.
  template <std::size_t P>
  using predictor_t = typename std::conditional_t<(P < kCount), std::tuple_element<(P < kCount ? P : 0), std::tuple<Stages...>>,
                                                  std::type_identity<detail::broken_link>>::type;

  // Does stage I+1 take stage I's pixel classes directly?
  template <std::size_t I, class In>
  static constexpr bool fuses_at() {
    if constexpr (I + 1 < kCount) return FusesWith<stage_t<I + 1>, stage_t<I>, In>;
    else return false;
  }

  template <std::size_t I, class In, class OnResult>
  void step(const In& in, OnResult& on_result) {
    if constexpr (I == kCount) {
      on_result(in);
    } else {
      auto& s = std::get<I>(stages_);
      constexpr std::size_t P = predictor_after<I>();
      if constexpr (fuses_at<I, In>()) {
        constexpr std::size_t PF = predictor_after<I + 1>();
        if constexpr (FusesWithFeedback<stage_t<I + 1>, stage_t<I>, In, predictor_t<PF>>)
          step<I + 2>(std::get<I + 1>(stages_).process_fused(in, s, std::as_const(std::get<PF>(stages_))), on_result);
        else
          step<I + 2>(std::get<I + 1>(stages_).process_fused(in, s), on_result);
      } else if constexpr (NeedsFeedback<stage_t<I>, In>) {
        static_assert(detail::feedback_provided<stage_t<I>, (P < kCount)>::value);
        if constexpr (P < kCount) step<I + 1>(s.process(in, std::as_const(std::get<P>(stages_))), on_result);
      } else if constexpr (TakesFeedback<stage_t<I>, In, predictor_t<P>>) {
        step<I + 1>(s.process(in, std::as_const(std::get<P>(stages_))), on_result);
      } else if constexpr (StageFor<stage_t<I>, In>) {
        step<I + 1>(s.process(in), on_result);
      } else {
        s.consume(in);
        step<I + 1>(in, on_result);
      }
    }
  }

  std::tuple<Stages...> stages_;
  detail::StopFlag stop_;
  detail::ParameterMailbox mailbox_;
};

template <class T>
struct is_pipeline : std::false_type {};
template <class... S>
struct is_pipeline<Pipeline<S...>> : std::true_type {};

// Builds a pipeline in data-flow order from stages of any namespace.
template <class... Stages>
auto make_pipeline(Stages... stages) {
  return Pipeline<Stages...>(std::move(stages)...);
}

// source | stage | stage ... (found by argument-dependent lookup on otrack's types; for a
// source and stage of your own namespace, start with otrack::make_pipeline(source)).
template <Source S, class Next>
  requires(!is_pipeline<S>::value)
auto operator|(S source, Next next) {
  return Pipeline<S, Next>(std::move(source), std::move(next));
}
template <class... S, class Next>
auto operator|(Pipeline<S...>&& pipeline, Next next) {
  return std::apply(
      [&](S&... stages) { return Pipeline<S..., Next>(std::move(stages)..., std::move(next)); },
      pipeline.stages());
}

}  // namespace otrack
