#pragma once
// Camera poses and an inertial sensor fused: an error-state Kalman filter that predicts the
// tool's pose at every IMU sample and corrects it at every camera pose, so that poses come
// out at the IMU's rate (100-1000 Hz) while the camera gives 30.
//
// State, in the camera frame (the camera is the world: it does not move): the IMU's
// position p and velocity v, its orientation R = R_camera_imu, the gyro and accelerometer
// biases, and gravity g as a full vector (its direction follows from how the camera is
// mounted, which nobody tells us; its length is known and starts it). The error of R is a
// small rotation on the left, in camera axes, as everywhere in otrack (core/se3.hpp).
//
//   gyro  w_m = w + b_g + noise          accel a_m = R^T (a - g) + b_a + noise
//   R' = R Exp((w_m - b_g) dt)           v' = v + (R (a_m - b_a) + g) dt
//
// Between two samples the readings change linearly (trapezoidal integration); past the last
// one (a camera pose between samples) the last reading holds. A camera pose that arrives late
// (a frame's processing takes longer than an IMU period, as it does when both run live on
// their own threads, core/component.hpp) is applied at its own time: the filter goes back
// to the state it had then and replays the samples since, for up to history_s.
//
// Honest output: before the first camera pose, and once the camera has been silent for
// longer than max_coast_s, a pose is lost (with the camera's last reason), not dead
// reckoned into the blue; so is one less certain than max_position_sigma_mm (between the
// first two camera poses, when the speed is not known yet). The biases and gravity survive a loss: they belong to the sensor.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <otrack/core/config.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/sources/imu_csv.hpp>

namespace otrack {

namespace detail {

// The filter's history, oldest first: a ring that grows only until it holds history_s of
// samples, so that a sample in steady state allocates nothing (a std::deque of these
// 2.8 KB entries would allocate one node per sample).
template <class T>
class HistoryRing {
 public:
  [[nodiscard]] bool empty() const { return count_ == 0; }
  [[nodiscard]] std::size_t size() const { return count_; }
  T& operator[](std::size_t i) { return slots_[(head_ + i) % slots_.size()]; }
  const T& operator[](std::size_t i) const { return slots_[(head_ + i) % slots_.size()]; }
  T& back() { return (*this)[count_ - 1]; }
  void pop_front() {
    head_ = (head_ + 1) % slots_.size();
    --count_;
  }
  void push_back(T value) {
    if (count_ == slots_.size()) {  // full: twice the room, oldest first again
      std::vector<T> grown;
      grown.reserve(slots_.empty() ? 64 : 2 * slots_.size());
      for (std::size_t i = 0; i < count_; ++i) grown.push_back(std::move((*this)[i]));
      grown.resize(grown.capacity());
      slots_ = std::move(grown);
      head_ = 0;
    }
    (*this)[count_++] = std::move(value);
  }

 private:
  std::vector<T> slots_;
  std::size_t head_ = 0, count_ = 0;
};

}  // namespace detail

struct ImuFilterOptions {
  double gyro_noise_density = 2.0e-4;   // rad/s/sqrt(Hz): the data sheet's rate noise density
  double accel_noise_density = 2.0e-3;  // m/s^2/sqrt(Hz)
  double gyro_bias_walk = 2.0e-5;       // rad/s^2/sqrt(Hz)
  double accel_bias_walk = 2.0e-4;      // m/s^3/sqrt(Hz)
  double gyro_bias_sigma = 0.02;        // rad/s: how far the gyro bias may be from zero at start
  double accel_bias_sigma = 0.2;        // m/s^2
  double gravity_sigma = 1.5;           // m/s^2 per axis: the first guess at gravity's direction
  double velocity_sigma = 1000.0;       // mm/s: the tool's speed when first seen
  double gravity = 9.80665;             // m/s^2: local gravity's magnitude
  double max_coast_s = 0.1;             // IMU alone for at most this long after a camera pose
  double max_position_sigma_mm = 1.0;   // a less certain position is no pose (lost: uncertain)
  double history_s = 0.5;               // how late a camera pose may arrive and still count
};

class ImuFilter {
 public:
  static constexpr int N = 18;  // p, v, theta, b_g, b_a, g
  using MatN = Eigen::Matrix<double, N, N>;

  ImuFilter() = default;
  // T_tool_imu: where the IMU sits on the tool (Tool::T_tool_imu); tip_tool: the tool's tip.
  explicit ImuFilter(ImuFilterOptions options, const Eigen::Isometry3d& T_tool_imu = Eigen::Isometry3d::Identity(),
                     const Eigen::Vector3d& tip_tool = Eigen::Vector3d::Zero())
      : options_(options), T_tool_imu_(T_tool_imu), T_imu_tool_(T_tool_imu.inverse()), tip_tool_(tip_tool) {}

