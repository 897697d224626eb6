#pragma once
// Accuracy against ground truth, as a sink any pipeline can carry after its pose stage:
//
//   auto tracker = make_pipeline(SyntheticSource{scene}, ..., SpherePose{tool, camera},
//                                AccuracyMetrics{scene_truths(scene)});
//
// Per frame it records the translation, rotation and tip errors of a tracked pose and
// whether the pose was a false one; the summary adds the detection rate, the jitter on
// still segments and the reprojection error. consume() does not allocate once the frame
// table is reserved (AccuracyOptions::expected_frames, or the size of a truth table).
//
// What the numbers mean:
// - errors: over every tracked frame that has a truth (the truth knows where the tool is
//   even when it is hidden), so a false pose shows in max and p95 as well as in the count;
// - detection rate: tracked frames / frames where the tool is fully visible;
// - correct rate: tracked frames that are not false poses / fully visible frames (PoTE's
//   "share of frames the tracker got right");
// - false pose (otrack's one definition; the demo, the benches and the tests count with it):
//   a reported pose that is wrong, farther from the truth than the bounds
//   (AccuracyOptions::false_translation_mm / false_rotation_deg), or a pose reported while
//   none of the tool's markers can be seen even in part (nothing to measure: invented). A
//   pose from a partial view (a marker hidden or at the image border) is not false if it
//   is right; those are counted apart (partial_poses, partial_worst_tip_mm), since a method
//   that needs every marker (the sphere method) must report none there;
// - jitter: on still segments (consecutive frames whose true tip moves less than
//   still_tolerance_mm), the spread of the estimated tip, sqrt(mean |p - mean p|^2) per
//   segment, pooled over segments. The truth is constant there, so this is pure noise.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/concepts.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/metrics/pose_error.hpp>
#include <otrack/metrics/statistics.hpp>
#include <otrack/metrics/truth.hpp>

namespace otrack {

struct AccuracyOptions {
  int tool = 0;                       // which of FrameTruth::tools the poses are of
  double false_translation_mm = 5.0;  // a tracked pose farther than this is a false pose
  double false_rotation_deg = 5.0;    // ... or turned more than this
  double still_tolerance_mm = 1e-6;   // the true tip moving less than this per frame: still
  std::size_t expected_frames = 0;    // frames to reserve for (0: the truth table's size, or 1024)
};

// One frame as the metric saw it. Errors are NaN where there is nothing to compare.
struct FrameScore {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t sequence = 0;
  double timestamp = 0.0;
  bool has_truth = false;
  bool tracked = false;
  bool fully_visible = false;  // the truth: every marker of the tool seen
  bool unseen = false;         // the truth: no marker of the tool seen, even in part
  bool false_pose = false;
  double translation_mm = kNaN;
  double rotation_deg = kNaN;
  double tip_mm = kNaN;
  double reprojection_px = kNaN;
  Eigen::Vector3d tip_estimate = Eigen::Vector3d::Zero();  // camera frame, when tracked
  Eigen::Vector3d tip_truth = Eigen::Vector3d::Zero();     // camera frame, when has_truth
};

struct JitterSummary {
  std::size_t segments = 0;  // still segments with at least two tracked frames
  std::size_t frames = 0;    // tracked frames in them
  double tip_std_mm = SampleStats::kNaN;          // pooled over the segments
  double worst_segment_mm = SampleStats::kNaN;    // the largest per-segment spread
};

struct AccuracySummary {
  std::uint64_t frames = 0;            // frames consumed
  std::uint64_t frames_with_truth = 0;
  std::uint64_t tracked = 0;           // frames with a pose (with or without truth)
  std::uint64_t tracked_without_truth = 0;  // not scored

  SampleStats translation_mm;
  SampleStats rotation_deg;
  SampleStats tip_mm;
  SampleStats reprojection_px;  // over every tracked frame

  std::uint64_t visible_frames = 0;  // the tool fully visible
  std::uint64_t detected = 0;        // tracked among them
  std::uint64_t correct = 0;         // tracked and not false among them
  double detection_rate = SampleStats::kNaN;
  double correct_rate = SampleStats::kNaN;

