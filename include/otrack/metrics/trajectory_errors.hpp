#pragma once
// Errors of an estimated trajectory against a ground-truth one, both read from TUM files:
// poses are paired by nearest timestamp (as evo's APE does) and compared as they are, with
// no alignment (both are T_camera_tool in the same camera). And bounds on the result, for
// a test or a CI job that must fail when a tracker gets worse.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/io/errors.hpp>
#include <otrack/io/tum_writer.hpp>
#include <otrack/metrics/detail/text_table.hpp>
#include <otrack/metrics/pose_error.hpp>
#include <otrack/metrics/statistics.hpp>

namespace otrack {

struct AssociationOptions {
  double max_dt = 0.01;  // s: the farthest apart two paired poses may be (evo's default)
  double offset = 0.0;   // s: added to every estimate timestamp first (evo's t_offset)
};

struct Association {
  std::size_t estimate = 0;  // index into the estimate
  std::size_t truth = 0;     // index into the truth
  double dt = 0.0;           // estimate time + offset - truth time, s
};

// Pairs each estimate pose with the truth pose nearest in time, if within max_dt. A truth
// pose pairs with one estimate at most (the nearest; the earlier one on a tie), so a
// duplicated estimate line cannot count twice. Neither input need be sorted. Pairs come in
// estimate order.
inline std::vector<Association> associate(std::span<const TumPose> estimate, std::span<const TumPose> truth,
                                          AssociationOptions options = {}) {
  std::vector<std::size_t> by_time(truth.size());
  std::iota(by_time.begin(), by_time.end(), std::size_t{0});
  std::stable_sort(by_time.begin(), by_time.end(),
                   [&](std::size_t a, std::size_t b) { return truth[a].timestamp < truth[b].timestamp; });

  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<std::size_t> best(truth.size(), kNone);  // truth -> estimate
  std::vector<double> best_dt(truth.size(), 0.0);
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    const double t = estimate[i].timestamp + options.offset;
    const auto it = std::lower_bound(by_time.begin(), by_time.end(), t,
                                     [&](std::size_t j, double v) { return truth[j].timestamp < v; });
    std::size_t j = kNone;
    double dt = 0.0;
    const auto consider = [&](std::size_t cand) {
      const double d = t - truth[cand].timestamp;
      if (j == kNone || std::abs(d) < std::abs(dt)) {
        j = cand;
        dt = d;
      }
    };
    if (it != by_time.begin()) consider(*(it - 1));
    if (it != by_time.end()) consider(*it);
    if (j == kNone || !(std::abs(dt) <= options.max_dt)) continue;
    if (best[j] == kNone || std::abs(dt) < std::abs(best_dt[j])) {
      best[j] = i;
      best_dt[j] = dt;
    }
  }
  std::vector<Association> pairs;
  for (std::size_t j = 0; j < truth.size(); ++j)
    if (best[j] != kNone) pairs.push_back({best[j], j, best_dt[j]});
  std::sort(pairs.begin(), pairs.end(), [](const Association& a, const Association& b) { return a.estimate < b.estimate; });
  return pairs;
}

struct TrajectoryOptions {
  AssociationOptions association;
  std::optional<Eigen::Vector3d> tip_tool;  // the tool tip, tool frame, mm; none: no tip errors
};

struct TrajectoryErrors {
  std::size_t estimate_poses = 0;
  std::size_t truth_poses = 0;
  std::size_t matched = 0;
  TrajectoryOptions options;
  SampleStats translation_mm;
  SampleStats rotation_deg;
  SampleStats tip_mm;  // empty without options.tip_tool
  SampleStats dt_s;    // |dt| of the pairs
  std::vector<Association> pairs;
  std::vector<PoseError> errors;  // per pair (tip_mm NaN without a tip)
};

