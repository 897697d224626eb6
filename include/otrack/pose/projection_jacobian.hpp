#pragma once
// A point's pixel and its derivative with respect to a pose step, analytically, through
// the camera's whole lens model (CameraModel::distort's Jacobian): for least-squares pose
// problems with many points, where central differences would cost twelve projections per
// point and step.

#include <Eigen/Core>

#include <otrack/core/camera.hpp>
#include <otrack/core/se3.hpp>

namespace otrack {

// The pixel of p (camera frame) and d pixel / d(pose increment) for p = T * p_tool, in
// otrack's tangent order (core/se3.hpp): dp/dt = I, dp/dr = -[arm]x, arm = p - t (R p_tool).
inline Eigen::Vector2d project_with_jacobian(const CameraModel& camera, const Eigen::Vector3d& p, const Eigen::Vector3d& arm,
                                             Eigen::Matrix<double, 2, 6>& J) {
  const double iz = 1.0 / p.z();
  const Eigen::Vector2d xy(p.x() * iz, p.y() * iz);
  Eigen::Matrix2d Jd;
  const Eigen::Vector2d xd = camera.distort(xy, Jd);
  Eigen::Matrix2d Kp;
  Kp << camera.K()(0, 0), camera.K()(0, 1), 0.0, camera.K()(1, 1);
  Eigen::Matrix<double, 2, 3> Jn;
  Jn << iz, 0.0, -xy.x() * iz, 0.0, iz, -xy.y() * iz;
  const Eigen::Matrix<double, 2, 3> Jp = Kp * Jd * Jn;
  J.leftCols<3>() = Jp;
  J.rightCols<3>() = -Jp * skew(arm);
  return camera.to_pixel(xd);
}

}  // namespace otrack
