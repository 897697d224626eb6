#pragma once
// The calibration report as OpenCV's calibration sample writes it (left_intrinsics.yml's
// layout): the camera (what load_camera reads) plus how it was obtained, the per-view
// reprojection errors and the views otrack rejected, so a file says how far to trust it.

#include <cmath>
#include <filesystem>
#include <string>
#include <variant>

#include <opencv2/core.hpp>

#include <otrack/calib/board.hpp>
#include <otrack/calib/detail/pose_math.hpp>
#include <otrack/calib/intrinsics.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

// Writes `result` (its camera, with T_camera_rig if it has one) as OpenCV FileStorage YAML.
// Throws FileError.
inline void save_calibration(const std::filesystem::path& path, const IntrinsicsResult& result,
                             const CalibrationBoard& board, const IntrinsicsOptions& options = {}) {
  const CameraModel& cam = result.camera;
  if (cam.width() <= 0 || cam.height() <= 0 || !(cam.fx() > 0.0) || !(cam.fy() > 0.0) || !cam.K().allFinite())
    throw FileError(path, "cannot write: not a valid camera");
  try {
    cv::FileStorage fs = detail::camera_yaml::open_for_writing(path);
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
    detail::camera_yaml::write_intrinsics(fs, cam);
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
    detail::camera_yaml::write_rig_pose(fs, cam);
    fs.release();
  } catch (const cv::Exception& e) {
    throw FileError(path, detail::concat("cannot write: OpenCV: ", e.err));
  }
}

}  // namespace otrack
