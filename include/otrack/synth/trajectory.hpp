#pragma once
// A smooth, deterministic tool motion for synthetic scenes.
//
// Every coordinate is a sum of two sines of incommensurate frequencies, so the motion never
// repeats within a test, has bounded speed, and any instant can be evaluated on its own:
// the ground truth of frame i needs no replay of frames 0..i-1.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>

namespace otrack {

// [begin, end), seconds.
struct TimeSpan {
  double begin = 0.0;
  double end = 0.0;
};

// The part of the reference frame's view that the motion may use: tangents of the half
// opening angles (x right, y down), as for a camera looking along +z.
struct ViewCone {
  double half_tan_x = 0.0;
  double half_tan_y = 0.0;
};

// The largest axis-aligned cone that stays inside the image of `camera` (lens distortion
// included): the smallest undistorted |x| on the left/right edges, |y| on the top/bottom.
inline ViewCone view_cone(const CameraModel& camera) {
  const double w = camera.width(), h = camera.height();
  ViewCone v{1e9, 1e9};
  constexpr int kSteps = 16;
  for (int i = 0; i <= kSteps; ++i) {
    const double a = static_cast<double>(i) / kSteps;
    const Eigen::Vector2d left = camera.undistort({-0.5, -0.5 + a * h});
    const Eigen::Vector2d right = camera.undistort({w - 0.5, -0.5 + a * h});
    const Eigen::Vector2d top = camera.undistort({-0.5 + a * w, -0.5});
    const Eigen::Vector2d bottom = camera.undistort({-0.5 + a * w, h - 0.5});
    v.half_tan_x = std::min({v.half_tan_x, -left.x(), right.x()});
    v.half_tan_y = std::min({v.half_tan_y, -top.y(), bottom.y()});
  }
  v.half_tan_x = std::max(v.half_tan_x, 0.0);
  v.half_tan_y = std::max(v.half_tan_y, 0.0);
  return v;
}

struct TrajectoryConfig {
  double z_min = 250.0;  // working range along the reference z axis, mm
  double z_max = 450.0;
  ViewCone view{};         // zero: the scene takes it from its reference camera
  double view_fill = 0.7;  // share of the free lateral range that the motion sweeps
  double max_angle = 35.0 * std::numbers::pi / 180.0;  // about each axis, rad
  double time_scale = 1.0;                             // > 1 moves faster
  std::vector<TimeSpan> still;                         // the tool holds its pose (for jitter metrics)
  std::vector<TimeSpan> leave_view;                    // the tool is entirely out of view
  double leave_ramp = 0.5;  // seconds to slide out before / back in after a stretch
};

namespace detail {

// C1 ramp 0 -> 1 on [0, 1]: no velocity jump where it starts or ends.
constexpr double smoothstep(double x) {
  x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
  return x * x * (3.0 - 2.0 * x);
}

// 0.6 sin + 0.4 sin: stays in [-1, 1] and reaches close to both ends.
struct Wave {
  double f1, f2, p1, p2;  // Hz, rad
  [[nodiscard]] double operator()(double t) const {
    constexpr double k2pi = 2.0 * std::numbers::pi;
    return 0.6 * std::sin(k2pi * f1 * t + p1) + 0.4 * std::sin(k2pi * f2 * t + p2);
  }
};

}  // namespace detail

// T_ref_tool(t) for one tool: the tool's marker centre moves through the working range and
// the tool turns by up to max_angle about each axis, around a pose that faces the reference
// camera (tool +Z toward the camera: the spheres' raised side, the printed face of an
// ArUco marker, whose +Z leaves the printed face).
class Trajectory {
 public:
  // centre_tool: the point the motion steers (the markers' centre, tool frame);
  // radius: how far the markers reach from it (keeps them in view); tool_index shifts
  // the phases so that several tools do not move in lockstep.
  Trajectory(TrajectoryConfig config, const Eigen::Vector3d& centre_tool, double radius, int tool_index)
      : config_(std::move(config)), centre_tool_(centre_tool), radius_(radius), phase_(11.0 * tool_index) {}

  [[nodiscard]] const TrajectoryConfig& config() const { return config_; }
  [[nodiscard]] const Eigen::Vector3d& centre_tool() const { return centre_tool_; }
  [[nodiscard]] double radius() const { return radius_; }

  // The time the motion has advanced by at t: still spans are cut out, so the pose holds
  // exactly during them and carries on from there afterwards.
  [[nodiscard]] double motion_time(double t) const {
    double m = t;
    for (const TimeSpan& s : config_.still) {
      if (t >= s.end)
        m -= s.end - s.begin;
      else if (t > s.begin)
        m -= t - s.begin;
    }
    return m;
  }

  // 0: in view, 1: entirely out of view (a leave-view stretch), in between: sliding.
  [[nodiscard]] double leave_amount(double t) const {
    double a = 0.0;
    const double ramp = std::max(config_.leave_ramp, 1e-9);
    for (const TimeSpan& s : config_.leave_view) {
      if (t < s.begin)
        a = std::max(a, detail::smoothstep((t - (s.begin - ramp)) / ramp));
      else if (t < s.end)
        a = 1.0;
      else
        a = std::max(a, 1.0 - detail::smoothstep((t - s.end) / ramp));
    }
    return a;
  }

  [[nodiscard]] Eigen::Isometry3d T_ref_tool(double t) const {
    using detail::Wave;
    const double tau = config_.time_scale * motion_time(t) + phase_;
    const double z_mid = 0.5 * (config_.z_min + config_.z_max);
    const double z_half = 0.5 * (config_.z_max - config_.z_min);
    const double z = z_mid + z_half * Wave{0.08, 0.19, 4.0, 2.1}(tau);
    // Lateral range at this depth: what is left of the view once the markers' reach is
    // taken off, so the markers stay inside the image whatever the rotation.
    const double free_x = std::max(0.0, config_.view.half_tan_x - radius_ / z) * config_.view_fill;
    const double free_y = std::max(0.0, config_.view.half_tan_y - radius_ / z) * config_.view_fill;
    double x = z * free_x * Wave{0.07, 0.19, 1.1, 0.4}(tau);
    const double y = z * free_y * Wave{0.09, 0.23, 2.6, 1.7}(tau);
    // Leaving the view: slide right until the markers are a radius past the image edge.
    x += leave_amount(t) * 2.0 * (config_.view.half_tan_x * z + radius_);

    const double a = config_.max_angle;
    const double rx = a * Wave{0.11, 0.27, 0.9, 2.9}(tau);
    const double ry = a * Wave{0.08, 0.21, 2.2, 0.6}(tau);
    const double rz = a * Wave{0.06, 0.17, 1.6, 3.7}(tau);
    // Facing the camera: 180 deg about x turns tool +Z toward -Z of the reference frame.
    const Eigen::Matrix3d R_face =
        Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
            .toRotationMatrix() *
        R_face;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    // Turn about the marker centre, not the tool origin, so rotation does not swing the
    // markers out of view.
    T.translation() = Eigen::Vector3d(x, y, z) - R * centre_tool_;
    return T;
  }

 private:
  TrajectoryConfig config_;
  Eigen::Vector3d centre_tool_;
  double radius_;
  double phase_;
};

}  // namespace otrack