  static constexpr std::string_view stage_name = "imu";
  static constexpr auto parameters() {
    using F = ImuFilter;
    return std::tuple{
        param<F>("gyro_noise_density", [](F& f) -> double& { return f.options_.gyro_noise_density; }, {1e-7, 1.0},
                 "gyro white noise (rad/s/sqrt(Hz))"),
        param<F>("accel_noise_density", [](F& f) -> double& { return f.options_.accel_noise_density; }, {1e-6, 10.0},
                 "accelerometer white noise (m/s^2/sqrt(Hz))"),
        param<F>("gyro_bias_walk", [](F& f) -> double& { return f.options_.gyro_bias_walk; }, {0.0, 1.0},
                 "gyro bias random walk (rad/s^2/sqrt(Hz))"),
        param<F>("accel_bias_walk", [](F& f) -> double& { return f.options_.accel_bias_walk; }, {0.0, 10.0},
                 "accelerometer bias random walk (m/s^3/sqrt(Hz))"),
        param<F>("max_coast_s", [](F& f) -> double& { return f.options_.max_coast_s; }, {0.0, 5.0},
                 "poses from the IMU alone for at most this long after the last camera pose (s)"),
        param<F>("max_position_sigma_mm", [](F& f) -> double& { return f.options_.max_position_sigma_mm; },
                 {1e-3, 1e4}, "a pose whose position is less certain than this is reported lost (mm, 1 sigma)")};
  }

  [[nodiscard]] const ImuFilterOptions& options() const { return options_; }
  ImuFilterOptions& options() { return options_; }

  // One IMU sample (in time order): the pose at its time, or lost (see above).
  ToolPose add_imu(const ImuSample& sample);

  // A camera pose: corrects the state at its time and returns the fused pose then. A lost
  // pose changes nothing and passes through (with the IMU's pose if it may still coast).
  ToolPose add_pose(const ToolPose& camera);

  // The pose at the filter's present time (its last sample or camera pose), as add_imu gives it.
  [[nodiscard]] ToolPose current() const { return output(now_, now_.t); }

  [[nodiscard]] bool initialized() const { return now_.initialized; }
  [[nodiscard]] double time() const { return now_.t; }
  // The last IMU sample's and the last camera pose's time (s; very negative: none yet).
  [[nodiscard]] double last_sample_time() const { return now_.sample_t; }
  [[nodiscard]] double last_camera_time() const { return now_.last_camera; }
  [[nodiscard]] Eigen::Vector3d gyro_bias() const { return now_.bg; }                // rad/s
  [[nodiscard]] Eigen::Vector3d accel_bias() const { return now_.ba / 1000.0; }      // m/s^2
  [[nodiscard]] Eigen::Vector3d gravity_camera() const { return now_.g / 1000.0; }   // m/s^2
  [[nodiscard]] Eigen::Vector3d velocity() const { return now_.v; }                  // mm/s, the IMU's
  [[nodiscard]] const MatN& covariance() const { return now_.P; }

 private:
  struct State {
    double t = 0.0;
    bool initialized = false;
    bool has_reading = false;
    double last_camera = -1e300;
    double sample_t = -1e300;  // the held reading's time
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d bg = Eigen::Vector3d::Zero(), ba = Eigen::Vector3d::Zero(), g = Eigen::Vector3d::Zero();
    Eigen::Vector3d w_m = Eigen::Vector3d::Zero(), a_m = Eigen::Vector3d::Zero();  // the held reading (mm/s^2)
    int markers = 0;
    double rms_px = 0.0;
    MatN P = MatN::Identity();
  };
  struct Entry {
    State state;  // after the sample
    ImuSample sample;
  };

  // To the sample's time, the readings taken as changing linearly from the held one to the
  // sample's (trapezoidal: a held reading would lag the motion by half a period, a bias far
  // above the sensor's noise at 0.5 m/s), then hold the sample's.
  void step(State& s, const ImuSample& sample) const;

  // To time t on the held reading (a camera pose between two samples).
  void propagate(State& s, double t) const { propagate(s, t, s.w_m, s.a_m); }

  // To time t, the readings going from the held ones to (w1, a1) (mm/s^2).
  void propagate(State& s, double t, const Eigen::Vector3d& w1, const Eigen::Vector3d& a1) const;

  // The camera's pose of the tool as the IMU's pose, with its covariance carried over.
  void camera_to_imu(const ToolPose& camera, Eigen::Isometry3d& T_camera_imu, Eigen::Matrix<double, 6, 6>& cov) const;

  void start(State& s, const ToolPose& camera) const;

  void correct(State& s, const ToolPose& camera) const;

  [[nodiscard]] ToolPose output(const State& s, double t) const;

  ImuFilterOptions options_{};
  Eigen::Isometry3d T_tool_imu_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_imu_tool_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d tip_tool_ = Eigen::Vector3d::Zero();
  State now_;
  detail::HistoryRing<Entry> history_;
  LostReason last_reason_ = LostReason::no_markers;
};

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/filter/detail/imu_filter_impl.hpp>
#endif
