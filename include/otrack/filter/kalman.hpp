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
#include <string_view>
#include <tuple>

#include <otrack/core/concepts.hpp>
#include <otrack/core/config.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/se3.hpp>

namespace otrack {

struct KalmanOptions {
  double translation_accel_sigma = 500.0;  // mm/s^2, white-noise acceleration (a hand-held tool)
  double rotation_accel_sigma = 5.0;       // rad/s^2
  double max_gap_s = 0.25;                 // a longer gap between poses restarts the filter
  // false: the filter still follows the tool (its prediction places the search windows) but
  // passes each measured pose on unchanged, for a later filter that wants them raw (an IMU
  // filter, filter/imu_fusion.hpp: smoothed poses are not independent measurements).
  bool smooth = true;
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

  // Parameters by name (core/parameters.hpp): filter.max_gap_s, ...
  static constexpr std::string_view stage_name = "filter";
  static constexpr auto parameters() {
    using K = Kalman;
    return std::tuple{
        param<K>("translation_accel_sigma", [](K& k) -> double& { return k.options_.translation_accel_sigma; },
                 {1e-3, 1e7}, "white-noise acceleration of the tool (mm/s^2)"),
        param<K>("rotation_accel_sigma", [](K& k) -> double& { return k.options_.rotation_accel_sigma; },
                 {1e-6, 1e5}, "white-noise angular acceleration of the tool (rad/s^2)"),
        param<K>("max_gap_s", [](K& k) -> double& { return k.options_.max_gap_s; }, {0.0, 60.0},
                 "a longer gap between poses restarts the filter (s)"),
        param<K>("smooth", [](K& k) -> bool& { return k.options_.smooth; }, {0, 1},
                 "false: pass measured poses on unchanged (the filter still predicts the search windows)")};
  }
  void reset() { initialized_ = false; }

  ToolPose process(const ToolPose& in);

  // The pose expected at time t (for search windows): constant velocity from the last update.
  [[nodiscard]] Eigen::Isometry3d predict_pose(double t) const;
  // Feedback: the pose expected at time t, with its covariance, from the last tracked pose
  // if that is at most max_gap_s old.
  [[nodiscard]] std::optional<PosePrediction> predict(double t) const;
  [[nodiscard]] Eigen::Vector3d velocity() const { return xt_.tail<3>(); }  // mm/s
  [[nodiscard]] Eigen::Vector3d angular_velocity() const { return w_; }     // rad/s
  [[nodiscard]] const Mat6& translation_covariance() const { return Pt_; }  // (p, v)
  [[nodiscard]] const Mat6& rotation_covariance() const { return Pr_; }     // (theta, w)

 private:
  void start(const ToolPose& in);

  static Mat6 transition(double dt);
  static Mat6 process_noise(double dt, double sigma);

  void propagate(double dt);

  // Both halves observe the first three states: H = [I 0].
  static void correct(Vec6& x_err, Mat6& P, const Eigen::Vector3d& innovation, const Eigen::Matrix3d& Rm);

  void update(const ToolPose& in);

  KalmanOptions options_{};
  bool initialized_ = false;
  bool has_state_ = false;  // a tracked pose was seen (the state survives a reset, for predict())
  int updates_ = 0;         // poses since the last start
  double last_time_ = 0.0;
  Vec6 xt_ = Vec6::Zero();  // p (mm), v (mm/s)
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d w_ = Eigen::Vector3d::Zero();  // rad/s, camera frame
  Mat6 Pt_ = Mat6::Identity();
  Mat6 Pr_ = Mat6::Identity();
};
static_assert(PoseFilter<Kalman>);
static_assert(Predictor<Kalman>);
static_assert(!std::is_polymorphic_v<Kalman>);

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/filter/detail/kalman_impl.hpp>
#endif
