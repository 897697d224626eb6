#pragma once
// KLT as a box follower (PoTE III-A): corners found inside the box when it is seeded keep
// their place relative to the box (PoTE eq. 6); each corner tracked into the next frame by
// pyramidal Lucas-Kanade votes for the box's new place, and the votes are averaged with
// weights from the tracking residuals (eq. 7). The box keeps its size, as PoTE's does. The
// centre's covariance is that of the mean of the votes (their weighted spread over their
// number), with a floor for what their agreement cannot show.
//
// Two guards PoTE does not spell out: a corner counts only if tracking it back lands where
// it started (the forward-backward check), and votes far from the others' median (beyond
// 3 median absolute deviations) are left out, so that corners on the background behind
// the tool, which stay put, do not hold the box back.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <otrack/core/box.hpp>
#include <otrack/tracking/box_experts.hpp>

namespace otrack {

struct KltBoxOptions {
  int max_corners = 80;
  double corner_quality = 0.01;     // of the strongest corner's (goodFeaturesToTrack)
  double corner_distance_px = 4.0;  // minimum distance between corners
  int window_px = 21;               // Lucas-Kanade window side
  int pyramid_levels = 3;
  double max_forward_backward_px = 1.0;
  int min_corners = 6;              // fewer left: the follower abstains and is drifting
  double min_kept_share = 0.3;      // fewer than this share of the seeded corners left: drifting
  double floor_px = 0.5;            // the centre's standard deviation is never claimed below this
};

class KltBox {
 public:
  explicit KltBox(KltBoxOptions options = {}) : options_(options) {
    options_.min_corners = std::max(options_.min_corners, 1);  // a vote is needed to take a median
  }

  void reseed(const BoxFrame& f, const Box& box) {
    points_.clear();
    offsets_.clear();
    const cv::Rect r = box_pixels(box, f.grey.size());
    if (r.width < 4 || r.height < 4) {
      seeded_ = 0;
      return;
    }
    cv::goodFeaturesToTrack(f.grey(r), corners_, options_.max_corners, options_.corner_quality,
                            options_.corner_distance_px);
    for (cv::Point2f& p : corners_) p += cv::Point2f(static_cast<float>(r.x), static_cast<float>(r.y));
    points_.assign(corners_.begin(), corners_.end());
    relocate(box);
    seeded_ = points_.size();
  }

  std::optional<BoxAnswer> follow(const BoxFrame& f) {
    if (f.previous_grey.empty() || !f.last || points_.size() < static_cast<std::size_t>(options_.min_corners))
      return std::nullopt;
    const cv::Size win(options_.window_px, options_.window_px);
    cv::calcOpticalFlowPyrLK(f.previous_grey, f.grey, points_, next_, status_, error_, win, options_.pyramid_levels);
    cv::calcOpticalFlowPyrLK(f.grey, f.previous_grey, next_, back_, status_back_, error_back_, win,
                             options_.pyramid_levels);
    // Votes for the box centre, one per corner that tracked both ways.
    votes_.clear();
    weights_.clear();
    std::size_t kept = 0;
    for (std::size_t j = 0; j < points_.size(); ++j) {
      if (!status_[j] || !status_back_[j]) continue;
      if (std::hypot(back_[j].x - points_[j].x, back_[j].y - points_[j].y) > options_.max_forward_backward_px) continue;
      points_[kept] = next_[j];
      offsets_[kept] = offsets_[j];
      ++kept;
      votes_.emplace_back(next_[j].x - offsets_[j].x, next_[j].y - offsets_[j].y);
      weights_.push_back(1.0 / (1.0 + static_cast<double>(error_[j])));
    }
    points_.resize(kept);
    offsets_.resize(kept);
    if (kept < static_cast<std::size_t>(options_.min_corners)) return std::nullopt;
    Eigen::Matrix2d spread;
    double n = 0.0;
    const cv::Point2d centre = robust_weighted_mean(spread, n);
    Box b = *f.last;
    b.x = centre.x - 0.5 * b.w;
    b.y = centre.y - 0.5 * b.h;
    return BoxAnswer{b, mean_covariance(spread, n, options_.floor_px)};
  }

  // The box the track settled on this frame: the corners' offsets are taken relative to it.
  void relocate(const Box& box) {
    offsets_.resize(points_.size());
    for (std::size_t j = 0; j < points_.size(); ++j)
      offsets_[j] = cv::Point2d(points_[j].x - box.cx(), points_[j].y - box.cy());
  }

  [[nodiscard]] bool drifting() const {
    return points_.size() < static_cast<std::size_t>(options_.min_corners) ||
           static_cast<double>(points_.size()) < options_.min_kept_share * static_cast<double>(seeded_);
  }
  [[nodiscard]] std::size_t corners() const { return points_.size(); }

 private:
  // PoTE eq. 7 over the votes within 3 MADs of the median (per axis); `spread`: their
  // weighted covariance, `n`: how many they are (Kish's effective number).
  cv::Point2d robust_weighted_mean(Eigen::Matrix2d& spread, double& n) {
    const auto median_of = [this](auto coord) {
      scratch_.clear();
      for (const cv::Point2d& v : votes_) scratch_.push_back(coord(v));
      const auto mid = scratch_.begin() + static_cast<std::ptrdiff_t>(scratch_.size() / 2);
      std::nth_element(scratch_.begin(), mid, scratch_.end());
      return *mid;
    };
    const auto x = [](const cv::Point2d& v) { return v.x; };
    const auto y = [](const cv::Point2d& v) { return v.y; };
    const double mx = median_of(x), my = median_of(y);
    const double dx = median_of([&](const cv::Point2d& v) { return std::abs(v.x - mx); });
    const double dy = median_of([&](const cv::Point2d& v) { return std::abs(v.y - my); });
    const double lx = 3.0 * std::max(dx, 0.5), ly = 3.0 * std::max(dy, 0.5);
    const auto inlier = [&](std::size_t j) { return std::abs(votes_[j].x - mx) <= lx && std::abs(votes_[j].y - my) <= ly; };
    cv::Point2d sum(0.0, 0.0);
    double wsum = 0.0, w2sum = 0.0;
    for (std::size_t j = 0; j < votes_.size(); ++j) {
      if (!inlier(j)) continue;
      sum += weights_[j] * votes_[j];
      wsum += weights_[j];
      w2sum += weights_[j] * weights_[j];
    }
    if (!(wsum > 0.0)) {  // no vote within 3 MADs (NaN residuals): the median, and a wide spread
      spread = Eigen::Matrix2d::Identity() * (dx * dx + dy * dy + 1.0);
      n = 1.0;
      return {mx, my};
    }
    const cv::Point2d mean = sum / wsum;
    spread.setZero();
    for (std::size_t j = 0; j < votes_.size(); ++j) {
      if (!inlier(j)) continue;
      const Eigen::Vector2d d(votes_[j].x - mean.x, votes_[j].y - mean.y);
      spread += (weights_[j] / wsum) * d * d.transpose();
    }
    n = wsum * wsum / w2sum;
    return mean;
  }

  KltBoxOptions options_;
  std::vector<cv::Point2f> points_, corners_, next_, back_;
  std::vector<cv::Point2d> offsets_, votes_;
  std::vector<unsigned char> status_, status_back_;
  std::vector<float> error_, error_back_;
  std::vector<double> weights_, scratch_;
  std::size_t seeded_ = 0;
};

}  // namespace otrack
