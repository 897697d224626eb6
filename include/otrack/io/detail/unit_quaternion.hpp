#pragma once
// The rotation of a pose as the quaternion that trajectory files write.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace otrack::detail {

// A unit quaternion with w >= 0: q and -q are one rotation, and one sign keeps files
// comparable line by line.
inline Eigen::Quaterniond unit_quaternion(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

}  // namespace otrack::detail
