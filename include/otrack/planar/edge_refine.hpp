#pragma once
// Marker corners from the square's four edges: each edge located to a fraction of a pixel
// along many profiles across it (long ones first, to reach across motion blur, then short
// ones), straightened by undoing the lens distortion, fitted with a line; each corner is
// where two lines meet.
//
// Why: cornerSubPix (OpenCV's CORNER_REFINE_SUBPIX) pulls a convex corner 0.1-0.2 px toward
// the inside of the square (test_synth_aruco), so the square looks smaller and the pose
// sits too far away; an edge is measured along its whole length, where it is straight and
// unbiased, and a corner from two lines inherits that.
//
// Each profile runs across the edge from the black border cell (inside) into the white
// quiet zone; the edge is where the integral of darkness says the step is (for a step
// blurred symmetrically, exact, and averaging the noise of every sample).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include <otrack/core/camera.hpp>

namespace otrack {

struct EdgeRefineOptions {
  double profile_half_px = 3.0;  // profile half-length across the edge (capped by the cell size)
  double profile_step_px = 0.5;
  double sample_spacing_px = 2.0;  // between profiles along an edge
  double blurred_half_px = 12.0;   // the first fit's profiles: across a motion-blurred edge (capped by the cell size)
  int blurred_profiles = 8;        // per edge in the first fit (its samples twice profile_step_px apart)
  int max_profiles = 24;           // per edge (at most 24)
  double max_shift_px = 2.0;       // a corner that moves more than this (the first fit: plus its reach) keeps its old place
};

namespace detail {

// Bilinear grey value at (x, y) of a CV_8UC1 or CV_8UC3 (BGR) image; x, y must be inside.
inline double grey_at(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  auto px = [&](int xx, int yy) -> double {
    const std::uint8_t* p = img.ptr<std::uint8_t>(yy);
    if (img.channels() == 1) return p[xx];
    const std::uint8_t* q = p + 3 * xx;
    return 0.114 * q[0] + 0.587 * q[1] + 0.299 * q[2];
  };
  const double top = (1 - fx) * px(x0, y0) + fx * px(x0 + 1, y0);
  const double bottom = (1 - fx) * px(x0, y0 + 1) + fx * px(x0 + 1, y0 + 1);
  return (1 - fy) * top + fy * bottom;
}

}  // namespace detail

namespace detail {

// One fit of the four edges with profiles of half-length R (px) across them: the refined
// corners, or nothing if an edge cannot be measured or a corner would move more than
// max_shift_px. `ramp_px` gets the width of the widest edge's grey ramp (its profiles'
// median of the step divided by its steepest slope): about 2 px for a sharp edge, the blur
// streak across a blurred one (motion blurs the edges across the motion, not those along it).
struct EdgeFit {
  double half_px;       // R: profiles run over [-R, R] across the edge
  double step_px;       // between samples along a profile
  int profiles;         // per edge, at most 24
  double spacing_px;    // between profiles along an edge
  double max_shift_px;  // a corner that would move more fails the fit
};

inline std::optional<std::array<Eigen::Vector2d, 4>> fit_edges(const cv::Mat& image, const CameraModel& camera,
                                                                const std::array<Eigen::Vector2d, 4>& corners,
                                                                const EdgeFit& fit, double* ramp_px = nullptr) {
  const double R = fit.half_px;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < 4; ++k) centre += 0.25 * corners[k];
  std::array<Eigen::Vector3d, 4> lines;  // a x + b y + c = 0 in normalised undistorted coordinates
  double widest = 0.0;                   // of the edges' median ramps
  for (std::size_t k = 0; k < 4; ++k) {
    std::array<double, 24> ramps{};
    std::size_t n_ramps = 0;
    const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % 4];
    const double L = (b - a).norm();
    const Eigen::Vector2d d = (b - a) / L;
    Eigen::Vector2d n(d.y(), -d.x());
    if (n.dot(centre - 0.5 * (a + b)) > 0.0) n = -n;  // outward: from the black border into the white
    const double t0 = (R + 2.0) / L, t1 = 1.0 - t0;
    if (t1 <= t0) return std::nullopt;
    const int count = std::clamp(static_cast<int>((t1 - t0) * L / fit.spacing_px), 2, std::min(fit.profiles, 24));
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    std::array<Eigen::Vector2d, 24> pts;
    int used = 0;
    const int m = std::clamp(static_cast<int>(std::lround(2.0 * R / fit.step_px)), 6, 63);
    const double ds = 2.0 * R / m;
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector2d base = a + (b - a) * (t0 + (t1 - t0) * (i + 0.5) / count);
      const Eigen::Vector2d lo = base - n * R, hi = base + n * R;
      if (std::min({lo.x(), hi.x(), lo.y(), hi.y()}) < 0.0 || std::max(lo.x(), hi.x()) > image.cols - 2.0 ||
          std::max(lo.y(), hi.y()) > image.rows - 2.0)
        continue;
      std::array<double, 64> v{};
      for (int s = 0; s <= m; ++s)
        v[static_cast<std::size_t>(s)] = grey_at(image, lo.x() + (hi.x() - lo.x()) * s / m, lo.y() + (hi.y() - lo.y()) * s / m);
      const double dark = (v[0] + v[1] + v[2]) / 3.0;
      const double bright = (v[static_cast<std::size_t>(m)] + v[static_cast<std::size_t>(m - 1)] + v[static_cast<std::size_t>(m - 2)]) / 3.0;
      if (bright - dark < 20.0) continue;  // no clean step here (a shadow, an occluder)
      // Trapezoid integral of darkness over [-R, R]: the dark stretch is edge + R long.
      double integral = 0.0, steepest = 0.0;
      for (int s = 0; s <= m; ++s) {
        const double w = (s == 0 || s == m) ? 0.5 : 1.0;
        integral += w * std::clamp((bright - v[static_cast<std::size_t>(s)]) / (bright - dark), 0.0, 1.0) * ds;
        if (ramp_px && s >= 1) steepest = std::max(steepest, (v[static_cast<std::size_t>(s)] - v[static_cast<std::size_t>(s - 1)]) / ds);
      }
      if (steepest > 0.0) ramps[n_ramps++] = (bright - dark) / steepest;
      const double edge = integral - R;
      const Eigen::Vector2d p = camera.undistort(base + n * edge);
      pts[static_cast<std::size_t>(used++)] = p;
      mean += p;
    }
    if (used < 2) return std::nullopt;
    if (n_ramps > 0) {
      std::nth_element(ramps.begin(), ramps.begin() + n_ramps / 2, ramps.begin() + n_ramps);
      widest = std::max(widest, ramps[n_ramps / 2]);
    }
    mean /= used;
    for (int i = 0; i < used; ++i) {
      const Eigen::Vector2d q = pts[static_cast<std::size_t>(i)] - mean;
      scatter += q * q.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
    const Eigen::Vector2d normal = eig.eigenvectors().col(0);  // smallest spread: across the line
    lines[k] = Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(mean));
  }
  std::array<Eigen::Vector2d, 4> refined = corners;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector3d x = lines[(k + 3) % 4].cross(lines[k]);  // corner k: edges k-1 and k
    if (std::abs(x.z()) < 1e-12) return std::nullopt;
    refined[k] = camera.to_pixel(camera.distort(x.head<2>() / x.z()));
    if ((refined[k] - corners[k]).norm() > fit.max_shift_px) return std::nullopt;
  }
  if (ramp_px) *ramp_px = widest;
  return refined;
}

}  // namespace detail

