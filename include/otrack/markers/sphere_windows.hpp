#pragma once
// Search windows for a tracked tool's spheres: the fused threshold + blob pass reads only
// the image around where each sphere is expected, so that while the tool is tracked its
// coarse pass no longer covers the whole frame. With the spheres themselves read on a
// bounded number of rows (BlobLimits::max_rows, as sphere_blob_limits sets it), the cost of
// a tracked frame no longer depends on the image size (docs/results.md, "Sphere search
// windows").
//
// From the prediction (feedback: core/prediction.hpp, the Kalman filter's), each sphere
// centre is projected; its window is the sphere's predicted disc (1.5x its radius, for
// distortion and the off-axis stretch) grown by `sigmas` standard deviations of the centre's
// predicted image position, from the prediction's 6x6 covariance carried through the
// projection. A prediction without a covariance grows the window by the sphere's motion since
// the last pose instead. WindowedBlobs falls back to the whole frame when there is no
// prediction, when the windows would cover more than `max_share` of it, or when they hold
// fewer blobs than spheres expected in view (a window missed: the tool moved faster than
// predicted, or a sphere is hidden).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <tuple>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/observations.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/markers/blobs.hpp>

namespace otrack {

struct SphereWindowOptions {
  bool enabled = true;      // false: every frame is searched whole (otrack-track --no-windows)
  double sigmas = 4.0;      // predicted standard deviations of a centre, each side
  double margin_px = 3.0;   // beyond the predicted disc and its uncertainty
  double max_share = 0.25;  // windows covering more of the frame: search the frame
};

class SphereWindows {
 public:
  SphereWindows() = default;
  SphereWindows(const Tool& tool, const CameraModel& camera, SphereWindowOptions options = {})
      : points_(tool.spheres.points), radius_(tool.spheres.radius), camera_(camera), options_(options) {
    windows_.reserve(points_.size());
  }

  // The windows for this prediction in a frame of width x height; false: search it whole.
  bool predict(const PosePrediction& p, int width, int height) {
    windows_.clear();
    expected_ = 0;
    if (!options_.enabled || width <= 0 || height <= 0) return false;
    const Eigen::Matrix3d R = p.T_camera_tool.linear();
    const double fx = camera_.fx(), fy = camera_.fy();
    double area = 0.0;
    for (const Eigen::Vector3d& point : points_) {
      const Eigen::Vector3d X = p.T_camera_tool * point;
      if (X.z() <= radius_) return false;  // at or behind the camera: no window to trust
      const Eigen::Vector2d u = camera_.project(X);
      const double r_px = 1.5 * std::sqrt(fx * fy) * radius_ / X.z();
      double sx = 0.0, sy = 0.0;  // half-widths for the centre's uncertainty
      if (p.has_covariance) {
        // d(pixel)/d(pose), pinhole: the translation moves X, the rotation (camera axes,
        // about the tool origin) moves it by -[R p]x dr.
        Eigen::Matrix<double, 2, 3> Jp;
        Jp << fx / X.z(), 0.0, -fx * X.x() / (X.z() * X.z()), 0.0, fy / X.z(), -fy * X.y() / (X.z() * X.z());
        Eigen::Matrix<double, 2, 6> J;
        J.leftCols<3>() = Jp;
        J.rightCols<3>() = -Jp * skew(R * point);
        const Eigen::Matrix2d S = J * p.covariance * J.transpose();
        sx = options_.sigmas * std::sqrt(std::max(0.0, S(0, 0)));
        sy = options_.sigmas * std::sqrt(std::max(0.0, S(1, 1)));
      } else {
        const Eigen::Vector3d X_last = p.T_camera_tool_last * point;
        if (X_last.z() > 0.0) {
          const Eigen::Vector2d moved = (u - camera_.project(X_last)).cwiseAbs();
          sx = moved.x();
          sy = moved.y();
        }
      }
      const double hx = r_px + sx + options_.margin_px, hy = r_px + sy + options_.margin_px;
      if (!std::isfinite(hx) || !std::isfinite(hy) || !u.allFinite()) return false;
      const Blobs::Region w{static_cast<int>(std::floor(u.x() - hx)), static_cast<int>(std::floor(u.y() - hy)),
                            static_cast<int>(std::ceil(u.x() + hx)) + 1, static_cast<int>(std::ceil(u.y() + hy)) + 1};
      // A sphere expected in view: its whole predicted disc inside the frame.
      if (u.x() - r_px >= 0.0 && u.y() - r_px >= 0.0 && u.x() + r_px < width && u.y() + r_px < height) ++expected_;
      const int x0 = std::max(0, w.x0), y0 = std::max(0, w.y0), x1 = std::min(width, w.x1), y1 = std::min(height, w.y1);
      if (x0 >= x1 || y0 >= y1) continue;  // out of the frame
      area += static_cast<double>(x1 - x0) * static_cast<double>(y1 - y0);
      windows_.push_back(w);
    }
    return !windows_.empty() && area <= options_.max_share * static_cast<double>(width) * static_cast<double>(height);
  }

