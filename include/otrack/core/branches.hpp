#pragma once
// Graph shapes beside the chain: sub-chains as stages, parallel branches joined into one
// value, and experts that may abstain. Each is a stage of a Pipeline like any other, so
// the whole graph is still one type, resolved at compile time, with no virtual dispatch.
//
//   Chain      stages without a source, run in order (a thresholder and the extractor
//              after it fused, as in a Pipeline): one stage.
//   Branches   one branch per part of a bundle (std::tuple or std::array: one camera each,
//              say), run concurrently on oneTBB, joined as a std::tuple of their outputs.
//   BranchArray   N copies of one branch over a std::array<In, N>, joined as an array.
//   Experts    the same input to every expert; each answers (std::optional<T> with a value)
//              or abstains; the next stage gets those that answered (ExpertAnswers<T, N>).
//
//   auto rig = rig_source | otrack::BranchArray<decltype(per_camera), 2>{per_camera}
//                         | Triangulate{...};
//
// Concurrency: BranchOptions::threads (0: oneTBB's default, 1: one branch after another).
// What runs concurrently shares no mutable state by construction: each branch is held by
// value in its own slot, reads only its own part of the (const) input and writes only its
// own slot of the output; the static_asserts below refuse branches that are references.
// A branch holding a pointer to something shared is the one case the types cannot see.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <otrack/core/concepts.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/static_vector.hpp>

namespace otrack {

// ---- Chain -------------------------------------------------------------------------

template <class... Stages>
class Chain {
  static_assert(sizeof...(Stages) >= 1, "otrack::Chain: a chain needs at least one stage");

 public:
  explicit Chain(Stages... stages) : stages_(std::move(stages)...) {}

  template <class In>
  auto process(const In& in) {
    return step<0>(in, static_cast<const NoPrediction*>(nullptr));
  }
  // With feedback (core/prediction.hpp): each stage that takes it gets the predictor (an
  // extractor's search windows, a pose stage's choice between mirror poses). Unlike a
  // pipeline's, a stage inside the chain is not a predictor for the stages before it.
  template <class In, Predictor P>
  auto process(const In& in, const P& predictor) {
    return step<0>(in, &predictor);
  }

  template <std::size_t I>
  auto& stage() { return std::get<I>(stages_); }
  template <class S>
  S& stage() { return std::get<S>(stages_); }

  // Parameters by name (core/parameters.hpp): the stages' as if they stood in the pipeline.
  template <class F>
  void for_each_part(F&& f) {
    std::apply([&](auto&... s) { (f(std::string_view{}, s), ...); }, stages_);
  }

 private:
  static constexpr std::size_t kCount = sizeof...(Stages);
  template <std::size_t I>
  using stage_t = std::tuple_element_t<I, std::tuple<Stages...>>;

  // Does stage I+1 take stage I's pixel classes directly?
  template <std::size_t I, class In>
  static constexpr bool fuses_at() {
    if constexpr (I + 1 < kCount) return FusesWith<stage_t<I + 1>, stage_t<I>, In>;
    else return false;
  }

  // `p`: the predictor, or null (a NoPrediction pointer) without feedback.
  template <std::size_t I, class In, class P>
  auto step(const In& in, const P* p) {
    constexpr bool feedback = !std::is_same_v<P, NoPrediction>;
    if constexpr (I == kCount) {
      return In(in);
    } else {
      auto& s = std::get<I>(stages_);
      if constexpr (fuses_at<I, In>()) {
        if constexpr (feedback && FusesWithFeedback<stage_t<I + 1>, stage_t<I>, In, P>)
          return step<I + 2>(std::get<I + 1>(stages_).process_fused(in, s, *p), p);
        else
          return step<I + 2>(std::get<I + 1>(stages_).process_fused(in, s), p);
      } else if constexpr (StageFor<stage_t<I>, In>) {
        if constexpr (feedback && TakesFeedback<stage_t<I>, In, P>)
          return step<I + 1>(s.process(in, *p), p);
        else
          return step<I + 1>(s.process(in), p);
      } else {
        // To fix this: the stage named below needs process(const In&) or consume(const In&)
        // for the input the stage before it (or the chain's own input) gives it.
        static_assert(Sink<stage_t<I>, In>, "otrack::Chain: a stage cannot take its input");
        s.consume(in);
        return step<I + 1>(in, p);
      }
    }
  }