  std::uint64_t partial_frames = 0;  // the tool partly seen (a marker hidden or cut by the border)
  std::uint64_t partial_poses = 0;   // ... and tracked there (false or not)
  double partial_worst_tip_mm = SampleStats::kNaN;  // the largest tip error among those
  std::uint64_t unseen_frames = 0;   // no marker of the tool seen at all
  std::uint64_t unseen_lost = 0;     // ... and honestly reported lost
  std::uint64_t false_poses = 0;     // false_unseen + false_far
  std::uint64_t false_unseen = 0;    // a pose while no marker could be seen
  std::uint64_t false_far = 0;       // a pose beyond the bounds, on a frame where the tool was seen

  JitterSummary jitter;
  AccuracyOptions options;  // the bounds these numbers were counted with
};

namespace detail {

// Jitter over the still segments of a frame table (see the header comment).
inline JitterSummary still_jitter(std::span<const FrameScore> frames, double still_tolerance_mm) {
  JitterSummary j;
  double pooled_sq = 0.0;
  std::size_t i = 0;
  while (i < frames.size()) {
    // The segment [i, e): each frame still relative to the one before it.
    std::size_t e = i + 1;
    while (e < frames.size() && frames[e].has_truth && frames[e - 1].has_truth &&
           frames[e].sequence == frames[e - 1].sequence + 1 &&
           (frames[e].tip_truth - frames[e - 1].tip_truth).norm() < still_tolerance_mm)
      ++e;
    if (e - i >= 2) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      std::size_t n = 0;
      for (std::size_t k = i; k < e; ++k)
        if (frames[k].tracked) {
          mean += frames[k].tip_estimate;
          ++n;
        }
      if (n >= 2) {
        mean /= static_cast<double>(n);
        double sq = 0.0;
        for (std::size_t k = i; k < e; ++k)
          if (frames[k].tracked) sq += (frames[k].tip_estimate - mean).squaredNorm();
        const double seg = std::sqrt(sq / static_cast<double>(n));
        j.worst_segment_mm = j.segments == 0 ? seg : std::max(j.worst_segment_mm, seg);
        ++j.segments;
        j.frames += n;
        pooled_sq += sq;
      }
    }
    i = e;
  }
  if (j.frames > 0) j.tip_std_mm = std::sqrt(pooled_sq / static_cast<double>(j.frames));
  return j;
}

inline double rate(std::uint64_t part, std::uint64_t whole) {
  return whole == 0 ? SampleStats::kNaN : static_cast<double>(part) / static_cast<double>(whole);
}

}  // namespace detail

template <TruthProvider Provider>
class AccuracyMetrics {
 public:
  explicit AccuracyMetrics(Provider provider, AccuracyOptions options = {})
      : provider_(std::move(provider)), options_(options) {
    std::size_t n = options_.expected_frames;
    if constexpr (detail::is_truth_table<Provider>::value) {
      if (n == 0) n = provider_.size();
    }
    frames_.reserve(n == 0 ? 1024 : n);
  }

  // Scores one frame: every frame, tracked or lost, so that rates have their denominators.
  void consume(const ToolPose& pose) {
    FrameScore s;
    s.sequence = pose.stamp.sequence;
    s.timestamp = pose.stamp.timestamp;
    s.tracked = pose.tracked();
    if (s.tracked) {
      s.tip_estimate = pose.tip_camera;
      s.reprojection_px = pose.rms_reprojection_px;
    }
    if (const ToolTruth* truth = tool_truth(pose.stamp.sequence)) {
      s.has_truth = true;
      s.fully_visible = truth->fully_visible;
      s.unseen = !truth->fully_visible && truth->visible_mask == 0 && truth->partly_visible_mask == 0;
      s.tip_truth = truth->tip_camera;
      if (s.tracked) {
        s.translation_mm = translation_error_mm(pose.T_camera_tool, truth->T_camera_tool);
        s.rotation_deg = rotation_error_deg(pose.T_camera_tool, truth->T_camera_tool);
        s.tip_mm = point_error_mm(pose.tip_camera, truth->tip_camera);
        s.false_pose = s.unseen || s.translation_mm > options_.false_translation_mm ||
                       s.rotation_deg > options_.false_rotation_deg;
      }
    }
    frames_.push_back(s);
  }

