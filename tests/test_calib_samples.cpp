// Calibration on OpenCV's own sample images (Debian's opencv-doc, examples/data): the
// chessboard pairs left01..left14 / right01..right14 (9x6 inner corners; left10/right10
// are not shipped). The published result for the left camera is left_intrinsics.yml,
// copied into tests/data.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <otrack/calib.hpp>
#include <otrack/io/camera_yaml.hpp>

namespace fs = std::filesystem;

namespace {

const fs::path kSamples = "/usr/share/doc/opencv-doc/examples/data";
constexpr double kSquareMm = 25.0;  // left_intrinsics.yml: square_size 0.025 (m)

struct Samples {
  std::vector<otrack::BoardView> left, right;  // shot i of left pairs with shot i of right
};

// Detected once for all tests: detection is the slow part.
const Samples* samples() {
  static const Samples* s = [] {
    if (!fs::exists(kSamples / "left01.jpg")) return static_cast<Samples*>(nullptr);
    static Samples loaded;
    const otrack::BoardDetector detector(otrack::Chessboard{9, 6, kSquareMm});
    for (int i = 1; i <= 14; ++i) {
      char l[32], r[32];
      std::snprintf(l, sizeof l, "left%02d.jpg", i);
      std::snprintf(r, sizeof r, "right%02d.jpg", i);
      if (!fs::exists(kSamples / l) || !fs::exists(kSamples / r)) continue;
      loaded.left.push_back(detector.detect(cv::imread((kSamples / l).string(), cv::IMREAD_GRAYSCALE), l));
      loaded.right.push_back(detector.detect(cv::imread((kSamples / r).string(), cv::IMREAD_GRAYSCALE), r));
    }
    return &loaded;
  }();
  return s;
}

#define REQUIRE_SAMPLES()                                                                          \
  const Samples* s = samples();                                                                    \
  if (s == nullptr) {                                                                              \
    WARN("SKIPPED: OpenCV sample images not found in " << kSamples << " (install opencv-doc)");   \
    return;                                                                                        \
  }

std::vector<otrack::BoardView> found(const std::vector<otrack::BoardView>& views) {
  std::vector<otrack::BoardView> out;
  for (const auto& v : views)
    if (v.found) out.push_back(v);
  return out;
}

double plain_calibrate_camera(const std::vector<otrack::BoardView>& views, int flags, cv::Mat& K, cv::Mat& D) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const auto& v : views) {
    object.push_back(v.object_points);
    image.push_back(v.image_points);
  }
  K = cv::Mat::eye(3, 3, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  return cv::calibrateCamera(object, image, cv::Size(640, 480), K, D, rvecs, tvecs, flags);
}

}  // namespace

TEST_CASE("intrinsics of OpenCV's left images agree with its published left_intrinsics.yml") {
  REQUIRE_SAMPLES();
  const auto views = found(s->left);
  REQUIRE(views.size() == s->left.size());  // all 13 images show the board
  const otrack::CameraModel published = otrack::load_camera(OTRACK_TEST_DATA_DIR "/left_intrinsics.yml");

  // left_intrinsics.yml says flags: 2 (CALIB_FIX_ASPECT_RATIO) with aspectRatio 1 and uses
  // all 13 views; the same here.
  otrack::IntrinsicsOptions options;
  options.fix_aspect_ratio = true;
  options.reject_outliers = false;
  const otrack::IntrinsicsResult r = otrack::calibrate_intrinsics(views, options);
  REQUIRE(r.opencv_flags == cv::CALIB_FIX_ASPECT_RATIO);
  REQUIRE(r.used_views() == 13);
  REQUIRE(r.rejected.empty());

  const double dfx = r.camera.fx() / published.fx() - 1.0;
  const double dfy = r.camera.fy() / published.fy() - 1.0;
  const double dcx = r.camera.cx() - published.cx(), dcy = r.camera.cy() - published.cy();
  WARN("left: fx " << r.camera.fx() << " (published " << published.fx() << ", " << 100 * dfx << " %), cx "
                   << r.camera.cx() << " (" << dcx << " px), cy " << r.camera.cy() << " (" << dcy << " px), rms "
                   << r.rms_px << " px (published 0.3926)");
  CHECK(std::abs(dfx) < 0.005);
  CHECK(std::abs(dfy) < 0.005);
  CHECK(std::abs(dcx) < 2.0);
  CHECK(std::abs(dcy) < 2.0);

  // The same detected corners through plain cv::calibrateCamera, same flags and default ones.
  cv::Mat K, D;
  const double rms_same = plain_calibrate_camera(views, cv::CALIB_FIX_ASPECT_RATIO, K, D);
  const double rms_default = plain_calibrate_camera(views, 0, K, D);
  WARN("plain cv::calibrateCamera rms: " << rms_same << " px (flags 2), " << rms_default << " px (flags 0)");
  CHECK(std::abs(r.rms_px - rms_same) < 0.05);
  CHECK(std::abs(r.rms_px - rms_default) < 0.05);

  // Per-view errors are the RMS of each view under the final camera, as published (the
  // second view, left02, is the worst: 1.18 px in left_intrinsics.yml).
  for (std::size_t i = 0; i < views.size(); ++i)
    CHECK(std::abs(otrack::view_rms(r.camera, views[i], r.views[i].T_camera_board) - r.views[i].rms_px) < 1e-3);
  std::size_t worst = 0;
  for (std::size_t i = 0; i < r.views.size(); ++i)
    if (r.views[i].rms_px > r.views[worst].rms_px) worst = i;
  WARN("worst view " << r.views[worst].name << ": " << r.views[worst].rms_px << " px");
  CHECK(r.views[worst].name == "left02.jpg");
}

