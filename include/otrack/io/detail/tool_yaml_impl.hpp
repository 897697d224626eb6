#pragma once
// The definitions behind otrack/io/tool_yaml.hpp: inline in the header-only library, compiled once
// into otrack::compiled otherwise (core/config.hpp).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/tool.hpp>
#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/io/detail/file_text.hpp>
#include <otrack/io/detail/yaml_text.hpp>
#include <otrack/io/errors.hpp>
#include <otrack/io/mesh_file.hpp>
#include <otrack/io/tool_yaml.hpp>

namespace otrack {

namespace detail::tool_yaml {

inline std::string join(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : detail::concat(prefix, ".", key);
}
inline std::string index(const std::string& key, std::size_t i) {
  return detail::concat(key, "[", std::to_string(i), "]");
}

// Reads values out of a yaml-cpp tree, failing with the file, line and key of the problem.
class Reader {
 public:
  explicit Reader(std::string_view file) : file_(file) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& problem) const {
    throw FileError(file_, key, line_of(at), problem);
  }

  static int line_of(const YAML::Node& n) {
    if (!n.IsDefined()) return 0;
    const YAML::Mark m = n.Mark();
    return m.is_null() || m.line < 0 ? 0 : m.line + 1;  // yaml-cpp counts lines from 0
  }

  void expect_map(const YAML::Node& n, const std::string& key) const {
    if (!n.IsMap()) fail(n, key, detail::concat("expected a map of keys, got ", kind(n)));
  }

  // Unknown keys are typos ("tipp:") that would otherwise silently take a default.
  void only_keys(const YAML::Node& map, const std::string& prefix,
                 std::initializer_list<std::string_view> allowed) const {
    std::vector<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string name = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
      // yaml-cpp keeps both of two equal keys and lookups see the first: say so instead.
      for (const auto& other : seen)
        if (other == name) fail(it->first, join(prefix, name), "duplicate key");
      seen.push_back(name);
      bool known = false;
      for (auto a : allowed) known = known || a == name;
      if (known) continue;
      std::string list;
      for (auto a : allowed) list += detail::concat(list.empty() ? "" : ", ", a);
      fail(it->first, join(prefix, name), detail::concat("unknown key; expected one of ", list));
    }
  }

  // A child of a map that must be there; a missing one is reported at the map's line.
  YAML::Node require(const YAML::Node& map, const std::string& prefix, const char* key) const {
    YAML::Node n = map[key];
    if (!n.IsDefined()) fail(map, join(prefix, key), "missing");
    if (n.IsNull()) fail(key_node(map, key), join(prefix, key), "has no value");
    return n;
  }

  // The key itself, for its line (yaml-cpp marks an empty value at the next token).
  static YAML::Node key_node(const YAML::Node& map, std::string_view key) {
    for (auto it = map.begin(); it != map.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == key) return it->first;
    return map;
  }

  // A child that may be left out; given without a value ("tip:") it is refused rather than
  // taken as left out, since a value was meant (a tip silently at the origin is dangerous).
  YAML::Node optional(const YAML::Node& map, const std::string& prefix, const char* key,
                      std::string_view instead) const {
    YAML::Node n = map[key];
    if (n.IsDefined() && n.IsNull())
      fail(key_node(map, key), join(prefix, key),
           detail::concat("has no value; give one, or leave the key out ", instead));
    return n;
  }

