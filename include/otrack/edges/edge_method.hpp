#pragma once
// The edge method as a value: a whole tracker for a tool without markers, from a source, a
// camera, the tool (its edge model) and the pose to start from:
//
//   auto tracker = otrack::edge_tracker(otrack::VideoSource{"session.mp4"}, camera, tool, T_start,
//                                       {.range = {200, 600}})
//                | otrack::TumWriter{"session.tum"};
//
// is  source | EdgeTracker.  The tracker takes feedback too (core/prediction.hpp: a Kalman
// filter after it predicts the pose its moving edges start from), but the method does not
// add one: KLT and the tracker's own last velocity start it better. On the
// instrument_occluded scene, with a Kalman filter's prediction, the track was lost at frame
// 57 for good (56 of 150 frames); without, 134 of 150 (docs/results.md).

#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/edges/edge_tracker.hpp>
#include <otrack/methods/working_range.hpp>

namespace otrack {

struct EdgeMethodOptions {
  WorkingRange range{100.0, 2000.0};
  EdgeTrackerOptions tracker{};  // its min/max_depth_mm are taken from `range`
};

// The edge tracker of the method (its working range checked and applied). T_start: where
// to start (throws if no edge is in view from it); nothing: a tracker that reports every
// frame lost until it is given a start (for listing its parameters).
inline EdgeTracker edge_method_tracker(const CameraModel& camera, const Tool& tool,
                                       const std::optional<Eigen::Isometry3d>& T_start, EdgeMethodOptions options = {}) {
  if (tool.model.empty())
    throw std::invalid_argument("otrack::edge_tracker: tool '" + tool.name + "' has no edge model (formats.md, \"Edge model\")");
  options.range.check();
  options.tracker.min_depth_mm = options.range.min_mm;
  options.tracker.max_depth_mm = options.range.max_mm;
  EdgeTracker edges(tool, camera, options.tracker);
  if (T_start) edges.initialize(*T_start);
  return edges;
}

template <Source S>
auto edge_tracker(S source, const CameraModel& camera, const Tool& tool, const std::optional<Eigen::Isometry3d>& T_start,
                  EdgeMethodOptions options = {}) {
  return std::move(source) | edge_method_tracker(camera, tool, T_start, options);
}

}  // namespace otrack
