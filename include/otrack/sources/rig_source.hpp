#pragma once
// N cameras as one source: a bundle of one frame per camera for each instant.
//
//   otrack::RigSource rig{std::array{otrack::VideoSource{"cam0/frame_%05d.png", 30, 0},
//                                    otrack::VideoSource{"cam1/frame_%05d.png", 30, 1}},
//                         {.tolerance_s = 0.004}};
//   auto tracker = std::move(rig) | otrack::BranchArray<PerCamera, 2>{per_camera} | ...;
//
// Each camera keeps its own timestamps. An instant starts at the earliest frame waiting
// among the cameras; every camera whose waiting frame lies within the tolerance of it
// joins the bundle, the others have missed that instant (their frame waits for the next
// one). A camera that missed an instant, or whose input has ended or failed, appears in
// the bundle as an empty bad frame (Stamp::bad_frame) with its camera id: the stages after
// see that it has nothing, and the bundle goes on with the others. The bundles end when
// every camera's input has.
//
// What happened is counted per camera (stats()): frames delivered, instants missed, why it
// ended; and the skew of each bundle (latest minus earliest timestamp of its frames).
//
// With RigSyncOptions::threads other than 1 the cameras' next frames are read at once, on
// oneTBB: on recordings, reading and decoding the frames is most of a rig's time per bundle.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include <otrack/core/branches.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>

namespace otrack {

struct RigSyncOptions {
  // How far apart (s) the frames of one instant may be: below a frame interval, above the
  // cameras' trigger jitter. 0: timestamps must be equal (recordings numbered alike).
  double tolerance_s = 0.004;
  // Cameras read at once: 0 one per core, 1 one after another (the default, for sources
  // that share a device or a decoder between them; otrack's own sources share nothing).
  int threads = 1;
};

struct RigCameraStats {
  std::uint64_t frames = 0;   // frames it delivered into bundles
  std::uint64_t missed = 0;   // instants it had no frame for (while its input lasted)
  bool ended = false;         // its input has ended (or failed)
  std::uint64_t ended_at = 0; // the bundle at which it ended
  std::string error;          // what its source threw, if it failed
};

template <Source S, std::size_t N>
class RigSource {
  static_assert(N >= 1, "otrack::RigSource: at least one camera");

 public:
  using frame_type = source_frame_t<S>;
  using bundle_type = std::array<frame_type, N>;

  explicit RigSource(std::array<S, N> sources, RigSyncOptions options = {})
      : sources_(std::move(sources)), options_(options), reader_(BranchOptions{options.threads}) {
    if (!(options_.tolerance_s >= 0.0))
      throw std::invalid_argument("otrack::RigSource: tolerance_s must be >= 0");
    if (options_.threads < 0) throw std::invalid_argument("otrack::RigSource: threads must be >= 0");
  }

  std::optional<bundle_type> next() {
    // Each camera touches only its own source, waiting frame and stats; what a source throws
    // ends that camera alone (fill catches it).
    reader_.run<N>([this](auto c) { fill(c); });
    // The instant: the earliest waiting frame.
    double t0 = 0.0;
    bool any = false;
    for (std::size_t c = 0; c < N; ++c)
      if (waiting_[c]) {
        const double t = waiting_[c]->stamp.timestamp;
        t0 = any ? std::min(t0, t) : t;
        any = true;
      }
    if (!any) return std::nullopt;  // every input has ended
    bundle_type bundle;
    double t_min = t0, t_max = t0;
    for (std::size_t c = 0; c < N; ++c) {
      if (waiting_[c] && waiting_[c]->stamp.timestamp <= t0 + options_.tolerance_s) {
        bundle[c] = std::move(*waiting_[c]);
        waiting_[c].reset();
        t_max = std::max(t_max, bundle[c].stamp.timestamp);
        ++stats_[c].frames;
      } else {
        // Missed this instant (its next frame is later) or ended: an empty frame in its place.
        bundle[c] = frame_type{};
        bundle[c].stamp.timestamp = t0;
        bundle[c].stamp.sequence = bundles_;
        bundle[c].stamp.camera_id = static_cast<int>(c);
        bundle[c].stamp.bad_frame = true;
        if (!stats_[c].ended) ++stats_[c].missed;
      }
    }
    last_skew_s_ = t_max - t_min;
    max_skew_s_ = std::max(max_skew_s_, last_skew_s_);
    ++bundles_;
    return bundle;
  }

  [[nodiscard]] const RigCameraStats& stats(std::size_t camera) const { return stats_.at(camera); }
  [[nodiscard]] std::uint64_t bundles() const { return bundles_; }
  // Latest minus earliest timestamp in the last bundle, and the most over the run (s).
  [[nodiscard]] double last_skew_s() const { return last_skew_s_; }
  [[nodiscard]] double max_skew_s() const { return max_skew_s_; }
  [[nodiscard]] const RigSyncOptions& options() const { return options_; }
  [[nodiscard]] static constexpr std::size_t cameras() { return N; }
  S& camera(std::size_t c) { return sources_.at(c); }
  const S& camera(std::size_t c) const { return sources_.at(c); }

 private:
  // Makes camera c's next frame wait, unless one waits already or its input has ended. A
  // camera whose source throws has failed alone: the others go on.
  void fill(std::size_t c) {
    if (waiting_[c] || stats_[c].ended) return;
    try {
      waiting_[c] = sources_[c].next();
    } catch (const std::exception& e) {
      waiting_[c].reset();
      stats_[c].error = e.what();
    }
    if (!waiting_[c]) {
      stats_[c].ended = true;
      stats_[c].ended_at = bundles_;
    }
  }

  std::array<S, N> sources_;
  RigSyncOptions options_;
  detail::BranchRunner reader_;
  std::array<std::optional<frame_type>, N> waiting_{};
  std::array<RigCameraStats, N> stats_{};
  std::uint64_t bundles_ = 0;
  double last_skew_s_ = 0.0, max_skew_s_ = 0.0;
};

}  // namespace otrack
