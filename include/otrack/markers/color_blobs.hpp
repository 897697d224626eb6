#pragma once
// A sphere tool's blobs in one frame, each labelled with its colour: for spheres told apart
// by colour (the JHU tracker's markers), one threshold per colour, each fused with the blob
// extractor (markers/blobs.hpp); Blob::color says which colour of the tool's SphereColors
// the blob is. For spheres that look alike it is the one fused pass, blobs unlabelled (-1).
//
//   otrack::ColorBlobs blobs{tool.spheres, otrack::sphere_blob_limits(tool, camera)};
//   otrack::BlobObservations obs = blobs.process(frame);
//
// Each colour reads the frame once (with `decimation`, its coarse grid once and the frame
// only around what it found there), so a four-colour tool costs about four coarse passes.
// Each colour keeps at most its share of the kMaxBlobs slots, so that clutter in one colour
// cannot crowd out the spheres of the others (what is left out is counted in `dropped`).

#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/observations.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

namespace otrack {

class ColorBlobs {
 public:
  ColorBlobs(const SphereMarkers& spheres, BlobLimits limits) : blobs_(limits) {
    const SphereColors c = sphere_colors(spheres);
    labelled_ = !spheres.colors.empty();
    for (const HsvRange& range : c.colors) thresholds_.emplace_back(range);
  }

  [[nodiscard]] const BlobLimits& limits() const { return blobs_.limits(); }
  BlobLimits& limits() { return blobs_.limits(); }
  // The thresholds, one per colour, in SphereColors order.
  [[nodiscard]] const std::vector<HsvThreshold>& thresholds() const { return thresholds_; }

  // Parameters by name: blobs.*, and threshold.* (one colour) or color0.threshold.*, ...
  template <class F>
  void for_each_part(F&& f) {
    f(std::string_view{}, blobs_);
    for (std::size_t k = 0; k < thresholds_.size(); ++k)
      f(std::string_view{labelled_ ? "color" + std::to_string(k) : std::string()}, thresholds_[k]);
  }

  BlobObservations process(const BgrFrame& frame) {
    if (!labelled_) return blobs_.process_fused(frame, thresholds_.front());
    BlobObservations out;
    out.stamp = frame.stamp;
    const std::size_t share = kMaxBlobs / thresholds_.size();
    for (std::size_t k = 0; k < thresholds_.size(); ++k) {
      const BlobObservations one = blobs_.process_fused(frame, thresholds_[k]);
      out.dropped += one.dropped;
      for (std::size_t i = 0; i < one.blobs.size(); ++i) {
        Blob b = one.blobs[i];
        b.color = static_cast<int>(k);
        if (i >= share || !out.blobs.push_back(b)) ++out.dropped;
      }
    }
    return out;
  }

 private:
  Blobs blobs_;
  std::vector<HsvThreshold> thresholds_;
  bool labelled_ = false;
};
static_assert(MarkerExtractor<ColorBlobs, BgrFrame>);
static_assert(!std::is_polymorphic_v<ColorBlobs>);

}  // namespace otrack