  [[nodiscard]] const std::vector<Blobs::Region>& windows() const { return windows_; }
  // Spheres whose predicted disc lies wholly in the frame: the blobs the windows must hold.
  [[nodiscard]] std::size_t expected() const { return expected_; }
  [[nodiscard]] const SphereWindowOptions& options() const { return options_; }

  // Parameters by name (core/parameters.hpp): windows.enabled, ...
  static constexpr std::string_view stage_name = "windows";
  static constexpr auto parameters() {
    using W = SphereWindows;
    return std::tuple{
        param<W>("enabled", [](W& w) -> bool& { return w.options_.enabled; }, {0, 1},
                 "search windows while the tool is tracked (false: every frame whole)"),
        param<W>("sigmas", [](W& w) -> double& { return w.options_.sigmas; }, {0.0, 100.0},
                 "predicted standard deviations of a sphere's centre, each side"),
        param<W>("margin_px", [](W& w) -> double& { return w.options_.margin_px; }, {0.0, 1000.0},
                 "beyond the predicted disc and its uncertainty (px)"),
        param<W>("max_share", [](W& w) -> double& { return w.options_.max_share; }, {0.0, 1.0},
                 "windows covering more of the frame than this: search it whole")};
  }

 private:
  std::vector<Eigen::Vector3d> points_;
  double radius_ = 0.0;
  CameraModel camera_;
  SphereWindowOptions options_;
  std::vector<Blobs::Region> windows_;
  std::size_t expected_ = 0;
};

// Blobs (fused with the thresholder) that search the spheres' windows while the tool is
// tracked, and the whole frame otherwise. With no Predictor after it in the pipeline, or
// options.enabled false, it is Blobs.
class WindowedBlobs {
 public:
  WindowedBlobs() = default;
  WindowedBlobs(BlobLimits limits, const Tool& tool, const CameraModel& camera, SphereWindowOptions options = {})
      : blobs_(limits), windows_(tool, camera, options) {}

  BlobObservations process(const MaskFrame& mask) { return blobs_.process(mask); }

  template <PixelFormat F, PixelClassifier<F> Threshold>
  BlobObservations process_fused(const Frame<F>& frame, const Threshold& threshold) {
    ++whole_frames_;
    return blobs_.process_fused(frame, threshold);
  }

  template <PixelFormat F, PixelClassifier<F> Threshold, Predictor P>
  BlobObservations process_fused(const Frame<F>& frame, const Threshold& threshold, const P& predictor) {
    if (windows_.options().enabled && !frame.image.empty()) {  // off: not even a prediction
      const auto prediction = predictor.predict(frame.stamp.timestamp);
      if (prediction && windows_.predict(*prediction, frame.image.width(), frame.image.height())) {
        BlobObservations out = blobs_.process_fused_in(frame, threshold, windows_.windows());
        if (out.blobs.size() >= windows_.expected() && windows_.expected() > 0) {
          ++window_frames_;
          return out;
        }
      }
    }
    return process_fused(frame, threshold);
  }

  [[nodiscard]] const BlobLimits& limits() const { return blobs_.limits(); }
  BlobLimits& limits() { return blobs_.limits(); }
  [[nodiscard]] const SphereWindows& windows() const { return windows_; }

  // Parameters by name: the blobs' and the windows' (blobs.*, windows.*).
  template <class F>
  void for_each_part(F&& f) {
    f(std::string_view{}, blobs_);
    f(std::string_view{}, windows_);
  }
  // Frames searched in windows only, and frames searched whole (no prediction, a window
  // missed, or windows off).
  [[nodiscard]] std::uint64_t window_frames() const { return window_frames_; }
  [[nodiscard]] std::uint64_t whole_frames() const { return whole_frames_; }

 private:
  Blobs blobs_;
  SphereWindows windows_;
  std::uint64_t window_frames_ = 0;
  std::uint64_t whole_frames_ = 0;
};
static_assert(MarkerExtractor<WindowedBlobs, MaskFrame>);

}  // namespace otrack
