#pragma once
// Edges started by a learned detector: a tool without markers, followed by its edge model
// (edges/edge_tracker.hpp), whose image a HOG detector finds (tracking/hog_detector.hpp,
// trained by otrack-train-detector). Whenever the edges are not tracking, each of the
// detector's best boxes gives start poses (edges/pose_in_box.hpp): the model turned as the
// last pose tracked was (after a loss) and as the prior is, at three depths around the one
// the box's size gives; the prior pose itself comes last. The tracker tries them after the
// last pose moved on, the first whose fit passes its checks wins, and that start is given
// out only once the next frame tracks from it, as any start is.
//
//   auto tracker = otrack::edge_tracker_with_detector(source, camera, tool, T_prior,
//                                                     otrack::load_hog_model("detector.yaml"));
//
// is  source | EdgesWithDetector{HogDetector, EdgeTracker, T_prior}.
//
// The prior is a pose the tool is roughly in (the user's --init-pose): its rotation must be
// near the tool's (every prior 10 degrees off started on the instrument scenes, five of
// six 20 degrees off: docs/results.md); its position need not be anything like.

#include <array>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/edges/edge_method.hpp>
#include <otrack/edges/edge_tracker.hpp>
#include <otrack/edges/pose_in_box.hpp>
#include <otrack/tracking/hog_detector.hpp>

namespace otrack {

struct DetectorStartOptions {
  int boxes = 2;                                      // the best-scored boxes tried
  std::array<double, 3> depth_factors{1.0, 0.9, 1.1};  // around the depth the box's size gives
  // The prior turned by +-this about each camera axis is tried too (0: the prior alone):
  // the edges reach some 10 degrees from a start, the prior may be further off.
  double turn_deg = 15.0;
};

struct DetectorStartStats {
  std::uint64_t detector_runs = 0, boxes_found = 0;
};

class EdgesWithDetector {
 public:
  EdgesWithDetector(HogDetector detector, EdgeTracker edges, const Eigen::Isometry3d& prior,
                    DetectorStartOptions options = {})
      : detector_(std::move(detector)), edges_(std::move(edges)), prior_(prior), o_(options) {
    edges_.set_starts(std::span<const Eigen::Isometry3d>(&prior_, 1));
  }

  ToolPose process(const Frame<Bgr8>& frame) {
    // Lost, or confirming a start: this frame's boxes give the guesses (a second opinion).
    if ((!edges_.tracking() || edges_.confirming()) && !frame.stamp.bad_frame && !frame.image.empty())
      restart_from_boxes(frame.image.mat());
    return edges_.process(frame);
  }

  // The edge tracker's parameters (edges.*) at this level.
  template <class F>
  void for_each_part(F&& f) {
    f(std::string_view{}, edges_);
  }

  [[nodiscard]] const EdgeTracker& edges() const { return edges_; }
  [[nodiscard]] const std::vector<ScoredBox>& boxes() const { return boxes_; }  // the last frame's detections
  [[nodiscard]] const DetectorStartStats& stats() const { return stats_; }

 private:
  void restart_from_boxes(const cv::Mat& image) {
    cv::cvtColor(image, grey_, cv::COLOR_BGR2GRAY);
    boxes_ = detector_.detect(grey_);
    ++stats_.detector_runs;
    stats_.boxes_found += boxes_.size();
    // The turns tried: the last pose's (after a loss), the prior's, the prior's turned.
    std::array<Eigen::Matrix3d, 8> turns;
    std::size_t n_turns = 0;
    if (const auto last = edges_.last_known_pose()) turns[n_turns++] = last->linear();
    turns[n_turns++] = prior_.linear();
    if (o_.turn_deg > 0.0)
      for (int axis = 0; axis < 3; ++axis)
        for (const double sign : {1.0, -1.0})
          turns[n_turns++] = Eigen::AngleAxisd(sign * o_.turn_deg * std::numbers::pi / 180.0, Eigen::Vector3d::Unit(axis)) *
                             prior_.linear();
    starts_.clear();
    const std::size_t n_boxes = std::min(boxes_.size(), static_cast<std::size_t>(std::max(0, o_.boxes)));
    for (std::size_t r = 0; r < n_turns; ++r)
      for (std::size_t b = 0; b < n_boxes; ++b)
        if (const auto T = pose_in_box(edges_.model(), edges_.camera(), turns[r], boxes_[b].box, prior_.translation().z()))
          for (const double f : o_.depth_factors) starts_.push_back(scale_depth(edges_.model(), *T, f));
    starts_.push_back(prior_);
    edges_.set_starts(starts_);
  }

  HogDetector detector_;
  EdgeTracker edges_;
  Eigen::Isometry3d prior_;
  DetectorStartOptions o_;
  cv::Mat grey_;
  std::vector<ScoredBox> boxes_;
  std::vector<Eigen::Isometry3d> starts_;
  DetectorStartStats stats_;
};

// The edge method (edges/edge_method.hpp) started and restarted from the detector's boxes.
template <Source S>
auto edge_tracker_with_detector(S source, const CameraModel& camera, const Tool& tool, const Eigen::Isometry3d& prior,
                                HogModel detector, EdgeMethodOptions options = {}, DetectorStartOptions starts = {}) {
  return std::move(source) | EdgesWithDetector{HogDetector{std::move(detector)},
                                               edge_method_tracker(camera, tool, std::nullopt, options), prior, starts};
}

}  // namespace otrack
