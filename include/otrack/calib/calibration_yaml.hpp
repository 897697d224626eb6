#pragma once
// The calibration report as OpenCV's calibration sample writes it (left_intrinsics.yml's
// layout): the camera (what load_camera reads) plus how it was obtained, the per-view
// reprojection errors and the views otrack rejected, so a file says how far to trust it.

#include <cmath>
#include <filesystem>
#include <string>
#include <system_error>
#include <variant>

#include <opencv2/core.hpp>

#include <otrack/calib/board.hpp>
#include <otrack/calib/detail/pose_math.hpp>
#include <otrack/calib/intrinsics.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

// Writes `result` (its camera, with T_camera_rig if it has one) as OpenCV FileStorage YAML.
// Throws FileError.
inline void save_calibration(const std::filesystem::path& path, const IntrinsicsResult& result, const CalibrationBoard& board,
                             const IntrinsicsOptions& options = {}) {
  const CameraModel& cam = result.camera;
  if (cam.width() <= 0 || cam.height() <= 0 || !(cam.fx() > 0.0) || !(cam.fy() > 0.0) || !cam.K().allFinite())
    throw FileError(path, "cannot write: not a valid camera");
  std::error_code ec;
  const auto dir = path.parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw FileError(path, detail::concat("cannot write: the directory ", dir.string(), " does not exist"));
  try {
    cv::FileStorage fs(path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) throw FileError(path, "cannot open for writing");
    fs.writeComment(detail::concat("otrack calibration: ", describe(board), "; lengths in mm"));
    fs << "nframes" << static_cast<int>(result.used_views());
    fs << "image_width" << cam.width();
    fs << "image_height" << cam.height();
    if (const auto* c = std::get_if<Chessboard>(&board)) {
      fs << "board_width" << c->cols << "board_height" << c->rows << "square_size" << c->square_mm;
    } else {
      const auto& b = std::get<CharucoBoard>(board);
      fs << "board_width" << b.squares_x << "board_height" << b.squares_y << "square_size" << b.square_mm;
      fs << "marker_size" << b.marker_mm << "dictionary" << b.dictionary;
    }
    if (options.fix_aspect_ratio) fs << "aspectRatio" << options.aspect_ratio;
    fs << "flags" << result.opencv_flags;
    cv::Mat K(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cam.K()(r, c);
    fs << "camera_matrix" << K;
    const int n = cam.distortion_count() == 0 ? 5 : static_cast<int>(cam.distortion_count());
    cv::Mat D(n, 1, CV_64F);
    for (int i = 0; i < n; ++i) D.at<double>(i) = cam.distortion()[static_cast<std::size_t>(i)];
    fs << "distortion_coefficients" << D;
    fs << "avg_reprojection_error" << result.rms_px;

    // Per used view, in input order: its error and its board pose (rvec, tvec in mm), as
    // the sample writes them; then the names, which the sample does not keep.
    const int used = static_cast<int>(result.used_views());
    cv::Mat errors(used, 1, CV_64F), extrinsics(used, 6, CV_64F);
    int row = 0;
    for (const ViewResult& v : result.views) {
      if (!v.used) continue;
      errors.at<double>(row) = v.rms_px;
      const Eigen::Vector3d w = so3_log(v.T_camera_board.linear());
      for (int k = 0; k < 3; ++k) {
        extrinsics.at<double>(row, k) = w(k);
        extrinsics.at<double>(row, 3 + k) = v.T_camera_board.translation()(k);
      }
      ++row;
    }
    if (used > 0) {
      fs << "per_view_reprojection_errors" << errors;
      fs << "extrinsic_parameters" << extrinsics;
    }
    fs << "views" << "[";
    for (const ViewResult& v : result.views)
      if (v.used) fs << v.name;
    fs << "]";
    fs << "rejected_views" << "[";
    for (const RejectedView& r : result.rejected) {
      fs << "{" << "name" << r.name << "reason" << r.reason;
      const double rms = result.views[r.index].rms_px;
      if (std::isfinite(rms)) fs << "rms" << rms;
      fs << "}";
    }
    fs << "]";
    if (!cam.T_camera_rig().matrix().isIdentity(0.0)) {
      fs.writeComment("T_camera_rig: maps rig points into this camera (mm)");
      cv::Mat R(3, 3, CV_64F), t(3, 1, CV_64F);
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) R.at<double>(r, c) = cam.T_camera_rig().linear()(r, c);
        t.at<double>(r) = cam.T_camera_rig().translation()(r);
      }
      fs << "rotation" << R << "translation" << t;
    }
    fs.release();
  } catch (const cv::Exception& e) {
    throw FileError(path, detail::concat("cannot write: OpenCV: ", e.err));
  }
}

}  // namespace otrack
