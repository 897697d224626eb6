#pragma once
// A simulated IMU on a scene's tool: what a gyro and an accelerometer fixed to it would read
// while it follows the scene's motion (SceneConfig::imu), and the exact pose at any instant
// for scoring poses between camera frames.
//
// The motion is analytic (synth/trajectory.hpp), so the true angular rate and acceleration
// come from central differences of the pose itself; the sensor adds a bias that walks and
// white noise, as the SceneImu figures say. Readings are in the IMU's axes (the tool's
// T_tool_imu), the accelerometer's including gravity (formats.md, "IMU samples").

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/se3.hpp>
#include <otrack/sources/imu_csv.hpp>
#include <otrack/synth/detail/random.hpp>
#include <otrack/synth/scene.hpp>

namespace otrack {

// T_camera_tool of tool `tool` in camera 0 at any time t (not only at frames).
inline Eigen::Isometry3d scene_pose_at(const SceneConfig& scene, const Trajectory& trajectory, double t) {
  return scene.rig.at(0).T_camera_rig() * trajectory.T_ref_tool(t);
}

// Gravity in camera 0's frame, m/s^2.
inline Eigen::Vector3d scene_gravity_camera(const SceneConfig& scene) {
  return scene.rig.at(0).T_camera_rig().linear() * scene.imu.gravity_rig;
}

// The readings of the scene's IMU (tool 0) from time 0 to the last frame's, at imu.rate_hz.
// Deterministic: the scene's seed names the noise. Throws std::invalid_argument when the
// scene has no IMU.
inline std::vector<ImuSample> simulate_imu(const SceneConfig& scene) {
  const SceneImu& imu = scene.imu;
  if (!(imu.rate_hz > 0.0)) throw std::invalid_argument("otrack::simulate_imu: the scene has no IMU (imu.rate_hz is 0)");
  if (scene.tools.empty()) throw std::invalid_argument("otrack::simulate_imu: the scene has no tool");
  const Trajectory trajectory = scene.trajectory(0);
  const Eigen::Isometry3d T_tool_imu = scene.tools[0].T_tool_imu;
  const Eigen::Vector3d g_camera = scene_gravity_camera(scene) * 1000.0;  // mm/s^2
  const auto T_camera_imu = [&](double t) { return scene_pose_at(scene, trajectory, t) * T_tool_imu; };

  const double dt = 1.0 / imu.rate_hz;
  const double end = scene.timestamp(scene.frame_count > 0 ? scene.frame_count - 1 : 0);
  const auto count = static_cast<std::size_t>(std::floor(end * imu.rate_hz + 1e-9)) + 1;
  detail::Rng rng(detail::mix_seed(scene.seed, 0x1A2B3C4Dull));
  const double gyro_sigma = imu.gyro_noise_density * std::sqrt(imu.rate_hz);
  const double accel_sigma = imu.accel_noise_density * std::sqrt(imu.rate_hz);
  const double gyro_walk = imu.gyro_bias_walk * std::sqrt(dt);
  const double accel_walk = imu.accel_bias_walk * std::sqrt(dt);
  const auto noise = [&](double sigma) {
    Eigen::Vector3d n;  // drawn in x, y, z order (a constructor's arguments have none)
    for (int i = 0; i < 3; ++i) n[i] = sigma * rng.normal();
    return n;
  };
  Eigen::Vector3d gyro_bias = imu.gyro_bias, accel_bias = imu.accel_bias;

  // Steps small enough that the difference error stays far below the sensor noise, large
  // enough that rounding does too (positions ~1e2 mm, doubles ~1e-16).
  constexpr double h = 1e-3;
  std::vector<ImuSample> samples;
  samples.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) * dt;
    const Eigen::Isometry3d before = T_camera_imu(t - h), now = T_camera_imu(t), after = T_camera_imu(t + h);
    const Eigen::Vector3d rate = so3_log(before.linear().transpose() * after.linear()) / (2.0 * h);  // IMU axes
    const Eigen::Vector3d accel_camera =
        (after.translation() - 2.0 * now.translation() + before.translation()) / (h * h);  // mm/s^2
    const Eigen::Vector3d specific_force = now.linear().transpose() * (accel_camera - g_camera) / 1000.0;  // m/s^2
    ImuSample s;
    s.timestamp = t;
    s.gyro = rate + gyro_bias + noise(gyro_sigma);
    s.accel = specific_force + accel_bias + noise(accel_sigma);
    samples.push_back(s);
    gyro_bias += noise(gyro_walk);
    accel_bias += noise(accel_walk);
  }
  return samples;
}

// The fastest the tool origin moves in camera 0 over the scene, mm/s (sampled at 1 ms).
inline double scene_peak_speed(const SceneConfig& scene) {
  const Trajectory trajectory = scene.trajectory(0);
  const double end = scene.timestamp(scene.frame_count > 0 ? scene.frame_count - 1 : 0);
  double peak = 0.0;
  for (double t = 0.0; t + 1e-3 <= end; t += 1e-3)
    peak = std::max(peak, (scene_pose_at(scene, trajectory, t + 1e-3).translation() -
                           scene_pose_at(scene, trajectory, t).translation()).norm() / 1e-3);
  return peak;
}

}  // namespace otrack
