#pragma once
// Where a tracked tool's planar markers will be in the next frame: the image region a
// marker detector searches instead of the whole frame (ArucoExtract, AprilTagExtract).
//
// From the prediction (feedback: core/prediction.hpp) the tool's marker corners are projected; their bounding
// box, grown by a fixed margin plus the corners' predicted motion since the last pose, is
// the window. A detector that finds a corner near the window's border must not trust it (a
// marker cut by the border can decode from the inner contour of its black border, a ghost
// ~8 px inside the true square): near_border() says so, and the caller grows the window or
// searches the frame.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <otrack/planar/marker_observations.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/tool.hpp>

namespace otrack {

struct SearchWindowOptions {
  double margin_px = 20.0;     // around the predicted corners
  double guard_px = 14.0;      // a corner found closer to the window's border: not trusted
  double motion_margin = 1.0;  // times the corners' predicted motion since the last pose
  double max_share = 0.5;      // a window covering more of the frame: search the frame
};

class SearchWindow {
 public:
  SearchWindow() = default;
  // The geometry of the tool's planar markers (its first kMaxToolMarkers).
  explicit SearchWindow(const Tool& tool, SearchWindowOptions options = {}) : options_(options) {
    n_markers_ = std::min(tool.aruco.size(), kMaxToolMarkers);
    for (std::size_t i = 0; i < n_markers_; ++i) {
      const ArucoMarker& m = tool.aruco[i];
      const double h = 0.5 * m.size;
      const std::array<Eigen::Vector3d, 4> c{{{-h, h, 0.0}, {h, h, 0.0}, {h, -h, 0.0}, {-h, -h, 0.0}}};
      for (std::size_t k = 0; k < 4; ++k) corners_tool_[i][k] = m.T_tool_marker * c[k];
      centre_tool_[i] = m.T_tool_marker.translation();
      normal_tool_[i] = m.T_tool_marker.linear().col(2);
    }
  }

  [[nodiscard]] const SearchWindowOptions& options() const { return options_; }

  // The window for time t in a frame of `size`, or false (no recent pose, a marker at or
  // behind the camera, a window too small or covering more than max_share of the frame):
  // then the frame is searched whole.
  bool predict(const PosePrediction& prediction, const CameraModel& camera, cv::Size size) {
    rect_ = cv::Rect();
    frame_ = size;
    const Eigen::Isometry3d& T = prediction.T_camera_tool;
    const Eigen::Isometry3d& T_last = prediction.T_camera_tool_last;
    double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18, motion = 0.0;
    shortest_side_ = 1e18;
    facing_ = 0;
    for (std::size_t i = 0; i < n_markers_; ++i) {
      // Seen at less than ~75 degrees from its normal: a detector should find it.
      const Eigen::Vector3d c = T * centre_tool_[i];
      facing_ += (T.linear() * normal_tool_[i]).dot(-c.normalized()) > 0.25;
      std::array<Eigen::Vector2d, 4> u;
      for (std::size_t k = 0; k < 4; ++k) {
        const Eigen::Vector3d p = T * corners_tool_[i][k], q = T_last * corners_tool_[i][k];
        if (p.z() <= 1.0 || q.z() <= 1.0) return false;
        u[k] = camera.project(p);
        motion = std::max(motion, (u[k] - camera.project(q)).norm());
        x0 = std::min(x0, u[k].x());
        y0 = std::min(y0, u[k].y());
        x1 = std::max(x1, u[k].x());
        y1 = std::max(y1, u[k].y());
      }
      for (std::size_t k = 0; k < 4; ++k) shortest_side_ = std::min(shortest_side_, (u[(k + 1) % 4] - u[k]).norm());
    }
    if (n_markers_ == 0) return false;
    const double m = options_.margin_px + options_.motion_margin * motion;
    const cv::Rect r(cv::Point(static_cast<int>(std::floor(x0 - m)), static_cast<int>(std::floor(y0 - m))),
                     cv::Point(static_cast<int>(std::ceil(x1 + m)), static_cast<int>(std::ceil(y1 + m))));
    rect_ = r & cv::Rect(0, 0, size.width, size.height);
    if (rect_.width < 16 || rect_.height < 16 || !within_share(rect_)) {
      rect_ = cv::Rect();
      return false;
    }
    return true;
  }

  // Grows the window by half its size (the tool moved more than predicted); false when the
  // grown window would cover more than max_share of the frame.
  bool grow() {
    const int gx = rect_.width / 4 + 1, gy = rect_.height / 4 + 1;
    const cv::Rect grown =
        cv::Rect(rect_.x - gx, rect_.y - gy, rect_.width + 2 * gx, rect_.height + 2 * gy) & cv::Rect(0, 0, frame_.width, frame_.height);
    if (!within_share(grown)) return false;
    rect_ = grown;
    return true;
  }

  // A corner within `guard` px (at least options().guard_px) of a window border that is
  // not the frame's own.
  [[nodiscard]] bool near_border(const MarkerObservations& found, double guard = 0.0) const {
    guard = std::max(guard, options_.guard_px);
    for (const MarkerCorners& m : found.markers)
      for (const auto& c : m.corners) {
        const bool at_left = rect_.x > 0 && c.x() - rect_.x < guard;
        const bool at_top = rect_.y > 0 && c.y() - rect_.y < guard;
        const bool at_right = rect_.br().x < frame_.width && rect_.br().x - c.x() < guard;
        const bool at_bottom = rect_.br().y < frame_.height && rect_.br().y - c.y() < guard;
        if (at_left || at_top || at_right || at_bottom) return true;
      }
    return false;
  }

  void clear() { rect_ = cv::Rect(); }
  [[nodiscard]] const cv::Rect& rect() const { return rect_; }
  // Of the last prediction: the shortest predicted marker side (px) and how many markers
  // face the camera.
  [[nodiscard]] double shortest_side() const { return shortest_side_; }
  [[nodiscard]] std::size_t facing_markers() const { return facing_; }

 private:
  [[nodiscard]] bool within_share(const cv::Rect& r) const {
    return static_cast<double>(r.area()) <= options_.max_share * static_cast<double>(frame_.area());
  }

  SearchWindowOptions options_;
  std::array<std::array<Eigen::Vector3d, 4>, kMaxToolMarkers> corners_tool_{};
  std::array<Eigen::Vector3d, kMaxToolMarkers> centre_tool_{}, normal_tool_{};
  std::size_t n_markers_ = 0;
  cv::Rect rect_;
  cv::Size frame_;
  double shortest_side_ = 0.0;
  std::size_t facing_ = 0;
};

}  // namespace otrack
