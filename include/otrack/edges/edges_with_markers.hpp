#pragma once
// Edges started by markers: a tool that carries markers and has an edge model. The marker
// method's pose (a sphere or planar chain without a source, core/branches.hpp's Chain)
// initialises the edge tracker whenever the edges are not tracking, so that a lost track
// re-initialises by the same means; while they track, the edges' pose (with KLT) is the
// one given out, and it keeps going where the markers are hidden.
//
//   auto tracker = source | otrack::EdgesWithMarkers{otrack::chain(otrack::ArucoExtract{tool, camera},
//                                                                  otrack::PlanarPose{tool, camera}),
//                                                    otrack::EdgeTracker{tool, camera}};

#include <string_view>
#include <utility>

#include <otrack/core/frame.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/edges/edge_tracker.hpp>

namespace otrack {

template <class Markers>
class EdgesWithMarkers {
 public:
  EdgesWithMarkers(Markers markers, EdgeTracker edges) : markers_(std::move(markers)), edges_(std::move(edges)) {}

  ToolPose process(const Frame<Bgr8>& frame) {
    if (!edges_.tracking()) {
      const ToolPose m = markers_.process(frame);
      if (m.tracked()) edges_.reinitialize(m);
    }
    return edges_.process(frame);
  }

  // The marker chain's parameters and the edge tracker's (edges.*), at this level.
  template <class F>
  void for_each_part(F&& f) {
    f(std::string_view{}, markers_);
    f(std::string_view{}, edges_);
  }

  [[nodiscard]] const EdgeTracker& edges() const { return edges_; }
  Markers& markers() { return markers_; }

 private:
  Markers markers_;
  EdgeTracker edges_;
};

}  // namespace otrack
