#pragma once
// The image box a tool covers at a pose: the bounds of its markers' outlines (each sphere's
// silhouette, each ArUco marker's black square), clipped to the image. It is the box truth
// of the synthetic scenes and the box a marker method reports as a detector, so both are
// measured the same way. Markers hidden behind something still count: the tool is there.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/box.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/tool.hpp>

namespace otrack {

namespace detail {
struct BoxBounds {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  void add(const Eigen::Vector2d& p) {
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
};
}  // namespace detail

// Empty when no part of the tool is in front of the camera and inside the image.
inline std::optional<Box> tool_box(const CameraModel& camera, const Tool& tool, const Eigen::Isometry3d& T_camera_tool) {
  constexpr double kNear = 1.0;  // mm: points closer than this to the camera plane are left out
  detail::BoxBounds b;
  bool any = false;
  const auto add = [&](const Eigen::Vector3d& p) {
    if (p.z() < kNear) return;
    b.add(camera.project(p));
    any = true;
  };
  if (tool.kind == MarkerKind::spheres) {
    // The silhouette of a sphere is the circle where the rays from the camera graze it.
    constexpr int kRim = 16;
    const double r = tool.spheres.radius;
    for (const Eigen::Vector3d& point : tool.spheres.points) {
      const Eigen::Vector3d c = T_camera_tool * point;
      const double d = c.norm();
      if (d <= r * 1.001) continue;
      const Eigen::Vector3d axis = c / d, e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
      const Eigen::Vector3d rim_centre = c * (1.0 - r * r / (d * d));
      const double rho = r * std::sqrt(d * d - r * r) / d;
      for (int i = 0; i < kRim; ++i) {
        const double a = 2.0 * std::numbers::pi * i / kRim;
        add(rim_centre + rho * (std::cos(a) * e1 + std::sin(a) * e2));
      }
    }
  } else {
    for (const ArucoMarker& m : tool.aruco) {
      const double h = 0.5 * m.size;
      for (const auto& [u, v] : {std::pair{-h, -h}, std::pair{h, -h}, std::pair{h, h}, std::pair{-h, h}})
        add(T_camera_tool * (m.T_tool_marker * Eigen::Vector3d(u, v, 0.0)));
    }
  }
  if (!any) return std::nullopt;
  const double x0 = std::max(b.x0, 0.0), y0 = std::max(b.y0, 0.0);
  const double x1 = std::min(b.x1, static_cast<double>(camera.width()));
  const double y1 = std::min(b.y1, static_cast<double>(camera.height()));
  if (x1 <= x0 || y1 <= y0) return std::nullopt;
  return Box{x0, y0, x1 - x0, y1 - y0};
}

}  // namespace otrack
