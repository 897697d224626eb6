#pragma once
// A tool pose with its frames in its name, and an honest status.
//
// Convention (ViSP's cMo): T_a_b maps points from frame b into frame a, so
// p_camera = T_camera_tool * p_tool. Lengths in millimetres.

#include <cstdint>
#include <limits>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/frame.hpp>

namespace otrack {

enum class LostReason : std::uint8_t {
  none,                  // tracked
  no_markers,            // nothing marker-like in the frame
  too_few_markers,       // fewer markers than the method needs (hidden, left the view)
  no_consistent_match,   // markers seen, but no assignment fits the tool geometry
  reprojection_error,    // a pose was found but its RMS reprojection error is out of bounds
  implausible_pose,      // behind the camera, out of the working range, ...
  ambiguous,             // two poses explain the image equally well
  bad_frame,             // the frame could not be read or is empty
  uncertain,             // a filter's estimate, but too uncertain to pass for a pose (an IMU's, before it knows the speed)
};

constexpr std::string_view to_string(LostReason r) {
  switch (r) {
    case LostReason::none: return "none";
    case LostReason::no_markers: return "no_markers";
    case LostReason::too_few_markers: return "too_few_markers";
    case LostReason::no_consistent_match: return "no_consistent_match";
    case LostReason::reprojection_error: return "reprojection_error";
    case LostReason::implausible_pose: return "implausible_pose";
    case LostReason::ambiguous: return "ambiguous";
    case LostReason::bad_frame: return "bad_frame";
    case LostReason::uncertain: return "uncertain";
  }
  return "unknown";
}
inline constexpr int kLostReasonCount = 9;

// 6x6 covariance of the pose, tangent order (tx, ty, tz, rx, ry, rz): mm^2 and rad^2.
// t is the position of the tool origin in the camera frame; r is a small rotation of the
// tool about its origin, as a rotation vector in camera axes (applied on the left of R).
using PoseCovariance = Eigen::Matrix<double, 6, 6>;

struct ToolPose {
  Stamp stamp;
  Eigen::Isometry3d T_camera_tool = Eigen::Isometry3d::Identity();
  Eigen::Vector3d tip_camera = Eigen::Vector3d::Zero();  // the tool tip, camera frame, mm
  PoseCovariance covariance = PoseCovariance::Identity() * 1e6;
  double rms_reprojection_px = 0.0;
  int markers_used = 0;
  LostReason lost_reason = LostReason::no_markers;
  // A rig's pose (multiview/rig_spheres.hpp): the cameras that saw the markers used, the
  // fiducial registration error, and the tip's expected error (Fitzpatrick's TRE). Zero
  // cameras and NaN for a single camera's pose.
  int cameras = 0;
  double fre_mm = std::numeric_limits<double>::quiet_NaN();
  double tip_error_expected_mm = std::numeric_limits<double>::quiet_NaN();

  [[nodiscard]] bool tracked() const { return lost_reason == LostReason::none; }

  // The one way to make a tracked pose: the tool's pose, its tip (given in the tool frame)
  // carried into the camera frame, and what the estimator knows of its quality.
  static ToolPose tracked_pose(const Stamp& stamp, const Eigen::Isometry3d& T_camera_tool, const Eigen::Vector3d& tip_tool,
                               int markers_used, double rms_reprojection_px = 0.0,
                               const PoseCovariance& covariance = PoseCovariance::Identity() * 1e6) {
    ToolPose p;
    p.stamp = stamp;
    p.T_camera_tool = T_camera_tool;
    p.tip_camera = T_camera_tool * tip_tool;
    p.markers_used = markers_used;
    p.rms_reprojection_px = rms_reprojection_px;
    p.covariance = covariance;
    p.lost_reason = LostReason::none;
    return p;
  }

  // A lost pose keeps only its stamp and the reason: nothing that could be mistaken for a pose.
  static ToolPose lost(const Stamp& stamp, LostReason why, int markers_seen = 0) {
    ToolPose p;
    p.stamp = stamp;
    p.lost_reason = why;
    p.markers_used = markers_seen;
    return p;
  }
};

}  // namespace otrack
