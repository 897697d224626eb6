#pragma once
// otrack's one clock for live data: seconds on the steady clock since one fixed instant of
// the process (its first use). Every live component stamps with it, a camera's driver
// stamps are shifted onto it (sources/video_source.hpp), so stamps from different threads
// and sensors compare directly. Recordings keep their own times (formats.md).

#include <chrono>

namespace otrack {

inline std::chrono::steady_clock::time_point clock_epoch() {
  static const std::chrono::steady_clock::time_point epoch = std::chrono::steady_clock::now();
  return epoch;
}

inline double clock_seconds(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(t - clock_epoch()).count();
}
inline double clock_seconds() { return clock_seconds(std::chrono::steady_clock::now()); }

// The steady-clock instant of a time on otrack's clock (to sleep until it).
inline std::chrono::steady_clock::time_point clock_time_point(double seconds) {
  return clock_epoch() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
}

}  // namespace otrack
