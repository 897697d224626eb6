#pragma once
// The definitions behind otrack/core/se3.hpp: inline in the header-only library, compiled once
// into otrack::compiled otherwise (core/config.hpp).

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <otrack/core/se3.hpp>

namespace otrack {

// The rotation vector w as a rotation matrix (Rodrigues).
OTRACK_INLINE Eigen::Matrix3d so3_exp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// The rotation vector of R (angle in [0, pi]).
OTRACK_INLINE Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// The angle of R_a^T R_b in radians: how far apart two rotations are. Through quaternions,
// 2 atan2(|v|, |w|): acos of the trace loses all precision near zero.
OTRACK_INLINE double rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const Eigen::Quaterniond d = Eigen::Quaterniond(R_a).conjugate() * Eigen::Quaterniond(R_b);
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

// [v]x: skew(v) * u == v.cross(u).
OTRACK_INLINE Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

// The rotation nearest to a 3x3 matrix (Frobenius norm).
OTRACK_INLINE Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

// T moved by the increment d (see the order above).
OTRACK_INLINE Eigen::Isometry3d apply_increment(const PoseIncrement& d, const Eigen::Isometry3d& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = so3_exp(d.tail<3>()) * T.linear();
  out.translation() = T.translation() + d.head<3>();
  return out;
}

}  // namespace otrack
