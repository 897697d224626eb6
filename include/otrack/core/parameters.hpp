#pragma once
// Parameters by name: each stage declares its tunable numbers once, and a pipeline lists
// them as `stage.param`, sets them from text and takes changes while it runs.
//
// A stage declares them with a name and a static function (lambdas returning a reference
// to the field, so that private members and nested options can be reached):
//
//   static constexpr std::string_view stage_name = "filter";
//   static constexpr auto parameters() {
//     return std::tuple{otrack::param<Kalman>("max_gap_s", [](Kalman& k) -> double& { return k.options_.max_gap_s; },
//                                             {0.0, 10.0}, "a longer gap between poses restarts the filter (s)")};
//   }
//   void parameters_changed();   // optional: recompute what follows from them; throw to refuse
//
// A composite stage (otrack::Chain, BranchArray, Branches, Experts) lists its parts' with
// `for_each_part(f)`, calling f(prefix, part); a prefix "branch0" gives "branch0.stage.param".
//
// None of this is on the frame path: the table is built when asked for, a change is
// applied between frames, and all a run pays per frame is one atomic load (Pipeline).

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <functional>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace otrack {

// The closed range a parameter accepts (ints and bools: the same numbers, exactly).
struct ParamRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};

// One declared parameter of a stage: T is double, an integer type or bool.
template <class Stage, class T>
struct Param {
  std::string_view name;
  T& (*field)(Stage&);
  ParamRange range;
  std::string_view description;
};

template <class Stage, class Field>
constexpr auto param(std::string_view name, Field field, ParamRange range, std::string_view description) {
  using T = std::remove_reference_t<std::invoke_result_t<Field, Stage&>>;
  static_assert(std::is_arithmetic_v<T>, "otrack::param: a parameter is a number or a bool");
  return Param<Stage, T>{name, +field, range, description};
}

template <class S>
concept HasParameters = requires {
  { S::stage_name } -> std::convertible_to<std::string_view>;
  S::parameters();
};

namespace detail {
struct visit_nothing {
  template <class Part>
  void operator()(std::string_view, Part&) const {}
};
}  // namespace detail

template <class S>
concept HasParts = requires(S& s) { s.for_each_part(detail::visit_nothing{}); };

// Refused: an unknown name, text that is not a value of the parameter's type, a value out of
// its range, or one its stage refuses. The message names the parameter and what it takes.
class ParameterError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A parameter of one pipeline (or stage), found by its full name. It points into that
// object: valid while the object lives and does not move.
struct ParameterRef {
  std::string name;  // "pose.max_rms_px", "branch1.threshold.v_min"
  std::string_view type;
  ParamRange range;
  std::string_view description;
  std::function<double()> get;
  std::function<void(double)> set;  // the field only
  std::function<void()> changed;    // the stage's parameters_changed(), if any (may throw)
};

namespace detail {

template <class T>
constexpr std::string_view param_type_name() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_integral_v<T>) return "int";
  else return "double";
}

// An integer's declared range, within what its type holds (a value beyond would not convert).
template <class T>
constexpr ParamRange range_within_type(ParamRange r) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    // Wider than a double holds exactly (64 bits): 2^53, which every such type holds.
    constexpr bool wide = std::numeric_limits<T>::digits >= 53;
    constexpr double hi = wide ? 9007199254740992.0 : static_cast<double>(std::numeric_limits<T>::max());
    constexpr double lo = std::is_signed_v<T> ? (wide ? -hi : static_cast<double>(std::numeric_limits<T>::lowest())) : 0.0;
    r.min = std::max(r.min, lo);
    r.max = std::min(r.max, hi);
  }
  return r;
}

inline std::string join_name(std::string_view prefix, std::string_view name) {
  return prefix.empty() ? std::string(name) : std::string(prefix) + "." + std::string(name);
}

// A stage name taken twice at one level: the second is "name2", the third "name3".
inline std::string unique_stage_name(std::vector<std::string>& taken, std::string_view name) {
  std::string unique(name);
  for (int k = 2; std::find(taken.begin(), taken.end(), unique) != taken.end(); ++k)
    unique = std::string(name) + std::to_string(k);
  taken.push_back(unique);
  return unique;
}

template <class S>
void collect_parameters(S& stage, std::string_view prefix, std::vector<std::string>& taken,
                        std::vector<ParameterRef>& out) {
  if constexpr (HasParameters<S>) {
    const std::string stage_prefix = join_name(prefix, unique_stage_name(taken, S::stage_name));
    std::function<void()> changed;
    if constexpr (requires { stage.parameters_changed(); }) changed = [&stage] { stage.parameters_changed(); };
    std::apply(
        [&](const auto&... p) {
          (out.push_back(ParameterRef{
               join_name(stage_prefix, p.name),
               param_type_name<std::remove_reference_t<decltype(p.field(stage))>>(),
               range_within_type<std::remove_reference_t<decltype(p.field(stage))>>(p.range), p.description,
               [&stage, f = p.field] { return static_cast<double>(f(stage)); },
               [&stage, f = p.field](double v) {
                 using T = std::remove_reference_t<decltype(f(stage))>;
                 if constexpr (std::is_same_v<T, bool>) f(stage) = v != 0.0;
                 else f(stage) = static_cast<T>(v);
               },
               changed}),
           ...);
        },
        S::parameters());
  }
  if constexpr (HasParts<S>) {
    stage.for_each_part([&](std::string_view part_prefix, auto& part) {
      if (part_prefix.empty()) {  // the part's names stand at this level: one list of names taken
        collect_parameters(part, prefix, taken, out);
      } else {
        std::vector<std::string> own;
        collect_parameters(part, join_name(prefix, part_prefix), own, out);
      }
    });
  }
}