  std::tuple<Stages...> stages_;
};

template <class... Stages>
auto chain(Stages... stages) {
  return Chain<Stages...>(std::move(stages)...);
}

// ---- running several callables, concurrently or not ----------------------------------

struct BranchOptions {
  int threads = 0;  // 0: oneTBB's default (one per core); 1: one branch after another
};

namespace detail {

// Runs f(integral_constant<K>) for K = 0..N-1: on oneTBB's arena, or in order here.
class BranchRunner {
 public:
  explicit BranchRunner(BranchOptions options)
      : options_(options), arena_(options.threads > 0 ? options.threads : tbb::task_arena::automatic) {}

  [[nodiscard]] const BranchOptions& options() const { return options_; }

  template <std::size_t N, class F>
  void run(F&& f) {
    if (options_.threads == 1 || N == 1) {
      [&]<std::size_t... K>(std::index_sequence<K...>) { (f(std::integral_constant<std::size_t, K>{}), ...); }(
          std::make_index_sequence<N>{});
      return;
    }
    // Branches 1..N-1 as tasks, branch 0 in the calling thread (measured: faster than
    // making it a task too, 1.9x against 1.6-1.8x for two branches); wait() rethrows what a
    // task threw, and a throw from branch 0 still waits for the others first.
    arena_.execute([&] {
      tbb::task_group group;
      [&]<std::size_t... K>(std::index_sequence<K...>) {
        ((K == 0 ? void() : group.run([&f] { f(std::integral_constant<std::size_t, K>{}); })), ...);
      }(std::make_index_sequence<N>{});
      try {
        f(std::integral_constant<std::size_t, 0>{});
      } catch (...) {
        group.wait();
        throw;
      }
      group.wait();
    });
  }

 private:
  BranchOptions options_;
  tbb::task_arena arena_;
};

template <class B>
struct branch_by_value {
  // To fix this: give a branch by value (std::move it in); a reference would let two
  // branches, or a branch and its owner, share mutable state across threads.
  static_assert(!std::is_reference_v<B> && !std::is_pointer_v<B>,
                "otrack::Branches: branch B is a reference or pointer, not a value");
  static constexpr bool value = true;
};

}  // namespace detail

// ---- Branches: one branch per part of a bundle ----------------------------------------

template <class... B>
class Branches {
  static_assert((detail::branch_by_value<B>::value && ...));

 public:
  explicit Branches(B... branches) : Branches(BranchOptions{}, std::move(branches)...) {}
  explicit Branches(BranchOptions options, B... branches) : runner_(options), branches_(std::move(branches)...) {}

  // Bundle: std::tuple<In...> or std::array<In, N>, one part per branch.
  template <class Bundle>
  auto process(const Bundle& bundle) {
    // To fix this: the bundle needs one part per branch (std::tuple or std::array of the
    // branches' inputs, in order).
    static_assert(std::tuple_size_v<Bundle> == sizeof...(B),
                  "otrack::Branches: the bundle has not one part per branch");
    using Out = std::tuple<decltype(std::declval<B&>().process(std::get<0>(bundle)))...>;
    Out out;
    runner_.template run<sizeof...(B)>([&](auto k) {
      constexpr std::size_t K = decltype(k)::value;
      std::get<K>(out) = std::get<K>(branches_).process(std::get<K>(bundle));
    });
    return out;
  }

  template <std::size_t K>
  auto& branch() { return std::get<K>(branches_); }
  [[nodiscard]] const BranchOptions& options() const { return runner_.options(); }

  // Parameters by name: "branch0.stage.param", "branch1.stage.param", ...
  template <class F>
  void for_each_part(F&& f) {
    [&]<std::size_t... K>(std::index_sequence<K...>) {
      (f(std::string_view{"branch" + std::to_string(K)}, std::get<K>(branches_)), ...);
    }(std::index_sequence_for<B...>{});
  }

