#pragma once
// A rigid tool: markers at known places in its own frame, and a tip (formats.md).

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace otrack {

// An HSV range in OpenCV's units: H 0..179, S and V 0..255. A range with low H > high H
// wraps around 180 (reds).
struct HsvRange {
  std::array<int, 3> low{0, 0, 0};
  std::array<int, 3> high{179, 255, 255};
};

enum class MarkerKind { spheres, aruco };

struct SphereMarkers {
  double radius = 0.0;                // mm
  HsvRange color;
  std::vector<Eigen::Vector3d> points;  // sphere centres, tool frame, mm
};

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
};

}  // namespace otrack
