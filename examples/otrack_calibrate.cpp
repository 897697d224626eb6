// otrack-calibrate: camera intrinsics from images of a board, or the extrinsics of a rig.
//
//   otrack-calibrate --images 'data/left*.jpg' --chessboard 9 6 25 -o left.yaml
//   otrack-calibrate --images frames/ --charuco 5 7 40 20 DICT_6X6_250 -o cam.yaml --ros cam_ros.yaml
//   otrack-calibrate --video board.mp4 --every 15 --chessboard 9 6 25 -o cam.yaml
//   otrack-calibrate --rig --images 'left*.jpg' --images 'right*.jpg' --chessboard 9 6 25
//                    -o left.yaml -o right.yaml
//
// One line per image (board found or not), then the RMS reprojection error and the views
// rejected as outliers. In --rig mode each --images is one camera; images of one moment are
// paired by the last number in their names (left07.jpg with right07.jpg).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <otrack/calib.hpp>
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/ros_camera_info.hpp>

namespace fs = std::filesystem;

namespace {

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp"})
    if (ext == e) return true;
  return false;
}

// A folder (its images, by name), a glob pattern, or one file.
std::vector<std::string> list_images(const std::string& spec) {
  std::vector<std::string> files;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    for (const auto& entry : fs::directory_iterator(spec))
      if (entry.is_regular_file() && is_image(entry.path())) files.push_back(entry.path().string());
  } else if (spec.find_first_of("*?[") != std::string::npos) {
    std::vector<cv::String> found;
    try {
      cv::glob(spec, found, false);
    } catch (const cv::Exception&) {
      // OpenCV throws for a folder that does not exist: that is just "nothing matches".
    }
    for (const auto& f : found) files.push_back(f);
  } else if (fs::is_regular_file(spec, ec)) {
    files.push_back(spec);
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error(otrack::detail::concat("no images match '", spec, "'"));
  return files;
}

int to_int(const std::string& text, const char* what) {
  std::size_t used = 0;
  const int v = std::stoi(text, &used);
  if (used != text.size()) throw std::runtime_error(otrack::detail::concat(what, ": expected a whole number, got '", text, "'"));
  return v;
}

double to_double(const std::string& text, const char* what) {
  std::size_t used = 0;
  const double v = std::stod(text, &used);
  if (used != text.size()) throw std::runtime_error(otrack::detail::concat(what, ": expected a number, got '", text, "'"));
  return v;
}

otrack::CalibrationBoard parse_board(const std::vector<std::string>& chess, const std::vector<std::string>& charuco) {
  if (chess.empty() == charuco.empty())
    throw std::runtime_error("give the board: --chessboard COLS ROWS SQUARE_MM or --charuco SX SY SQUARE_MM MARKER_MM DICT");
  otrack::CalibrationBoard board;
  if (!chess.empty())
    board = otrack::Chessboard{to_int(chess[0], "--chessboard cols"), to_int(chess[1], "--chessboard rows"),
                               to_double(chess[2], "--chessboard square")};
  else
    board = otrack::CharucoBoard{to_int(charuco[0], "--charuco squares_x"), to_int(charuco[1], "--charuco squares_y"),
                                 to_double(charuco[2], "--charuco square"), to_double(charuco[3], "--charuco marker"),
                                 charuco[4]};
  otrack::check_board(board);
  return board;
}

void print_view(std::size_t i, std::size_t n, const otrack::BoardView& v) {
  if (v.found)
    std::printf("[%3zu/%zu] %s: found, %zu corners\n", i + 1, n, v.name.c_str(), v.size());
  else
    std::printf("[%3zu/%zu] %s: not found\n", i + 1, n, v.name.c_str());
  std::fflush(stdout);
}

std::vector<otrack::BoardView> detect_images(const otrack::BoardDetector& detector, const std::vector<std::string>& files) {
  std::vector<otrack::BoardView> views;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const cv::Mat image = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
    otrack::BoardView v = detector.detect(image, fs::path(files[i]).filename().string());
    if (image.empty()) std::printf("[%3zu/%zu] %s: cannot read the image\n", i + 1, files.size(), v.name.c_str());
    else print_view(i, files.size(), v);
    views.push_back(std::move(v));
  }
  return views;
}

