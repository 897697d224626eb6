#pragma once
// The edge method as a value: a whole tracker for a tool without markers, from a source, a
// camera, the tool (its edge model) and the pose to start from:
//
//   auto tracker = otrack::edge_tracker(otrack::VideoSource{"session.mp4"}, camera, tool, T_start,
//                                       {.range = {200, 600}})
//                | otrack::TumWriter{"session.tum"};
//
// is  source | EdgeTracker | Kalman,  with the filter's prediction fed back to the edge
// tracker (core/prediction.hpp) as the pose its moving edges start from. The filter passes
// the measured poses on unchanged by default (filter.smooth = false): the edges' pose is
// already the fusion of edges and KLT.

#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/edges/edge_tracker.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/methods/working_range.hpp>

namespace otrack {

struct EdgeMethodOptions {
  WorkingRange range{100.0, 2000.0};
  EdgeTrackerOptions tracker{};  // its min/max_depth_mm are taken from `range`
  KalmanOptions filter{.smooth = false};
};

template <Source S>
auto edge_tracker(S source, const CameraModel& camera, const Tool& tool, const Eigen::Isometry3d& T_start,
                  EdgeMethodOptions options = {}) {
  if (tool.model.empty())
    throw std::invalid_argument("otrack::edge_tracker: tool '" + tool.name + "' has no edge model (formats.md, \"Edge model\")");
  options.range.check();
  options.tracker.min_depth_mm = options.range.min_mm;
  options.tracker.max_depth_mm = options.range.max_mm;
  EdgeTracker edges(tool, camera, options.tracker);
  edges.initialize(T_start);
  return std::move(source) | std::move(edges) | Kalman{options.filter};
}

}  // namespace otrack
