#pragma once
// Dense optical flow as a box follower (PoTE III-B): the flow of the pixels inside the box
// between the previous frame and this one, and the box moves by their mean (over the box's
// inner part: FlowBoxOptions::inset). The flow
// is DIS (OpenCV's DISOpticalFlow), worked out only over the box and a margin around it,
// so its cost follows the box, not the frame. The box keeps its size, as PoTE's does. The
// centre's covariance is that of the mean flow: the flow's spread over the number of DIS
// patches in the box (its independent estimates), with a floor.
//
// It abstains when less than half the box is inside the image (the mean would be the
// border's), and never drifts in the follower's sense: it has nothing to re-seed.

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include <otrack/core/box.hpp>
#include <otrack/tracking/box_experts.hpp>

namespace otrack {

struct FlowBoxOptions {
  int preset = cv::DISOpticalFlow::PRESET_FAST;
  double margin = 0.5;      // flow is worked out over the box grown by this share of its size on each side
  int min_margin_px = 16;
  double floor_px = 0.5;    // the centre's standard deviation is never claimed below this
  double inset = 0.2;       // the flow is averaged over the box less this share of its size on each side
};

class FlowBox {
 public:
  explicit FlowBox(FlowBoxOptions options = {}) : options_(options), dis_(cv::DISOpticalFlow::create(options.preset)) {}
  // Each copy its own DIS instance (it keeps buffers between calls).
  FlowBox(const FlowBox& o) : FlowBox(o.options_) {}
  FlowBox& operator=(const FlowBox& o) {
    if (this != &o) *this = FlowBox(o.options_);
    return *this;
  }
  FlowBox(FlowBox&&) noexcept = default;
  FlowBox& operator=(FlowBox&&) noexcept = default;

  void reseed(const BoxFrame&, const Box&) {}
  [[nodiscard]] bool drifting() const { return false; }

  std::optional<BoxAnswer> follow(const BoxFrame& f) {
    if (f.previous_grey.empty() || !f.last || f.previous_grey.size() != f.grey.size()) return std::nullopt;
    const Box& b = *f.last;
    const cv::Rect inside = box_pixels(b, f.grey.size());
    if (static_cast<double>(inside.area()) < 0.5 * b.area() || inside.width < 4 || inside.height < 4) return std::nullopt;
    const int mx = std::max(options_.min_margin_px, static_cast<int>(options_.margin * b.w));
    const int my = std::max(options_.min_margin_px, static_cast<int>(options_.margin * b.h));
    const cv::Rect region = cv::Rect(inside.x - mx, inside.y - my, inside.width + 2 * mx, inside.height + 2 * my) &
                            cv::Rect(cv::Point(0, 0), f.grey.size());
    f.previous_grey(region).copyTo(previous_);  // DIS takes whole images only
    f.grey(region).copyTo(current_);
    // OpenCV 4.6's DIS keeps buffers of its first image size and fails on another: a new
    // instance when the region's size changes (the box took a detection's size).
    if (region.size() != last_size_) {
      dis_ = cv::DISOpticalFlow::create(options_.preset);
      last_size_ = region.size();
    }
    dis_->calc(previous_, current_, flow_);
    cv::Scalar mean, stddev;
    // The flow near the box's rim is smoothed toward the background's by DIS's variational
    // refinement (its mean over the whole box ran 1-3 px a frame short on the aruco scene):
    // only the box's inner part is averaged.
    const cv::Rect in_region = inside - region.tl();
    const int ix = static_cast<int>(options_.inset * in_region.width), iy = static_cast<int>(options_.inset * in_region.height);
    const cv::Rect core(in_region.x + ix, in_region.y + iy, std::max(1, in_region.width - 2 * ix), std::max(1, in_region.height - 2 * iy));
    cv::meanStdDev(flow_(core), mean, stddev);
    Box moved = b;
    moved.x += mean[0];
    moved.y += mean[1];
    const Eigen::Matrix2d spread = Eigen::Vector2d(stddev[0] * stddev[0], stddev[1] * stddev[1]).asDiagonal();
    constexpr double kPatchArea = 8.0 * 8.0;  // DIS's default patch
    return BoxAnswer{moved, mean_covariance(spread, core.area() / kPatchArea, options_.floor_px)};
  }

 private:
  FlowBoxOptions options_;
  cv::Ptr<cv::DISOpticalFlow> dis_;
  cv::Mat previous_, current_, flow_;
  cv::Size last_size_;
};

}  // namespace otrack
