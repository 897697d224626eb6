#pragma once
// The definitions behind otrack/filter/kalman.hpp: inline in the header-only library,
// compiled once into otrack::compiled otherwise (core/config.hpp).

#include <cmath>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <otrack/core/se3.hpp>
#include <otrack/filter/kalman.hpp>

namespace otrack {

OTRACK_INLINE ToolPose Kalman::process(const ToolPose& in) {
  if (!in.tracked()) {
    reset();
    return in;
  }
  const double dt = in.stamp.timestamp - last_time_;
  if (!initialized_ || dt <= 0.0 || dt > options_.max_gap_s) {
    start(in);
    return in;
  }
  propagate(dt);
  update(in);
  last_time_ = in.stamp.timestamp;
  ++updates_;
  if (!options_.smooth) return in;

  ToolPose out = in;
  out.T_camera_tool.linear() = R_;
  out.T_camera_tool.translation() = xt_.head<3>();
  out.tip_camera = out.T_camera_tool * (in.T_camera_tool.inverse() * in.tip_camera);
  out.covariance.setZero();
  out.covariance.topLeftCorner<3, 3>() = Pt_.topLeftCorner<3, 3>();
  out.covariance.bottomRightCorner<3, 3>() = Pr_.topLeftCorner<3, 3>();
  return out;
}

OTRACK_INLINE Eigen::Isometry3d Kalman::predict_pose(double t) const {
  const double dt = t - last_time_;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = xt_.head<3>() + xt_.tail<3>() * dt;
  T.linear() = so3_exp(w_ * dt) * R_;
  return T;
}

OTRACK_INLINE std::optional<PosePrediction> Kalman::predict(double t) const {
  if (!has_state_ || t < last_time_ || t - last_time_ > options_.max_gap_s) return std::nullopt;
  const double dt = t - last_time_;
  PosePrediction p;
  p.T_camera_tool = predict_pose(t);
  p.T_camera_tool_last.linear() = R_;
  p.T_camera_tool_last.translation() = xt_.head<3>();
  p.last_time = last_time_;
  p.has_velocity = updates_ >= 2;
  const Mat6 F = transition(dt);
  p.covariance.topLeftCorner<3, 3>() =
      (F * Pt_ * F.transpose() + process_noise(dt, options_.translation_accel_sigma)).topLeftCorner<3, 3>();
  p.covariance.bottomRightCorner<3, 3>() =
      (F * Pr_ * F.transpose() + process_noise(dt, options_.rotation_accel_sigma)).topLeftCorner<3, 3>();
  p.has_covariance = true;
  return p;
}

OTRACK_INLINE void Kalman::start(const ToolPose& in) {
  initialized_ = true;
  has_state_ = true;
  updates_ = 1;
  last_time_ = in.stamp.timestamp;
  xt_.head<3>() = in.T_camera_tool.translation();
  xt_.tail<3>().setZero();
  R_ = in.T_camera_tool.linear();
  w_.setZero();
  Pt_.setZero();
  Pr_.setZero();
  Pt_.topLeftCorner<3, 3>() = in.covariance.topLeftCorner<3, 3>();
  Pr_.topLeftCorner<3, 3>() = in.covariance.bottomRightCorner<3, 3>();
  // Unknown velocities: about a metre per second, a few radians per second.
  Pt_.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * 1e6;
  Pr_.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * 10.0;
}

OTRACK_INLINE Kalman::Mat6 Kalman::transition(double dt) {
  Mat6 F = Mat6::Identity();
  F.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * dt;
  return F;
}

OTRACK_INLINE Kalman::Mat6 Kalman::process_noise(double dt, double sigma) {
  const double q = sigma * sigma;
  Mat6 Q;
  Q.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * (q * dt * dt * dt / 3.0);
  Q.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * (q * dt * dt / 2.0);
  Q.bottomLeftCorner<3, 3>() = Q.topRightCorner<3, 3>();
  Q.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * (q * dt);
  return Q;
}

OTRACK_INLINE void Kalman::propagate(double dt) {
  const Mat6 F = transition(dt);
  xt_ = F * xt_;
  Pt_ = F * Pt_ * F.transpose() + process_noise(dt, options_.translation_accel_sigma);
  R_ = so3_exp(w_ * dt) * R_;
  Pr_ = F * Pr_ * F.transpose() + process_noise(dt, options_.rotation_accel_sigma);
}

OTRACK_INLINE void Kalman::correct(Vec6& x_err, Mat6& P, const Eigen::Vector3d& innovation,
                                   const Eigen::Matrix3d& Rm) {
  const Eigen::Matrix3d S = P.topLeftCorner<3, 3>() + Rm;
  const Eigen::Matrix<double, 6, 3> K = P.leftCols<3>() * S.inverse();
  x_err = K * innovation;
  P = (Mat6::Identity() - K * Eigen::Matrix<double, 3, 6>::Identity()) * P;
  P = 0.5 * (P + P.transpose());
}

OTRACK_INLINE void Kalman::update(const ToolPose& in) {
  Vec6 dx;
  correct(dx, Pt_, in.T_camera_tool.translation() - xt_.head<3>(), in.covariance.topLeftCorner<3, 3>());
  xt_ += dx;
  const Eigen::Vector3d dtheta = so3_log(in.T_camera_tool.linear() * R_.transpose());
  correct(dx, Pr_, dtheta, in.covariance.bottomRightCorner<3, 3>());
  R_ = so3_exp(dx.head<3>()) * R_;
  w_ += dx.tail<3>();
}

}  // namespace otrack
