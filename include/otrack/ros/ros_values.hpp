#pragma once
// ROS 1's numbers and otrack's types, both ways (C++20; no ROS headers): the camera of a
// camera_info, and a pose in ROS's units. ros/tracker_bridge_impl.hpp uses them; they are
// apart so that a test reaches them without the trackers.

#include <cmath>
#include <cstddef>
#include <string>
#include <variant>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/io/detail/unit_quaternion.hpp>
#include <otrack/ros/tracker_bridge.hpp>

namespace otrack::ros1 {

// camera_info's camera for images of `geometry`, or what is wrong with it.
inline std::variant<CameraModel, std::string> camera_from_info(const CameraInfoValues& info, ImageGeometry geometry) {
  if (info.width <= 0 || info.height <= 0)
    return "camera_info has no image size (" + std::to_string(info.width) + "x" + std::to_string(info.height) +
           "): is the camera calibrated?";
  if (info.binning_x > 1 || info.binning_y > 1 || info.roi_width > 0 || info.roi_height > 0)
    return std::string("camera_info sets binning or a region of interest, which otrack does not apply: publish "
                       "the full-resolution camera_info");
  CameraModel camera;
  camera.set_image_size(info.width, info.height);
  Eigen::Matrix3d K;
  if (geometry == ImageGeometry::raw) {
    for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = info.K[static_cast<std::size_t>(i)];
  } else {
    for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = info.P[static_cast<std::size_t>((i / 3) * 4 + i % 3)];
    // A stereo camera's rectified image is turned by R from its optical frame, which its
    // frame_id names: poses from it would be turned by R too. (All zero: R not given.)
    bool identity = true, zero = true;
    for (std::size_t i = 0; i < 9; ++i) {
      identity = identity && std::abs(info.R[i] - (i % 4 == 0 ? 1.0 : 0.0)) <= 1e-9;
      zero = zero && info.R[i] == 0.0;
    }
    if (!identity && !zero)
      return std::string("camera_info's R is not the identity (a rectified stereo camera): poses in its rectified "
                         "image would be turned by R from the frame its frame_id names; track the raw image instead");
  }
  const char* which = geometry == ImageGeometry::raw ? "K" : "P";
  if (!K.allFinite() || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0) || K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 ||
      std::abs(K(2, 2) - 1.0) > 1e-9)
    return std::string("camera_info's ") + which + " is not a camera matrix [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0" +
           (geometry == ImageGeometry::raw ? " (all zero: the camera is not calibrated)" : "");
  camera.set_camera_matrix(K);
  if (geometry == ImageGeometry::raw) {
    const std::string& m = info.distortion_model;
    const std::size_t n = info.D.size();
    if (m == "plumb_bob" || (m.empty() && n != 8)) {
      if (n != 0 && n != 4 && n != 5)
        return "camera_info: plumb_bob has 5 coefficients (k1 k2 p1 p2 k3), got " + std::to_string(n);
    } else if (m == "rational_polynomial" || m.empty()) {
      if (n != 0 && n != 5 && n != 8 && n != 12 && n != 14)
        return "camera_info: rational_polynomial has 8 coefficients (k1 k2 p1 p2 k3 k4 k5 k6), got " +
               std::to_string(n);
    } else if (m == "equidistant" || m == "fisheye") {
      return "camera_info's distortion model '" + m + "' (fisheye) is not supported: otrack uses OpenCV's pinhole "
             "model; publish rectified images and set rectified: true";
    } else {
      return "camera_info's distortion model '" + m + "' is unknown: expected plumb_bob or rational_polynomial";
    }
    for (double d : info.D)
      if (!std::isfinite(d)) return std::string("camera_info: a distortion coefficient is not finite");
    // All of them, in OpenCV's order (aruco_ros kept four and zeroed the rest).
    camera.set_distortion(info.D.data(), info.D.size());
  }
  return camera;
}

inline PoseValues pose_values(const std::string& tool, const ToolPose& pose) {
  PoseValues v;
  v.tool = tool;
  v.tracked = pose.tracked();
  v.lost_reason = std::string(to_string(pose.lost_reason));
  v.markers = pose.markers_used;
  if (!v.tracked) return v;  // no numbers that could pass for a pose
  v.rms_reprojection_px = pose.rms_reprojection_px;
  const Eigen::Vector3d t = pose.T_camera_tool.translation() * 1e-3;
  // The quaternion otrack's TUM files have (one sign of the two), so that both agree.
  const Eigen::Quaterniond q = otrack::detail::unit_quaternion(pose.T_camera_tool);
  v.position_m = {t.x(), t.y(), t.z()};
  v.orientation_xyzw = {q.x(), q.y(), q.z(), q.w()};
  const Eigen::Vector3d tip = pose.tip_camera * 1e-3;
  v.tip_m = {tip.x(), tip.y(), tip.z()};
  // otrack's tangent order is ROS's (x y z, then rotations about the camera's axes); mm to m.
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      v.covariance[static_cast<std::size_t>(r * 6 + c)] =
          pose.covariance(r, c) * (r < 3 ? 1e-3 : 1.0) * (c < 3 ? 1e-3 : 1.0);
  return v;
}


}  // namespace otrack::ros1
