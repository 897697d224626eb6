#pragma once
// Ground truth of a frame: where each tool really was and which of its markers could be
// seen. Synthetic scenes work it out from their geometry (synth/scene.hpp); recordings read
// it from files (metrics/truth.hpp); the accuracy metrics score poses against it.

#include <cstdint>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/box.hpp>
#include <otrack/core/static_vector.hpp>

namespace otrack {

// What really happened in one frame, for one tool.
struct ToolTruth {
  Eigen::Isometry3d T_camera_tool = Eigen::Isometry3d::Identity();
  Eigen::Vector3d tip_camera = Eigen::Vector3d::Zero();
  // Bit i: marker i is entirely seen (inside the image, hidden by no occluder, sphere or
  // marker; an ArUco marker must also face the camera).
  std::uint32_t visible_mask = 0;
  // Bit i: some part of marker i is seen (a detector may find it, with a biased centre).
  std::uint32_t partly_visible_mask = 0;
  int marker_count = 0;
  bool fully_visible = false;  // every marker visible
  // The image box of the tool's markers, hidden ones too (core/tool_box.hpp); empty when
  // the tool is out of view. Synthetic scenes and box files (boxes.csv) give it.
  std::optional<Box> box;
};

struct FrameTruth {
  double timestamp = 0.0;
  std::uint64_t sequence = 0;
  int camera_id = 0;
  StaticVector<ToolTruth, 4> tools;
};

}  // namespace otrack
