#pragma once
// The overlay's drawing, as free functions on a BGR image, so a user can draw the same
// things on an image of their own (and the tests can check each one apart):
// blobs, planar markers (their corners and ids), the tool's axes (cv::drawFrameAxes), its
// tip, a trail of tips, and a status line.
// Nothing of a pose is drawn for a lost pose: it has none to show, only its reason.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/planar/marker_observations.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/observations.hpp>
#include <otrack/core/pose.hpp>

namespace otrack {

struct OverlayColors {
  cv::Scalar blob{255, 255, 0};       // cyan
  cv::Scalar marker{0, 255, 255};     // yellow: planar markers' outlines and ids
  cv::Scalar tip{255, 0, 255};        // magenta
  cv::Scalar trail{0, 200, 255};      // amber
  cv::Scalar tracked{60, 200, 60};    // green status
  cv::Scalar lost{40, 40, 230};       // red status
};

// OpenCV's camera matrix and distortion vector of a camera model (for cv::drawFrameAxes).
struct CvCamera {
  cv::Mat K, D;
  explicit CvCamera(const CameraModel& camera) {
    K = (cv::Mat_<double>(3, 3) << camera.fx(), camera.K()(0, 1), camera.cx(), 0.0, camera.fy(), camera.cy(), 0.0,
         0.0, 1.0);
    D = cv::Mat::zeros(1, static_cast<int>(camera.distortion_count()), CV_64F);
    for (int i = 0; i < D.cols; ++i) D.at<double>(i) = camera.distortion()[static_cast<std::size_t>(i)];
  }
};

namespace detail {
inline cv::Point to_cv_point(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}
// A point is drawn only in front of the camera and not absurdly far outside the image.
inline bool drawable(const CameraModel& camera, const Eigen::Vector3d& p_camera, Eigen::Vector2d& px) {
  if (!(p_camera.z() > 1e-6)) return false;
  px = camera.project(p_camera);
  const double m = 4.0 * (camera.width() + camera.height());
  return std::isfinite(px.x()) && std::isfinite(px.y()) && px.x() > -m && px.y() > -m && px.x() < m && px.y() < m;
}
}  // namespace detail

// Each blob: its outline (the equivalent disc), its bounding box and a cross at its centroid.
inline void draw_blobs(cv::Mat& image, const BlobObservations& blobs, const OverlayColors& colors = {}) {
  for (const Blob& b : blobs.blobs) {
    const cv::Point c = detail::to_cv_point(b.centroid);
    cv::rectangle(image, cv::Point(b.x_min, b.y_min), cv::Point(b.x_max, b.y_max), colors.blob, 1);
    cv::circle(image, c, std::max(2, static_cast<int>(std::lround(b.radius))), colors.blob, 1, cv::LINE_AA);
    cv::drawMarker(image, c, colors.blob, cv::MARKER_CROSS, 8, 1);
  }
}

// Each planar marker: its four corners as a closed outline, corner 0 (the printed marker's
// top left, formats.md) as a filled dot, and its id just outside corner 0 (the marker's
// centre is where a pose draws its axes). A marker with a corner not finite is skipped.
inline void draw_markers(cv::Mat& image, const MarkerObservations& markers, const OverlayColors& colors = {}) {
  const double scale = std::clamp(image.cols / 2400.0, 0.4, 0.8);
  const int text_thickness = scale >= 0.6 ? 2 : 1;
  for (const MarkerCorners& m : markers.markers) {
    const bool finite = std::all_of(m.corners.begin(), m.corners.end(), [](const Eigen::Vector2d& c) {
      return std::isfinite(c.x()) && std::isfinite(c.y()) && std::abs(c.x()) < 1e6 && std::abs(c.y()) < 1e6;
    });
    if (!finite) continue;
    std::array<cv::Point, 4> p;
    for (std::size_t i = 0; i < 4; ++i) p[i] = detail::to_cv_point(m.corners[i]);
    for (std::size_t i = 0; i < 4; ++i) cv::line(image, p[i], p[(i + 1) % 4], colors.marker, 2);
    cv::circle(image, p[0], 5, colors.marker, cv::FILLED);
    char text[24];  // "id -2147483648" fits std::string's small buffer (cv::putText's own buffers aside)
    std::snprintf(text, sizeof text, "id %d", m.id);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, text_thickness, &baseline);
    // Away from the centre, past corner 0, on the side it points to.
    const Eigen::Vector2d centre = 0.25 * (m.corners[0] + m.corners[1] + m.corners[2] + m.corners[3]);
    Eigen::Vector2d out = m.corners[0] - centre;
    out = out.norm() > 1e-9 ? Eigen::Vector2d(out / out.norm()) : Eigen::Vector2d(-1.0, -1.0).normalized();
    const cv::Point a = detail::to_cv_point(m.corners[0] + 10.0 * out);
    const cv::Point org(out.x() < 0.0 ? a.x - size.width : a.x, out.y() < 0.0 ? a.y : a.y + size.height);
    cv::putText(image, text, org, cv::FONT_HERSHEY_SIMPLEX, scale, colors.marker, text_thickness,
                cv::LINE_AA);
  }
}

