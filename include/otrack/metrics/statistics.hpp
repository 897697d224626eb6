#pragma once
// Summary statistics of a sample: the numbers every metric below reports.
//
// Conventions, stated once:
// - Percentiles interpolate linearly between order statistics at rank p (n - 1) (NumPy's
//   default, Hyndman & Fan type 7), so the median of {1, 2, 3, 4} is 2.5 and the p95 of
//   {1, ..., 20} is 19.05. A single value is its own median, p95 and max.
// - stddev is the population standard deviation (divides by n): jitter is a property of the
//   frames seen, not an estimate of some larger population.
// - Non-finite values (NaN: "no value for this frame") are left out and not counted.
// - An empty sample has count 0 and NaN everywhere else (JSON writes NaN as null).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

namespace otrack {

struct SampleStats {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::size_t count = 0;
  double mean = kNaN;
  double median = kNaN;
  double p95 = kNaN;
  double max = kNaN;
  double rms = kNaN;  // sqrt(mean of squares): for errors, dominated by the large ones
  double min = kNaN;
  double stddev = kNaN;

  [[nodiscard]] bool empty() const { return count == 0; }
};

// The p-quantile (p in [0, 1]) of sorted finite values, type 7 (see above); NaN if empty.
inline double percentile_sorted(std::span<const double> sorted, double p) {
  if (sorted.empty()) return SampleStats::kNaN;
  p = std::clamp(p, 0.0, 1.0);
  const double rank = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(rank));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = rank - static_cast<double>(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

// Summarises `values` in place: reorders them (finite values first, sorted). No allocation,
// for callers that own a scratch copy already.
inline SampleStats summarize_in_place(std::span<double> values) {
  const auto finite_end = std::partition(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
  const std::span<double> v = values.first(static_cast<std::size_t>(finite_end - values.begin()));
  SampleStats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0.0, sum_sq = 0.0;
  for (const double x : v) {
    sum += x;
    sum_sq += x * x;
  }
  const double n = static_cast<double>(v.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sum_sq / n);
  // Two passes for the spread: sum_sq/n - mean^2 cancels badly for tight samples (jitter).
  double dev_sq = 0.0;
  for (const double x : v) dev_sq += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(dev_sq / n);
  s.min = v.front();
  s.max = v.back();
  s.median = percentile_sorted(v, 0.5);
  s.p95 = percentile_sorted(v, 0.95);
  return s;
}

// Summarises a sample (copies it; the input keeps its order).
inline SampleStats summarize(std::span<const double> values) {
  std::vector<double> scratch(values.begin(), values.end());
  return summarize_in_place(scratch);
}

}  // namespace otrack
