#pragma once
// CPU time and resident memory of this process, from /proc (MOTT's computational metrics),
// and a sampler that turns them into a time series over a run.
//
// The readers use open/read into a stack buffer: no heap, so a sampler can run inside a
// pipeline's frame loop. Where /proc is not there (not Linux), they return NaN.
//
// CPU use is in percent of one core, as top shows it: 100 is one core busy, the most is
// 100 * cpu_cores(). The kernel counts CPU time in clock ticks (usually 10 ms), so a
// percentage over a short interval is coarse; the sampler clamps it to [0, 100 * cores].

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <span>
#include <string_view>
#include <thread>
#include <vector>

#if defined(__linux__)
#include <fcntl.h>
#include <unistd.h>
#endif

#include <otrack/metrics/statistics.hpp>

namespace otrack {

namespace detail {

// Reads a whole small file into buf (at most buf.size() - 1 bytes), 0-terminated; returns
// the bytes read, or 0 if it cannot.
inline std::size_t read_small_file(const char* path, std::span<char> buf) {
#if defined(__linux__)
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  std::size_t used = 0;
  while (used + 1 < buf.size()) {
    const ::ssize_t r = ::read(fd, buf.data() + used, buf.size() - 1 - used);
    if (r <= 0) break;
    used += static_cast<std::size_t>(r);
  }
  ::close(fd);
  buf[used] = '\0';
  return used;
#else
  (void)path;
  (void)buf;
  return 0;
#endif
}

inline bool parse_u64(std::string_view& text, unsigned long long& value) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  const auto r = std::from_chars(text.data(), text.data() + text.size(), value);
  if (r.ec != std::errc()) return false;
  text.remove_prefix(static_cast<std::size_t>(r.ptr - text.data()));
  return true;
}

}  // namespace detail

// User + system CPU time of the process so far, seconds (/proc/self/stat fields 14 and 15).
inline double process_cpu_seconds() {
#if defined(__linux__)
  char buf[2048];
  const std::size_t n = detail::read_small_file("/proc/self/stat", buf);
  std::string_view text(buf, n);
  // The command name (field 2) is in parentheses and may hold spaces or ')': fields are
  // counted from the last ')'.
  const std::size_t close = text.rfind(')');
  if (close == std::string_view::npos) return std::numeric_limits<double>::quiet_NaN();
  text.remove_prefix(close + 1);
  // Field 3 (state) is a letter; fields 4..13 are numbers (some may be negative, none of
  // those we skip is): skip 11 fields, then utime and stime.
  for (int field = 3; field <= 13; ++field) {
    while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
    while (!text.empty() && text.front() != ' ') text.remove_prefix(1);
  }
  unsigned long long utime = 0, stime = 0;
  if (!detail::parse_u64(text, utime) || !detail::parse_u64(text, stime))
    return std::numeric_limits<double>::quiet_NaN();
  const long ticks = ::sysconf(_SC_CLK_TCK);
  if (ticks <= 0) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(utime + stime) / static_cast<double>(ticks);
#else
  return std::numeric_limits<double>::quiet_NaN();
#endif
}

// Resident memory of the process, MiB (VmRSS of /proc/self/status).
inline double process_rss_mib() {
  char buf[8192];
  const std::size_t n = detail::read_small_file("/proc/self/status", buf);
  const std::string_view text(buf, n);
  constexpr std::string_view kKey = "\nVmRSS:";
  const std::size_t at = text.find(kKey);
  if (at == std::string_view::npos) return std::numeric_limits<double>::quiet_NaN();
  std::string_view rest = text.substr(at + kKey.size());
  unsigned long long kib = 0;
  if (!detail::parse_u64(rest, kib)) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(kib) / 1024.0;  // the kernel writes kB, meaning KiB
}

// CPU cores online (at least 1); asked once, as the answer does not change in a run.
inline unsigned cpu_cores() {
  static const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  return cores;
}

struct ProcessSample {
  double time_s = 0.0;       // since the sampler started
  double cpu_percent = SampleStats::kNaN;  // over the interval since the previous sample
  double rss_mib = SampleStats::kNaN;
};

// Samples CPU use and resident memory every `period_s` (polled, e.g. once per frame: a poll
// that is not due costs one clock read).
class ProcessSampler {
 public:
  using clock = std::chrono::steady_clock;

  explicit ProcessSampler(double period_s = 0.1, std::size_t expected_samples = 3000) : period_s_(period_s) {
    samples_.reserve(expected_samples);
    (void)cpu_cores();  // asked here, so that no sample in a frame loop is the first to ask
  }

  // Starts a new series (keeps the reserved storage) with a first sample.
  void start(clock::time_point now = clock::now()) {
    samples_.clear();
    start_ = now;
    started_ = true;
    sample(now);
  }

  // Takes a sample if one is due; starts the series if it was not.
  void poll(clock::time_point now = clock::now()) {
    if (!started_) {
      start(now);
      return;
    }
    if (std::chrono::duration<double>(now - last_).count() >= period_s_) sample(now);
  }

  // Takes a sample now.
  void sample(clock::time_point now = clock::now()) {
    if (!started_) {
      start(now);
      return;
    }
    const double cpu = process_cpu_seconds();
    ProcessSample s;
    s.time_s = std::chrono::duration<double>(now - start_).count();
    s.rss_mib = process_rss_mib();
    if (!samples_.empty()) {
      const double wall = std::chrono::duration<double>(now - last_).count();
      if (wall > 0.0) s.cpu_percent = clamp_percent(100.0 * (cpu - last_cpu_) / wall);
    } else {
      first_cpu_ = cpu;
    }
    last_ = now;
    last_cpu_ = cpu;
    samples_.push_back(s);
  }

  [[nodiscard]] std::span<const ProcessSample> samples() const { return samples_; }
  [[nodiscard]] double period_s() const { return period_s_; }

  // CPU use from the first sample to the last, percent of one core (NaN before two samples).
  [[nodiscard]] double average_cpu_percent() const {
    if (samples_.size() < 2) return SampleStats::kNaN;
    const double wall = samples_.back().time_s - samples_.front().time_s;
    return wall > 0.0 ? clamp_percent(100.0 * (last_cpu_ - first_cpu_) / wall) : SampleStats::kNaN;
  }

  [[nodiscard]] double peak_rss_mib() const {
    double peak = SampleStats::kNaN;
    for (const ProcessSample& s : samples_)
      if (std::isfinite(s.rss_mib) && !(peak >= s.rss_mib)) peak = s.rss_mib;
    return peak;
  }

 private:
  static double clamp_percent(double p) {
    return std::isfinite(p) ? std::clamp(p, 0.0, 100.0 * cpu_cores()) : SampleStats::kNaN;
  }

  double period_s_ = 0.1;
  bool started_ = false;
  clock::time_point start_{}, last_{};
  double first_cpu_ = 0.0, last_cpu_ = 0.0;
  std::vector<ProcessSample> samples_;
};

}  // namespace otrack
