#pragma once
// What the example programs print after a run: frames, tracked, lost and why, latency.

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <optional>
#include <vector>

#include <otrack/core/pose.hpp>

namespace otrack_examples {

// A sink that counts outcomes and keeps each frame's latency (reserved up front).
class RunSummary {
 public:
  explicit RunSummary(std::size_t expected_frames = 4096) { latency_us_.reserve(expected_frames); }

  void consume(const otrack::ToolPose& pose) {
    ++frames_;
    if (pose.tracked()) ++tracked_;
    else ++lost_[static_cast<std::size_t>(pose.lost_reason)];
    if (pose.stamp.arrival.time_since_epoch().count() != 0)
      latency_us_.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - pose.stamp.arrival).count());
  }

  [[nodiscard]] std::size_t frames() const { return frames_; }
  [[nodiscard]] std::size_t tracked() const { return tracked_; }
  [[nodiscard]] std::size_t lost(otrack::LostReason why) const { return lost_[static_cast<std::size_t>(why)]; }
  [[nodiscard]] double latency_quantile(double q) const {
    if (latency_us_.empty()) return 0.0;
    std::vector<double> v = latency_us_;
    const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
  }

  void print(std::FILE* out = stdout) const {
    std::fprintf(out, "frames   %zu\n", frames_);
    std::fprintf(out, "tracked  %zu (%.1f %%)\n", tracked_, frames_ ? 100.0 * static_cast<double>(tracked_) / static_cast<double>(frames_) : 0.0);
    const auto bad = static_cast<std::size_t>(otrack::LostReason::bad_frame);
    for (std::size_t r = 1; r < lost_.size(); ++r)
      if (lost_[r] && r != bad)
        std::fprintf(out, "lost     %zu  %s\n", lost_[r], std::string(otrack::to_string(static_cast<otrack::LostReason>(r))).c_str());
    if (lost_[bad]) std::fprintf(out, "bad      %zu frames could not be read (see the messages above)\n", lost_[bad]);
    std::fprintf(out, "latency  median %.0f us, p95 %.0f us (per frame once in memory)\n", latency_quantile(0.5), latency_quantile(0.95));
  }

 private:
  std::size_t frames_ = 0, tracked_ = 0;
  std::array<std::size_t, otrack::kLostReasonCount> lost_{};
  std::vector<double> latency_us_;
};

// A sink that may be absent (a file the user did not ask for).
template <class S>
struct MaybeSink {
  std::optional<S> sink;
  void initialize() {
    if constexpr (requires(S& s) { s.initialize(); }) if (sink) sink->initialize();
  }
  void finalize() {
    if constexpr (requires(S& s) { s.finalize(); }) if (sink) sink->finalize();
  }
  void consume(const otrack::ToolPose& p) {
    if (sink) sink->consume(p);
  }
  void close() {
    if constexpr (requires(S& s) { s.close(); }) if (sink) sink->close();
  }
};

// Closes an output stage (throws if its data did not reach the file); other stages: nothing.
template <class Stage>
void close_output(Stage& stage) {
  if constexpr (requires { stage.close(); }) stage.close();
}

}  // namespace otrack_examples
