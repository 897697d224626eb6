#pragma once
// Frames per second over time (MOTT's Fig. 14 plots it beside CPU and memory): a sink notes
// when each result comes out, and fps_series() counts them in windows of time.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <span>
#include <type_traits>
#include <vector>

#include <otrack/core/concepts.hpp>
#include <otrack/core/pose.hpp>

namespace otrack {

class FrameRateTrace {
 public:
  using clock = std::chrono::steady_clock;

  explicit FrameRateTrace(std::size_t expected_frames = 10'000) { times_s_.reserve(expected_frames); }

  void initialize() {
    times_s_.clear();
    started_ = false;
  }

  template <class T>
  void consume(const T&) {
    const auto now = clock::now();
    if (!started_) {
      start_ = now;
      started_ = true;
    }
    times_s_.push_back(std::chrono::duration<double>(now - start_).count());
  }

  // When each result came out, s since the first (so the first is 0).
  [[nodiscard]] std::span<const double> times_s() const { return times_s_; }

 private:
  std::vector<double> times_s_;
  clock::time_point start_{};
  bool started_ = false;
};
static_assert(Sink<FrameRateTrace, ToolPose>);
static_assert(!std::is_polymorphic_v<FrameRateTrace>);

struct RatePoint {
  double time_s = 0.0;  // the window's end
  double fps = 0.0;
};

// Results per second in consecutive windows of `window_s` over `times_s` (sorted); a last,
// partial window counts if it is at least half a window long.
inline std::vector<RatePoint> fps_series(std::span<const double> times_s, double window_s = 0.25) {
  std::vector<RatePoint> out;
  if (times_s.size() < 2 || !(window_s > 0.0)) return out;
  const double end = times_s.back();
  std::size_t i = 1;  // the first result starts the clock: n results span n - 1 intervals
  for (double t0 = 0.0; t0 < end; t0 += window_s) {
    const double t1 = std::min(t0 + window_s, end);
    std::size_t n = 0;
    for (; i < times_s.size() && times_s[i] <= t1; ++i) ++n;
    const double len = t1 - t0;
    if (len >= 0.5 * window_s || out.empty()) out.push_back({t1, len > 0.0 ? static_cast<double>(n) / len : 0.0});
  }
  return out;
}

}  // namespace otrack