std::vector<otrack::BoardView> detect_video(const otrack::BoardDetector& detector, const std::string& source, int every,
                                            int max_views) {
  cv::VideoCapture capture;
  const bool device = !source.empty() && std::all_of(source.begin(), source.end(), [](unsigned char c) { return std::isdigit(c); });
  if (device ? !capture.open(std::stoi(source)) : !capture.open(source))
    throw std::runtime_error(otrack::detail::concat("cannot open video '", source, "'"));
  std::vector<otrack::BoardView> views;
  cv::Mat frame;
  for (int index = 0; capture.read(frame); ++index) {
    if (index % every != 0) continue;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d", index);
    otrack::BoardView v = detector.detect(frame, name);
    print_view(views.size(), views.size() + 1, v);
    if (v.found) views.push_back(std::move(v));
    if (max_views > 0 && static_cast<int>(views.size()) >= max_views) break;
  }
  return views;
}

void print_intrinsics(const char* label, const otrack::IntrinsicsResult& r) {
  const otrack::CameraModel& c = r.camera;
  std::printf("%s: RMS %.4f px over %zu views", label, r.rms_px, r.used_views());
  std::printf("; fx %.3f fy %.3f cx %.3f cy %.3f (1-sigma %.2f %.2f %.2f %.2f px)\n", c.fx(), c.fy(), c.cx(), c.cy(),
              r.std_dev.fx, r.std_dev.fy, r.std_dev.cx, r.std_dev.cy);
  std::printf("  distortion:");
  for (std::size_t i = 0; i < c.distortion_count(); ++i) std::printf(" %.6g", c.distortion()[i]);
  std::printf("\n");
  for (const auto& v : r.views)
    if (v.used && v.rms_px > 2.0 * r.rms_px) std::printf("  view %s: RMS %.3f px (kept)\n", v.name.c_str(), v.rms_px);
  for (const auto& rej : r.rejected) {
    const double rms = r.views[rej.index].rms_px;
    if (!std::isnan(rms))
      std::printf("  rejected %s: %s; %.3f px under the final camera\n", rej.name.c_str(), rej.reason.c_str(), rms);
    else
      std::printf("  rejected %s: %s\n", rej.name.c_str(), rej.reason.c_str());
  }
}

// The frame number of an image: the last run of digits in its name ("left07.jpg" -> "7").
std::optional<long> frame_key(const std::string& file) {
  const std::string stem = fs::path(file).stem().string();
  const auto end = stem.find_last_of("0123456789");
  if (end == std::string::npos) return std::nullopt;
  auto begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  return std::stol(stem.substr(begin, end - begin + 1));
}

int run_mono(const otrack::BoardDetector& detector, const std::vector<std::string>& images, const std::string& video,
             int every, int max_views, const otrack::IntrinsicsOptions& options, const std::string& out,
             const std::string& ros) {
  const auto views = video.empty() ? detect_images(detector, list_images(images.at(0)))
                                   : detect_video(detector, video, every, max_views);
  const otrack::IntrinsicsResult r = otrack::calibrate_intrinsics(views, options);
  print_intrinsics("camera", r);
  otrack::save_calibration(out, r, detector.board(), options);
  std::printf("wrote %s\n", out.c_str());
  if (!ros.empty()) {
    otrack::save_ros_camera_info(ros, r.camera, fs::path(out).stem().string());
    std::printf("wrote %s (ROS camera_info)\n", ros.c_str());
  }
  return 0;
}

