#pragma once
// What a planar-marker extractor reports: the four corners of every tool marker it found,
// in a fixed-capacity set (no heap).

#include <array>
#include <cstddef>

#include <Eigen/Core>

#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/static_vector.hpp>

namespace otrack {

// No square marker fits in fewer pixels a side (a 4x4 marker with its border is 6 cells),
// and the detectors fail on less: OpenCV's asserts on a 1-pixel image, libapriltag crashes.
inline constexpr int kMinMarkerSearchSide = 8;

inline constexpr std::size_t kMaxToolMarkers = 16;

// One decoded marker: its id, which of the tool's markers it is, and its corners in
// detection order (formats.md), pixels of the full frame.
struct MarkerCorners {
  int id = 0;
  int marker = 0;  // index into Tool::aruco
  std::array<Eigen::Vector2d, 4> corners{};
};

struct MarkerObservations {
  using observation_concept = observation_tag;
  Stamp stamp;
  StaticVector<MarkerCorners, kMaxToolMarkers> markers;
  int foreign = 0;       // decoded markers whose id the tool does not define (dropped)
  int duplicates = 0;    // a tool id decoded more than once: dropped, never guessed between
  bool windowed = false; // found inside a search window (else: the full frame)
};

// Adds one decoded tool marker. The same tool marker decoded twice: one of them is not the
// tool's and nothing says which, so it is dropped and counted, never guessed.
inline void add_decoded_marker(MarkerObservations& out, const MarkerCorners& found) {
  for (MarkerCorners& m : out.markers)
    if (m.marker == found.marker) {
      m = out.markers.back();
      out.markers.pop_back();
      ++out.duplicates;
      return;
    }
  if (out.markers.size() < out.markers.capacity()) out.markers.push_back(found);
}

}  // namespace otrack
