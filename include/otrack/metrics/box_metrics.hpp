#pragma once
// Box tracking scored against the box truth (ToolTruth::box), as PoTE scores it: a frame
// is a true positive when the reported box overlaps the true one with IoU > 0.5 (the
// PASCAL measure), a false positive when a box is reported that does not, a false negative
// when the tool is in view and no box is reported, a true negative when neither is there.
//
//   auto pipeline = source | tracker | otrack::BoxMetrics{otrack::scene_truths(scene)};
//   const otrack::BoxSummary s = pipeline.stage<otrack::BoxMetrics>().summary();
//
// iou_rate, the figure the tracking issue compares trackers by, is the share of frames
// with the tool in view whose box is a true positive.

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <otrack/core/box.hpp>
#include <otrack/core/truth.hpp>
#include <otrack/metrics/statistics.hpp>
#include <otrack/metrics/truth.hpp>

namespace otrack {

struct BoxSummary {
  std::uint64_t frames = 0;        // frames scored (with a truth)
  std::uint64_t in_view = 0;       // the tool's box in the image
  std::uint64_t true_positives = 0, false_positives = 0, false_negatives = 0, true_negatives = 0;
  double iou_rate = SampleStats::kNaN;   // true positives / in view
  double accuracy = SampleStats::kNaN;   // (true positives + true negatives) / frames
  double mean_iou = SampleStats::kNaN;   // over the frames in view, 0 where no box was reported
};

class BoxMetrics {
 public:
  explicit BoxMetrics(std::vector<FrameTruth> truths, int tool = 0, double min_iou = 0.5)
      : truths_(std::move(truths)), tool_(tool), min_iou_(min_iou) {}

  // Anything with a stamp and an optional box (TrackedBox).
  template <class Tracked>
    requires requires(const Tracked& t) { t.stamp.sequence; t.box; }
  void consume(const Tracked& t) {
    const FrameTruth* truth = find_truth(truths_, t.stamp.sequence);
    if (truth == nullptr || static_cast<std::size_t>(tool_) >= truth->tools.size()) return;
    const std::optional<Box>& real = truth->tools[static_cast<std::size_t>(tool_)].box;
    ++s_.frames;
    const double overlap = real && t.box ? iou(*t.box, *real) : 0.0;
    if (real) {
      ++s_.in_view;
      iou_sum_ += overlap;
    }
    if (t.box && real && overlap > min_iou_) ++s_.true_positives;
    else if (t.box) ++s_.false_positives;
    else if (real) ++s_.false_negatives;
    else ++s_.true_negatives;
    ious_.push_back(real ? overlap : -1.0);
  }

  [[nodiscard]] BoxSummary summary() const {
    BoxSummary s = s_;
    if (s.in_view > 0) {
      s.iou_rate = static_cast<double>(s.true_positives) / static_cast<double>(s.in_view);
      s.mean_iou = iou_sum_ / static_cast<double>(s.in_view);
    }
    if (s.frames > 0) s.accuracy = static_cast<double>(s.true_positives + s.true_negatives) / static_cast<double>(s.frames);
    return s;
  }
  // Each scored frame's IoU in order (-1 where the tool was out of view).
  [[nodiscard]] std::span<const double> ious() const { return ious_; }

 private:
  std::vector<FrameTruth> truths_;
  int tool_;
  double min_iou_;
  BoxSummary s_;
  double iou_sum_ = 0.0;
  std::vector<double> ious_;
};

}  // namespace otrack