  std::string text(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, key, detail::concat("expected a name, got ", kind(n)));
    return n.Scalar();
  }

  double number(const YAML::Node& n, const std::string& key) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v))
      fail(n, key, detail::concat("expected a number, got ", kind(n)));
    if (!std::isfinite(v)) fail(n, key, detail::concat("expected a finite number, got ", n.Scalar()));
    return v;
  }

  double positive(const YAML::Node& n, const std::string& key) const {
    const double v = number(n, key);
    if (v <= 0.0) fail(n, key, detail::concat("must be > 0, got ", detail::number_text(v)));
    return v;
  }

  int integer(const YAML::Node& n, const std::string& key) const {
    int v = 0;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, v))
      fail(n, key, detail::concat("expected an integer, got ", kind(n)));
    return v;
  }

  template <std::size_t N>
  std::array<double, N> numbers(const YAML::Node& n, const std::string& key, const char* what) const {
    if (!n.IsSequence() || n.size() != N) fail(n, key, detail::concat("expected ", what, ", got ", kind(n)));
    std::array<double, N> v{};
    for (std::size_t i = 0; i < N; ++i) v[i] = number(n[i], index(key, i));
    return v;
  }

  Eigen::Vector3d vec3(const YAML::Node& n, const std::string& key) const {
    const auto v = numbers<3>(n, key, "[x, y, z]");
    return {v[0], v[1], v[2]};
  }

  [[nodiscard]] const std::string& file() const { return file_; }

  static std::string kind(const YAML::Node& n) {
    if (!n.IsDefined() || n.IsNull()) return "nothing";
    if (n.IsScalar()) return detail::concat("'", n.Scalar(), "'");
    if (n.IsSequence()) return detail::concat("a list of ", std::to_string(n.size()));
    return "a map";
  }

 private:
  std::string file_;
};

inline HsvRange read_color(const Reader& r, const YAML::Node& n, const std::string& key) {
  r.expect_map(n, key);
  r.only_keys(n, key, {"hsv_low", "hsv_high"});
  HsvRange range;
  // OpenCV's 8-bit HSV: H 0..179 (degrees / 2), S and V 0..255.
  constexpr std::array<int, 3> kMax{179, 255, 255};
  constexpr std::array<const char*, 3> kChannel{"H", "S", "V"};
  const auto read = [&](const char* name, std::array<int, 3>& out) {
    const std::string k = join(key, name);
    const YAML::Node v = r.require(n, key, name);
    if (!v.IsSequence() || v.size() != 3)
      r.fail(v, k, detail::concat("expected [H, S, V], got ", Reader::kind(v)));
    for (std::size_t i = 0; i < 3; ++i) {
      const int c = r.integer(v[i], index(k, i));
      if (c < 0 || c > kMax[i])
        r.fail(v[i], index(k, i),
               detail::concat(kChannel[i], " must be in 0..", std::to_string(kMax[i]),
                              " (OpenCV's 8-bit HSV), got ", std::to_string(c)));
      out[i] = c;
    }
  };
  read("hsv_low", range.low);
  read("hsv_high", range.high);
  // Hue may wrap (low > high selects reds across 180); saturation and value cannot.
  for (std::size_t i = 1; i < 3; ++i)
    if (range.low[i] > range.high[i])
      r.fail(n, key,
             detail::concat(kChannel[i], " range is empty: hsv_low ", std::to_string(range.low[i]),
                            " > hsv_high ", std::to_string(range.high[i])));
  return range;
}

