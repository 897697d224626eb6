#pragma once
// The undistorted ray through every pixel of one camera, computed once.
//
// Why a map: inverting the lens model costs a few Newton steps per pixel (~0.1 us), and a
// frame traces 10^5 pixels and more (edge pixels 16 times), so undistorting per frame
// would cost tens of milliseconds; the map costs 8 bytes a pixel (16 MB at 1080p) and
// turns each ray into one load. Why not cv::undistortPoints over the grid: its fixed-point
// iteration (5 steps by default) is not converged near the border of a strongly distorted
// lens. Here CameraModel::undistort (converged Gauss-Newton) runs on a coarse grid, the
// grid is interpolated (~1e-2 px off), and two chord-Newton steps per pixel on the forward
// model polish it; what remains is the float storage, ~1e-4 px at the image border.

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <otrack/core/camera.hpp>

namespace otrack::detail {

class RayMap {
 public:
  RayMap() = default;
  explicit RayMap(const CameraModel& camera) : w_(camera.width()), h_(camera.height()) {
    xy_.create(h_, w_, CV_32FC2);
    const Eigen::Matrix3d& K = camera.K();
    const auto target = [&](double px, double py) {
      const double yd = (py - K(1, 2)) / K(1, 1);
      return Eigen::Vector2d((px - K(0, 2) - K(0, 1) * yd) / K(0, 0), yd);
    };
    if (!camera.has_distortion()) {
      for (int y = 0; y < h_; ++y) {
        auto* row = xy_.ptr<float>(y);
        for (int x = 0; x < w_; ++x) {
          const Eigen::Vector2d n = target(x, y);
          row[2 * x] = static_cast<float>(n.x());
          row[2 * x + 1] = static_cast<float>(n.y());
        }
      }
    } else {
      constexpr int kStep = 16;
      const auto nodes = [](int n) {
        std::vector<int> v;
        for (int i = 0; i < n - 1; i += kStep) v.push_back(i);
        v.push_back(n - 1);
        return v;
      };
      const std::vector<int> xs = nodes(w_), ys = nodes(h_);
      std::vector<Eigen::Vector2d> coarse(xs.size() * ys.size());
      for (std::size_t j = 0; j < ys.size(); ++j)
        for (std::size_t i = 0; i < xs.size(); ++i)
          coarse[j * xs.size() + i] = camera.undistort(Eigen::Vector2d(xs[i], ys[j]));
      Eigen::Matrix2d P;  // d pixel / d distorted normalised coordinates
      P << K(0, 0), K(0, 1), 0.0, K(1, 1);
      std::size_t j = 0;
      for (int y = 0; y < h_; ++y) {
        while (j + 2 < ys.size() && y > ys[j + 1]) ++j;
        const double fy = static_cast<double>(y - ys[j]) / (ys[j + 1] - ys[j]);
        auto* row = xy_.ptr<float>(y);
        std::size_t i = 0;
        for (int x = 0; x < w_; ++x) {
          while (i + 2 < xs.size() && x > xs[i + 1]) ++i;
          const double fx = static_cast<double>(x - xs[i]) / (xs[i + 1] - xs[i]);
          const Eigen::Vector2d& a = coarse[j * xs.size() + i];
          const Eigen::Vector2d& b = coarse[j * xs.size() + i + 1];
          const Eigen::Vector2d& c = coarse[(j + 1) * xs.size() + i];
          const Eigen::Vector2d& d = coarse[(j + 1) * xs.size() + i + 1];
          Eigen::Vector2d n = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
          // Two chord-Newton steps on distort(n) = target, with the inverse Jacobian taken
          // from the cell (d n / d pixel, times d pixel / d distorted): it is a few 1e-3
          // off, so each step cuts the error ~1000-fold, at one forward evaluation a step.
          Eigen::Matrix2d A;
          A.col(0) = 0.5 * ((b - a) + (d - c)) / (xs[i + 1] - xs[i]);
          A.col(1) = 0.5 * ((c - a) + (d - b)) / (ys[j + 1] - ys[j]);
          const Eigen::Matrix2d M = A * P;
          const Eigen::Vector2d goal = target(x, y);
          for (int step = 0; step < 2; ++step) n -= M * (camera.distort(n) - goal);
          row[2 * x] = static_cast<float>(n.x());
          row[2 * x + 1] = static_cast<float>(n.y());
        }
      }
    }
    x_min_ = y_min_ = 1e30;
    x_max_ = y_max_ = -1e30;
    for (int y = 0; y < h_; ++y) {
      const auto* row = xy_.ptr<float>(y);
      for (int x = 0; x < w_; ++x) {
        x_min_ = std::min(x_min_, static_cast<double>(row[2 * x]));
        x_max_ = std::max(x_max_, static_cast<double>(row[2 * x]));
        y_min_ = std::min(y_min_, static_cast<double>(row[2 * x + 1]));
        y_max_ = std::max(y_max_, static_cast<double>(row[2 * x + 1]));
      }
    }
  }

