#pragma once
// A rigid tool: markers at known places in its own frame, or an edge model, and a tip
// (formats.md).

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/edge_model.hpp>

namespace otrack {

// An HSV range in OpenCV's units: H 0..179, S and V 0..255. A range with low H > high H
// wraps around 180 (reds).
struct HsvRange {
  std::array<int, 3> low{0, 0, 0};
  std::array<int, 3> high{179, 255, 255};
  friend bool operator==(const HsvRange&, const HsvRange&) = default;
};

// none: a tool without markers, tracked by its edge model alone.
enum class MarkerKind { spheres, aruco, none };

struct SphereMarkers {
  double radius = 0.0;                // mm
  HsvRange color;                     // every sphere's, when `colors` is empty
  // Spheres told apart by colour (the JHU tracker's markers): one range per sphere, in the
  // order of `points`. Empty: every sphere has `color`, and they look alike.
  std::vector<HsvRange> colors;
  std::vector<Eigen::Vector3d> points;  // sphere centres, tool frame, mm
};

// The colours a tool's spheres come in, each once (in order of first use), and which of
// them each sphere has: sphere[i] indexes `colors`, or is -1 for spheres that look alike
// (then `colors` holds the one common colour).
struct SphereColors {
  std::vector<HsvRange> colors;
  std::vector<int> sphere;
};

inline SphereColors sphere_colors(const SphereMarkers& s) {
  if (!s.colors.empty() && s.colors.size() != s.points.size())
    throw std::invalid_argument("otrack::sphere_colors: " + std::to_string(s.colors.size()) + " sphere colours for " +
                                std::to_string(s.points.size()) + " spheres; give one per sphere, or none");
  SphereColors out;
  if (s.colors.empty()) {
    out.colors = {s.color};
    out.sphere.assign(s.points.size(), -1);
    return out;
  }
  for (const HsvRange& c : s.colors) {
    std::size_t k = 0;
    while (k < out.colors.size() && !(out.colors[k] == c)) ++k;
    if (k == out.colors.size()) out.colors.push_back(c);
    out.sphere.push_back(static_cast<int>(k));
  }
  return out;
}

struct ArucoMarker {
  std::string dictionary;  // cv::aruco predefined dictionary name, e.g. DICT_4X4_50
  int id = 0;
  double size = 0.0;       // side of the black square, mm
  Eigen::Isometry3d T_tool_marker = Eigen::Isometry3d::Identity();
};

struct Tool {
  std::string name;
  MarkerKind kind = MarkerKind::spheres;
  SphereMarkers spheres;             // when kind == spheres
  std::vector<ArucoMarker> aruco;    // when kind == aruco (one or more markers)
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();  // tool frame, mm
  // Where an inertial sensor sits on the tool (filter/imu_filter.hpp): its axes and origin
  // in the tool frame. Identity: at the tool origin, axes aligned (the file's default).
  Eigen::Isometry3d T_tool_imu = Eigen::Isometry3d::Identity();
  // Its edge model (core/edge_model.hpp), for edge tracking; empty when the file gives none.
  EdgeModel model;
};

}  // namespace otrack
