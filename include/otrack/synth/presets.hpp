#pragma once
// Named synthetic scenes, small enough for tests and benchmarks, and the built-in tools.

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/synth/scene.hpp>

namespace otrack {

// The four-sphere pointer of formats.md.
inline Tool sphere_pointer_tool() {
  Tool t;
  t.name = "sphere_pointer";
  t.kind = MarkerKind::spheres;
  t.spheres.radius = 10.0;
  t.spheres.color.low = {20, 100, 100};
  t.spheres.color.high = {35, 255, 255};
  t.spheres.points = {{0.0, 0.0, 0.0}, {75.0, 0.0, 0.0}, {23.0, 104.0, 0.0}, {43.0, 42.0, 17.0}};
  t.tip = {0.0, -120.0, 0.0};
  return t;
}

// Four spheres of four colours on a square, the JHU tracker's kind of marker: the geometry
// alone cannot tell the square's four turns apart (nor where the tip is), the colours do.
inline Tool color_square_tool() {
  Tool t;
  t.name = "color_square";
  t.kind = MarkerKind::spheres;
  t.spheres.radius = 10.0;
  t.spheres.colors = {{{20, 100, 100}, {35, 255, 255}},     // yellow
                      {{50, 100, 100}, {75, 255, 255}},     // green
                      {{100, 100, 100}, {125, 255, 255}},   // blue
                      {{140, 100, 100}, {165, 255, 255}}};  // magenta
  t.spheres.color = t.spheres.colors.front();
  t.spheres.points = {{0.0, 0.0, 0.0}, {70.0, 0.0, 0.0}, {70.0, 70.0, 0.0}, {0.0, 70.0, 0.0}};
  t.tip = {35.0, -120.0, 0.0};
  return t;
}

// The ArUco pointer of formats.md: DICT_4X4_50 id 7, 50 mm.
inline Tool aruco_pointer_tool() {
  Tool t;
  t.name = "aruco_pointer";
  t.kind = MarkerKind::aruco;
  ArucoMarker m;
  m.dictionary = "DICT_4X4_50";
  m.id = 7;
  m.size = 50.0;
  t.aruco.push_back(m);
  t.tip = {0.0, -100.0, 0.0};
  return t;
}

namespace detail {

// A 1080p camera with a mild lens (a little barrel, a touch of decentring).
inline CameraModel preset_camera_1080p() {
  CameraModel cam(1920, 1080, 1400.0, 1400.0, 962.5, 538.0);
  const double d[5] = {-0.12, 0.09, 0.0004, -0.0003, -0.02};
  cam.set_distortion(d, 5);
  return cam;
}

inline CameraModel preset_camera_720p() {
  CameraModel cam(1280, 720, 800.0, 800.0, 641.0, 359.0);
  const double d[5] = {-0.09, 0.05, -0.0002, 0.0003, -0.01};
  cam.set_distortion(d, 5);
  return cam;
}

// Four cameras on a ring around the rig's z axis, each tilted toward a point on that axis
// at `distance`, so neighbours are ~30 deg apart and opposite ones ~40 deg. The rig frame
// is the ring's centre looking along +z (no camera sits there).
inline std::vector<CameraModel> ring_rig(const CameraModel& intrinsics, double tilt_deg, double distance) {
  std::vector<CameraModel> rig;
  const Eigen::Vector3d target(0.0, 0.0, distance);
  const double tilt = tilt_deg * std::numbers::pi / 180.0;
  for (int i = 0; i < 4; ++i) {
    const double az = (45.0 + 90.0 * i) * std::numbers::pi / 180.0;
    const Eigen::Vector3d z_c(-std::sin(tilt) * std::cos(az), -std::sin(tilt) * std::sin(az), std::cos(tilt));
    const Eigen::Vector3d position = target - distance * z_c;
    // Keep each camera's image "up" close to the rig's.
    const Eigen::Vector3d y_c =
        (Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(z_c) * z_c).normalized();
    const Eigen::Vector3d x_c = y_c.cross(z_c);
    Eigen::Isometry3d T_rig_camera = Eigen::Isometry3d::Identity();
    T_rig_camera.linear().col(0) = x_c;
    T_rig_camera.linear().col(1) = y_c;
    T_rig_camera.linear().col(2) = z_c;
    T_rig_camera.translation() = position;
    CameraModel cam = intrinsics;
    cam.set_T_camera_rig(T_rig_camera.inverse());
    rig.push_back(cam);
  }
  return rig;
}

inline SceneConfig spheres_scene() {
  SceneConfig s;
  s.rig = {preset_camera_1080p()};
  s.tools = {sphere_pointer_tool()};
  s.frame_count = 120;
  s.fps = 30.0;
  s.seed = 7;
  s.noise_sigma = 2.0;
  s.still = {{60, 75}};
  s.distractors = {3, 2, 2, true};
  s.motion.time_scale = 2.0;  // a short clip still sweeps much of the working range
  return s;
}

}  // namespace detail

inline std::vector<std::string_view> scene_preset_names() {
  return {"spheres", "aruco", "aruco_occluded", "occluded", "multi_camera", "jhu_rig", "jhu_colors", "imu"};
}

// A named scene: "spheres", "aruco", "aruco_occluded" (the ArUco pointer twice as fast,
// blurred, its marker partly hidden by a disc in frames 30-55 and a larger one in 95-120:
// ArUco decodes no partly hidden marker), "occluded", "multi_camera", "jhu_rig",
// "jhu_colors" or "imu" (the sphere pointer moving fast, up to about 0.5 m/s, before a 720p
// camera, with a 200 Hz IMU on it).
inline SceneConfig scene_preset(std::string_view name) {
  if (name == "spheres") return detail::spheres_scene();
  if (name == "aruco") {
    SceneConfig s = detail::spheres_scene();
    s.tools = {aruco_pointer_tool()};
    s.distractors = {2, 0, 4, true};
    return s;
  }
  if (name == "aruco_occluded") {
    SceneConfig s = scene_preset("aruco");
    s.frame_count = 150;
    s.still.clear();
    s.motion.time_scale = 2.0;
    s.motion_blur = {true, 4, 0.5};
    Occluder disc;
    disc.frames = {30, 55};
    disc.radius = 12.0;
    Occluder larger = disc;
    larger.frames = {95, 120};
    larger.radius = 16.0;
    s.occluders = {disc, larger};
    return s;
  }
  if (name == "occluded") {
    SceneConfig s = detail::spheres_scene();
    s.frame_count = 130;
    s.still.clear();
    Occluder disc;  // hides sphere 2
    disc.frames = {20, 40};
    disc.covers = 0b0100;
    disc.radius = 14.0;
    Occluder bar;  // hides spheres 0 and 1
    bar.frames = {50, 70};
    bar.covers = 0b0011;
    bar.shape = OccluderShape::bar;
    bar.radius = 14.0;
    bar.length = 10.0;
    bar.bgr = {90, 100, 110};
    s.occluders = {disc, bar};
    s.leave_view = {{90, 110}};
    return s;
  }
  if (name == "multi_camera") {
    SceneConfig s = detail::spheres_scene();
    s.rig = detail::ring_rig(detail::preset_camera_720p(), 21.0, 350.0);
    s.frame_count = 60;
    s.still.clear();
    s.distractors = {2, 1, 0, true};
    // No camera sits at the rig origin: the motion stays in the middle of the common view.
    s.motion.view = {0.45, 0.28};
    s.motion.view_fill = 0.6;
    return s;
  }
  if (name == "jhu_rig") {
    // The JHU layout: four 720p cameras around a small working volume; hands come between
    // the tool and one or two cameras at a time (each hides every marker from its camera).
    SceneConfig s = scene_preset("multi_camera");
    s.frame_count = 150;
    auto hand = [](std::uint64_t begin, std::uint64_t end, int camera) {
      Occluder o;
      o.frames = {begin, end};
      o.covers = 0b1111;
      o.radius = 45.0;
      o.standoff = 150.0;
      o.camera = camera;
      o.bgr = {95, 110, 150};  // skin-ish, outside the spheres' hue
      return o;
    };
    s.occluders = {hand(20, 50, 0), hand(40, 70, 2), hand(85, 105, 1), hand(115, 140, 3), hand(125, 135, 0)};
    return s;
  }
  if (name == "jhu_colors") {
    // The JHU rig and hands with the JHU kind of tool: a square of four colours.
    SceneConfig s = scene_preset("jhu_rig");
    s.tools = {color_square_tool()};
    return s;
  }
  if (name == "imu") {
    SceneConfig s = detail::spheres_scene();
    s.rig = {detail::preset_camera_720p()};
    s.frame_count = 150;
    s.still.clear();  // a stop from full speed in no time would be an infinite acceleration
    s.distractors = {2, 1, 1, true};
    s.motion.time_scale = 3.5;
    s.imu.rate_hz = 200.0;
    return s;
  }
  std::string names;
  for (const std::string_view n : scene_preset_names()) names += (names.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("otrack::scene_preset: unknown scene '" + std::string(name) +
                              "'; valid: " + names);
}

}  // namespace otrack