  [[nodiscard]] int width() const { return w_; }
  [[nodiscard]] int height() const { return h_; }

  // The ray (x/z, y/z, 1) through the centre of pixel (x, y); not unit length, which the
  // tracer does not need.
  [[nodiscard]] Eigen::Vector3d ray(int x, int y) const {
    const float* p = xy_.ptr<float>(y) + 2 * x;
    return {p[0], p[1], 1.0};
  }

  // The same anywhere in the image: bilinear between pixel centres (and linear past the
  // outermost ones). The lens model is smooth, so this is exact to ~1e-6 px.
  [[nodiscard]] Eigen::Vector3d ray_at(double px, double py) const {
    const int ix = std::clamp(static_cast<int>(std::floor(px)), 0, w_ - 2);
    const int iy = std::clamp(static_cast<int>(std::floor(py)), 0, h_ - 2);
    const double fx = px - ix, fy = py - iy;
    const float* a = xy_.ptr<float>(iy) + 2 * ix;
    const float* b = xy_.ptr<float>(iy + 1) + 2 * ix;
    const double x = (1 - fy) * ((1 - fx) * a[0] + fx * a[2]) + fy * ((1 - fx) * b[0] + fx * b[2]);
    const double y = (1 - fy) * ((1 - fx) * a[1] + fx * a[3]) + fy * ((1 - fx) * b[1] + fx * b[3]);
    return {x, y, 1.0};
  }

  // The ray through the pixel corner (x - 1/2, y - 1/2): the mean of the four pixels
  // around it (ray_at's bilinear weights there, without its floor and clamp).
  [[nodiscard]] Eigen::Vector3d corner_ray(int x, int y) const {
    if (x < 1 || y < 1 || x >= w_ || y >= h_) return ray_at(x - 0.5, y - 0.5);
    const float* a = xy_.ptr<float>(y - 1) + 2 * (x - 1);
    const float* b = xy_.ptr<float>(y) + 2 * (x - 1);
    return {0.25 * (static_cast<double>(a[0]) + a[2] + b[0] + b[2]),
            0.25 * (static_cast<double>(a[1]) + a[3] + b[1] + b[3]), 1.0};
  }

  // The view's bounding box in normalised coordinates: where the lens model is trusted.
  [[nodiscard]] double x_min() const { return x_min_; }
  [[nodiscard]] double x_max() const { return x_max_; }
  [[nodiscard]] double y_min() const { return y_min_; }
  [[nodiscard]] double y_max() const { return y_max_; }
  [[nodiscard]] const cv::Mat& mat() const { return xy_; }

 private:
  cv::Mat xy_;  // CV_32FC2
  int w_ = 0;
  int h_ = 0;
  double x_min_ = 0.0, x_max_ = 0.0, y_min_ = 0.0, y_max_ = 0.0;
};

}  // namespace otrack::detail
