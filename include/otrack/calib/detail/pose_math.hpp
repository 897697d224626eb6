#pragma once
// Small rotation helpers shared by the calibrations: conversions between OpenCV's
// (rvec, tvec) and Eigen poses, the exponential map, and a mean of rotations.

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

#include <otrack/pose/rigid_fit.hpp>

namespace otrack::detail::calib {

// Angle of R_a^T R_b in radians: how far apart two rotations are.
inline double rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double c = std::clamp(((R_a.transpose() * R_b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

// The nearest rotation to a 3x3 matrix (in the Frobenius sense).
inline Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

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
