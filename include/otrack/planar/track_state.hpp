#pragma once
// The last poses of a tool, as a Predictor (core/prediction.hpp): constant velocity from the
// last two tracked poses. PlanarPose keeps one, so that a planar-marker pipeline without a
// filter still has feedback for its search windows; with a Kalman after it, the pipeline
// hands the filter's prediction instead.

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/pose.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/se3.hpp>

namespace otrack {

class TrackState {
 public:
  double max_age_s = 0.25;  // a prediction older than this is no prediction

  // Called with each pose returned; a lost pose keeps the last one (so a brief loss still
  // has a prediction), but never extends it.
  void update(const ToolPose& pose) {
    if (!pose.tracked()) return;
    const double dt = pose.stamp.timestamp - time_;
    if (valid_ && dt > 0.0 && dt <= max_age_s) {
      velocity_ = (pose.T_camera_tool.translation() - T_.translation()) / dt;
      angular_ = so3_log(pose.T_camera_tool.linear() * T_.linear().transpose()) / dt;
      has_velocity_ = true;
    } else {
      velocity_.setZero();
      angular_.setZero();
      has_velocity_ = false;
    }
    T_ = pose.T_camera_tool;
    time_ = pose.stamp.timestamp;
    valid_ = true;
  }
  void reset() { valid_ = has_velocity_ = false; }

  // The pose expected at time t, or none when the tool has not been tracked recently.
  [[nodiscard]] std::optional<PosePrediction> predict(double t) const {
    if (!valid_ || t - time_ > max_age_s || t < time_) return std::nullopt;
    const double dt = t - time_;
    PosePrediction p;
    p.T_camera_tool = T_;
    p.T_camera_tool.translation() += velocity_ * dt;
    p.T_camera_tool.linear() = so3_exp(angular_ * dt) * T_.linear();
    p.T_camera_tool_last = T_;
    p.last_time = time_;
    p.has_velocity = has_velocity_;
    return p;
  }

 private:
  bool valid_ = false;
  bool has_velocity_ = false;
  double time_ = 0.0;
  Eigen::Isometry3d T_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();  // mm/s
  Eigen::Vector3d angular_ = Eigen::Vector3d::Zero();   // rad/s, camera frame
};
static_assert(Predictor<TrackState>);

}  // namespace otrack