TEST_CASE("outlier views of the left images are rejected and named") {
  REQUIRE_SAMPLES();
  const otrack::CameraModel published = otrack::load_camera(OTRACK_TEST_DATA_DIR "/left_intrinsics.yml");
  otrack::IntrinsicsOptions options;
  options.fix_aspect_ratio = true;  // rejection on (the default)
  const otrack::IntrinsicsResult r = otrack::calibrate_intrinsics(s->left, options);
  REQUIRE(!r.rejected.empty());
  std::string names;
  for (const auto& rej : r.rejected) names += rej.name + " (" + rej.reason + ") ";
  WARN("rejected: " << names << "; rms " << r.rms_px << " px over " << r.used_views() << " views, fx " << r.camera.fx()
                    << ", cx " << r.camera.cx() << ", cy " << r.camera.cy());
  CHECK(r.rejected.front().name == "left02.jpg");
  CHECK_THAT(r.rejected.front().reason, Catch::Matchers::Contains("outlier"));
  CHECK(!r.views[1].used);
  CHECK(r.views[1].rms_px > 1.0);  // its error under the final camera is still reported
  CHECK(r.rms_px < 0.3);
  // Without left02 the fit moves (the published one includes it), though not far: measured
  // -0.33 % in fx and 1.9 px in cy.
  CHECK(std::abs(r.camera.fx() / published.fx() - 1.0) < 0.01);
  CHECK(std::abs(r.camera.cx() - published.cx()) < 3.0);
  CHECK(std::abs(r.camera.cy() - published.cy()) < 3.0);

  // The report in the sample's layout: load_camera reads the camera back exactly, OpenCV
  // reads the per-view errors, and the rejected view is named with its reason.
  const fs::path file = fs::temp_directory_path() / otrack::detail::concat("otrack_test_calib_", std::to_string(std::random_device{}()), ".yml");
  otrack::save_calibration(file, r, otrack::Chessboard{9, 6, kSquareMm}, options);
  const otrack::CameraModel back = otrack::load_camera(file);
  CHECK(back.K() == r.camera.K());
  CHECK(back.distortion() == r.camera.distortion());
  cv::FileStorage fs(file.string(), cv::FileStorage::READ);
  CHECK(static_cast<int>(fs["nframes"]) == 12);
  CHECK(static_cast<int>(fs["flags"]) == cv::CALIB_FIX_ASPECT_RATIO);
  cv::Mat per_view;
  fs["per_view_reprojection_errors"] >> per_view;
  CHECK(per_view.rows == 12);
  CHECK(std::abs(static_cast<double>(fs["avg_reprojection_error"]) - r.rms_px) < 1e-12);
  CHECK(static_cast<std::string>(fs["rejected_views"][0]["name"]) == "left02.jpg");
  CHECK_THAT(static_cast<std::string>(fs["rejected_views"][0]["reason"]), Catch::Matchers::Contains("outlier"));
  CHECK(fs["views"].size() == 12);
  fs.release();
  fs::remove(file);
}

