#pragma once
// Rigid alignment of two point sets (Kabsch), fixed-size, for a pose's starting value.

#include <cmath>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace otrack::detail {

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