inline TrajectoryErrors compare_trajectories(std::span<const TumPose> estimate, std::span<const TumPose> truth,
                                             const TrajectoryOptions& options = {}) {
  TrajectoryErrors r;
  r.estimate_poses = estimate.size();
  r.truth_poses = truth.size();
  r.options = options;
  r.pairs = associate(estimate, truth, options.association);
  r.matched = r.pairs.size();
  std::vector<double> t, rot, tip, dt;
  for (const Association& a : r.pairs) {
    const Eigen::Isometry3d& T_est = estimate[a.estimate].T;
    const Eigen::Isometry3d& T_true = truth[a.truth].T;
    PoseError e = options.tip_tool ? pose_error(T_est, T_true, *options.tip_tool)
                                   : PoseError{translation_error_mm(T_est, T_true), rotation_error_deg(T_est, T_true),
                                               SampleStats::kNaN};
    r.errors.push_back(e);
    t.push_back(e.translation_mm);
    rot.push_back(e.rotation_deg);
    tip.push_back(e.tip_mm);
    dt.push_back(std::abs(a.dt));
  }
  r.translation_mm = summarize_in_place(t);
  r.rotation_deg = summarize_in_place(rot);
  r.tip_mm = summarize_in_place(tip);
  r.dt_s = summarize_in_place(dt);
  return r;
}

// Bounds ------------------------------------------------------------------------------

enum class ErrorKind : std::uint8_t { translation, rotation, tip };
enum class StatisticKind : std::uint8_t { mean, median, p95, max, rms };

constexpr std::string_view to_string(ErrorKind k) {
  switch (k) {
    case ErrorKind::translation: return "translation";
    case ErrorKind::rotation: return "rotation";
    case ErrorKind::tip: return "tip";
  }
  return "unknown";
}
constexpr std::string_view error_unit(ErrorKind k) { return k == ErrorKind::rotation ? "deg" : "mm"; }
constexpr std::string_view to_string(StatisticKind s) {
  switch (s) {
    case StatisticKind::mean: return "mean";
    case StatisticKind::median: return "median";
    case StatisticKind::p95: return "p95";
    case StatisticKind::max: return "max";
    case StatisticKind::rms: return "rms";
  }
  return "unknown";
}

inline double statistic_value(const SampleStats& s, StatisticKind k) {
  switch (k) {
    case StatisticKind::mean: return s.mean;
    case StatisticKind::median: return s.median;
    case StatisticKind::p95: return s.p95;
    case StatisticKind::max: return s.max;
    case StatisticKind::rms: return s.rms;
  }
  return SampleStats::kNaN;
}

inline const SampleStats& error_stats(const TrajectoryErrors& e, ErrorKind k) {
  switch (k) {
    case ErrorKind::translation: return e.translation_mm;
    case ErrorKind::rotation: return e.rotation_deg;
    case ErrorKind::tip: return e.tip_mm;
  }
  return e.translation_mm;
}

// "statistic of error <= limit", e.g. tip p95 <= 0.6 mm.
struct ErrorBound {
  ErrorKind error = ErrorKind::tip;
  StatisticKind statistic = StatisticKind::median;
  double limit = 0.0;  // mm or deg
};

// The command-line flag that sets a bound: "--max-tip-p95".
inline std::string bound_flag(const ErrorBound& b) {
  return detail::concat("--max-", to_string(b.error), "-", to_string(b.statistic));
}

struct BoundCheck {
  ErrorBound bound;
  double value = SampleStats::kNaN;
  bool broken = false;
  std::string message;  // one line naming the bound, its flag, the value and the limit
};

// Checks every bound. A bound on a statistic with no value (no matched poses; tip errors
// without a tip) is broken: a run that measured nothing has not shown it is good enough.
inline std::vector<BoundCheck> check_bounds(const TrajectoryErrors& e, std::span<const ErrorBound> bounds) {
  std::vector<BoundCheck> checks;
  for (const ErrorBound& b : bounds) {
    BoundCheck c;
    c.bound = b;
    c.value = statistic_value(error_stats(e, b.error), b.statistic);
    c.broken = !(c.value <= b.limit);
    const std::string name = detail::concat(to_string(b.error), " ", to_string(b.statistic));
    const std::string limit = detail::concat(detail::general_text(b.limit, 6), " ", error_unit(b.error));
    if (std::isnan(c.value))
      c.message = detail::concat(name, " has no value (", e.matched == 0 ? "no pose matched" : "no tip given",
                                 "): bound ", limit, " (", bound_flag(b), ") not met");
    else
      c.message = detail::concat(name, " = ", detail::general_text(c.value, 6), " ", error_unit(b.error),
                                 c.broken ? " > bound " : " <= bound ", limit, " (", bound_flag(b), ")");
    checks.push_back(std::move(c));
  }
  return checks;
}

}  // namespace otrack
