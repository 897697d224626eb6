#pragma once
// An instrument without markers, for synthetic scenes: a box handle with a grip below it,
// a round shaft and a two-part jaw, as a laparoscopic grasper has. One shape gives the mesh the renderer draws,
// the tool's edge model (core/edge_model.hpp) and the same geometry as a ViSP .cao model
// (a cylinder and polygons), so that otrack and ViSP track the very same object.
//
// Tool frame: x along the shaft toward the jaw, origin at the jaw's hinge, +z toward the
// camera at the trajectory's rest pose. Millimetres.

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/edge_model.hpp>
#include <otrack/core/tool.hpp>

namespace otrack {

struct InstrumentShape {
  double shaft_radius = 5.0;    // a 10 mm instrument
  double shaft_length = 130.0;  // from the handle to the hinge
  int shaft_sides = 24;         // facets of the round shaft (smooth: below the sharp angle)
  Eigen::Vector3d handle_size{36.0, 26.0, 22.0};  // x (along the shaft), y, z
  // The grip: a box down from the handle (-y), as a pistol-grip instrument has. It makes
  // the tool three-dimensional: a straight tool seen from its side leaves its depth and
  // its tilt out of the image plane nearly interchangeable (millimetres of depth for a
  // tenth of a pixel).
  Eigen::Vector3d grip_size{22.0, 60.0, 18.0};
  double jaw_length = 24.0;
  double jaw_width = 8.0;       // along z
  double jaw_thickness = 4.0;   // along y
  double jaw_opening_deg = 10.0;  // each jaw's turn away from the shaft's axis
};

// What each triangle of the rendered mesh is (for its colour and its shading normal).
enum class InstrumentPart : std::uint8_t { shaft, cap, handle, jaw };

struct InstrumentMesh {
  EdgeModel model;                   // vertices, triangles, edges (sharp angle 30 deg)
  std::vector<InstrumentPart> part;  // per triangle
};

namespace detail {

// A box's corners by bits (1: +x, 2: +y, 4: +z) and its six faces, counter-clockwise from
// outside: -x, +x, -y, +y, -z, +z.
inline constexpr int kBoxQuads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

inline Eigen::Vector3d box_corner(const Eigen::Isometry3d& T, int i, double x0, double x1, double hy, double hz) {
  return T * Eigen::Vector3d((i & 1) ? x1 : x0, (i & 2) ? hy : -hy, (i & 4) ? hz : -hz);
}

// A box as 8 corners (T * [±x, ±y, ±z] / 2 + offset along x from `x0`) and 12 triangles,
// counter-clockwise from outside.
inline void add_box(InstrumentMesh& m, const Eigen::Isometry3d& T, double x0, double x1, double hy, double hz,
                    InstrumentPart part) {
  const int base = static_cast<int>(m.model.vertices.size());
  for (int i = 0; i < 8; ++i) m.model.vertices.push_back(box_corner(T, i, x0, x1, hy, hz));
  for (const auto& q : kBoxQuads) {
    m.model.triangles.push_back({base + q[0], base + q[1], base + q[2]});
    m.model.triangles.push_back({base + q[0], base + q[2], base + q[3]});
    m.part.push_back(part);
    m.part.push_back(part);
  }
}

// The jaw's two halves: a box each, turned about the z axis by ±opening at the hinge.
inline std::array<Eigen::Isometry3d, 2> jaw_frames(const InstrumentShape& s) {
  std::array<Eigen::Isometry3d, 2> T;
  for (int k = 0; k < 2; ++k) {
    const double sign = k == 0 ? 1.0 : -1.0;
    T[static_cast<std::size_t>(k)] = Eigen::Isometry3d::Identity();
    T[static_cast<std::size_t>(k)].linear() =
        Eigen::AngleAxisd(sign * s.jaw_opening_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T[static_cast<std::size_t>(k)].translation() = Eigen::Vector3d(0.0, sign * 0.5 * s.jaw_thickness, 0.0);
  }
  return T;
}

}  // namespace detail

// The grip's box frame: its x from the handle's far end, centred below the handle.
inline Eigen::Isometry3d grip_frame(const InstrumentShape& s) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(-s.shaft_length - 0.5 * s.handle_size.x() - 0.5 * s.grip_size.x(),
                                    -0.5 * s.handle_size.y() - 0.5 * s.grip_size.y(), 0.0);
  return T;
}

// The tip: the middle of the jaw's far end.
inline Eigen::Vector3d instrument_tip(const InstrumentShape& s) {
  const double a = s.jaw_opening_deg * std::numbers::pi / 180.0;
  return {s.jaw_length * std::cos(a), 0.0, 0.0};
}

inline InstrumentMesh instrument_mesh(const InstrumentShape& s) {
  InstrumentMesh m;
  std::vector<Eigen::Vector3d>& v = m.model.vertices;
  std::vector<std::array<int, 3>>& t = m.model.triangles;
  // The shaft: a tube from x = -length to 0, closed by a cap at the hinge end (its other
  // end meets the handle).
  const int n = s.shaft_sides;
  const double x0 = -s.shaft_length;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * i / n;
    const double y = s.shaft_radius * std::cos(a), z = s.shaft_radius * std::sin(a);
    v.emplace_back(x0, y, z);
    v.emplace_back(0.0, y, z);
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    t.push_back({2 * i, 2 * j, 2 * j + 1});
    t.push_back({2 * i, 2 * j + 1, 2 * i + 1});
    m.part.push_back(InstrumentPart::shaft);
    m.part.push_back(InstrumentPart::shaft);
  }
  const int centre = static_cast<int>(v.size());
  v.emplace_back(0.0, 0.0, 0.0);
  for (int i = 0; i < n; ++i) {
    t.push_back({centre, 2 * i + 1, 2 * ((i + 1) % n) + 1});
    m.part.push_back(InstrumentPart::cap);
  }
  const Eigen::Vector3d& h = s.handle_size;
  detail::add_box(m, Eigen::Isometry3d::Identity(), x0 - h.x(), x0, 0.5 * h.y(), 0.5 * h.z(), InstrumentPart::handle);
  if (s.grip_size.y() > 0.0) detail::add_box(m, grip_frame(s), 0.0, s.grip_size.x(), 0.5 * s.grip_size.y(), 0.5 * s.grip_size.z(), InstrumentPart::handle);
  for (const Eigen::Isometry3d& T : detail::jaw_frames(s))
    detail::add_box(m, T, 0.0, s.jaw_length, 0.5 * s.jaw_thickness, 0.5 * s.jaw_width, InstrumentPart::jaw);
  std::vector<InstrumentPart> part = std::move(m.part);
  m.model = edge_model_from_mesh(std::move(m.model.vertices), std::move(m.model.triangles), 30.0);
  m.part = std::move(part);
  return m;
}

