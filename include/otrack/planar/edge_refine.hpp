#pragma once
// Marker corners from the square's four edges: each edge located to a fraction of a pixel
// along many short profiles, straightened by undoing the lens distortion, fitted with a
// line; each corner is where two lines meet.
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

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include <otrack/core/camera.hpp>

namespace otrack {

struct EdgeRefineOptions {
  double profile_half_px = 3.0;  // profile half-length across the edge (capped by the cell size)
  double profile_step_px = 0.5;
  double sample_spacing_px = 2.0;  // between profiles along an edge
  int max_profiles = 24;           // per edge
  int passes = 1;
  double max_shift_px = 2.0;       // a corner that moves more than this keeps its old place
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

// Refines the four corners (detection order, full-frame pixels) of a marker whose black
// square has `cells` cells a side (marker bits + 2). Returns false, leaving them as they
// were, when the edges cannot be measured (too small, too close to the image border).
inline bool refine_corners_on_edges(const cv::Mat& image, const CameraModel& camera, int cells,
                                    std::array<Eigen::Vector2d, 4>& corners, const EdgeRefineOptions& o = {}) {
  for (int pass = 0; pass < o.passes; ++pass) {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    double min_side = 1e18;
    for (std::size_t k = 0; k < 4; ++k) {
      centre += 0.25 * corners[k];
      min_side = std::min(min_side, (corners[(k + 1) % 4] - corners[k]).norm());
    }
    const double R = std::min(o.profile_half_px, 0.4 * min_side / cells);
    if (R < 1.0) return false;
    std::array<Eigen::Vector3d, 4> lines;  // a x + b y + c = 0 in normalised undistorted coordinates
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % 4];
      const double L = (b - a).norm();
      const Eigen::Vector2d d = (b - a) / L;
      Eigen::Vector2d n(d.y(), -d.x());
      if (n.dot(centre - 0.5 * (a + b)) > 0.0) n = -n;  // outward: from the black border into the white
      const double t0 = (R + 2.0) / L, t1 = 1.0 - t0;
      if (t1 <= t0) return false;
      const int count = std::clamp(static_cast<int>((t1 - t0) * L / o.sample_spacing_px), 2, o.max_profiles);
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
      std::array<Eigen::Vector2d, 256> pts;
      int used = 0;
      const int steps = static_cast<int>(std::lround(2.0 * R / o.profile_step_px));
      for (int i = 0; i < count; ++i) {
        const Eigen::Vector2d base = a + (b - a) * (t0 + (t1 - t0) * (i + 0.5) / count);
        const Eigen::Vector2d lo = base - n * R, hi = base + n * R;
        if (std::min({lo.x(), hi.x(), lo.y(), hi.y()}) < 0.0 || std::max(lo.x(), hi.x()) > image.cols - 2.0 ||
            std::max(lo.y(), hi.y()) > image.rows - 2.0)
          continue;
        std::array<double, 64> v{};
        const int m = std::min(steps, 63);
        for (int s = 0; s <= m; ++s) v[static_cast<std::size_t>(s)] = detail::grey_at(image, lo.x() + (hi.x() - lo.x()) * s / m, lo.y() + (hi.y() - lo.y()) * s / m);
        const double dark = (v[0] + v[1] + v[2]) / 3.0;
        const double bright = (v[static_cast<std::size_t>(m)] + v[static_cast<std::size_t>(m - 1)] + v[static_cast<std::size_t>(m - 2)]) / 3.0;
        if (bright - dark < 20.0) continue;  // no clean step here (a shadow, an occluder)
        // Trapezoid integral of darkness over [-R, R]: the dark stretch is edge + R long.
        double integral = 0.0;
        const double ds = 2.0 * R / m;
        for (int s = 0; s <= m; ++s) {
          const double w = (s == 0 || s == m) ? 0.5 : 1.0;
          integral += w * std::clamp((bright - v[static_cast<std::size_t>(s)]) / (bright - dark), 0.0, 1.0) * ds;
        }
        const double edge = integral - R;
        const Eigen::Vector2d p = camera.undistort(base + n * edge);
        pts[static_cast<std::size_t>(used++)] = p;
        mean += p;
      }
      if (used < 2) return false;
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
      if (std::abs(x.z()) < 1e-12) return false;
      const Eigen::Vector2d xy = x.head<2>() / x.z();
      refined[k] = camera.to_pixel(camera.distort(xy));
      if ((refined[k] - corners[k]).norm() > o.max_shift_px) return false;
    }
    corners = refined;
  }
  return true;
}

}  // namespace otrack
