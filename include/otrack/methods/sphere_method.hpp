#pragma once
// The sphere method as a value: a whole tracker from a source, a camera, a tool and one
// options struct with one working range,
//
//   auto tracker = otrack::sphere_tracker(otrack::VideoSource{"session.mp4"}, camera, tool,
//                                         {.range = {200, 500}})
//                | otrack::CsvLog{"session.csv"};
//
// which is the same pipeline as writing the stages out, with the numbers that follow from
// the tool and the camera worked out by otrack:
//
//   auto tracker = source | otrack::HsvThreshold{tool.spheres.color}
//                | otrack::WindowedBlobs{otrack::sphere_blob_limits(tool, camera), tool, camera}
//                | otrack::SpherePose{tool, camera} | otrack::Kalman{};
//
// WindowedBlobs is Blobs that, while Kalman predicts the tool, reads only a window around
// each sphere (markers/sphere_windows.hpp); `windows.enabled = false` searches every frame
// whole.

#include <algorithm>
#include <cmath>
#include <numbers>

#include <stdexcept>
#include <string>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/markers/sphere_windows.hpp>
#include <otrack/methods/working_range.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

namespace otrack {

// The rows a tall sphere is measured on (BlobLimits::max_rows): about 48 to 71 of its rows,
// as the coarse grid sees its height.
inline constexpr int kSphereRows = 48;

// Blob bounds for spheres of the tool's radius inside the pose stage's working range, and
// the coarse grid step: a sphere at the far end must still be two grid steps across.
inline BlobLimits sphere_blob_limits(const Tool& tool, const CameraModel& camera,
                                     const SpherePoseOptions& options = {}) {
  const double f = std::sqrt(camera.fx() * camera.fy());
  const double r = tool.spheres.radius;
  const double r_far = f * r / options.max_depth_mm;
  const double r_near = f * r / std::max(options.min_depth_mm, 2.0 * r);
  BlobLimits limits;
  // A quarter of the far sphere's disc (noise eats its rim), at least a few pixels.
  limits.min_area = std::max(6.0, 0.25 * std::numbers::pi * r_far * r_far);
  // Lens distortion and the off-axis stretch enlarge the disc: allow 1.5x its radius.
  limits.max_area = std::numbers::pi * (1.5 * r_near) * (1.5 * r_near);
  limits.min_roundness = options.min_roundness;
  limits.min_fill = options.min_fill;
  limits.max_kurtosis = options.max_kurtosis;
  // Capped where the coarse pass no longer gains: its margins grow with the step.
  limits.decimation = std::clamp(static_cast<int>(r_far), 1, 16);
  // A sphere 2 x 48 rows tall or more is measured on every s-th row and pixel, so its
  // cost stops growing with its size: while tracking, a 3840x2160 frame costs 1.1x a 1280x720
  // one, for 3840x2160's accuracy near 1920x1080's (docs/results.md, "Sphere search windows";
  // blobs.max_rows 0 reads every row).
  limits.max_rows = kSphereRows;
  return limits;
}

struct SphereMethodOptions {
  WorkingRange range{};
  // The pose stage's other settings; its min/max_depth_mm are taken from `range`.
  SpherePoseOptions pose{};
  KalmanOptions filter{};
  SphereWindowOptions windows{};  // search windows while tracking (enabled by default)
};

// HsvThreshold | WindowedBlobs (fused with it, windows from Kalman's prediction) | SpherePose
// | Kalman after `source`.
template <Source S>
auto sphere_tracker(S source, const CameraModel& camera, const Tool& tool, SphereMethodOptions options = {}) {
  if (tool.kind != MarkerKind::spheres)
    throw std::invalid_argument("otrack::sphere_tracker: tool '" + tool.name + "' carries no spheres");
  options.range.check();
  SpherePoseOptions pose = options.pose;
  pose.min_depth_mm = options.range.min_mm;
  pose.max_depth_mm = options.range.max_mm;
  return std::move(source) | HsvThreshold{tool.spheres.color} |
         WindowedBlobs{sphere_blob_limits(tool, camera, pose), tool, camera, options.windows} |
         SpherePose{tool, camera, pose} | Kalman{options.filter};
}

}  // namespace otrack
