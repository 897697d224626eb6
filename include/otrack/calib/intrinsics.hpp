#pragma once
// Camera intrinsics from board views (cv::calibrateCamera), with the per-view reprojection
// errors and automatic rejection of outlier views.
//
// A view whose corners were found wrongly (a blurred frame, a corner on the wrong square)
// pulls the whole fit and shows up as a per-view RMS far above the others. Such views are
// dropped one at a time, worst first, refitting after each, and every dropped view is
// reported with its error and the limit it broke: nothing is left out silently.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <otrack/calib/board_pose.hpp>
#include <otrack/calib/board_view.hpp>
#include <otrack/calib/calibration_error.hpp>
#include <otrack/calib/detail/pose_math.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

struct IntrinsicsOptions {
  // What the model may fit (each maps to one cv::calibrateCamera flag).
  bool fix_aspect_ratio = false;     // fx / fy held at aspect_ratio (CALIB_FIX_ASPECT_RATIO)
  double aspect_ratio = 1.0;         // fx / fy, used with fix_aspect_ratio
  bool zero_tangential = false;      // p1 = p2 = 0 (CALIB_ZERO_TANGENT_DIST)
  bool fix_principal_point = false;  // at the image centre (CALIB_FIX_PRINCIPAL_POINT)
  bool rational_model = false;       // k4, k5, k6 too: 8 coefficients (CALIB_RATIONAL_MODEL)
  bool fix_k3 = false;               // k3 = 0 (CALIB_FIX_K3): few views or a narrow lens
  int extra_opencv_flags = 0;        // any other cv::CALIB_* flags, passed through

  // Outlier views: one is dropped while its RMS exceeds both outlier_factor x the median
  // view RMS and outlier_floor_px (so a uniformly good set keeps all its views), at most
  // max_rejected_fraction of the views, and never below min_views.
  bool reject_outliers = true;
  double outlier_factor = 3.0;
  double outlier_floor_px = 0.5;
  double max_rejected_fraction = 0.25;
  int min_views = 3;
};