// What a value reads as: "0.25", "12", "true".
inline std::string format_parameter(std::string_view type, double v) {
  if (type == "bool") return v != 0.0 ? "true" : "false";
  if (type == "int" && std::abs(v) < 1e18) return std::to_string(static_cast<long long>(v));
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace detail

// The parameters of one stage, or of each stage of a composite, with full names.
template <class S>
std::vector<ParameterRef> parameters_of(S& stage, std::string_view prefix = {}) {
  std::vector<ParameterRef> out;
  std::vector<std::string> taken;
  detail::collect_parameters(stage, prefix, taken, out);
  return out;
}

// "[0, 10]", "true or false".
inline std::string describe_range(const ParameterRef& p) {
  if (p.type == "bool") return "true or false";
  // Appended piece by piece: GCC 12 at -O3 sees a false -Wrestrict in "[" + std::string.
  std::string out("[");
  out.append(detail::format_parameter(p.type, p.range.min)).append(", ");
  out.append(detail::format_parameter(p.type, p.range.max)).append("]");
  return out;
}

inline std::string current_value(const ParameterRef& p) { return detail::format_parameter(p.type, p.get()); }

// The value `text` gives parameter p, checked against its type and range.
inline double parse_parameter(const ParameterRef& p, std::string_view text) {
  const auto refuse = [&](std::string_view why) -> double {
    throw ParameterError(p.name + " = '" + std::string(text) + "': " + std::string(why) + " (" + std::string(p.type) +
                         " in " + describe_range(p) + ")");
  };
  if (p.type == "bool") {
    if (text == "true" || text == "1" || text == "yes" || text == "on") return 1.0;
    if (text == "false" || text == "0" || text == "no" || text == "off") return 0.0;
    return refuse("not a bool");
  }
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc{} || r.ptr != text.data() + text.size() || !std::isfinite(v))
    return refuse("not a number");
  if (p.type == "int" && v != std::floor(v)) return refuse("not a whole number");
  if (v < p.range.min || v > p.range.max) return refuse("out of range");
  return v;
}

inline ParameterRef& find_parameter(std::vector<ParameterRef>& table, std::string_view name) {
  for (ParameterRef& p : table)
    if (p.name == name) return p;
  std::string known;  // the names of the stage it was meant for, or all stages'
  const std::string_view stage = name.substr(0, name.rfind('.'));
  for (const ParameterRef& p : table)
    if (p.name.starts_with(std::string(stage) + ".")) known += (known.empty() ? "" : ", ") + p.name;
  if (known.empty()) {
    std::vector<std::string> stages;
    for (const ParameterRef& p : table) {
      std::string s = p.name.substr(0, p.name.rfind('.'));
      if (std::find(stages.begin(), stages.end(), s) == stages.end()) stages.push_back(std::move(s));
    }
    for (const std::string& s : stages) known += (known.empty() ? "" : ", ") + s;
    throw ParameterError("unknown parameter '" + std::string(name) + "' (stages with parameters: " +
                         (known.empty() ? "none" : known) + ")");
  }
  throw ParameterError("unknown parameter '" + std::string(name) + "' (this stage has " + known + ")");
}

// Sets one parameter from text. If its stage refuses the new value (parameters_changed()
// throws), the old one is put back and the refusal thrown as a ParameterError.
inline void set_parameter(std::vector<ParameterRef>& table, std::string_view name, std::string_view text) {
  ParameterRef& p = find_parameter(table, name);
  const double value = parse_parameter(p, text);
  const double old = p.get();
  p.set(value);
  if (!p.changed) return;
  try {
    p.changed();
  } catch (const std::exception& e) {
    p.set(old);
    p.changed();
    throw ParameterError(p.name + " = " + std::string(text) + ": refused by its stage: " + e.what());
  }
}

namespace detail {

// Changes posted from other threads, applied by the run between two frames. Movable like
// the pipeline that holds it (a move while another thread posts is the caller's race).
class ParameterMailbox {
 public:
  ParameterMailbox() = default;
  ParameterMailbox(ParameterMailbox&& o) noexcept : posted_(std::move(o.posted_)), refused_(std::move(o.refused_)) {
    pending_.store(!posted_.empty(), std::memory_order_relaxed);
  }
  ParameterMailbox& operator=(ParameterMailbox&& o) noexcept {
    posted_ = std::move(o.posted_);
    refused_ = std::move(o.refused_);
    pending_.store(!posted_.empty(), std::memory_order_relaxed);
    return *this;
  }

  void post(std::string name, std::string value) {
    const std::lock_guard lock(mutex_);
    posted_.emplace_back(std::move(name), std::move(value));
    pending_.store(true, std::memory_order_release);
  }
  // The one load a run pays per frame.
  [[nodiscard]] bool pending() const noexcept { return pending_.load(std::memory_order_acquire); }
  std::vector<std::pair<std::string, std::string>> take() {
    const std::lock_guard lock(mutex_);
    pending_.store(false, std::memory_order_relaxed);
    return std::exchange(posted_, {});
  }
  void refuse(std::string why) {
    const std::lock_guard lock(mutex_);
    refused_.push_back(std::move(why));
  }
  std::vector<std::string> take_refused() {
    const std::lock_guard lock(mutex_);
    return std::exchange(refused_, {});
  }

 private:
  std::mutex mutex_;
  std::atomic<bool> pending_{false};
  std::vector<std::pair<std::string, std::string>> posted_;
  std::vector<std::string> refused_;
};

}  // namespace detail

}  // namespace otrack