// Refines the four corners (detection order, full-frame pixels) of a marker whose black
// square has `cells` cells a side (marker bits + 2), in two fits. The first has long, sparse
// profiles (blurred_half_px): a motion-blurred edge is a ramp as wide as the streak across
// it, and short profiles would sit inside it, where the detector's threshold put the
// corners; long ones reach its plateaus and find its middle, the edge's place at
// mid-exposure. The second starts from there with short, dense profiles
// (profile_half_px), which measure a sharp edge to a few hundredths of a pixel, or long
// ones again if the first saw an edge's ramp wider than profile_half_px. Returns false,
// leaving the corners as they were, when the edges cannot be measured (too small, too close
// to the image border).
inline bool refine_corners_on_edges(const cv::Mat& image, const CameraModel& camera, int cells,
                                    std::array<Eigen::Vector2d, 4>& corners, const EdgeRefineOptions& o = {}) {
  double min_side = 1e18;
  for (std::size_t k = 0; k < 4; ++k) min_side = std::min(min_side, (corners[(k + 1) % 4] - corners[k]).norm());
  const double cap = 0.4 * min_side / cells;  // inside the black border cell
  const double R_short = std::min(o.profile_half_px, cap), R_long = std::max(R_short, std::min(o.blurred_half_px, cap));
  if (R_short < 1.0) return false;
  const detail::EdgeFit sharp{R_short, o.profile_step_px, o.max_profiles, o.sample_spacing_px, o.max_shift_px};
  if (R_long > R_short) {
    double ramp = 0.0;
    const detail::EdgeFit coarse{R_long, 2.0 * o.profile_step_px, o.blurred_profiles, o.sample_spacing_px, o.max_shift_px + R_long};
    const detail::EdgeFit blurred{R_long, 2.0 * o.profile_step_px, o.max_profiles, o.sample_spacing_px, o.max_shift_px};
    if (const auto found = detail::fit_edges(image, camera, corners, coarse, &ramp))
      if (const auto fine = detail::fit_edges(image, camera, *found, ramp > R_short ? blurred : sharp)) {
        corners = *fine;
        return true;
      }
  }
  // No room for long profiles (a small marker, the image border, an occluder), or the second
  // fit did not confirm the first: the short fit from the detector's corners alone.
  const auto fine = detail::fit_edges(image, camera, corners, sharp);
  if (!fine) return false;
  corners = *fine;
  return true;
}

}  // namespace otrack
