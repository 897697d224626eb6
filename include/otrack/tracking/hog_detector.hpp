#pragma once
// The learned detector (tracking/hog_model.hpp) over a frame: for each of the model's
// components, the frame shrunk by its image_scale and its window scored by its SVM at
// every place and at scales 1.1 apart (cv::HOGDescriptor::detectMultiScale, no grouping of
// its own); then greedy non-maximum suppression over all the components' windows: of
// windows overlapping by IoU > nms_iou, the best scored stays. A window's score is its
// margin above its component's threshold (min_score), so that the components' scores
// compare: 0 at each one's threshold.
//
// As a box tracker's detector (HogBoxDetector) it answers with the best-scored box that
// overlaps the track's last box (PoTE: of the reliable detections that intersect the last
// box, the one of maximum score), or else, and whenever the track is no longer gated by its
// last box (BoxFrame::gated), the best overall. Its score is
// the margin above the threshold mapped into (0, 1), 0.5 at the threshold (a logistic of
// slope 4 per unit of margin: monotone, not a calibrated probability), so
// BoxTrackerOptions' default min_score of 0.5 keeps what the model's thresholds keep. It
// knows no covariance of its own: its answer's is PoTE's eq. 4, from the box's size.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include <otrack/core/box.hpp>
#include <otrack/tracking/box_experts.hpp>
#include <otrack/tracking/hog_model.hpp>

namespace otrack {

struct ScoredBox {
  Box box;
  double score = 0.0;  // HogDetector's: the SVM margin above the threshold
};

// Greedy non-maximum suppression, best score first.
inline std::vector<ScoredBox> suppress_overlaps(std::vector<ScoredBox> boxes, double max_iou) {
  std::sort(boxes.begin(), boxes.end(), [](const ScoredBox& a, const ScoredBox& b) { return a.score > b.score; });
  std::vector<ScoredBox> kept;
  for (const ScoredBox& b : boxes)
    if (std::none_of(kept.begin(), kept.end(), [&](const ScoredBox& k) { return iou(k.box, b.box) > max_iou; }))
      kept.push_back(b);
  return kept;
}

struct HogDetectOptions {
  double scale_step = 1.1;   // between the scales searched
  double nms_iou = 0.3;
  double min_score = -1.0;   // below 0: each component's own threshold; else this margin for all
};

class HogDetector {
 public:
  explicit HogDetector(HogModel model, HogDetectOptions options = {}) : model_(std::move(model)), options_(options) {
    if (const auto problem = hog_model_problem(model_))
      throw std::invalid_argument("otrack::HogDetector: the model's " + problem->first + " " + problem->second);
    for (const HogComponent& c : model_.components) {
      hogs_.push_back(model_.descriptor(c));
      hogs_.back().setSVMDetector(c.detector);
    }
  }

  // Every detection in a grey image (full size), of every component, suppressed, best first.
  std::vector<ScoredBox> detect(const cv::Mat& grey) {
    std::vector<ScoredBox> boxes;
    for (std::size_t k = 0; k < hogs_.size(); ++k) {
      const HogComponent& c = model_.components[k];
      const double s = c.image_scale;
      const cv::Size shrunk(static_cast<int>(std::lround(grey.cols * s)), static_cast<int>(std::lround(grey.rows * s)));
      if (shrunk.width < c.window.width || shrunk.height < c.window.height) continue;
      if (s != 1.0) cv::resize(grey, small_, shrunk, 0, 0, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
      else small_ = grey;
      const double threshold = options_.min_score >= 0.0 ? options_.min_score : c.min_score;
      // (a margin below the threshold is never reported: the tracker's gate sees only these)
      found_.clear();
      weights_.clear();
      hogs_[k].detectMultiScale(small_, found_, weights_, threshold, cv::Size(model_.cell, model_.cell), cv::Size(0, 0),
                                options_.scale_step, 0.0);
      for (std::size_t i = 0; i < found_.size(); ++i) {
        const cv::Rect& r = found_[i];
        boxes.push_back({Box{r.x / s, r.y / s, r.width / s, r.height / s},
                         (i < weights_.size() ? weights_[i] : threshold) - threshold});
      }
    }
    return suppress_overlaps(std::move(boxes), options_.nms_iou);
  }

  [[nodiscard]] const HogModel& model() const { return model_; }

 private:
  HogModel model_;
  HogDetectOptions options_;
  std::vector<cv::HOGDescriptor> hogs_;  // one per component
  cv::Mat small_;
  std::vector<cv::Rect> found_;
  std::vector<double> weights_;
};

class HogBoxDetector {
 public:
  explicit HogBoxDetector(HogModel model, HogDetectOptions options = {}) : detector_(std::move(model), options) {}

  std::optional<BoxAnswer> detect(const BoxFrame& f) { return answer(detector_.detect(f.grey), f); }

  // The answer from a frame's detections (best first): the best, or while a track is gated
  // the best that overlaps its last box, with a score from its margin above the threshold.
  // (Apart from detect(), so that detections computed once can answer several trackers.)
  static std::optional<BoxAnswer> answer(const std::vector<ScoredBox>& found, const BoxFrame& f) {
    if (found.empty()) return std::nullopt;
    const ScoredBox* pick = &found.front();
    if (f.last && f.gated)
      for (const ScoredBox& b : found)
        if (iou(b.box, *f.last) > 0.0) {
          pick = &b;
          break;
        }
    return pote_answer(pick->box, 1.0 / (1.0 + std::exp(-4.0 * pick->score)));
  }

  HogDetector& detector() { return detector_; }

 private:
  HogDetector detector_;
};

}  // namespace otrack
