#pragma once
// How far an estimated pose is from the true one: the three errors every accuracy metric
// reports. No alignment: both poses are T_camera_tool in the same camera frame, so the
// errors are what a user of the pose would suffer (evo's APE without --align).

#include <cmath>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/se3.hpp>

namespace otrack {

// |t_est - t_true|, mm: where the tool origin was put.
inline double translation_error_mm(const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_true) {
  return (T_est.translation() - T_true.translation()).norm();
}

// The angle of R_est^T R_true, degrees (core/se3.hpp's rotation_angle: precise near zero,
// where good trackers live).
inline double rotation_error_deg(const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_true) {
  return rotation_angle(T_est.linear(), T_true.linear()) * 180.0 / std::numbers::pi;
}

// |p_est - p_true|, mm (e.g. the tool tip in camera frame: what a surgeon points with).
inline double point_error_mm(const Eigen::Vector3d& p_est, const Eigen::Vector3d& p_true) {
  return (p_est - p_true).norm();
}

struct PoseError {
  double translation_mm = 0.0;
  double rotation_deg = 0.0;
  double tip_mm = 0.0;
};

// All three, with the tip given in the tool frame (mapped by each pose).
inline PoseError pose_error(const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_true,
                            const Eigen::Vector3d& tip_tool) {
  return {translation_error_mm(T_est, T_true), rotation_error_deg(T_est, T_true),
          point_error_mm(T_est * tip_tool, T_true * tip_tool)};
}

}  // namespace otrack
