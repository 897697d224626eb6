#pragma once
// Constant-velocity Kalman filters on translation and on rotation, as MOTT has them.
//
// Translation: state (p, v), linear. Rotation: state (orientation, angular velocity),
// filtered multiplicatively: the error is a small rotation vector on the left of the
// predicted orientation, so there are no Euler-angle singularities. The measurement noise
// is the pose estimator's own covariance, so a pose that is less certain in depth is
// trusted less in depth. A lost pose passes through unchanged and resets the filter:
// a filter must not coast a tool that is no longer seen into an invented pose.
//
// It is a Predictor (core/prediction.hpp): earlier stages that search a window around the
// tool get its prediction for their frame through the pipeline. After a loss the last
// state still predicts, for up to max_gap_s, so a brief loss keeps its window; it never
// reports a pose from it.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <optional>

#include <otrack/core/concepts.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/se3.hpp>

namespace otrack {

struct KalmanOptions {
  double translation_accel_sigma = 500.0;   // mm/s^2, white-noise acceleration (a hand-held tool)
  double rotation_accel_sigma = 5.0;        // rad/s^2
  double max_gap_s = 0.25;                  // a longer gap between poses restarts the filter
};

class Kalman {
 public:
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;

  Kalman() = default;
  explicit Kalman(KalmanOptions options) : options_(options) {}

  [[nodiscard]] const KalmanOptions& options() const { return options_; }
  KalmanOptions& options() { return options_; }
  [[nodiscard]] bool initialized() const { return initialized_; }
  void reset() { initialized_ = false; }

  ToolPose process(const ToolPose& in) {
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

    ToolPose out = in;
    out.T_camera_tool.linear() = R_;
    out.T_camera_tool.translation() = xt_.head<3>();
    out.tip_camera = out.T_camera_tool * (in.T_camera_tool.inverse() * in.tip_camera);
    out.covariance.setZero();
    out.covariance.topLeftCorner<3, 3>() = Pt_.topLeftCorner<3, 3>();
    out.covariance.bottomRightCorner<3, 3>() = Pr_.topLeftCorner<3, 3>();
    return out;
  }

  // The pose expected at time t (for search windows): constant velocity from the last update.
  [[nodiscard]] Eigen::Isometry3d predict_pose(double t) const {
    const double dt = t - last_time_;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = xt_.head<3>() + xt_.tail<3>() * dt;
    T.linear() = so3_exp(w_ * dt) * R_;
    return T;
  }
  // Feedback: the pose expected at time t, with its covariance, from the last tracked pose
  // if that is at most max_gap_s old.
  [[nodiscard]] std::optional<PosePrediction> predict(double t) const {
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
  [[nodiscard]] Eigen::Vector3d velocity() const { return xt_.tail<3>(); }          // mm/s
  [[nodiscard]] Eigen::Vector3d angular_velocity() const { return w_; }             // rad/s
  [[nodiscard]] const Mat6& translation_covariance() const { return Pt_; }         // (p, v)
  [[nodiscard]] const Mat6& rotation_covariance() const { return Pr_; }            // (theta, w)

 private:
  void start(const ToolPose& in) {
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

  static Mat6 transition(double dt) {
    Mat6 F = Mat6::Identity();
    F.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * dt;
    return F;
  }
  static Mat6 process_noise(double dt, double sigma) {
    const double q = sigma * sigma;
    Mat6 Q;
    Q.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * (q * dt * dt * dt / 3.0);
    Q.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * (q * dt * dt / 2.0);
    Q.bottomLeftCorner<3, 3>() = Q.topRightCorner<3, 3>();
    Q.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * (q * dt);
    return Q;
  }

  void propagate(double dt) {
    const Mat6 F = transition(dt);
    xt_ = F * xt_;
    Pt_ = F * Pt_ * F.transpose() + process_noise(dt, options_.translation_accel_sigma);
    R_ = so3_exp(w_ * dt) * R_;
    Pr_ = F * Pr_ * F.transpose() + process_noise(dt, options_.rotation_accel_sigma);
  }

  // Both halves observe the first three states: H = [I 0].
  static void correct(Vec6& x_err, Mat6& P, const Eigen::Vector3d& innovation, const Eigen::Matrix3d& Rm) {
    const Eigen::Matrix3d S = P.topLeftCorner<3, 3>() + Rm;
    const Eigen::Matrix<double, 6, 3> K = P.leftCols<3>() * S.inverse();
    x_err = K * innovation;
    P = (Mat6::Identity() - K * Eigen::Matrix<double, 3, 6>::Identity()) * P;
    P = 0.5 * (P + P.transpose());
  }

  void update(const ToolPose& in) {
    Vec6 dx;
    correct(dx, Pt_, in.T_camera_tool.translation() - xt_.head<3>(), in.covariance.topLeftCorner<3, 3>());
    xt_ += dx;
    const Eigen::Vector3d dtheta = so3_log(in.T_camera_tool.linear() * R_.transpose());
    correct(dx, Pr_, dtheta, in.covariance.bottomRightCorner<3, 3>());
    R_ = so3_exp(dx.head<3>()) * R_;
    w_ += dx.tail<3>();
  }

  KalmanOptions options_{};
  bool initialized_ = false;
  bool has_state_ = false;  // a tracked pose was seen (the state survives a reset, for predict())
  int updates_ = 0;         // poses since the last start
  double last_time_ = 0.0;
  Vec6 xt_ = Vec6::Zero();                     // p (mm), v (mm/s)
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d w_ = Eigen::Vector3d::Zero();  // rad/s, camera frame
  Mat6 Pt_ = Mat6::Identity();
  Mat6 Pr_ = Mat6::Identity();
};
static_assert(PoseFilter<Kalman>);
static_assert(Predictor<Kalman>);
static_assert(!std::is_polymorphic_v<Kalman>);

}  // namespace otrack
