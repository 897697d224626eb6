#pragma once
// What a box tracker's experts see and say (tracking/box_tracker.hpp). Two kinds:
//
// - a BoxDetector finds the tool in the frame on its own and scores what it found (a marker
//   method, a learned detector): detect(frame) -> std::optional<BoxAnswer>;
// - a BoxFollower carries the last box to this frame from the previous one (KLT, dense
//   flow): follow(frame) -> std::optional<BoxAnswer>; reseed(frame, box) starts it afresh
//   on a box of this frame; drifting() says it has lost too much of what it followed.
//
// Either may abstain on a frame (an empty optional): it then drops out of the product.
// Each answer carries the covariance of its box centre as the expert itself knows it (the
// spread of KLT's votes, of the flow, a pose's covariance carried into the image);
// pote_answer() gives PoTE's eq. 4 instead, from the box's size alone.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <optional>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <otrack/core/box.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/fusion/product_of_experts.hpp>

namespace otrack {

// One frame as the experts see it: the frame, its grey image and the previous frame's
// (empty on the first frame of a track), the box the track had in the previous frame, and
// whether a detection must overlap that box to take part (false once the track has gone
// unconfirmed long enough: BoxTrackerOptions::regate_frames).
struct BoxFrame {
  const BgrFrame& frame;
  const cv::Mat& grey;
  const cv::Mat& previous_grey;
  const std::optional<Box>& last;
  bool gated = true;
};

struct BoxAnswer {
  Box box;
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();  // of the box centre, px^2
  double score = 1.0;  // a detector's confidence, compared with BoxTrackerOptions::min_score
};

// PoTE eq. 4: the box's centre as the mean, diag(w, h) / 6 as the covariance.
inline BoxAnswer pote_answer(const Box& b, double score = 1.0) { return {b, box_gaussian(b).covariance, score}; }

// The covariance of a mean of n samples of covariance `spread`, with a floor (px) below
// which the expert does not claim to know the centre (its systematic errors).
inline Eigen::Matrix2d mean_covariance(const Eigen::Matrix2d& spread, double n, double floor_px) {
  return spread / std::max(n, 1.0) + floor_px * floor_px * Eigen::Matrix2d::Identity();
}

// An answer with a box and covariance of finite numbers and a box of some size (an expert
// that returns NaN has failed, and must not poison the track).
inline bool finite_answer(const BoxAnswer& a) {
  return std::isfinite(a.box.x) && std::isfinite(a.box.y) && std::isfinite(a.box.w) && std::isfinite(a.box.h) &&
         a.box.w > 0.0 && a.box.h > 0.0 && a.covariance.allFinite() && !std::isnan(a.score);
}

template <class E>
concept BoxDetector = requires(E& e, const BoxFrame& f) {
  { e.detect(f) } -> std::same_as<std::optional<BoxAnswer>>;
};

template <class E>
concept BoxFollower = requires(E& e, const E& ce, const BoxFrame& f, const Box& b) {
  { e.follow(f) } -> std::same_as<std::optional<BoxAnswer>>;
  e.reseed(f, b);
  { ce.drifting() } -> std::convertible_to<bool>;
};

template <class E>
concept BoxExpert = BoxDetector<E> || BoxFollower<E>;

// The part of the image a box covers, as whole pixels; empty if none.
inline cv::Rect box_pixels(const Box& b, const cv::Size& image) {
  return cv::Rect(cv::Point(static_cast<int>(std::floor(b.x)), static_cast<int>(std::floor(b.y))),
                  cv::Point(static_cast<int>(std::ceil(b.x + b.w)), static_cast<int>(std::ceil(b.y + b.h)))) &
         cv::Rect(cv::Point(0, 0), image);
}

}  // namespace otrack
