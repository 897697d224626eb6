#pragma once
// How an overlay at the end of a pipeline sees what came before the pose: taps, placed
// where the values flow, note them in an OverlayFeed that the caller owns.
//
//   otrack::OverlayFeed feed;   // outlives the pipeline
//   auto tracker = source | otrack::FrameTap{&feed} | HsvThreshold{...} | Blobs{...}
//                | otrack::BlobTap{&feed} | SpherePose{...} | otrack::Overlay{camera, &feed};
//
//   // The planar-marker method: MarkerTap between the extractor and the pose.
//   auto aruco = source | otrack::FrameTap{&feed} | ArucoExtract{tool, camera, {}, &state}
//              | otrack::MarkerTap{&feed} | PlanarPose{tool, camera, {}, &state}
//              | otrack::Overlay{camera, &feed};
//
// Cheap by design: FrameTap keeps a view of the frame, not a copy (a pipeline finishes a
// frame before it asks its source for the next, so the view is valid until the overlay
// has drawn); BlobTap and MarkerTap copy the fixed-capacity blob or marker set (no heap).
// Taps are sinks, so FrameTap before a thresholder leaves its fusion with Blobs intact; a
// tap between the thresholder and Blobs would not (any sink there writes the mask).

#include <cstdint>
#include <type_traits>

#include <otrack/planar/marker_observations.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/observations.hpp>

namespace otrack {

struct OverlayFeed {
  BgrFrame frame;           // a view: valid only while its frame is in the pipeline
  bool has_frame = false;
  BlobObservations blobs;
  bool has_blobs = false;
  MarkerObservations markers;  // planar markers (ArUco): corners and ids
  bool has_markers = false;

  // The frame, if it is the one of `sequence` (else the overlay draws on a blank canvas).
  [[nodiscard]] const BgrFrame* frame_of(std::uint64_t sequence) const {
    return has_frame && frame.stamp.sequence == sequence && !frame.image.empty() ? &frame : nullptr;
  }
  [[nodiscard]] const BlobObservations* blobs_of(std::uint64_t sequence) const {
    return has_blobs && blobs.stamp.sequence == sequence ? &blobs : nullptr;
  }
  [[nodiscard]] const MarkerObservations* markers_of(std::uint64_t sequence) const {
    return has_markers && markers.stamp.sequence == sequence ? &markers : nullptr;
  }
};

// Notes the frame (a view) for the overlay. A null feed: does nothing.
struct FrameTap {
  OverlayFeed* feed = nullptr;
  void consume(const BgrFrame& frame) const {
    if (feed == nullptr) return;
    feed->frame = frame;
    feed->has_frame = true;
  }
};
static_assert(Sink<FrameTap, BgrFrame>);
static_assert(!std::is_polymorphic_v<FrameTap>);

// Notes the blobs for the overlay. A null feed: does nothing.
struct BlobTap {
  OverlayFeed* feed = nullptr;
  void consume(const BlobObservations& blobs) const {
    if (feed == nullptr) return;
    feed->blobs = blobs;
    feed->has_blobs = true;
  }
};
static_assert(Sink<BlobTap, BlobObservations>);
static_assert(!std::is_polymorphic_v<BlobTap>);

// Notes the planar markers (corners and ids) for the overlay. A null feed: does nothing.
struct MarkerTap {
  OverlayFeed* feed = nullptr;
  void consume(const MarkerObservations& markers) const {
    if (feed == nullptr) return;
    feed->markers = markers;
    feed->has_markers = true;
  }
};
static_assert(Sink<MarkerTap, MarkerObservations>);
static_assert(!std::is_polymorphic_v<MarkerTap>);

}  // namespace otrack
