#pragma once
// A start pose for the edges from a box in the image (a learned detector's,
// tracking/hog_detector.hpp) and a rotation prior: the model turned as the prior says,
// its centre on the ray through the box's centre, and as far away as makes its image as
// large as the box (the square root of the areas). The box fixes the position across the
// view well and the depth only roughly (a detector's box has the aspect it was trained
// with, whatever the tool's turn), so edges/edges_with_detector.hpp tries a few depths
// around this one.

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/box.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/edge_model.hpp>

namespace otrack {

namespace detail {
// The centre of the model's bounds, tool frame.
inline Eigen::Vector3d model_centre(const EdgeModel& model) {
  Eigen::Vector3d lo = model.vertices.front(), hi = lo;
  for (const Eigen::Vector3d& v : model.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return 0.5 * (lo + hi);
}
}  // namespace detail

// nullopt: an empty box or model, or a placement that puts part of the model behind the
// camera (too close to be the tool in that box).
inline std::optional<Eigen::Isometry3d> pose_in_box(const EdgeModel& model, const CameraModel& camera,
                                                    const Eigen::Matrix3d& R_camera_tool, const Box& box,
                                                    double start_depth_mm) {
  if (model.vertices.empty() || box.w <= 0.0 || box.h <= 0.0 || !(start_depth_mm > 0.0)) return std::nullopt;
  const Eigen::Vector3d centre = R_camera_tool * detail::model_centre(model);  // turned
  // The model's centre is placed at pixel (u, v) and depth z; each round moves (u, v) by the
  // offset of the image's bounds from the box, and z by the ratio of their sizes (both nearly
  // linear: a few rounds settle them).
  Eigen::Vector2d uv(box.cx(), box.cy());
  double z = start_depth_mm;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_camera_tool;
  for (int round = 0; round < 10; ++round) {
    const Eigen::Vector2d n = camera.undistort(uv);
    T.translation() = Eigen::Vector3d(n.x() * z, n.y() * z, z) - centre;
    double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
    for (const Eigen::Vector3d& v : model.vertices) {
      const Eigen::Vector3d p = T * v;
      if (p.z() < 1.0) return std::nullopt;
      const Eigen::Vector2d px = camera.project(p);
      u0 = std::min(u0, px.x());
      v0 = std::min(v0, px.y());
      u1 = std::max(u1, px.x());
      v1 = std::max(v1, px.y());
    }
    const double area = (u1 - u0) * (v1 - v0);
    if (!(area > 0.0)) return std::nullopt;  // a model seen edge on, as a point or a line
    const double scale = std::sqrt(area / box.area());
    const Eigen::Vector2d shift(box.cx() - 0.5 * (u0 + u1), box.cy() - 0.5 * (v0 + v1));
    uv += shift;
    z *= scale;
    if (shift.norm() < 0.05 && std::abs(scale - 1.0) < 1e-4) break;
  }
  const Eigen::Vector2d n = camera.undistort(uv);
  T.translation() = Eigen::Vector3d(n.x() * z, n.y() * z, z) - centre;
  return T;
}

// The same pose with the model's centre moved along its ray by `factor` of its depth: the
// same place in the image, nearer (< 1) or farther (> 1).
inline Eigen::Isometry3d scale_depth(const EdgeModel& model, const Eigen::Isometry3d& T, double factor) {
  const Eigen::Vector3d c = T * detail::model_centre(model);
  Eigen::Isometry3d out = T;
  out.translation() += (factor - 1.0) * c;
  return out;
}

}  // namespace otrack