int run_rig(const otrack::BoardDetector& detector, const std::vector<std::string>& images,
            const std::vector<std::string>& intrinsics, const otrack::IntrinsicsOptions& options, bool refine,
            const std::vector<std::string>& outputs, const std::vector<std::string>& ros) {
  const std::size_t C = images.size();
  if (C < 2) throw std::runtime_error("--rig needs one --images per camera, at least two");
  if (outputs.size() != C) throw std::runtime_error("--rig needs one -o per camera, in the order of --images");
  if (!intrinsics.empty() && intrinsics.size() != C) throw std::runtime_error("give --intrinsics for every camera or none");
  if (!ros.empty() && ros.size() != C) throw std::runtime_error("give --ros for every camera or none");

  // Every camera's images by frame number; the shots are all frame numbers seen.
  std::vector<std::map<long, std::string>> by_key(C);
  std::map<long, int> keys;
  for (std::size_t c = 0; c < C; ++c)
    for (const auto& f : list_images(images[c])) {
      const auto key = frame_key(f);
      if (!key) throw std::runtime_error(otrack::detail::concat(f, ": no frame number in the name to pair it by"));
      if (!by_key[c].emplace(*key, f).second)
        throw std::runtime_error(otrack::detail::concat(f, " and ", by_key[c][*key], " have the same frame number"));
      ++keys[*key];
    }

  std::vector<std::vector<otrack::BoardView>> views(C);
  std::vector<otrack::CameraModel> cameras(C);
  std::vector<std::optional<otrack::IntrinsicsResult>> calibrated(C);
  for (std::size_t c = 0; c < C; ++c) {
    std::printf("camera %zu: %s\n", c, images[c].c_str());
    std::size_t i = 0;
    for (const auto& [key, count] : keys) {
      const auto it = by_key[c].find(key);
      otrack::BoardView v;
      if (it == by_key[c].end()) {
        v.name = otrack::detail::concat("(no image for frame ", std::to_string(key), ")");
      } else {
        const cv::Mat image = cv::imread(it->second, cv::IMREAD_GRAYSCALE);
        v = detector.detect(image, fs::path(it->second).filename().string());
      }
      print_view(i++, keys.size(), v);
      views[c].push_back(std::move(v));
    }
    if (!intrinsics.empty()) {
      cameras[c] = otrack::load_camera(intrinsics[c]);
    } else {
      calibrated[c] = otrack::calibrate_intrinsics(views[c], options);
      print_intrinsics(otrack::detail::concat("camera ", std::to_string(c)).c_str(), *calibrated[c]);
      cameras[c] = calibrated[c]->camera;
      // A view the intrinsics rejected as an outlier is no better for the extrinsics.
      for (const auto& rej : calibrated[c]->rejected) views[c][rej.index].found = false;
    }
  }

  otrack::RigOptions rig_options;
  rig_options.refine_intrinsics = refine;
  rig_options.intrinsics = options;
  const otrack::RigResult rig = otrack::calibrate_rig(cameras, views, rig_options);
  std::printf("rig: RMS %.4f px over %zu shots seen by two or more cameras (%d iterations)\n", rig.rms_px, rig.shots_used,
              rig.iterations);
  for (const auto& d : rig.dropped)
    std::printf("  dropped camera %zu %s: %s\n", d.camera, d.name.c_str(), d.reason.c_str());
  for (std::size_t c = 0; c < C; ++c) {
    const Eigen::Isometry3d& T = rig.cameras[c].T_camera_rig();
    const Eigen::AngleAxisd aa(T.linear());
    std::printf("  camera %zu: %zu views, RMS %.4f px; T_camera_rig t [%.3f %.3f %.3f] mm (|t| %.3f mm), rotation %.4f deg\n",
                c, rig.camera_views[c], rig.camera_rms_px[c], T.translation().x(), T.translation().y(),
                T.translation().z(), T.translation().norm(), aa.angle() * 180.0 / 3.14159265358979323846);
  }

  for (std::size_t c = 0; c < C; ++c) {
    if (calibrated[c] && !refine) {
      otrack::IntrinsicsResult r = *calibrated[c];
      r.camera = rig.cameras[c];
      otrack::save_calibration(outputs[c], r, detector.board(), options);
    } else {
      otrack::save_camera(outputs[c], rig.cameras[c]);
    }
    std::printf("wrote %s\n", outputs[c].c_str());
  }
  if (!ros.empty()) {
    std::vector<otrack::RosCameraInfo> infos;
    for (std::size_t c = 0; c < C; ++c)
      infos.push_back(otrack::RosCameraInfo::monocular(rig.cameras[c], fs::path(outputs[c]).stem().string()));
    if (C == 2) {
      // A stereo pair: ROS wants the rectification (R1, R2) and rectified projections (P1, P2).
      const auto mat = [](const Eigen::MatrixXd& m) {
        cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
        for (int r = 0; r < out.rows; ++r)
          for (int k = 0; k < out.cols; ++k) out.at<double>(r, k) = m(r, k);
        return out;
      };
      const Eigen::Isometry3d& T = rig.cameras[1].T_camera_rig();  // T_right_left when camera 0 is the reference
      cv::Mat R1, R2, P1, P2, Q;
      cv::stereoRectify(mat(rig.cameras[0].K()), otrack::detail::calib::distortion(rig.cameras[0]), mat(rig.cameras[1].K()),
                        otrack::detail::calib::distortion(rig.cameras[1]),
                        cv::Size(rig.cameras[0].width(), rig.cameras[0].height()), mat(T.linear()),
                        mat(T.translation()), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0);
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) {
          infos[0].rectification(r, k) = R1.at<double>(r, k);
          infos[1].rectification(r, k) = R2.at<double>(r, k);
        }
        for (int k = 0; k < 4; ++k) {
          infos[0].projection(r, k) = P1.at<double>(r, k);
          infos[1].projection(r, k) = P2.at<double>(r, k);
        }
      }
    }
    for (std::size_t c = 0; c < C; ++c) {
      otrack::save_ros_camera_info(ros[c], infos[c]);
      std::printf("wrote %s (ROS camera_info)\n", ros[c].c_str());
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"otrack-calibrate: camera intrinsics from board images (or a rig's extrinsics with --rig)"};
  std::vector<std::string> images, outputs, ros, intrinsics, chess, charuco;
  std::string video;
  int every = 10, max_views = 0;
  bool rig = false, no_reject = false, refine = false;
  otrack::IntrinsicsOptions options;
  double aspect_ratio = 0.0;
  app.add_option("--images", images, "images: a folder, a glob pattern ('data/left*.jpg') or a file; --rig: one per camera");
  app.add_option("--video", video, "a video file or camera index instead of images (mono only)");
  app.add_option("--every", every, "with --video: use every N-th frame")->check(CLI::PositiveNumber);
  app.add_option("--max-views", max_views, "with --video: stop after this many views with a board (0: all)");
  app.add_option("--chessboard", chess, "chessboard: COLS ROWS SQUARE_MM (inner corners, e.g. 9 6 25)")->expected(3);
  app.add_option("--charuco", charuco, "ChArUco board: SQUARES_X SQUARES_Y SQUARE_MM MARKER_MM DICTIONARY")->expected(5);
  app.add_option("-o,--output", outputs, "camera file to write (OpenCV YAML); --rig: one per camera")->required();
  app.add_option("--ros", ros, "also write ROS camera_info YAML; --rig: one per camera");
  app.add_flag("--fix-aspect-ratio", options.fix_aspect_ratio, "fit fx / fy = 1 (CALIB_FIX_ASPECT_RATIO)");
  app.add_option("--aspect-ratio", aspect_ratio, "fit with fx / fy fixed at this value");
  app.add_flag("--zero-tangent", options.zero_tangential, "no tangential distortion (CALIB_ZERO_TANGENT_DIST)");
  app.add_flag("--fix-principal-point", options.fix_principal_point, "principal point at the image centre");
  app.add_flag("--rational", options.rational_model, "rational model: 8 distortion coefficients");
  app.add_flag("--fix-k3", options.fix_k3, "k3 = 0 (few views, or a narrow lens)");
  app.add_flag("--no-reject", no_reject, "keep every view (no outlier rejection)");
  app.add_option("--outlier-factor", options.outlier_factor, "reject views above this x the median view RMS (default 3)");
  app.add_option("--outlier-floor", options.outlier_floor_px, "... and above this RMS in px (default 0.5)");
  app.add_flag("--rig", rig, "calibrate a rig: one --images and -o per camera, the first is the reference");
  app.add_option("--intrinsics", intrinsics, "--rig: known camera files, one per camera (else calibrated from the images)");
  app.add_flag("--refine-intrinsics", refine, "--rig: refine the intrinsics in the joint step too");
  CLI11_PARSE(app, argc, argv);

  try {
    if (aspect_ratio > 0.0) {
      options.fix_aspect_ratio = true;
      options.aspect_ratio = aspect_ratio;
    }
    options.reject_outliers = !no_reject;
    const otrack::BoardDetector detector(parse_board(chess, charuco));
    std::printf("board: %s\n", otrack::describe(detector.board()).c_str());
    if (rig) return run_rig(detector, images, intrinsics, options, refine, outputs, ros);
    if (images.size() + (video.empty() ? 0 : 1) != 1) throw std::runtime_error("give one --images (or --video); several only with --rig");
    if (outputs.size() != 1 || ros.size() > 1) throw std::runtime_error("give one -o (and at most one --ros); several only with --rig");
    return run_mono(detector, images, video, every, max_views, options, outputs[0], ros.empty() ? std::string() : ros[0]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-calibrate: %s\n", e.what());
    return 2;
  }
}