  // Forgets every frame scored (keeps the reserved table).
  void reset() { frames_.clear(); }

  [[nodiscard]] std::span<const FrameScore> frames() const { return frames_; }
  [[nodiscard]] const AccuracyOptions& options() const { return options_; }
  [[nodiscard]] Provider& provider() { return provider_; }

  [[nodiscard]] AccuracySummary summary() const {
    AccuracySummary a;
    a.options = options_;
    a.frames = frames_.size();
    std::vector<double> t, r, tip, reproj;
    t.reserve(frames_.size());
    r.reserve(frames_.size());
    tip.reserve(frames_.size());
    reproj.reserve(frames_.size());
    for (const FrameScore& f : frames_) {
      if (f.tracked) {
        ++a.tracked;
        reproj.push_back(f.reprojection_px);
      }
      if (!f.has_truth) {
        if (f.tracked) ++a.tracked_without_truth;
        continue;
      }
      ++a.frames_with_truth;
      if (f.tracked) {
        t.push_back(f.translation_mm);
        r.push_back(f.rotation_deg);
        tip.push_back(f.tip_mm);
      }
      if (f.tracked && f.false_pose) ++(f.unseen ? a.false_unseen : a.false_far);
      if (f.fully_visible) {
        ++a.visible_frames;
        if (f.tracked) ++a.detected;
        if (f.tracked && !f.false_pose) ++a.correct;
      } else if (f.unseen) {
        ++a.unseen_frames;
        if (!f.tracked) ++a.unseen_lost;
      } else {
        ++a.partial_frames;
        if (f.tracked) {
          ++a.partial_poses;
          a.partial_worst_tip_mm = a.partial_poses == 1 ? f.tip_mm : std::max(a.partial_worst_tip_mm, f.tip_mm);
        }
      }
    }
    a.false_poses = a.false_unseen + a.false_far;
    a.detection_rate = detail::rate(a.detected, a.visible_frames);
    a.correct_rate = detail::rate(a.correct, a.visible_frames);
    a.translation_mm = summarize_in_place(t);
    a.rotation_deg = summarize_in_place(r);
    a.tip_mm = summarize_in_place(tip);
    a.reprojection_px = summarize_in_place(reproj);
    a.jitter = detail::still_jitter(frames_, options_.still_tolerance_mm);
    return a;
  }

 private:
  const ToolTruth* tool_truth(std::uint64_t sequence) {
    const FrameTruth* f = nullptr;
    if constexpr (detail::is_truth_table<Provider>::value) {
      f = find_truth(provider_, sequence);
    } else if constexpr (OptionalTruthCallable<Provider>) {
      cache_ = provider_(sequence);
      f = cache_ ? &*cache_ : nullptr;
    } else {
      cache_ = FrameTruth(provider_(sequence));
      f = &*cache_;
    }
    if (f == nullptr || options_.tool < 0 || static_cast<std::size_t>(options_.tool) >= f->tools.size())
      return nullptr;
    return &f->tools[static_cast<std::size_t>(options_.tool)];
  }

  Provider provider_;
  AccuracyOptions options_;
  std::vector<FrameScore> frames_;
  std::optional<FrameTruth> cache_;  // a callable's answer for the frame being scored
};

template <class Provider>
AccuracyMetrics(Provider, AccuracyOptions) -> AccuracyMetrics<Provider>;
template <class Provider>
AccuracyMetrics(Provider) -> AccuracyMetrics<Provider>;

static_assert(Sink<AccuracyMetrics<std::vector<FrameTruth>>, ToolPose>);
static_assert(!std::is_polymorphic_v<AccuracyMetrics<std::vector<FrameTruth>>>);

}  // namespace otrack
