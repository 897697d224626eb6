#pragma once
// Rotations and rigid motions: the exponential and logarithm of SO(3), and otrack's one
// tangent order for a pose step. Every refinement (sphere pose, planar pose, rig
// calibration), every pose covariance and the Kalman filter's measurement use this order:
//
//   PoseIncrement d = (tx, ty, tz, rx, ry, rz)   translation in mm, then rotation vector
//
// applied as T' = apply_increment(d, T): the origin moves by t, and the frame turns about
// its own origin by the rotation vector r, given in the outer (camera) frame. Covariance
// blocks therefore read as position (top left) and orientation (bottom right).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/config.hpp>

namespace otrack {

using PoseIncrement = Eigen::Matrix<double, 6, 1>;

// The rotation vector w as a rotation matrix (Rodrigues).
OTRACK_INLINE Eigen::Matrix3d so3_exp(const Eigen::Vector3d& w);

// The rotation vector of R (angle in [0, pi]).
OTRACK_INLINE Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);

// The angle of R_a^T R_b in radians: how far apart two rotations are. Through quaternions,
// 2 atan2(|v|, |w|): acos of the trace loses all precision near zero.
OTRACK_INLINE double rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

// [v]x: skew(v) * u == v.cross(u).
OTRACK_INLINE Eigen::Matrix3d skew(const Eigen::Vector3d& v);

// The rotation nearest to a 3x3 matrix (Frobenius norm).
OTRACK_INLINE Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M);

// T moved by the increment d (see the order above).
OTRACK_INLINE Eigen::Isometry3d apply_increment(const PoseIncrement& d, const Eigen::Isometry3d& T);

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/core/detail/se3_impl.hpp>
#endif
