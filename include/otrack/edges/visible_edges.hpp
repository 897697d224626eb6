#pragma once
// Which edges of a model show at a pose, and the control points along them: the first
// step of the moving-edges tracker (Fraunhofer's line tracker, ViSP's vpMbEdgeTracker).
//
// An edge shows when it is sharp and one of its faces turns toward the camera (or it has
// no faces: an explicit segment), or when it is on the silhouette (one face toward, one
// away). Control points are spaced `step_px` apart along its projection, and one that a
// face of the model hides (a ray cast against every other triangle) is dropped: that is
// the hidden-line removal. Each point carries its image normal, oriented away from the
// face that looks at the camera, so that a polarity (darker or brighter beyond the edge)
// means the same from frame to frame.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/edge_model.hpp>

namespace otrack {

struct ControlPoint {
  Eigen::Vector3d p_tool = Eigen::Vector3d::Zero();  // on the edge, tool frame
  Eigen::Vector3d dir_tool = Eigen::Vector3d::UnitX(); // the edge's direction, tool frame, unit
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();   // where the pose projects it
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX(); // unit, in the image
  int edge = 0;
  int bin = 0;  // which sixteenth of its edge it lies in (its polarity's slot)
  bool silhouette = false;  // on a smooth edge: the outline of a curved part
};

inline constexpr int kEdgeBins = 16;

struct VisibleEdgeOptions {
  // Between control points along an edge. 8 px (ViSP's vpMe samples every 10): on the
  // instrument scenes, against 5 px, the tip's p95 error 0.49 instead of 0.78 mm and a
  // fifth less time a frame (docs/results.md); nearer points add little but correlated noise.
  double step_px = 8.0;
  double min_length_px = 8.0;   // shorter projections carry no direction worth fitting
  double image_margin_px = 16.0; // points nearer the border are dropped: their search would leave the image
  std::size_t max_points = 480; // a cap: the step grows so that a close tool stays cheap
};

namespace detail {

// Does the segment from the camera to p (camera frame) cross triangle tri before p?
inline bool hides(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d pv = p.cross(e2);
  const double det = e1.dot(pv);
  if (std::abs(det) < 1e-12) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d tv = -a;
  const double u = tv.dot(pv) * inv;
  if (u < 0.0 || u > 1.0) return false;
  const Eigen::Vector3d qv = tv.cross(e1);
  const double v = p.dot(qv) * inv;
  if (v < 0.0 || u + v > 1.0) return false;
  const double s = e2.dot(qv) * inv;  // along p: 1 at the point itself
  return s > 1e-6 && s < 1.0 - 1e-4;
}

}  // namespace detail

// What sample_visible_edges works out per call, kept by the caller (no allocation once warm).
struct VisibleEdgeScratch {
  std::vector<signed char> facing;              // per triangle: toward the camera
  std::vector<Eigen::Vector3d> camera_vertices; // the model's vertices, camera frame
  std::vector<Eigen::Vector4d> bounds;          // per triangle: its image bounds (x0, y0, x1, y1)
};

// The control points of the edges that show at T_camera_tool, into `out` (cleared).
inline void sample_visible_edges(const EdgeModel& model, const CameraModel& camera, const Eigen::Isometry3d& T,
                                 const VisibleEdgeOptions& options, std::vector<ControlPoint>& out,
                                 VisibleEdgeScratch& scratch) {
  std::vector<signed char>& facing = scratch.facing;
  std::vector<Eigen::Vector3d>& camera_vertices = scratch.camera_vertices;
  out.clear();
  camera_vertices.resize(model.vertices.size());
  for (std::size_t i = 0; i < model.vertices.size(); ++i) camera_vertices[i] = T * model.vertices[i];
  facing.resize(model.triangles.size());
  for (std::size_t f = 0; f < model.triangles.size(); ++f) {
    const auto& t = model.triangles[f];
    const Eigen::Vector3d& a = camera_vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d n = (camera_vertices[static_cast<std::size_t>(t[1])] - a).cross(camera_vertices[static_cast<std::size_t>(t[2])] - a);
    facing[f] = n.dot(a) < 0.0 ? 1 : 0;
  }
  // Each triangle's image bounds, so that the hidden-line test casts a ray only against the
  // triangles whose bounds hold the point (a few of them, not all). A margin for the lens's
  // bending of straight edges; a triangle reaching behind the camera is always tested.
  const double margin = camera.has_distortion() ? 4.0 : 1.0;
  scratch.bounds.resize(model.triangles.size());
  for (std::size_t f = 0; f < model.triangles.size(); ++f) {
    const auto& t = model.triangles[f];
    Eigen::Vector4d b(1e18, 1e18, -1e18, -1e18);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& v = camera_vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
      if (v.z() <= 1.0) {
        b = Eigen::Vector4d(-1e18, -1e18, 1e18, 1e18);
        break;
      }
      const Eigen::Vector2d q = camera.project(v);
      b = Eigen::Vector4d(std::min(b[0], q.x()), std::min(b[1], q.y()), std::max(b[2], q.x()), std::max(b[3], q.y()));
    }
    scratch.bounds[f] = b + Eigen::Vector4d(-margin, -margin, margin, margin);
  }
  // Projected lengths first, so that the step can grow to respect the cap.
  double total_px = 0.0;
  const auto shows = [&](const EdgeModel::Edge& e) {
    const bool f0 = e.face0 >= 0 && facing[static_cast<std::size_t>(e.face0)];
    const bool f1 = e.face1 >= 0 && facing[static_cast<std::size_t>(e.face1)];
    if (e.face0 < 0 && e.face1 < 0) return true;
    return e.sharp ? (f0 || f1) : (f0 != f1);
  };
  for (const EdgeModel::Edge& e : model.edges) {
    const Eigen::Vector3d& A = camera_vertices[static_cast<std::size_t>(e.a)];
    const Eigen::Vector3d& B = camera_vertices[static_cast<std::size_t>(e.b)];
    if (A.z() <= 1.0 || B.z() <= 1.0 || !shows(e)) continue;
    total_px += (camera.project(A) - camera.project(B)).norm();
  }
  const double step = std::max(options.step_px, total_px / static_cast<double>(std::max<std::size_t>(options.max_points, 1)));
  for (std::size_t ei = 0; ei < model.edges.size(); ++ei) {
    const EdgeModel::Edge& e = model.edges[ei];
    const Eigen::Vector3d& A = camera_vertices[static_cast<std::size_t>(e.a)];
    const Eigen::Vector3d& B = camera_vertices[static_cast<std::size_t>(e.b)];
    if (A.z() <= 1.0 || B.z() <= 1.0 || !shows(e)) continue;
    const Eigen::Vector2d pa = camera.project(A), pb = camera.project(B);
    const double length = (pb - pa).norm();
    if (length < options.min_length_px) continue;
    // The face whose side the normal points away from: the one toward the camera.
    int inner = e.face0;
    if (e.face0 >= 0 && e.face1 >= 0 && !facing[static_cast<std::size_t>(e.face0)] && facing[static_cast<std::size_t>(e.face1)])
      inner = e.face1;
    Eigen::Vector2d inner_px = Eigen::Vector2d::Zero();
    if (inner >= 0) {
      const auto& t = model.triangles[static_cast<std::size_t>(inner)];
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) c += camera_vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
      inner_px = camera.project(c / 3.0);
    }
    const int n = std::max(1, static_cast<int>(length / step));
    const Eigen::Vector3d& Pa = model.vertices[static_cast<std::size_t>(e.a)];
    const Eigen::Vector3d& Pb = model.vertices[static_cast<std::size_t>(e.b)];
    for (int i = 0; i < n; ++i) {
      const double s = (i + 0.5) / n;
      ControlPoint cp;
      cp.p_tool = Pa + s * (Pb - Pa);
      cp.dir_tool = (Pb - Pa).normalized();
      const Eigen::Vector3d pc = A + s * (B - A);
      cp.pixel = camera.project(pc);
      if (!camera.in_image(cp.pixel, options.image_margin_px)) continue;
      // The local direction of the projected edge (curved by the lens): a small step along it.
      const Eigen::Vector2d ahead = camera.project(pc + 1e-3 * (B - A));
      Eigen::Vector2d dir = ahead - cp.pixel;
      if (dir.norm() < 1e-12) continue;
      dir.normalize();
      cp.normal = Eigen::Vector2d(-dir.y(), dir.x());
      if (inner >= 0 && cp.normal.dot(inner_px - cp.pixel) > 0.0) cp.normal = -cp.normal;
      bool hidden = false;
      for (std::size_t f = 0; f < model.triangles.size() && !hidden; ++f) {
        if (static_cast<int>(f) == e.face0 || static_cast<int>(f) == e.face1) continue;
        const Eigen::Vector4d& b = scratch.bounds[f];
        if (cp.pixel.x() < b[0] || cp.pixel.x() > b[2] || cp.pixel.y() < b[1] || cp.pixel.y() > b[3]) continue;
        const auto& t = model.triangles[f];
        hidden = detail::hides(camera_vertices[static_cast<std::size_t>(t[0])], camera_vertices[static_cast<std::size_t>(t[1])],
                               camera_vertices[static_cast<std::size_t>(t[2])], pc);
      }
      if (hidden) continue;
      cp.edge = static_cast<int>(ei);
      cp.silhouette = !e.sharp;
      cp.bin = std::min(kEdgeBins - 1, static_cast<int>(s * kEdgeBins));
      out.push_back(cp);
    }
  }
}

}  // namespace otrack
