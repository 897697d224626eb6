#pragma once
// Where the tool is expected next: the feedback from pose (or filter) to extractor.
//
// The extractor runs before the pose stage, so it cannot see this frame's pose; it reads
// the prediction that the pose stage left behind after the previous frame. The link is a
// plain object the user owns and hands to both stages by pointer, so the data flow is
// written down where the pipeline is built, not hidden in the stages.

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/pose.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/pose/rigid_fit.hpp>

namespace otrack {

class TrackState {
 public:
  double max_age_s = 0.25;         // a prediction older than this is no prediction
  const Kalman* filter = nullptr;  // when set (and running), predictions come from it

  // Called by the pose stage with each pose it returns; a lost pose keeps the last one
  // (so a brief loss still has a prediction), but never extends it.
  void update(const ToolPose& pose) {
    if (!pose.tracked()) return;
    const double dt = pose.stamp.timestamp - time_;
    if (valid_ && dt > 0.0 && dt <= max_age_s) {
      velocity_ = (pose.T_camera_tool.translation() - T_.translation()) / dt;
      angular_ = detail::so3_log(pose.T_camera_tool.linear() * T_.linear().transpose()) / dt;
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
  [[nodiscard]] std::optional<Eigen::Isometry3d> predict(double t) const {
    if (!valid_ || t - time_ > max_age_s || t < time_) return std::nullopt;
    if (filter != nullptr && filter->initialized()) return filter->predict_pose(t);
    const double dt = t - time_;
    Eigen::Isometry3d T = T_;
    T.translation() += velocity_ * dt;
    T.linear() = detail::so3_exp(angular_ * dt) * T_.linear();
    return T;
  }
  // The last pose seen (valid only while predict() gives one).
  [[nodiscard]] const Eigen::Isometry3d& last() const { return T_; }
  [[nodiscard]] double last_time() const { return time_; }
  [[nodiscard]] bool has_velocity() const { return has_velocity_; }

 private:
  bool valid_ = false;
  bool has_velocity_ = false;
  double time_ = 0.0;
  Eigen::Isometry3d T_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();  // mm/s
  Eigen::Vector3d angular_ = Eigen::Vector3d::Zero();   // rad/s, camera frame
};

}  // namespace otrack