inline SphereMarkers read_spheres(const Reader& r, const YAML::Node& m, const std::string& key) {
  r.only_keys(m, key, {"kind", "radius", "color", "colors", "points"});
  SphereMarkers s;
  s.radius = r.positive(r.require(m, key, "radius"), join(key, "radius"));
  const std::string pkey = join(key, "points");
  const YAML::Node points = r.require(m, key, "points");
  // Three points fix a pose; four or more make the match to image blobs unambiguous.
  if (!points.IsSequence() || points.size() < 3)
    r.fail(
        points, pkey,
        detail::concat("expected a list of at least 3 sphere centres [x, y, z] (4 or more recommended), got ",
                       Reader::kind(points)));
  for (std::size_t i = 0; i < points.size(); ++i) s.points.push_back(r.vec3(points[i], index(pkey, i)));
  // One colour for all spheres, or one per sphere (spheres told apart by colour).
  const YAML::Node colors = r.optional(m, key, "colors", "(every sphere then has `color`)");
  if (colors.IsDefined()) {
    const std::string ckey = join(key, "colors");
    if (m["color"].IsDefined())
      r.fail(Reader::key_node(m, "color"), join(key, "color"),
             "give either `color` (every sphere's) or `colors` (one per sphere), not both");
    if (!colors.IsSequence() || colors.size() != points.size())
      r.fail(colors, ckey,
             detail::concat("expected one colour per sphere (", std::to_string(points.size()), "), got ",
                            Reader::kind(colors)));
    for (std::size_t i = 0; i < colors.size(); ++i) s.colors.push_back(read_color(r, colors[i], index(ckey, i)));
    s.color = s.colors.front();
  } else {
    s.color = read_color(r, r.require(m, key, "color"), join(key, "color"));
  }
  // Real spheres cannot overlap; centres closer than a diameter are a typo.
  for (std::size_t i = 0; i < s.points.size(); ++i)
    for (std::size_t j = i + 1; j < s.points.size(); ++j) {
      const double d = (s.points[i] - s.points[j]).norm();
      if (d == 0.0)
        r.fail(points[j], index(pkey, j),
               detail::concat("sphere is at the same place as sphere ", std::to_string(i)));
      if (d < 2.0 * s.radius)
        r.fail(
            points[j], index(pkey, j),
            detail::concat("sphere overlaps sphere ", std::to_string(i), ": centres ", detail::number_text(d),
                           " mm apart, less than the diameter ", detail::number_text(2.0 * s.radius)));
    }
  // Spheres on one line leave the rotation about that line undetermined.
  std::size_t a = 0, b = 1;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    for (std::size_t j = i + 1; j < s.points.size(); ++j)
      if ((s.points[i] - s.points[j]).norm() > (s.points[a] - s.points[b]).norm()) {
        a = i;
        b = j;
      }
  const Eigen::Vector3d axis = (s.points[b] - s.points[a]).normalized();
  double off_line = 0.0;
  for (const auto& p : s.points) off_line = std::max(off_line, (p - s.points[a]).cross(axis).norm());
  if (off_line < 1e-6 * (s.points[b] - s.points[a]).norm())
    r.fail(points, pkey, "all sphere centres lie on one line; the tool's rotation about it would be unknown");
  return s;
}