 private:
  detail::BranchRunner runner_;
  std::tuple<B...> branches_;
};

// ---- BranchArray: N identical branches over an array -----------------------------------

template <class B, std::size_t N>
class BranchArray {
  static_assert(detail::branch_by_value<B>::value);
  static_assert(N >= 1, "otrack::BranchArray: at least one branch");

 public:
  explicit BranchArray(const B& branch, BranchOptions options = {})
      : runner_(options), branches_(copies(branch, std::make_index_sequence<N>{})) {}

  template <class In>
  auto process(const std::array<In, N>& parts) {
    std::array<decltype(std::declval<B&>().process(parts[0])), N> out;
    runner_.template run<N>([&](auto k) {
      constexpr std::size_t K = decltype(k)::value;
      out[K] = branches_[K].process(parts[K]);
    });
    return out;
  }

  B& branch(std::size_t k) { return branches_[k]; }
  [[nodiscard]] const BranchOptions& options() const { return runner_.options(); }

  // Parameters by name: "branch0.stage.param", ... (each copy its own).
  template <class F>
  void for_each_part(F&& f) {
    for (std::size_t k = 0; k < N; ++k) f(std::string_view{"branch" + std::to_string(k)}, branches_[k]);
  }

 private:
  template <std::size_t... K>
  static std::array<B, N> copies(const B& b, std::index_sequence<K...>) {
    return {{((void)K, b)...}};
  }

  detail::BranchRunner runner_;
  std::array<B, N> branches_;
};

// ---- Experts: answers from those that answer -------------------------------------------

// What a fan-in stage gets: the answers of the experts that answered, and which they were.
template <class T, std::size_t N>
struct ExpertAnswers {
  StaticVector<T, N> answers;
  std::array<std::size_t, N> expert{};  // expert[i]: the index of the expert of answers[i]
};

namespace detail {
template <class T>
struct optional_value {};
template <class T>
struct optional_value<std::optional<T>> {
  using type = T;
};
}  // namespace detail

template <class... E>
class Experts {
  static_assert((detail::branch_by_value<E>::value && ...));

 public:
  explicit Experts(E... experts) : Experts(BranchOptions{.threads = 1}, std::move(experts)...) {}
  explicit Experts(BranchOptions options, E... experts) : runner_(options), experts_(std::move(experts)...) {}

  template <class In>
  auto process(const In& in) {
    using First = std::remove_cvref_t<decltype(std::get<0>(experts_).process(in))>;
    using T = typename detail::optional_value<First>::type;
    // To fix this: every expert's process(const In&) returns std::optional of one type T
    // (empty when it abstains on this frame).
    static_assert((std::is_same_v<std::remove_cvref_t<decltype(std::declval<E&>().process(in))>, std::optional<T>> && ...),
                  "otrack::Experts: every expert must return std::optional<T> of the same T");
    std::tuple<decltype(std::declval<E&>().process(in))...> said;
    runner_.template run<sizeof...(E)>([&](auto k) {
      constexpr std::size_t K = decltype(k)::value;
      std::get<K>(said) = std::get<K>(experts_).process(in);
    });
    ExpertAnswers<T, sizeof...(E)> out;
    [&]<std::size_t... K>(std::index_sequence<K...>) {
      (
          [&] {
            if (!std::get<K>(said)) return;  // abstained
            out.expert[out.answers.size()] = K;
            out.answers.push_back(*std::get<K>(said));
          }(),
          ...);
    }(std::make_index_sequence<sizeof...(E)>{});
    return out;
  }

  template <std::size_t K>
  auto& expert() { return std::get<K>(experts_); }

  // Parameters by name: "expert0.stage.param", ...
  template <class F>
  void for_each_part(F&& f) {
    [&]<std::size_t... K>(std::index_sequence<K...>) {
      (f(std::string_view{"expert" + std::to_string(K)}, std::get<K>(experts_)), ...);
    }(std::index_sequence_for<E...>{});
  }

 private:
  detail::BranchRunner runner_;
  std::tuple<E...> experts_;
};

}  // namespace otrack