// The cv::calibrateCamera flags that the options ask for.
inline int opencv_calibration_flags(const IntrinsicsOptions& o) {
  int flags = o.extra_opencv_flags;
  if (o.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (o.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (o.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (o.rational_model) flags |= cv::CALIB_RATIONAL_MODEL;
  if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
  return flags;
}

struct ViewResult {
  std::string name;
  bool found = false;  // the view had a board (enough corners) to use
  bool used = false;   // the final fit used it (found and not rejected)
  std::size_t points = 0;
  double rms_px = std::numeric_limits<double>::quiet_NaN();  // under the final camera; NaN if not found
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
};

struct RejectedView {
  std::size_t index = 0;  // into the input views
  std::string name;
  std::string reason;  // "board not found", "RMS 1.18 px > 3 x median 0.21 px", ...
};

// 1-sigma uncertainties OpenCV estimates for the fit (px).
struct IntrinsicsStdDev {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
};

struct IntrinsicsResult {
  CameraModel camera;
  double rms_px = 0.0;               // RMS reprojection error over the used views
  std::vector<ViewResult> views;     // every input view, in input order
  std::vector<RejectedView> rejected;
  IntrinsicsStdDev std_dev;
  int opencv_flags = 0;

  [[nodiscard]] std::size_t used_views() const {
    return static_cast<std::size_t>(std::count_if(views.begin(), views.end(), [](const ViewResult& v) { return v.used; }));
  }
};

namespace detail::calib {

struct Fit {
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<double> per_view;  // aligned with the indices fitted
  cv::Mat std_intrinsics;
  double rms = 0.0;
};

inline Fit fit_intrinsics(const std::vector<BoardView>& views, const std::vector<std::size_t>& use, cv::Size size,
                          const IntrinsicsOptions& options) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (std::size_t i : use) {
    object.push_back(views[i].object_points);
    image.push_back(views[i].image_points);
  }
  Fit f;
  f.K = cv::Mat::eye(3, 3, CV_64F);
  // Without CALIB_USE_INTRINSIC_GUESS OpenCV reads only the ratio fx / fy from K.
  if (options.fix_aspect_ratio) f.K.at<double>(0, 0) = options.aspect_ratio;
  cv::Mat std_extrinsics, per_view;
  try {
    f.rms = cv::calibrateCamera(object, image, size, f.K, f.D, f.rvecs, f.tvecs, f.std_intrinsics, std_extrinsics,
                                per_view, opencv_calibration_flags(options));
  } catch (const cv::Exception& e) {
    throw CalibrationError(detail::concat("intrinsics: cv::calibrateCamera failed: ", e.err));
  }
  per_view.convertTo(per_view, CV_64F);
  for (int i = 0; i < static_cast<int>(per_view.total()); ++i) f.per_view.push_back(per_view.at<double>(i));
  return f;
}

inline CameraModel to_camera(const Fit& f, cv::Size size) {
  CameraModel camera(size.width, size.height, f.K.at<double>(0, 0), f.K.at<double>(1, 1), f.K.at<double>(0, 2),
                     f.K.at<double>(1, 2));
  cv::Mat d;
  f.D.convertTo(d, CV_64F);
  d = d.reshape(1, 1).clone();
  camera.set_distortion(d.ptr<double>(0), d.total());
  return camera;
}

}  // namespace detail::calib

// Calibrates one camera from its board views (views that were not found are reported as
// rejected, "board not found"). Throws CalibrationError when fewer than options.min_views
// views have a board, or when the views disagree on the image size.
inline IntrinsicsResult calibrate_intrinsics(const std::vector<BoardView>& views, const IntrinsicsOptions& options = {}) {
  namespace dc = detail::calib;
  IntrinsicsResult result;
  result.opencv_flags = opencv_calibration_flags(options);
  result.views.resize(views.size());

  std::vector<std::size_t> kept;
  cv::Size size;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const BoardView& v = views[i];
    result.views[i].name = v.name;
    result.views[i].points = v.size();
    if (!v.found || v.size() < 4 || v.object_points.size() != v.size()) {
      result.rejected.push_back({i, v.name, v.found ? detail::concat("only ", std::to_string(v.size()), " corners")
                                                    : std::string("board not found")});
      continue;
    }
    const cv::Size s(v.image_width, v.image_height);
    if (kept.empty()) {
      size = s;
    } else if (s != size) {
      throw CalibrationError(detail::concat("intrinsics: view '", v.name, "' is ", std::to_string(s.width), "x",
                                            std::to_string(s.height), " px, the views before it ", std::to_string(size.width),
                                            "x", std::to_string(size.height), "; one camera has one image size"));
    }
    result.views[i].found = true;
    kept.push_back(i);
  }
  const auto min_views = static_cast<std::size_t>(std::max(1, options.min_views));
  if (kept.size() < min_views)
    throw CalibrationError(detail::concat("intrinsics: the board was found in ", std::to_string(kept.size()), " of ",
                                          std::to_string(views.size()), " views; at least ", std::to_string(min_views),
                                          " are needed (more, from varied angles, give better intrinsics)"));
  if (size.width <= 0 || size.height <= 0)
    throw CalibrationError("intrinsics: the views carry no image size (BoardView::image_width/height)");

  dc::Fit fit = dc::fit_intrinsics(views, kept, size, options);
  if (options.reject_outliers) {
    const std::size_t found = kept.size();
    const auto max_drop = static_cast<std::size_t>(std::floor(static_cast<double>(found) * options.max_rejected_fraction));
    std::size_t dropped = 0;
    while (dropped < max_drop && kept.size() > min_views) {
      const double med = dc::median(fit.per_view);
      const double limit = std::max(options.outlier_factor * med, options.outlier_floor_px);
      const auto worst = static_cast<std::size_t>(std::max_element(fit.per_view.begin(), fit.per_view.end()) - fit.per_view.begin());
      const double err = fit.per_view[worst];
      if (!(err > limit)) break;
      const std::size_t index = kept[worst];
      result.rejected.push_back({index, views[index].name,
                                 detail::concat("outlier: RMS ", dc::short_number(err), " px > limit ", dc::short_number(limit), " px (",
                                                dc::short_number(options.outlier_factor), " x median ", dc::short_number(med), " px, at least ",
                                                dc::short_number(options.outlier_floor_px), " px)")});
      kept.erase(kept.begin() + static_cast<std::ptrdiff_t>(worst));
      ++dropped;
      fit = dc::fit_intrinsics(views, kept, size, options);
    }
  }

  result.camera = dc::to_camera(fit, size);
  result.rms_px = fit.rms;
  if (fit.std_intrinsics.total() >= 4) {
    cv::Mat s;
    fit.std_intrinsics.convertTo(s, CV_64F);
    result.std_dev = {s.at<double>(0), s.at<double>(1), s.at<double>(2), s.at<double>(3)};
  }
  for (std::size_t k = 0; k < kept.size(); ++k) {
    ViewResult& v = result.views[kept[k]];
    v.used = true;
    v.rms_px = fit.per_view[k];
    v.T_camera_board = dc::to_isometry(fit.rvecs[k], fit.tvecs[k]);
  }
  // Rejected views still get their error under the final camera: how far off they were.
  for (const RejectedView& r : result.rejected) {
    ViewResult& v = result.views[r.index];
    if (!v.found) continue;
    v.T_camera_board = board_pose(result.camera, views[r.index]);
    v.rms_px = view_rms(result.camera, views[r.index], v.T_camera_board);
  }
  std::sort(result.rejected.begin(), result.rejected.end(),
            [](const RejectedView& a, const RejectedView& b) { return a.index < b.index; });
  return result;
}

}  // namespace otrack
