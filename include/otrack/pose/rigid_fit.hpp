#pragma once
// Small fixed-size geometry for pose estimation: rigid alignment and SE(3) increments.

#include <cmath>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace otrack::detail {

// The rotation vector w as a rotation matrix (Rodrigues).
inline Eigen::Matrix3d so3_exp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

inline Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Applies an increment (tx, ty, tz, rx, ry, rz): the tool origin moves by t, and the tool
// turns about its own origin by the camera-frame rotation vector r. This is the tangent
// space of otrack's pose covariances, so their blocks read as position and orientation.
inline Eigen::Isometry3d apply_increment(const Eigen::Matrix<double, 6, 1>& d, const Eigen::Isometry3d& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = so3_exp(d.tail<3>()) * T.linear();
  out.translation() = T.translation() + d.head<3>();
  return out;
}

// The rigid transform that best maps points a_i onto b_i (least squares, Kabsch), for
// n <= MaxN points, without heap allocation.
template <int MaxN>
Eigen::Isometry3d fit_rigid(const Eigen::Vector3d* a, const Eigen::Vector3d* b, std::size_t n) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) { ca += a[i]; cb += b[i]; }
  ca /= static_cast<double>(n);
  cb /= static_cast<double>(n);
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) H += (a[i] - ca) * (b[i] - cb).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  T.translation() = cb - T.linear() * ca;
  return T;
}

}  // namespace otrack::detail
