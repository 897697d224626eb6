#pragma once
// What a marker extractor reports: image measurements, in fixed-capacity containers.

#include <cstddef>

#include <Eigen/Core>

#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/static_vector.hpp>

namespace otrack {

// A connected region of classified pixels.
struct Blob {
  Eigen::Vector2d centroid{0.0, 0.0};  // pixels, sub-pixel, from first moments
  double area = 0.0;                   // pixels
  double roundness = 0.0;              // minor / major axis of the moment ellipse: 1 for a disc
  double fill = 0.0;                   // area / area of the moment ellipse: 1 when filled
  double radius = 0.0;                 // equivalent-disc radius, sqrt(area / pi)
  // E[m^2] / E[m]^2 of the squared Mahalanobis distance m of the pixels from the centroid:
  // 4/3 for any uniform ellipse (so for any sphere's image), 1.4 for any parallelogram (a
  // square patch, however turned), higher for a disc cut by an edge.
  double kurtosis = 0.0;
  int x_min = 0, y_min = 0, x_max = 0, y_max = 0;  // bounding box, inclusive (of the rows read: BlobLimits::max_rows)
  int color = -1;  // which of the tool's colours it was found in (SphereColors), -1: they look alike
};

inline constexpr std::size_t kMaxBlobs = 64;

struct BlobObservations {
  using observation_concept = observation_tag;
  Stamp stamp;
  StaticVector<Blob, kMaxBlobs> blobs;
  std::size_t dropped = 0;  // candidates that did not fit (more than kMaxBlobs)
};

}  // namespace otrack