TEST_CASE("stereo on the left/right pairs agrees with cv::stereoCalibrate") {
  REQUIRE_SAMPLES();
  otrack::IntrinsicsOptions options;
  options.fix_aspect_ratio = true;
  options.reject_outliers = false;
  const auto left = otrack::calibrate_intrinsics(s->left, options);
  const auto right = otrack::calibrate_intrinsics(s->right, options);
  const otrack::RigResult rig = otrack::calibrate_rig({left.camera, right.camera}, {s->left, s->right});
  REQUIRE(rig.cameras.size() == 2);
  CHECK(rig.dropped.empty());
  const Eigen::Isometry3d T_right_left = rig.cameras[1].T_camera_rig();

  // OpenCV on the same corners, same intrinsics (its default flag CALIB_FIX_INTRINSIC).
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> pl, pr;
  for (std::size_t i = 0; i < s->left.size(); ++i) {
    if (!s->left[i].found || !s->right[i].found) continue;
    object.push_back(s->left[i].object_points);
    pl.push_back(s->left[i].image_points);
    pr.push_back(s->right[i].image_points);
  }
  cv::Mat K1 = otrack::detail::calib::camera_matrix(left.camera), D1 = otrack::detail::calib::distortion(left.camera);
  cv::Mat K2 = otrack::detail::calib::camera_matrix(right.camera), D2 = otrack::detail::calib::distortion(right.camera);
  cv::Mat R, T, E, F;
  const double cv_rms = cv::stereoCalibrate(object, pl, pr, K1, D1, K2, D2, cv::Size(640, 480), R, T, E, F,
                                            cv::CALIB_FIX_INTRINSIC);
  const Eigen::Vector3d t_cv(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  Eigen::Matrix3d R_cv;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_cv(r, c) = R.at<double>(r, c);
  const double angle_deg = otrack::rotation_angle(R_cv, T_right_left.linear()) * 180.0 / 3.141592653589793;
  WARN("stereo: baseline " << rig.baseline_mm(1) << " mm (cv::stereoCalibrate " << t_cv.norm() << " mm), |dt| "
                           << (t_cv - T_right_left.translation()).norm() << " mm, rotation difference " << angle_deg
                           << " deg; rms " << rig.rms_px << " px (cv " << cv_rms << " px), " << rig.shots_used
                           << " shots, " << rig.iterations << " iterations");
  CHECK(std::abs(rig.baseline_mm(1) - t_cv.norm()) < 0.05);
  CHECK((t_cv - T_right_left.translation()).norm() < 0.1);
  CHECK(angle_deg < 0.01);
  CHECK(std::abs(rig.rms_px - cv_rms) < 0.01);
}

TEST_CASE("stereo with intrinsics refined in the joint step agrees with cv::stereoCalibrate without CALIB_FIX_INTRINSIC") {
  REQUIRE_SAMPLES();
  otrack::IntrinsicsOptions options;
  options.fix_aspect_ratio = true;
  options.reject_outliers = false;
  const auto left = otrack::calibrate_intrinsics(s->left, options);
  const auto right = otrack::calibrate_intrinsics(s->right, options);
  otrack::RigOptions rig_options;
  rig_options.refine_intrinsics = true;
  rig_options.intrinsics = options;
  const otrack::RigResult rig = otrack::calibrate_rig({left.camera, right.camera}, {s->left, s->right}, rig_options);

  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> pl, pr;
  for (std::size_t i = 0; i < s->left.size(); ++i) {
    object.push_back(s->left[i].object_points);
    pl.push_back(s->left[i].image_points);
    pr.push_back(s->right[i].image_points);
  }
  cv::Mat K1 = otrack::detail::calib::camera_matrix(left.camera), D1 = otrack::detail::calib::distortion(left.camera);
  cv::Mat K2 = otrack::detail::calib::camera_matrix(right.camera), D2 = otrack::detail::calib::distortion(right.camera);
  cv::Mat R, T, E, F;
  const double cv_rms = cv::stereoCalibrate(object, pl, pr, K1, D1, K2, D2, cv::Size(640, 480), R, T, E, F,
                                            cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_FIX_ASPECT_RATIO,
                                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  const Eigen::Vector3d t_cv(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  const Eigen::Vector3d t = rig.cameras[1].T_camera_rig().translation();
  WARN("stereo, intrinsics refined: baseline " << t.norm() << " mm (cv " << t_cv.norm() << " mm), |dt| " << (t - t_cv).norm()
                                               << " mm; fx left " << rig.cameras[0].fx() << " (cv " << K1.at<double>(0, 0)
                                               << "), right " << rig.cameras[1].fx() << " (cv " << K2.at<double>(0, 0)
                                               << "); rms " << rig.rms_px << " px (cv " << cv_rms << " px)");
  CHECK(std::abs(t.norm() - t_cv.norm()) < 0.05);
  CHECK((t - t_cv).norm() < 0.1);
  CHECK(std::abs(rig.cameras[0].fx() - K1.at<double>(0, 0)) < 0.1);
  CHECK(std::abs(rig.cameras[1].fx() - K2.at<double>(0, 0)) < 0.1);
  CHECK(std::abs(rig.rms_px - cv_rms) < 0.005);
}
