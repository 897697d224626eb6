#pragma once
// Small helpers shared by the calibrations: conversions between OpenCV's (rvec, tvec) and
// Eigen poses, and a mean of rotations (the exponential map is core/se3.hpp's).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include <otrack/core/se3.hpp>

namespace otrack::detail::calib {

// Chordal L2 mean of rotations: the rotation nearest to their arithmetic mean. For
// rotations within a few degrees of each other it is the geodesic mean to first order.
inline Eigen::Matrix3d mean_rotation(const std::vector<Eigen::Matrix3d>& Rs) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& R : Rs) sum += R;
  return nearest_rotation(sum);
}

inline Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r, t;
  rvec.convertTo(r, CV_64F);
  tvec.convertTo(t, CV_64F);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(r.at<double>(0), r.at<double>(1), r.at<double>(2)));
  T.translation() = Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  return T;
}

inline void to_rvec_tvec(const Eigen::Isometry3d& T, cv::Mat& rvec, cv::Mat& tvec) {
  const Eigen::Vector3d w = so3_log(T.linear());
  rvec = (cv::Mat_<double>(3, 1) << w.x(), w.y(), w.z());
  tvec = (cv::Mat_<double>(3, 1) << T.translation().x(), T.translation().y(), T.translation().z());
}

// Three significant digits, for messages ("1.18", "0.207").
inline std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

}  // namespace otrack::detail::calib
