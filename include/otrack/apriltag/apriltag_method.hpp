#pragma once
// The planar-marker method with libapriltag's detector: source | AprilTagExtract |
// PlanarPose | Kalman (methods/planar_method.hpp), for tools whose markers are AprilTags.

#include <otrack/apriltag/apriltag_extract.hpp>
#include <otrack/methods/planar_method.hpp>

namespace otrack {

using AprilTagMethodOptions = PlanarMethodOptions<AprilTagExtractOptions>;

template <Source S>
auto apriltag_tracker(S source, const CameraModel& camera, const Tool& tool, const AprilTagMethodOptions& options = {}) {
  return planar_tracker<AprilTagExtract>(std::move(source), camera, tool, options);
}

}  // namespace otrack
