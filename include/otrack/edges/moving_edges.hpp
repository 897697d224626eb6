#pragma once
// Moving edges: at each control point, a one-dimensional search along the image normal for
// the gradient extremum of the expected polarity (Bouthemy's moving edges, as ViSP's vpMe
// uses them). The profile along the normal is sampled bilinearly, averaged over a few taps
// along the edge so that texture and noise count less than a straight step does; the edge
// is the strongest difference of neighbouring samples, placed where the profile crosses
// the middle of its two sides.
//
// Polarity: the sign of the step from the side of the face toward the camera to the other
// side. Each edge keeps one per sixteenth of its length (the background behind a silhouette
// changes along it), learned from the frames it was tracked in; where none is known yet,
// either sign is taken.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <otrack/edges/visible_edges.hpp>

namespace otrack {

struct MovingEdgeOptions {
  int range_px = 12;          // searched on each side of the predicted edge
  int tangent_taps = 2;       // on each side along the edge, 1 px apart
  double min_gradient = 6.0;  // grey levels per pixel: weaker is no edge
};

struct EdgeMatch {
  bool found = false;
  double offset = 0.0;     // along the control point's normal, pixels (sub-pixel)
  double gradient = 0.0;   // signed, grey levels per pixel
};

// Polarities per edge and bin: +1, -1, or 0 (not known).
using EdgePolarity = std::vector<std::array<std::int8_t, kEdgeBins>>;

namespace detail {

// Bilinear grey level of a CV_8UC1 image at (x, y) in the image's own pixels; the caller
// keeps (x, y) at least one pixel inside.
inline float bilinear(const cv::Mat& gray, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const std::uint8_t* r0 = gray.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = r0 + gray.step[0];
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

}  // namespace detail

// Searches every control point. `gray` is a crop of the frame whose top-left pixel is at
// `origin` in frame pixels; points whose search line leaves the crop are not found.
inline void search_moving_edges(const cv::Mat& gray, const Eigen::Vector2d& origin, std::span<const ControlPoint> points,
                                const EdgePolarity& polarity, const MovingEdgeOptions& o, std::vector<EdgeMatch>& out) {
  out.assign(points.size(), EdgeMatch{});
  const int R = o.range_px, taps = o.tangent_taps;
  std::array<float, 128> profile{};  // grey level at offsets -R-1 .. R+1
  std::array<float, 128> grad{};
  if (2 * R + 3 > static_cast<int>(profile.size())) return;
  const double reach = R + 1 + taps + 1;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const ControlPoint& cp = points[i];
    const Eigen::Vector2d p = cp.pixel - origin;
    if (p.x() - reach < 0.0 || p.y() - reach < 0.0 || p.x() + reach >= gray.cols - 1 || p.y() + reach >= gray.rows - 1) continue;
    const Eigen::Vector2d n = cp.normal, t(-n.y(), n.x());
    for (int k = -R - 1; k <= R + 1; ++k) {
      float sum = 0.0f;
      for (int j = -taps; j <= taps; ++j) {
        const Eigen::Vector2d q = p + k * n + j * t;
        sum += detail::bilinear(gray, q.x(), q.y());
      }
      profile[static_cast<std::size_t>(k + R + 1)] = sum / static_cast<float>(2 * taps + 1);
    }
    // Differences of neighbouring samples, at half-pixel offsets k + 1/2: a step lies in
    // one or two of them, while a central difference would mix in the shading slope on
    // one side and pull the edge toward it (a round shaft's outline moved 0.3 px inward).
    const int H = 2 * R + 2;  // offsets -R - 1/2 .. R + 1/2
    for (int j = 0; j < H; ++j) grad[static_cast<std::size_t>(j)] = profile[static_cast<std::size_t>(j + 1)] - profile[static_cast<std::size_t>(j)];
    const int want = cp.edge < static_cast<int>(polarity.size()) ? polarity[static_cast<std::size_t>(cp.edge)][static_cast<std::size_t>(cp.bin)] : 0;
    int best = 0;
    bool any = false;
    float best_score = 0.0f;
    for (int j = 0; j < H; ++j) {
      const float g = grad[static_cast<std::size_t>(j)];
      if (want != 0 && (g > 0.0f) != (want > 0)) continue;
      const float a = std::abs(g);
      if (a < o.min_gradient) continue;
      // A local extremum of |g|, and the strongest, with nearer ones preferred a little.
      const float before = j > 0 ? std::abs(grad[static_cast<std::size_t>(j - 1)]) : 0.0f;
      const float after = j + 1 < H ? std::abs(grad[static_cast<std::size_t>(j + 1)]) : 0.0f;
      if (a < before || a < after) continue;
      const double offset = j - R - 0.5;
      const float score = a * (1.0f - 0.25f * static_cast<float>(std::abs(offset) / (R + 0.5)));
      if (!any || score > best_score) {
        best_score = score;
        best = j;
        any = true;
      }
    }
    if (!any) continue;
    // Sub-pixel: where the profile crosses the middle of the levels on either side of the
    // step (one sample beyond each end of it). On an area-sampled step that is the edge
    // itself; the peak of the difference would lean toward a shading slope.
    const int ja = std::max(0, best - 1), jb = std::min(2 * R + 2, best + 2);
    const float mid = 0.5f * (profile[static_cast<std::size_t>(ja)] + profile[static_cast<std::size_t>(jb)]);
    const float p0 = profile[static_cast<std::size_t>(best)], p1 = profile[static_cast<std::size_t>(best + 1)];
    const double frac = std::abs(p1 - p0) > 1e-6f ? std::clamp(static_cast<double>((mid - p0) / (p1 - p0)), 0.0, 1.0) : 0.5;
    EdgeMatch& m = out[i];
    m.found = true;
    m.offset = best - R - 1 + frac;
    m.gradient = grad[static_cast<std::size_t>(best)];
  }
}

// Learns the polarities from the matches the pose kept (inlier[i]): the sign seen most in
// each bin replaces what was there, and a bin that was searched but kept no match forgets
// its sign (the background behind an outline changed, or another face now looks at the
// camera): a wrong polarity would otherwise never find its edge again.
// `votes` and `searched` are scratch, kept by the caller (no allocation per frame once warm).
inline void update_polarity(std::span<const ControlPoint> points, std::span<const EdgeMatch> matches,
                            std::span<const std::uint8_t> inlier, std::size_t edges, EdgePolarity& polarity,
                            std::vector<std::array<int, kEdgeBins>>& votes, std::vector<std::array<int, kEdgeBins>>& searched) {
  polarity.resize(edges);
  votes.assign(edges, {});
  searched.assign(edges, {});
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto e = static_cast<std::size_t>(points[i].edge), b = static_cast<std::size_t>(points[i].bin);
    ++searched[e][b];
    if (matches[i].found && inlier[i]) votes[e][b] += matches[i].gradient > 0.0 ? 1 : -1;
  }
  for (std::size_t e = 0; e < edges; ++e)
    for (std::size_t b = 0; b < static_cast<std::size_t>(kEdgeBins); ++b) {
      const int v = votes[e][b];
      if (v != 0)
        polarity[e][b] = static_cast<std::int8_t>(v > 0 ? 1 : -1);
      else if (searched[e][b] > 0)
        polarity[e][b] = 0;
    }
}

}  // namespace otrack
