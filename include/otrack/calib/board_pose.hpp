#pragma once
// The pose of a board in one view for a known camera (solvePnP), and how well the camera
// explains that view: the RMS reprojection error, in pixels.

#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <otrack/calib/board_view.hpp>
#include <otrack/calib/calibration_error.hpp>
#include <otrack/calib/detail/pose_math.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

namespace detail::calib {

inline cv::Mat camera_matrix(const CameraModel& camera) {
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = camera.K()(r, c);
  return K;
}

inline cv::Mat distortion(const CameraModel& camera) {
  const int n = camera.distortion_count() == 0 ? 5 : static_cast<int>(camera.distortion_count());
  cv::Mat d(n, 1, CV_64F);
  for (int i = 0; i < n; ++i) d.at<double>(i) = camera.distortion()[static_cast<std::size_t>(i)];
  return d;
}

}  // namespace detail::calib

// RMS distance (px) between the view's corners and the board corners projected through
// `camera` at T_camera_board. The same measure as cv::calibrateCamera's RMS.
inline double view_rms(const CameraModel& camera, const BoardView& view, const Eigen::Isometry3d& T_camera_board) {
  if (view.size() == 0) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < view.size(); ++i) {
    const cv::Point3f& o = view.object_points[i];
    const Eigen::Vector3d p = T_camera_board * Eigen::Vector3d(o.x, o.y, o.z);
    const Eigen::Vector2d px = camera.project(p);
    sum += (px - Eigen::Vector2d(view.image_points[i].x, view.image_points[i].y)).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(view.size()));
}

// T_camera_board of a view: IPPE (planar boards: no degenerate homography start), then
// Levenberg-Marquardt on all corners. Throws CalibrationError for fewer than 4 corners.
inline Eigen::Isometry3d board_pose(const CameraModel& camera, const BoardView& view) {
  if (view.size() < 4 || view.object_points.size() != view.size())
    throw CalibrationError(detail::concat("board pose: view '", view.name, "' has ", std::to_string(view.size()),
                                          " corners; a pose needs at least 4"));
  const cv::Mat K = detail::calib::camera_matrix(camera), D = detail::calib::distortion(camera);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(view.object_points, view.image_points, K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE))
    cv::solvePnP(view.object_points, view.image_points, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
  cv::solvePnPRefineLM(view.object_points, view.image_points, K, D, rvec, tvec);
  return detail::calib::to_isometry(rvec, tvec);
}

}  // namespace otrack
