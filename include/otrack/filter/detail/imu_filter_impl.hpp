#pragma once
// The definitions behind otrack/filter/imu_filter.hpp: inline in the header-only library,
// compiled once into otrack::compiled otherwise (core/config.hpp). Fixed-size 18x18 Eigen
// products are slow to compile: once is enough.

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <otrack/core/se3.hpp>
#include <otrack/filter/imu_filter.hpp>

namespace otrack {

OTRACK_INLINE ToolPose ImuFilter::add_imu(const ImuSample& sample) {
  if (!history_.empty() && sample.timestamp <= history_.back().sample.timestamp) return output(now_, sample.timestamp);
  step(now_, sample);
  history_.push_back({now_, sample});
  while (history_.size() > 2 && history_.back().sample.timestamp - history_[1].sample.timestamp > options_.history_s)
    history_.pop_front();
  return output(now_, sample.timestamp);
}

OTRACK_INLINE ToolPose ImuFilter::add_pose(const ToolPose& camera) {
  const double t = camera.stamp.timestamp;
  if (!camera.tracked()) {
    last_reason_ = camera.lost_reason;
    if (now_.initialized && t >= now_.t && t - now_.last_camera <= options_.max_coast_s) {
      State s = now_;
      propagate(s, t);
      ToolPose out = output(s, t);
      out.stamp = camera.stamp;
      return out;
    }
    return camera;
  }
  // No IMU sample yet, or none for a while (the sensor stopped): the camera's pose as it is.
  if (!now_.has_reading || t - now_.sample_t > options_.max_coast_s) return camera;
  // Where in the history the pose belongs: the last state at or before its time.
  std::size_t from = history_.size();
  if (t < now_.t) {
    while (from > 0 && history_[from - 1].state.t > t) --from;
    if (from == 0) return camera;  // older than the history: too late to count
    now_ = history_[from - 1].state;
  }
  propagate(now_, t);
  if (!now_.initialized || t - now_.last_camera > options_.max_coast_s)
    start(now_, camera);
  else
    correct(now_, camera);
  ToolPose out = output(now_, t);
  out.stamp = camera.stamp;
  // Replay what came after it, on the corrected state.
  for (std::size_t i = from; i < history_.size(); ++i) {
    step(now_, history_[i].sample);
    history_[i].state = now_;
  }
  return out;
}

OTRACK_INLINE void ImuFilter::step(State& s, const ImuSample& sample) const {
  // After a silence (a sensor restarted, a gap in a file) the motion in between is unknown:
  // the pose starts again from the next camera pose (the biases and gravity are kept).
  if (s.has_reading && sample.timestamp - s.sample_t > options_.max_coast_s) s.initialized = false;
  if (s.has_reading) propagate(s, sample.timestamp, sample.gyro, sample.accel * 1000.0);
  s.t = sample.timestamp;
  s.sample_t = sample.timestamp;
  s.w_m = sample.gyro;
  s.a_m = sample.accel * 1000.0;
  s.has_reading = true;
}

OTRACK_INLINE void ImuFilter::propagate(State& s, double t, const Eigen::Vector3d& w1, const Eigen::Vector3d& a1) const {
  const double dt = t - s.t;
  if (!(dt > 0.0)) return;
  s.t = t;
  if (!s.initialized) return;
  const Eigen::Vector3d w = 0.5 * (s.w_m + w1) - s.bg;
  const Eigen::Vector3d f0 = s.a_m - s.ba, f1 = a1 - s.ba;
  const Eigen::Matrix3d R0 = s.R;
  const Eigen::Matrix3d R1 = R0 * so3_exp(w * dt);
  const Eigen::Vector3d acc0 = R0 * f0 + s.g, acc1 = R1 * f1 + s.g;
  s.p += s.v * dt + (acc0 / 3.0 + acc1 / 6.0) * dt * dt;
  s.v += 0.5 * (acc0 + acc1) * dt;
  s.R = R1;

  // The error's first-order dynamics over the step, at the mean specific force.
  const Eigen::Vector3d Ra = 0.5 * (R0 * f0 + R1 * f1);
  const Eigen::Matrix3d Rm = 0.5 * (R0 + R1);
  MatN F = MatN::Identity();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Sa = skew(Ra);
  F.block<3, 3>(0, 3) = I * dt;
  F.block<3, 3>(0, 6) = -0.5 * Sa * dt * dt;
  F.block<3, 3>(0, 12) = -0.5 * Rm * dt * dt;
  F.block<3, 3>(0, 15) = 0.5 * I * dt * dt;
  F.block<3, 3>(3, 6) = -Sa * dt;
  F.block<3, 3>(3, 12) = -Rm * dt;
  F.block<3, 3>(3, 15) = I * dt;
  F.block<3, 3>(6, 9) = -Rm * dt;
  const double sa = options_.accel_noise_density * 1000.0, sg = options_.gyro_noise_density;
  const double wa = options_.accel_bias_walk * 1000.0, wg = options_.gyro_bias_walk;
  s.P = F * s.P * F.transpose();
  s.P.block<3, 3>(3, 3).diagonal().array() += sa * sa * dt;
  s.P.block<3, 3>(0, 0).diagonal().array() += sa * sa * dt * dt * dt / 3.0;
  s.P.block<3, 3>(6, 6).diagonal().array() += sg * sg * dt;
  s.P.block<3, 3>(9, 9).diagonal().array() += wg * wg * dt;
  s.P.block<3, 3>(12, 12).diagonal().array() += wa * wa * dt;
}

OTRACK_INLINE void ImuFilter::camera_to_imu(const ToolPose& camera, Eigen::Isometry3d& T_camera_imu, Eigen::Matrix<double, 6, 6>& cov) const {
  T_camera_imu = camera.T_camera_tool * T_tool_imu_;
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Identity();
  J.block<3, 3>(0, 3) = -skew(camera.T_camera_tool.linear() * T_tool_imu_.translation());
  cov = J * camera.covariance * J.transpose();
}

OTRACK_INLINE void ImuFilter::start(State& s, const ToolPose& camera) const {
  Eigen::Isometry3d T;
  Eigen::Matrix<double, 6, 6> cov;
  camera_to_imu(camera, T, cov);
  const bool first = !s.initialized && s.g.isZero();
  s.p = T.translation();
  s.R = T.linear();
  s.v.setZero();
  MatN P = MatN::Zero();
  P.block<3, 3>(0, 0) = cov.block<3, 3>(0, 0);
  P.block<3, 3>(0, 6) = cov.block<3, 3>(0, 3);
  P.block<3, 3>(6, 0) = cov.block<3, 3>(3, 0);
  P.block<3, 3>(6, 6) = cov.block<3, 3>(3, 3);
  P.block<3, 3>(3, 3).diagonal().setConstant(options_.velocity_sigma * options_.velocity_sigma);
  if (first) {
    // Gravity from the reading as if the tool were still: -R a_m, at gravity's length.
    const Eigen::Vector3d up = s.R * s.a_m;
    s.g = up.norm() > 1e-9 ? Eigen::Vector3d(-up.normalized() * options_.gravity * 1000.0) : Eigen::Vector3d::Zero();
    const double bg = options_.gyro_bias_sigma, ba = options_.accel_bias_sigma * 1000.0;
    const double gs = options_.gravity_sigma * 1000.0;
    P.block<3, 3>(9, 9).diagonal().setConstant(bg * bg);
    P.block<3, 3>(12, 12).diagonal().setConstant(ba * ba);
    P.block<3, 3>(15, 15).diagonal().setConstant(gs * gs);
  } else {
    // The sensor's biases and gravity are what they were.
    P.block<9, 9>(9, 9) = s.P.block<9, 9>(9, 9);
  }
  s.P = P;
  s.initialized = true;
  s.last_camera = camera.stamp.timestamp;
  s.markers = camera.markers_used;
  s.rms_px = camera.rms_reprojection_px;
}

OTRACK_INLINE void ImuFilter::correct(State& s, const ToolPose& camera) const {
  Eigen::Isometry3d T;
  Eigen::Matrix<double, 6, 6> Rm;
  camera_to_imu(camera, T, Rm);
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = T.translation() - s.p;
  r.tail<3>() = so3_log(T.linear() * s.R.transpose());
  // H picks p (0..2) and theta (6..8).
  Eigen::Matrix<double, 6, N> PHt_T;  // (P H^T)^T = H P
  PHt_T.topRows<3>() = s.P.middleRows<3>(0);
  PHt_T.bottomRows<3>() = s.P.middleRows<3>(6);
  Eigen::Matrix<double, 6, 6> S;
  S.leftCols<3>() = PHt_T.middleCols<3>(0);
  S.rightCols<3>() = PHt_T.middleCols<3>(6);
  S += Rm;
  const Eigen::Matrix<double, N, 6> K = PHt_T.transpose() * S.inverse();
  const Eigen::Matrix<double, N, 1> dx = K * r;
  s.p += dx.segment<3>(0);
  s.v += dx.segment<3>(3);
  s.R = nearest_rotation(so3_exp(dx.segment<3>(6)) * s.R);
  s.bg += dx.segment<3>(9);
  s.ba += dx.segment<3>(12);
  s.g += dx.segment<3>(15);
  // Joseph form: stays symmetric and positive whatever the rounding.
  MatN IKH = MatN::Identity();
  IKH.middleCols<3>(0) -= K.leftCols<3>();
  IKH.middleCols<3>(6) -= K.rightCols<3>();
  s.P = IKH * s.P * IKH.transpose() + K * Rm * K.transpose();
  s.last_camera = camera.stamp.timestamp;
  s.markers = camera.markers_used;
  s.rms_px = camera.rms_reprojection_px;
}

OTRACK_INLINE ToolPose ImuFilter::output(const State& s, double t) const {
  Stamp stamp;
  stamp.timestamp = t;
  if (!s.initialized) return ToolPose::lost(stamp, LostReason::no_markers);
  if (t - s.last_camera > options_.max_coast_s) return ToolPose::lost(stamp, last_reason_);
  // Right after the first camera pose the speed is unknown: no pose until a second one.
  const double sigma2 = options_.max_position_sigma_mm * options_.max_position_sigma_mm;
  if (s.P.block<3, 3>(0, 0).diagonal().maxCoeff() > sigma2) return ToolPose::lost(stamp, LostReason::uncertain);
  Eigen::Isometry3d T_camera_imu = Eigen::Isometry3d::Identity();
  T_camera_imu.linear() = s.R;
  T_camera_imu.translation() = s.p;
  const Eigen::Isometry3d T_camera_tool = T_camera_imu * T_imu_tool_;
  PoseCovariance cov;
  cov.block<3, 3>(0, 0) = s.P.block<3, 3>(0, 0);
  cov.block<3, 3>(0, 3) = s.P.block<3, 3>(0, 6);
  cov.block<3, 3>(3, 0) = s.P.block<3, 3>(6, 0);
  cov.block<3, 3>(3, 3) = s.P.block<3, 3>(6, 6);
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Identity();
  J.block<3, 3>(0, 3) = -skew(s.R * T_imu_tool_.translation());
  return ToolPose::tracked_pose(stamp, T_camera_tool, tip_tool_, s.markers, s.rms_px, J * cov * J.transpose());
}

}  // namespace otrack