// The instrument as a tool: no markers, the edge model, the tip.
inline Tool instrument_tool(const InstrumentShape& s, std::string name = "grasper") {
  Tool tool;
  tool.name = std::move(name);
  tool.kind = MarkerKind::none;
  tool.model = instrument_mesh(s).model;
  tool.tip = instrument_tip(s);
  return tool;
}

// A printed ArUco marker on the handle's top face (+z, toward the camera at rest), centred,
// its x along the tool's: for an instrument that carries a marker as well as its edge model
// (edges/edges_with_markers.hpp). 18 mm with its one-cell white rim fills 24 of the face's 26 mm.
inline ArucoMarker instrument_handle_marker(const InstrumentShape& s, std::string dictionary = "DICT_4X4_50", int id = 7,
                                            double size_mm = 18.0) {
  ArucoMarker m;
  m.dictionary = std::move(dictionary);
  m.id = id;
  m.size = size_mm;
  m.T_tool_marker.translation() = Eigen::Vector3d(-s.shaft_length - 0.5 * s.handle_size.x(), 0.0, 0.5 * s.handle_size.z());
  return m;
}

// The same shape as a ViSP CAO (V1) model: the handle and the jaws as polygons, the shaft
// as ViSP's cylinder primitive (whose two limb lines ViSP tracks).
inline std::string instrument_cao(const InstrumentShape& s) {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<int, 4>> faces;
  const auto box = [&](const Eigen::Isometry3d& T, double x0, double x1, double hy, double hz) {
    const int base = static_cast<int>(points.size());
    for (int i = 0; i < 8; ++i) points.push_back(detail::box_corner(T, i, x0, x1, hy, hz));
    for (const auto& q : detail::kBoxQuads) faces.push_back({base + q[0], base + q[1], base + q[2], base + q[3]});
  };
  const double x0 = -s.shaft_length;
  box(Eigen::Isometry3d::Identity(), x0 - s.handle_size.x(), x0, 0.5 * s.handle_size.y(), 0.5 * s.handle_size.z());
  if (s.grip_size.y() > 0.0) box(grip_frame(s), 0.0, s.grip_size.x(), 0.5 * s.grip_size.y(), 0.5 * s.grip_size.z());
  for (const Eigen::Isometry3d& T : detail::jaw_frames(s))
    box(T, 0.0, s.jaw_length, 0.5 * s.jaw_thickness, 0.5 * s.jaw_width);
  const int axis0 = static_cast<int>(points.size());
  points.emplace_back(x0, 0.0, 0.0);
  points.emplace_back(0.0, 0.0, 0.0);
  std::ostringstream out;
  out.precision(9);
  out << "V1\n# 3D points (mm, tool frame)\n" << points.size() << "\n";
  for (const Eigen::Vector3d& p : points) out << p.x() << " " << p.y() << " " << p.z() << "\n";
  out << "# 3D lines\n0\n# Faces from 3D lines\n0\n# Faces from 3D points\n" << faces.size() << "\n";
  for (const auto& f : faces) out << "4 " << f[0] << " " << f[1] << " " << f[2] << " " << f[3] << "\n";
  out << "# 3D cylinders\n1\n" << axis0 << " " << axis0 + 1 << " " << s.shaft_radius << "\n# 3D circles\n0\n";
  return out.str();
}

}  // namespace otrack