// The tool's axes (x red, y green, z blue, `axis_length_mm` long) and its tip. Nothing for a
// lost pose.
inline void draw_tool_pose(cv::Mat& image, const ToolPose& pose, const CameraModel& camera, const CvCamera& cv_camera,
                           double axis_length_mm = 30.0, const OverlayColors& colors = {}) {
  if (!pose.tracked()) return;
  const Eigen::Vector3d t = pose.T_camera_tool.translation();
  if (!(t.z() > axis_length_mm)) return;  // the axes would cross the camera plane
  const Eigen::AngleAxisd aa(pose.T_camera_tool.linear());
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  const cv::Vec3d rvec(r.x(), r.y(), r.z()), tvec(t.x(), t.y(), t.z());
  cv::drawFrameAxes(image, cv_camera.K, cv_camera.D, rvec, tvec, static_cast<float>(axis_length_mm), 2);
  Eigen::Vector2d tip;
  if (detail::drawable(camera, pose.tip_camera, tip)) {
    cv::circle(image, detail::to_cv_point(tip), 6, colors.tip, 2, cv::LINE_AA);
    cv::drawMarker(image, detail::to_cv_point(tip), colors.tip, cv::MARKER_TILTED_CROSS, 10, 2);
  }
}

// A polyline through recent tip positions (camera frame, oldest first).
inline void draw_trail(cv::Mat& image, std::span<const Eigen::Vector3d> tips_camera, const CameraModel& camera,
                       const OverlayColors& colors = {}) {
  cv::Point prev;
  bool have_prev = false;
  for (const Eigen::Vector3d& p : tips_camera) {
    Eigen::Vector2d px;
    if (!detail::drawable(camera, p, px)) {
      have_prev = false;
      continue;
    }
    const cv::Point q = detail::to_cv_point(px);
    if (have_prev) cv::line(image, prev, q, colors.trail, 2, cv::LINE_AA);
    prev = q;
    have_prev = true;
  }
}

// The status line, top left on a dark band: tracked (markers, reprojection error) or lost
// (and why), the frame and its latency; `label` names the method.
inline void draw_status(cv::Mat& image, const ToolPose& pose, double latency_ms, std::string_view label = {},
                        const OverlayColors& colors = {}) {
  char text[192];
  const std::string name(label);
  if (pose.tracked())
    std::snprintf(text, sizeof text, "%s%sframe %llu  TRACKED  %d markers  rms %.2f px  latency %.2f ms",
                  name.c_str(), name.empty() ? "" : "  ", static_cast<unsigned long long>(pose.stamp.sequence),
                  pose.markers_used, pose.rms_reprojection_px, latency_ms);
  else
    std::snprintf(text, sizeof text, "%s%sframe %llu  LOST: %s  latency %.2f ms", name.c_str(), name.empty() ? "" : "  ",
                  static_cast<unsigned long long>(pose.stamp.sequence), std::string(to_string(pose.lost_reason)).c_str(),
                  latency_ms);
  const double scale = std::clamp(image.cols / 1400.0, 0.5, 1.2);
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 2, &baseline);
  const cv::Rect band(0, 0, std::min(image.cols, size.width + 20), std::min(image.rows, size.height + baseline + 16));
  cv::rectangle(image, band, cv::Scalar(30, 30, 30), cv::FILLED);
  cv::putText(image, text, {10, size.height + 8}, cv::FONT_HERSHEY_SIMPLEX, scale,
              pose.tracked() ? colors.tracked : colors.lost, 2, cv::LINE_AA);
}

// The status band's rectangle for an image of `cols` columns (what draw_status covers).
inline cv::Rect status_band(const cv::Mat& image) {
  const double scale = std::clamp(image.cols / 1400.0, 0.5, 1.2);
  int baseline = 0;
  const cv::Size size = cv::getTextSize(std::string(191, 'W'), cv::FONT_HERSHEY_SIMPLEX, scale, 2, &baseline);
  return {0, 0, std::min(image.cols, size.width + 20), std::min(image.rows, size.height + baseline + 16)};
}

}  // namespace otrack