inline Eigen::Isometry3d read_pose(const Reader& r, const YAML::Node& n, const std::string& key) {
  const auto v = r.numbers<7>(n, key, "[tx, ty, tz, qx, qy, qz, qw]");
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // Eigen's constructor takes w first
  const double norm = q.norm();
  if (norm < 1e-6)
    r.fail(n, key, "the quaternion (qx, qy, qz, qw) is zero; expected a unit quaternion, scalar last");
  q.coeffs() /= norm;  // typed quaternions carry few digits
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

inline ArucoMarker read_aruco(const Reader& r, const YAML::Node& m, const std::string& key,
                              bool pose_required) {
  r.only_keys(m, key, {"kind", "dictionary", "id", "size", "T_tool_marker"});
  ArucoMarker a;
  const std::string dkey = join(key, "dictionary");
  const YAML::Node dict = r.require(m, key, "dictionary");
  a.dictionary = r.text(dict, dkey);
  const ArucoDictionaryInfo* info = find_aruco_dictionary(a.dictionary);
  if (info == nullptr)
    r.fail(dict, dkey,
           detail::concat("unknown ArUco dictionary '", a.dictionary, "'; expected one of ",
                          aruco_dictionary_names()));
  const YAML::Node id = r.require(m, key, "id");
  a.id = r.integer(id, join(key, "id"));
  if (a.id < 0 || a.id >= info->size)
    r.fail(id, join(key, "id"),
           detail::concat("must be in 0..", std::to_string(info->size - 1), " for ", a.dictionary, ", got ",
                          std::to_string(a.id)));
  a.size = r.positive(r.require(m, key, "size"), join(key, "size"));
  const YAML::Node pose = m["T_tool_marker"];
  if (pose_required && !pose.IsDefined())
    r.fail(m, join(key, "T_tool_marker"), "missing; each marker of a list needs its place on the tool");
  if (r.optional(m, key, "T_tool_marker", "(the marker frame is then the tool frame)").IsDefined())
    a.T_tool_marker = read_pose(r, pose, join(key, "T_tool_marker"));
  return a;
}

// DICT_4X4_50, _100 and _250 are the first markers of DICT_4X4_1000 (likewise 5X5, 6X6,
// 7X7): the same id in two of them is one printed marker.
inline std::string_view marker_family(std::string_view dictionary) {
  const bool sized = dictionary.size() > 8 && dictionary.substr(0, 5) == "DICT_" && dictionary[6] == 'X' &&
                     dictionary[8] == '_';
  return sized ? dictionary.substr(0, 8) : dictionary;
}

// Markers of a list that cannot both be on the tool: one printed marker listed twice, or two
// printed over each other (same plane and side, centres closer than half their sides summed,
// so the squares' inscribed circles overlap); a typo in an id or a T_tool_marker.
inline void check_marker_pair(const Reader& r, const YAML::Node& m, const std::string& key,
                              const ArucoMarker& a, const ArucoMarker& b, std::size_t j) {
  if (marker_family(a.dictionary) == marker_family(b.dictionary) && a.id == b.id) {
    const std::string same =
        a.dictionary == b.dictionary
            ? std::string()
            : detail::concat(" (", b.dictionary, " id ", std::to_string(b.id),
                             ": the smaller dictionaries are the first markers of the larger)");
    r.fail(m["id"], join(key, "id"),
           detail::concat("marker ", a.dictionary, " id ", std::to_string(a.id), " is already markers[",
                          std::to_string(j), "]", same));
  }
  const Eigen::Vector3d offset = a.T_tool_marker.translation() - b.T_tool_marker.translation();
  const Eigen::Vector3d normal = b.T_tool_marker.linear().col(2);
  const double reach = 0.5 * (a.size + b.size);
  if (a.T_tool_marker.linear().col(2).dot(normal) > 0.9998 && std::abs(normal.dot(offset)) < 1e-3 * reach &&
      offset.norm() < reach)
    r.fail(m["T_tool_marker"], join(key, "T_tool_marker"),
           detail::concat("the marker overlaps markers[", std::to_string(j), "]: in its plane, centres ",
                          detail::number_text(offset.norm()),
                          " mm apart, less than half their sides summed (", detail::number_text(reach), ")"));
}

inline std::string read_kind(const Reader& r, const YAML::Node& m, const std::string& key) {
  const std::string kkey = join(key, "kind");
  const YAML::Node k = r.require(m, key, "kind");
  const std::string kind = r.text(k, kkey);
  if (kind != "spheres" && kind != "aruco")
    r.fail(k, kkey, detail::concat("expected spheres or aruco, got '", kind, "'"));
  return kind;
}

// A list of vertex indices of the model (a face or a segment), each in range.
inline std::vector<int> read_indices(const Reader& r, const YAML::Node& n, const std::string& key, std::size_t vertices) {
  std::vector<int> out;
  for (std::size_t j = 0; j < n.size(); ++j) {
    const int v = r.integer(n[j], index(key, j));
    if (v < 0 || static_cast<std::size_t>(v) >= vertices)
      r.fail(n[j], key,
             detail::concat("vertex ", std::to_string(v), " of ", std::to_string(vertices), " (the vertices are numbered 0 to ",
                            std::to_string(vertices - 1), ")"));
    out.push_back(v);
  }
  return out;
}

// The edge model (formats.md, "Edge model"): a mesh file, or vertices, faces and segments
// inline. A mesh file's name is kept as given and read relative to `base` (the tool file's
// folder; empty: the current folder).
inline EdgeModel read_model(const Reader& r, const YAML::Node& m, const std::filesystem::path& base) {
  const std::string key = "model";
  r.expect_map(m, key);
  r.only_keys(m, key, {"mesh", "vertices", "faces", "segments", "sharp_angle_deg"});
  double sharp_angle_deg = 30.0;
  if (const YAML::Node a = r.optional(m, key, "sharp_angle_deg", "for 30 degrees"); a.IsDefined()) {
    sharp_angle_deg = r.number(a, join(key, "sharp_angle_deg"));
    if (!(sharp_angle_deg > 0.0 && sharp_angle_deg < 180.0))
      r.fail(a, join(key, "sharp_angle_deg"),
             detail::concat("must be in (0, 180) degrees, got ", detail::number_text(sharp_angle_deg)));
  }

  if (const YAML::Node mesh = r.optional(m, key, "mesh", "(then give the model inline: vertices, faces)");
      mesh.IsDefined()) {
    for (const char* inline_key : {"vertices", "faces", "segments"})
      if (m[inline_key].IsDefined())
        r.fail(Reader::key_node(m, inline_key), join(key, inline_key),
               "give either `mesh` (a mesh file) or the model inline (`vertices`, `faces`, `segments`), not both");
    const std::string name = r.text(mesh, join(key, "mesh"));
    EdgeModel model;
    try {
      model = load_mesh_model(base / std::filesystem::path(name), sharp_angle_deg);  // an absolute name stays
    } catch (const FileError& e) {
      r.fail(mesh, join(key, "mesh"), e.what());  // names the mesh file, as found from the tool file's folder
    }
    model.mesh_path = name;
    return model;
  }

  const std::string vkey = join(key, "vertices");
  const YAML::Node vertex_nodes = m["vertices"];
  if (!vertex_nodes.IsDefined())
    r.fail(m, vkey, "missing; give the model's `vertices` and `faces` inline, or a mesh file as `mesh`");
  if (vertex_nodes.IsNull()) r.fail(Reader::key_node(m, "vertices"), vkey, "has no value");
  if (!vertex_nodes.IsSequence() || vertex_nodes.size() < 3)
    r.fail(vertex_nodes, vkey, detail::concat("expected a list of at least 3 vertices [x, y, z], got ", Reader::kind(vertex_nodes)));
  std::vector<Eigen::Vector3d> vertices;
  for (std::size_t i = 0; i < vertex_nodes.size(); ++i) vertices.push_back(r.vec3(vertex_nodes[i], index(vkey, i)));

  // Polygons, fanned from their first vertex into triangles, none of which may lack an area
  // (it would have no normal to hide edges or make a silhouette with).
  const std::string fkey = join(key, "faces");
  const YAML::Node face_nodes = r.optional(m, key, "faces", "(the segments are then hidden by nothing)");
  const YAML::Node segment_nodes = r.optional(m, key, "segments", "(the edges then come from the faces)");
  if (!face_nodes.IsDefined() && !segment_nodes.IsDefined())
    r.fail(m, fkey, "missing; the edges come from the faces (or give them as `segments`)");
  std::vector<std::vector<int>> faces;
  std::vector<std::array<int, 3>> triangles;
  if (face_nodes.IsDefined()) {
    if (!face_nodes.IsSequence() || face_nodes.size() == 0)
      r.fail(face_nodes, fkey,
             detail::concat("expected a list of faces [i, j, k, ...] (vertex indices, counter-clockwise seen from "
                            "outside), got ",
                            Reader::kind(face_nodes)));
    for (std::size_t i = 0; i < face_nodes.size(); ++i) {
      const std::string k = index(fkey, i);
      const YAML::Node f = face_nodes[i];
      if (!f.IsSequence() || f.size() < 3)
        r.fail(f, k, detail::concat("expected a polygon of at least 3 vertex indices [i, j, k, ...], got ", Reader::kind(f)));
      std::vector<int> face = read_indices(r, f, k, vertices.size());
      for (std::size_t a = 0; a < face.size(); ++a)
        for (std::size_t b = a + 1; b < face.size(); ++b)
          if (face[a] == face[b])
            r.fail(f, k, detail::concat("vertex ", std::to_string(face[a]), " twice; a face has 3 or more distinct vertices"));
      for (std::size_t j = 1; j + 1 < face.size(); ++j) {
        const std::array<int, 3> t{face[0], face[j], face[j + 1]};
        const Eigen::Vector3d& p0 = vertices[static_cast<std::size_t>(t[0])];
        if ((vertices[static_cast<std::size_t>(t[1])] - p0).cross(vertices[static_cast<std::size_t>(t[2])] - p0).norm() < 1e-12)
          r.fail(f, k,
                 face.size() == 3
                     ? std::string("has no area: its vertices lie on one line")
                     : detail::concat("its triangle (", std::to_string(t[0]), ", ", std::to_string(t[1]), ", ",
                                      std::to_string(t[2]),
                                      ") has no area: those vertices lie on one line (a face is fanned from its "
                                      "first vertex; give convex polygons)"));
        triangles.push_back(t);
      }
      faces.push_back(std::move(face));
    }
  }

  std::vector<std::array<int, 2>> segments;
  if (segment_nodes.IsDefined()) {
    const std::string skey = join(key, "segments");
    if (!segment_nodes.IsSequence() || segment_nodes.size() == 0)
      r.fail(segment_nodes, skey, detail::concat("expected a list of segments [i, j] (vertex indices), got ", Reader::kind(segment_nodes)));
    for (std::size_t i = 0; i < segment_nodes.size(); ++i) {
      const std::string k = index(skey, i);
      const YAML::Node s = segment_nodes[i];
      if (!s.IsSequence() || s.size() != 2)
        r.fail(s, k, detail::concat("expected a segment [i, j] (two vertex indices), got ", Reader::kind(s)));
      const std::vector<int> ends = read_indices(r, s, k, vertices.size());
      if (ends[0] == ends[1]) r.fail(s, k, detail::concat("a segment from vertex ", std::to_string(ends[0]), " to itself"));
      for (std::size_t j = 0; j < segments.size(); ++j)
        if ((segments[j][0] == ends[0] && segments[j][1] == ends[1]) || (segments[j][0] == ends[1] && segments[j][1] == ends[0]))
          r.fail(s, k, detail::concat("the same segment as ", index(skey, j)));
      segments.push_back({ends[0], ends[1]});
    }
  }

  // Everything the builders check was checked above; what they find all the same is named
  // after the model.
  try {
    EdgeModel model = segment_nodes.IsDefined() ? edge_model_from_segments(std::move(vertices), segments, faces)
                                     : edge_model_from_mesh(std::move(vertices), std::move(triangles), sharp_angle_deg);
    model.sharp_angle_deg = sharp_angle_deg;
    return model;
  } catch (const std::invalid_argument& e) {
    r.fail(m, key, e.what());
  }
}

inline Tool read_tool(const Reader& r, const YAML::Node& root, const std::filesystem::path& base) {
  if (!root.IsDefined() || root.IsNull()) throw FileError(r.file(), "the tool file is empty");
  r.expect_map(root, "");
  r.only_keys(root, "", {"name", "markers", "model", "tip", "T_tool_imu"});
  Tool tool;
  // No name: the file's stem ("pointer.yaml" -> "pointer").
  if (const YAML::Node name = r.optional(root, "", "name", "(the tool is then named after its file)");
      name.IsDefined())
    tool.name = r.text(name, "name");
  else
    tool.name = std::filesystem::path(r.file()).stem().string();

  // Markers, an edge model, or both; a tool with neither could not be tracked.
  const bool has_model = root["model"].IsDefined();
  if (!has_model && !root["markers"].IsDefined())
    r.fail(root, "markers",
           "missing; a tool needs markers (spheres or ArUco), an edge model (`model:`, formats.md), or both");
  const YAML::Node markers = has_model ? r.optional(root, "", "markers", "(the tool is then tracked by its model alone)")
                                       : r.require(root, "", "markers");
  if (!markers.IsDefined()) {
    tool.kind = MarkerKind::none;
  } else if (markers.IsMap()) {
    if (read_kind(r, markers, "markers") == "spheres") {
      tool.kind = MarkerKind::spheres;
      tool.spheres = read_spheres(r, markers, "markers");
    } else {
      tool.kind = MarkerKind::aruco;
      tool.aruco.push_back(read_aruco(r, markers, "markers", false));
    }
  } else if (markers.IsSequence()) {
    if (markers.size() == 0) r.fail(markers, "markers", "the marker list is empty");
    tool.kind = MarkerKind::aruco;
    for (std::size_t i = 0; i < markers.size(); ++i) {
      const std::string key = index("markers", i);
      const YAML::Node m = markers[i];
      r.expect_map(m, key);
      if (read_kind(r, m, key) != "aruco")
        r.fail(m, join(key, "kind"), "a marker list holds ArUco markers only; spheres are one 'markers' map");
      ArucoMarker a = read_aruco(r, m, key, true);
      for (std::size_t j = 0; j < tool.aruco.size(); ++j) check_marker_pair(r, m, key, a, tool.aruco[j], j);
      tool.aruco.push_back(std::move(a));
    }
  } else {
    r.fail(markers, "markers",
           detail::concat("expected a map (one marker set) or a list of ArUco markers, got ",
                          Reader::kind(markers)));
  }

  // No tip: the tool origin (a reference body has no tip to speak of).
  if (const YAML::Node tip = r.optional(root, "", "tip", "for a tip at the tool origin"); tip.IsDefined())
    tool.tip = r.vec3(tip, "tip");
  // No IMU pose: an inertial sensor, if any, sits at the tool origin with the tool's axes.
  if (const YAML::Node imu = r.optional(root, "", "T_tool_imu", "(an IMU then sits at the tool origin, axes aligned)");
      imu.IsDefined())
    tool.T_tool_imu = read_pose(r, imu, "T_tool_imu");
  if (has_model) tool.model = read_model(r, r.require(root, "", "model"), base);
  return tool;
}

// parse_tool, with the folder that a mesh file's name is relative to.
inline Tool parse(std::string_view yaml_text, std::string_view name_for_errors, const std::filesystem::path& base) {
  const Reader reader(name_for_errors);
  const YAML::Node root = detail::load_yaml(yaml_text, std::filesystem::path(name_for_errors));
  try {
    return read_tool(reader, root, base);
  } catch (const FileError&) {
    throw;
  } catch (const YAML::Exception& e) {
    // yaml-cpp's own errors (a malformed tree it only notices when walked).
    throw FileError(name_for_errors, {}, e.mark.is_null() ? 0 : e.mark.line + 1, e.msg);
  } catch (const std::exception& e) {
    throw FileError(name_for_errors, detail::concat("cannot read: ", e.what()));
  }
}

}  // namespace detail::tool_yaml

