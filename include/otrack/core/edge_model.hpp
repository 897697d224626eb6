#pragma once
// The edge model of a tool without markers: a wireframe of 3D segments, with the faces
// that hide them (formats.md, "Edge model"). An edge tracker (edges/) projects the
// segments with a predicted pose and looks for them in the image.
//
// Two kinds of edge come from a mesh. A sharp edge (the faces on its two sides bend by
// more than the sharp angle, or it borders one face only) shows wherever it is not hidden.
// A smooth edge (a cylinder's facets) shows only where it is on the silhouette: one of
// its faces turned toward the camera, the other away. Explicit segments are sharp.

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace otrack {

struct EdgeModel {
  struct Edge {
    int a = 0, b = 0;               // vertex indices
    int face0 = -1, face1 = -1;     // the triangles on its sides (-1: none)
    bool sharp = true;              // false: shows only on the silhouette
  };
  std::vector<Eigen::Vector3d> vertices;    // tool frame, mm
  std::vector<std::array<int, 3>> triangles;  // hide edges behind them, and make silhouettes
  std::vector<Edge> edges;
  std::string mesh_path;      // the mesh file it came from, as the tool file gave it (empty: inline)
  double sharp_angle_deg = 30.0;

  [[nodiscard]] bool empty() const { return edges.empty(); }

  // The outward normal of triangle f (counter-clockwise seen from outside), unit.
  [[nodiscard]] Eigen::Vector3d normal(int f) const {
    const auto& t = triangles[static_cast<std::size_t>(f)];
    const Eigen::Vector3d& p0 = vertices[static_cast<std::size_t>(t[0])];
    return (vertices[static_cast<std::size_t>(t[1])] - p0).cross(vertices[static_cast<std::size_t>(t[2])] - p0).normalized();
  }
};

namespace detail {
inline void check_index(int i, std::size_t n, const char* what) {
  if (i < 0 || static_cast<std::size_t>(i) >= n)
    throw std::invalid_argument(std::string("otrack::EdgeModel: ") + what + " names vertex " + std::to_string(i) +
                                " of " + std::to_string(n));
}
}  // namespace detail

// From a closed or open triangle mesh (outward normals by counter-clockwise order): every
// edge once, sharp where its two faces bend by more than `sharp_angle_deg` or it borders
// one face. Throws std::invalid_argument on a bad index or a degenerate triangle.
inline EdgeModel edge_model_from_mesh(std::vector<Eigen::Vector3d> vertices, std::vector<std::array<int, 3>> triangles,
                                      double sharp_angle_deg = 30.0) {
  EdgeModel m;
  m.vertices = std::move(vertices);
  m.triangles = std::move(triangles);
  m.sharp_angle_deg = sharp_angle_deg;
  std::map<std::pair<int, int>, std::size_t> index;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const auto& t = m.triangles[f];
    for (int k = 0; k < 3; ++k) detail::check_index(t[static_cast<std::size_t>(k)], m.vertices.size(), "a triangle");
    const Eigen::Vector3d& p0 = m.vertices[static_cast<std::size_t>(t[0])];
    if ((m.vertices[static_cast<std::size_t>(t[1])] - p0).cross(m.vertices[static_cast<std::size_t>(t[2])] - p0).norm() < 1e-12)
      throw std::invalid_argument("otrack::EdgeModel: triangle " + std::to_string(f) + " has no area");
    for (int k = 0; k < 3; ++k) {
      int a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      if (a > b) std::swap(a, b);
      const auto [it, added] = index.try_emplace({a, b}, m.edges.size());
      if (added) {
        m.edges.push_back({a, b, static_cast<int>(f), -1, true});
      } else {
        m.edges[it->second].face1 = static_cast<int>(f);
      }
    }
  }
  const double cos_sharp = std::cos(sharp_angle_deg * std::numbers::pi / 180.0);
  for (EdgeModel::Edge& e : m.edges)
    e.sharp = e.face1 < 0 || m.normal(e.face0).dot(m.normal(e.face1)) < cos_sharp;
  return m;
}

// From explicit segments (always sharp) and polygon faces that hide them (fanned into
// triangles). Throws std::invalid_argument on a bad index.
inline EdgeModel edge_model_from_segments(std::vector<Eigen::Vector3d> vertices,
                                          const std::vector<std::array<int, 2>>& segments,
                                          const std::vector<std::vector<int>>& faces) {
  EdgeModel m;
  m.vertices = std::move(vertices);
  for (const auto& s : segments) {
    detail::check_index(s[0], m.vertices.size(), "a segment");
    detail::check_index(s[1], m.vertices.size(), "a segment");
    if (s[0] == s[1]) throw std::invalid_argument("otrack::EdgeModel: a segment from vertex " + std::to_string(s[0]) + " to itself");
    m.edges.push_back({s[0], s[1], -1, -1, true});
  }
  for (const auto& f : faces) {
    if (f.size() < 3) throw std::invalid_argument("otrack::EdgeModel: a face with fewer than 3 vertices");
    for (int i : f) detail::check_index(i, m.vertices.size(), "a face");
    for (std::size_t k = 1; k + 1 < f.size(); ++k) m.triangles.push_back({f[0], f[k], f[k + 1]});
  }
  return m;
}

}  // namespace otrack
