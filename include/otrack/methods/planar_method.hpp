#pragma once
// The planar-marker method as a value: a whole tracker from a source, a camera, a tool and
// one options struct with one working range. ArUco (OpenCV) and AprilTag (libapriltag,
// otrack/apriltag.hpp) share every stage but the extractor:
//
//   auto tracker = otrack::aruco_tracker(otrack::VideoSource{"session.mp4"}, camera, tool,
//                                        {.range = {200, 800}})
//                | otrack::CsvLog{"session.csv"};
//
// is  source | ArucoExtract | PlanarPose | Kalman,  with the filter's prediction fed back to
// the extractor (search windows) and to the pose stage (the choice between mirror poses)
// through the pipeline (core/prediction.hpp): no state to own, nothing to wire.
//
// Included by otrack/aruco.hpp (not otrack/methods.hpp, which a sphere tracker includes:
// OpenCV's aruco headers are not its business).

#include <algorithm>
#include <cstdint>
#include <string_view>

#include <otrack/aruco/aruco_extract.hpp>
#include <otrack/planar/planar_pose.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/methods/working_range.hpp>

namespace otrack {

// An AprilTag family as OpenCV names it (formats.md: DICT_APRILTAG_36h11, ...).
inline bool is_apriltag_family(std::string_view dictionary) { return dictionary.starts_with("DICT_APRILTAG_"); }

enum class PlanarDetector : std::uint8_t { aruco, apriltag };

// The detector a tool's markers call for: libapriltag when every marker is an AprilTag
// (OpenCV 4.6 decodes rendered AprilTags in under half the frames), else OpenCV's ArUco.
inline PlanarDetector planar_detector_for(const Tool& tool) {
  const bool all_apriltag = !tool.aruco.empty() && std::all_of(tool.aruco.begin(), tool.aruco.end(), [](const ArucoMarker& m) {
    return is_apriltag_family(m.dictionary);
  });
  return all_apriltag ? PlanarDetector::apriltag : PlanarDetector::aruco;
}

template <class ExtractOptions>
struct PlanarMethodOptions {
  WorkingRange range{50.0, 3000.0};
  ExtractOptions extract{};
  // The pose stage's other settings; its min/max_depth_mm are taken from `range`.
  PlanarPoseOptions pose{};
  KalmanOptions filter{};
};
using ArucoMethodOptions = PlanarMethodOptions<ArucoExtractOptions>;

// The pose stage's settings of the method: its own, with the working range's depths
// (the range checked first).
template <class ExtractOptions>
PlanarPoseOptions planar_pose_options(const PlanarMethodOptions<ExtractOptions>& options) {
  options.range.check();
  PlanarPoseOptions pose = options.pose;
  pose.min_depth_mm = options.range.min_mm;
  pose.max_depth_mm = options.range.max_mm;
  return pose;
}

// source | Extract | PlanarPose | Kalman, for any planar-marker extractor (ArucoExtract,
// AprilTagExtract) constructible from (tool, camera, options.extract).
template <class Extract, Source S, class ExtractOptions>
auto planar_tracker(S source, const CameraModel& camera, const Tool& tool,
                    const PlanarMethodOptions<ExtractOptions>& options) {
  return std::move(source) | Extract{tool, camera, options.extract} | PlanarPose{tool, camera, planar_pose_options(options)} |
         Kalman{options.filter};
}

template <Source S>
auto aruco_tracker(S source, const CameraModel& camera, const Tool& tool, const ArucoMethodOptions& options = {}) {
  return planar_tracker<ArucoExtract>(std::move(source), camera, tool, options);
}

}  // namespace otrack