// Parses a tool from YAML text (e.g. a default compiled into a program); errors name
// `name_for_errors` as the file, and a mesh file is found from the current folder. Throws
// FileError.
OTRACK_INLINE Tool parse_tool(std::string_view yaml_text, std::string_view name_for_errors) {
  return detail::tool_yaml::parse(yaml_text, name_for_errors, {});
}

// Reads a tool file; a mesh file it names is found from the tool file's folder. Throws
// FileError.
OTRACK_INLINE Tool load_tool(const std::filesystem::path& path) {
  return detail::tool_yaml::parse(detail::read_file_text(path), path.string(), path.parent_path());
}

// A tool as formats.md's YAML (the single-marker ArUco form when there is one marker at
// the tool origin, the list form otherwise; an edge model as its mesh file's name, or
// inline); parse_tool reads it back exactly.
OTRACK_INLINE std::string format_tool(const Tool& tool) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  auto vec = [&](const Eigen::Vector3d& v) {
    out << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
  };
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << tool.name;
  if (tool.kind != MarkerKind::none) out << YAML::Key << "markers" << YAML::Value;
  if (tool.kind == MarkerKind::none) {
    // An edge model alone (below).
  } else if (tool.kind == MarkerKind::spheres) {
    const auto& s = tool.spheres;
    out << YAML::BeginMap << YAML::Key << "kind" << YAML::Value << "spheres" << YAML::Key << "radius"
        << YAML::Value << s.radius;
    auto color = [&](const HsvRange& c) {
      out << YAML::BeginMap;
      out << YAML::Key << "hsv_low" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.low[0] << c.low[1]
          << c.low[2] << YAML::EndSeq;
      out << YAML::Key << "hsv_high" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.high[0] << c.high[1]
          << c.high[2] << YAML::EndSeq;
      out << YAML::EndMap;
    };
    if (s.colors.empty()) {
      out << YAML::Key << "color" << YAML::Value;
      color(s.color);
    } else {
      out << YAML::Key << "colors" << YAML::Value << YAML::BeginSeq;
      for (const HsvRange& c : s.colors) color(c);
      out << YAML::EndSeq;
    }
    out << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
    for (const auto& p : s.points) vec(p);
    out << YAML::EndSeq << YAML::EndMap;
  } else {
    const bool single =
        tool.aruco.size() == 1 && tool.aruco[0].T_tool_marker.isApprox(Eigen::Isometry3d::Identity(), 0.0);
    auto marker = [&](const ArucoMarker& m, bool with_pose) {
      out << YAML::BeginMap << YAML::Key << "kind" << YAML::Value << "aruco" << YAML::Key << "dictionary"
          << YAML::Value << m.dictionary << YAML::Key << "id" << YAML::Value << m.id << YAML::Key << "size"
          << YAML::Value << m.size;
      if (with_pose) {
        const Eigen::Quaterniond q(m.T_tool_marker.linear());
        const Eigen::Vector3d t = m.T_tool_marker.translation();
        out << YAML::Key << "T_tool_marker" << YAML::Value << YAML::Flow << YAML::BeginSeq << t.x() << t.y()
            << t.z() << q.x() << q.y() << q.z() << q.w() << YAML::EndSeq;
      }
      out << YAML::EndMap;
    };
    if (single) {
      marker(tool.aruco[0], false);
    } else {
      out << YAML::BeginSeq;
      for (const auto& m : tool.aruco) marker(m, true);
      out << YAML::EndSeq;
    }
  }
  out << YAML::Key << "tip" << YAML::Value;
  vec(tool.tip);
  if (!tool.T_tool_imu.isApprox(Eigen::Isometry3d::Identity(), 0.0)) {
    const Eigen::Quaterniond q(tool.T_tool_imu.linear());
    const Eigen::Vector3d t = tool.T_tool_imu.translation();
    out << YAML::Key << "T_tool_imu" << YAML::Value << YAML::Flow << YAML::BeginSeq << t.x() << t.y() << t.z() << q.x()
        << q.y() << q.z() << q.w() << YAML::EndSeq;
  }
  // The edge model: its mesh file's name, or the model inline. Inline, the faces are its
  // triangles; segments are written when its edges have no faces (it came from segments),
  // and otherwise follow from the faces again.
  if (const EdgeModel& m = tool.model; !m.mesh_path.empty() || !m.vertices.empty()) {
    out << YAML::Key << "model" << YAML::Value << YAML::BeginMap;
    if (!m.mesh_path.empty()) {
      out << YAML::Key << "mesh" << YAML::Value << m.mesh_path;
    } else {
      out << YAML::Key << "vertices" << YAML::Value << YAML::BeginSeq;
      for (const auto& v : m.vertices) vec(v);
      out << YAML::EndSeq;
      if (!m.triangles.empty()) {
        out << YAML::Key << "faces" << YAML::Value << YAML::BeginSeq;
        for (const auto& t : m.triangles) out << YAML::Flow << YAML::BeginSeq << t[0] << t[1] << t[2] << YAML::EndSeq;
        out << YAML::EndSeq;
      }
      const bool from_segments =
          std::any_of(m.edges.begin(), m.edges.end(), [](const EdgeModel::Edge& e) { return e.face0 < 0 && e.face1 < 0; });
      if (from_segments) {
        out << YAML::Key << "segments" << YAML::Value << YAML::BeginSeq;
        for (const auto& e : m.edges) out << YAML::Flow << YAML::BeginSeq << e.a << e.b << YAML::EndSeq;
        out << YAML::EndSeq;
      }
    }
    out << YAML::Key << "sharp_angle_deg" << YAML::Value << m.sharp_angle_deg;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

// Writes a tool file. Throws FileError.
OTRACK_INLINE void save_tool(const std::filesystem::path& path, const Tool& tool) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw FileError(path, "cannot open for writing");
  f << format_tool(tool);
  if (!f) throw FileError(path, "write error");
}

}  // namespace otrack
