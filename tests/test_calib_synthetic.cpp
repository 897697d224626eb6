// Calibration against a known truth: rigs of cameras whose board corners are projected
// with CameraModel (plus pixel noise), and ChArUco images rendered by warping OpenCV's own
// board drawing through a known camera.

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/calib.hpp>
#include <otrack/synth/board_views.hpp>
#include <otrack/synth/presets.hpp>

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Eigen::Isometry3d pose(double rx_deg, double ry_deg, double rz_deg, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rz_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(ry_deg * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx_deg * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

otrack::CameraModel camera(double f, double cx, double cy, double k1, double k2) {
  otrack::CameraModel c(1280, 1024, f, f * 1.001, cx, cy);
  const double d[5] = {k1, k2, 0.0005, -0.0003, 0.0};
  c.set_distortion(d, 5);
  return c;
}

struct Rig {
  std::vector<otrack::CameraModel> cameras;     // intrinsics
  std::vector<Eigen::Isometry3d> T_camera_rig;  // truth
};

// T_camera_rig of a camera at `position` (rig frame) looking at `target`, rolled a little.
Eigen::Isometry3d look_at(const Eigen::Vector3d& position, const Eigen::Vector3d& target, double roll_deg) {
  const Eigen::Vector3d z = (target - position).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();  // camera y points down
  Eigen::Isometry3d T_rig_camera = Eigen::Isometry3d::Identity();
  T_rig_camera.linear().col(0) = x;
  T_rig_camera.linear().col(1) = z.cross(x);
  T_rig_camera.linear().col(2) = z;
  T_rig_camera.linear() = T_rig_camera.linear() * Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_rig_camera.translation() = position;
  return T_rig_camera.inverse();
}

// Three cameras on a bar, toed in towards a working volume 1.2 m in front of camera 0.
const Eigen::Vector3d kVolume(235.0, 0.0, 1200.0);
Rig three_cameras() {
  Rig rig;
  rig.cameras = {camera(1400, 642, 508, -0.12, 0.08), camera(1350, 630, 515, -0.10, 0.05),
                 camera(1420, 645, 500, -0.15, 0.11)};
  // T_camera_rig maps rig (camera 0) points into each camera.
  rig.T_camera_rig = {Eigen::Isometry3d::Identity(), look_at({245.0, -3.0, -20.0}, kVolume, 0.7),
                      look_at({470.0, 28.0, -95.0}, kVolume, -1.2)};
  return rig;
}

// Shots of an 11x8 chessboard (30 mm) moving around the volume; views[c][s]. A view is
// found when the whole board is in front of and inside camera c and `sees(c, s)`.
template <class Sees>
std::vector<std::vector<otrack::BoardView>> shoot(const Rig& rig, std::size_t shots, double noise_px, unsigned seed,
                                                  Sees sees) {
  const otrack::Chessboard board{11, 8, 30.0};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, noise_px);
  std::vector<std::vector<otrack::BoardView>> views(rig.cameras.size());
  for (std::size_t s = 0; s < shots; ++s) {
    // Board centre around kVolume, facing the cameras.
    const Eigen::Isometry3d T_rig_board =
        pose(180.0 + 30.0 * u(rng), -10.0 + 30.0 * u(rng), 20.0 * u(rng),
             kVolume + Eigen::Vector3d(100.0 * u(rng), 80.0 * u(rng), 200.0 * u(rng))) *
        pose(0, 0, 0, {-150.0, -105.0, 0.0});
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      otrack::BoardView v;
      v.name = "cam" + std::to_string(c) + "_shot" + std::to_string(s);
      v.image_width = rig.cameras[c].width();
      v.image_height = rig.cameras[c].height();
      bool inside = true;
      for (int id = 0; id < otrack::board_corner_count(board); ++id) {
        const cv::Point3f o = otrack::board_corner(board, id);
        const Eigen::Vector3d p = rig.T_camera_rig[c] * T_rig_board * Eigen::Vector3d(o.x, o.y, o.z);
        const Eigen::Vector2d px = rig.cameras[c].project(p);
        inside = inside && p.z() > 0.0 && rig.cameras[c].in_image(px, 5.0);
        v.ids.push_back(id);
        v.object_points.push_back(o);
        v.image_points.emplace_back(static_cast<float>(px.x() + gauss(rng)), static_cast<float>(px.y() + gauss(rng)));
      }
      v.found = inside && sees(c, s);
      if (!v.found) {
        v.ids.clear();
        v.object_points.clear();
        v.image_points.clear();
      }
      views[c].push_back(std::move(v));
    }
  }
  return views;
}

struct Error {
  double mm, deg;
};
Error extrinsic_error(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
  return {(estimate.translation() - truth.translation()).norm(),
          otrack::rotation_angle(estimate.linear(), truth.linear()) / kDeg};
}

}  // namespace

TEST_CASE("rig extrinsics of three cameras seeing one board are recovered (sigma 0.15 px)") {
  const Rig rig = three_cameras();
  const auto views = shoot(rig, 60, 0.15, 42, [](std::size_t, std::size_t) { return true; });
  for (std::size_t c = 0; c < 3; ++c) {
    std::size_t n = 0;
    for (const auto& v : views[c]) n += v.found ? 1 : 0;
    REQUIRE(n >= 15);
  }
  const otrack::RigResult r = otrack::calibrate_rig(rig.cameras, views);
  CHECK(r.dropped.empty());
  CHECK(r.rms_px < 0.25);
  CHECK(r.cameras[0].T_camera_rig().isApprox(Eigen::Isometry3d::Identity()));
  for (std::size_t c = 1; c < 3; ++c) {
    const Error e = extrinsic_error(r.cameras[c].T_camera_rig(), rig.T_camera_rig[c]);
    WARN("rig camera " << c << ": " << e.mm << " mm, " << e.deg << " deg off (rms " << r.rms_px << " px, "
                       << r.shots_used << " shots, " << r.iterations << " iterations)");
    CHECK(e.mm < 0.1);
    CHECK(e.deg < 0.05);
  }
}

TEST_CASE("rig extrinsics chain through a camera when two cameras never see the board together (sigma 0.1 px)") {
  const Rig rig = three_cameras();
  // Shots 0-59: cameras 0 and 1 only; shots 60-119: cameras 1 and 2 only. Errors add up
  // along the chain, so camera 2 is placed less well than with shots all three see.
  const auto views = shoot(rig, 120, 0.1, 7, [](std::size_t c, std::size_t s) { return s < 60 ? c != 2 : c != 0; });
  const otrack::RigResult r = otrack::calibrate_rig(rig.cameras, views);
  for (std::size_t c = 1; c < 3; ++c) {
    const Error e = extrinsic_error(r.cameras[c].T_camera_rig(), rig.T_camera_rig[c]);
    WARN("chained rig camera " << c << ": " << e.mm << " mm, " << e.deg << " deg off");
    CHECK(e.mm < 0.1);
    CHECK(e.deg < 0.05);
  }
  // The reference can be any camera: with camera 1 the others are placed relative to it.
  otrack::RigOptions options;
  options.reference = 1;
  const otrack::RigResult r1 = otrack::calibrate_rig(rig.cameras, views, options);
  const Eigen::Isometry3d T_c2_c1 = rig.T_camera_rig[2] * rig.T_camera_rig[1].inverse();
  CHECK(extrinsic_error(r1.cameras[2].T_camera_rig(), T_c2_c1).mm < 0.1);
  CHECK(r1.cameras[1].T_camera_rig().isApprox(Eigen::Isometry3d::Identity()));
}

TEST_CASE("rig calibration refuses a camera that shares no shot and drops inconsistent views") {
  const Rig rig = three_cameras();
  SECTION("no overlap") {
    const auto views = shoot(rig, 20, 0.15, 3, [](std::size_t c, std::size_t) { return c != 2; });
    CHECK_THROWS_WITH(otrack::calibrate_rig(rig.cameras, views), Catch::Matchers::Contains("camera(s) 2 never see"));
  }
  SECTION("a chessboard numbered from the other end in one view") {
    auto views = shoot(rig, 20, 0.15, 5, [](std::size_t, std::size_t) { return true; });
    std::size_t shot = 0;
    while (!views[1][shot].found) ++shot;
    std::reverse(views[1][shot].image_points.begin(), views[1][shot].image_points.end());
    const otrack::RigResult r = otrack::calibrate_rig(rig.cameras, views);
    REQUIRE(r.dropped.size() == 1);
    CHECK(r.dropped[0].camera == 1);
    CHECK(r.dropped[0].shot == shot);
    CHECK_THAT(r.dropped[0].reason, Catch::Matchers::Contains("other end"));
    CHECK(extrinsic_error(r.cameras[1].T_camera_rig(), rig.T_camera_rig[1]).mm < 0.1);
  }
}

// Views for one camera's intrinsics, taken the usual way: the board close, tilted, moved
// over the whole image.
std::vector<otrack::BoardView> intrinsic_views(const otrack::CameraModel& cam, std::size_t n, double noise_px, unsigned seed) {
  const otrack::Chessboard board{11, 8, 30.0};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, noise_px);
  std::vector<otrack::BoardView> views;
  while (views.size() < n) {
    const double z = 650.0 + 150.0 * u(rng);
    const Eigen::Isometry3d T_camera_board =
        pose(180.0 + 40.0 * u(rng), 40.0 * u(rng), 30.0 * u(rng), {0.2 * z * u(rng), 0.15 * z * u(rng), z}) *
        pose(0, 0, 0, {-150.0, -105.0, 0.0});
    otrack::BoardView v;
    v.name = "intrinsics" + std::to_string(views.size());
    v.image_width = cam.width();
    v.image_height = cam.height();
    v.found = true;
    for (int id = 0; id < otrack::board_corner_count(board); ++id) {
      const cv::Point3f o = otrack::board_corner(board, id);
      const Eigen::Vector3d p = T_camera_board * Eigen::Vector3d(o.x, o.y, o.z);
      const Eigen::Vector2d px = cam.project(p);
      v.found = v.found && p.z() > 0.0 && cam.in_image(px, 5.0);
      v.ids.push_back(id);
      v.object_points.push_back(o);
      v.image_points.emplace_back(static_cast<float>(px.x() + gauss(rng)), static_cast<float>(px.y() + gauss(rng)));
    }
    if (v.found) views.push_back(std::move(v));
  }
  return views;
}

TEST_CASE("rig from calibrated intrinsics: each camera calibrated on its own, then the rig") {
  const Rig rig = three_cameras();
  std::vector<otrack::CameraModel> calibrated;
  for (std::size_t c = 0; c < 3; ++c) {
    const otrack::IntrinsicsResult in = otrack::calibrate_intrinsics(intrinsic_views(rig.cameras[c], 25, 0.15, 100 + static_cast<unsigned>(c)));
    calibrated.push_back(in.camera);
    WARN("camera " << c << " intrinsics error: fx " << in.camera.fx() - rig.cameras[c].fx() << " px, cx "
                   << in.camera.cx() - rig.cameras[c].cx() << " px, cy " << in.camera.cy() - rig.cameras[c].cy()
                   << " px; rms " << in.rms_px << " px");
    CHECK(std::abs(in.camera.fx() / rig.cameras[c].fx() - 1.0) < 0.002);
  }
  const auto views = shoot(rig, 60, 0.15, 42, [](std::size_t, std::size_t) { return true; });
  const otrack::RigResult fixed = otrack::calibrate_rig(calibrated, views);
  otrack::RigOptions options;
  options.refine_intrinsics = true;
  const otrack::RigResult refined = otrack::calibrate_rig(calibrated, views, options);
  for (std::size_t c = 1; c < 3; ++c) {
    const Error ef = extrinsic_error(fixed.cameras[c].T_camera_rig(), rig.T_camera_rig[c]);
    const Error er = extrinsic_error(refined.cameras[c].T_camera_rig(), rig.T_camera_rig[c]);
    WARN("rig camera " << c << " with calibrated intrinsics: " << ef.mm << " mm, " << ef.deg << " deg off (held fixed), "
                       << er.mm << " mm, " << er.deg << " deg off (refined in the joint step)");
    // The intrinsics' own errors now dominate (0.05 % of focal length is 0.6 mm at 1.2 m);
    // refining them on rig shots that cover only part of each image need not help.
    CHECK(ef.mm < 0.5);
    CHECK(ef.deg < 0.1);
    CHECK(er.mm < 1.0);
    CHECK(er.deg < 0.1);
  }
  WARN("rig rms: " << fixed.rms_px << " px with intrinsics held, " << refined.rms_px << " px refined");
  CHECK(refined.rms_px <= fixed.rms_px);
}

TEST_CASE("ChArUco intrinsics from rendered images of OpenCV's board drawing") {
  const otrack::CharucoBoard board{7, 5, 30.0, 22.0, "DICT_4X4_50"};
  const otrack::BoardDetector detector(board);
  // The board as printed: 80 px a square.
  constexpr int kPx = 80;
  const double mm_per_px = board.square_mm / kPx;
  cv::Mat printed;
  cv::aruco::CharucoBoard::create(7, 5, 30.0f, 22.0f, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50))
      ->draw(cv::Size(7 * kPx, 5 * kPx), printed, 0, 1);
  cv::Mat printed_with_margin;
  cv::copyMakeBorder(printed, printed_with_margin, kPx, kPx, kPx, kPx, cv::BORDER_CONSTANT, cv::Scalar(255));

  const otrack::CameraModel truth(800, 600, 700.0, 700.0, 405.0, 296.0);
  // Tilted up to 40 deg in every direction, the board in different parts of the image.
  std::vector<Eigen::Isometry3d> T_camera_board;
  for (int i = 0; i < 16; ++i) {
    const double azimuth = 2.0 * 3.14159265358979323846 * i / 16.0;
    const double tilt = i % 2 == 0 ? 40.0 : 25.0;
    T_camera_board.push_back(pose(tilt * std::cos(azimuth), tilt * std::sin(azimuth), 10.0 * std::sin(3.0 * azimuth),
                                  {-105.0 + 50.0 * std::sin(azimuth), -75.0 - 40.0 * std::cos(azimuth), 440.0 + 30.0 * (i % 3)}));
  }
  std::vector<otrack::BoardView> views;
  for (std::size_t i = 0; i < T_camera_board.size(); ++i) {
    // Printed pixel (u, v) (pixel centres at integers, margin included) -> board mm -> image.
    Eigen::Matrix3d A;
    A << mm_per_px, 0, (0.5 - kPx) * mm_per_px, 0, mm_per_px, (0.5 - kPx) * mm_per_px, 0, 0, 1;
    Eigen::Matrix3d Rt;
    Rt.col(0) = T_camera_board[i].linear().col(0);
    Rt.col(1) = T_camera_board[i].linear().col(1);
    Rt.col(2) = T_camera_board[i].translation();
    const Eigen::Matrix3d H = truth.K() * Rt * A;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
    cv::Mat image;
    cv::warpPerspective(printed_with_margin, image, Hcv, cv::Size(800, 600), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                        cv::Scalar(255));
    otrack::BoardView v = detector.detect(image, "render" + std::to_string(i));
    CHECK(v.found);
    CHECK(v.size() >= 20);
    for (std::size_t k = 0; k < v.size(); ++k) {
      const cv::Point3f expected = otrack::board_corner(board, v.ids[k]);
      CHECK(v.object_points[k] == expected);  // board_corner is OpenCV's ChArUco geometry
    }
    views.push_back(std::move(v));
  }
  otrack::IntrinsicsOptions options;
  options.zero_tangential = true;
  options.fix_k3 = true;
  const otrack::IntrinsicsResult r = otrack::calibrate_intrinsics(views, options);
  WARN("charuco: fx " << r.camera.fx() << " fy " << r.camera.fy() << " cx " << r.camera.cx() << " cy " << r.camera.cy()
                      << " (truth 700 700 405 296; 1-sigma cx " << r.std_dev.cx << ", cy " << r.std_dev.cy << "), rms "
                      << r.rms_px << " px, " << r.used_views() << " views");
  CHECK(std::abs(r.camera.fx() / 700.0 - 1.0) < 0.005);
  CHECK(std::abs(r.camera.fy() / 700.0 - 1.0) < 0.005);
  CHECK(std::abs(r.camera.cx() - 405.0) < 2.0);
  CHECK(std::abs(r.camera.cy() - 296.0) < 2.0);
  CHECK(r.rms_px < 0.3);
}

TEST_CASE("ChArUco corners of rendered rig views lie where the lens model projects them") {
  // The corners are where calibration takes them to be: no half-pixel shift (OpenCV 4.6's
  // interpolateCornersCharuco alone is +0.5 px off in x and y), and within a tenth of a
  // pixel through a distorted lens, with noise, at the tilts a rig's calibration shows.
  const otrack::SceneConfig scene = otrack::scene_preset("jhu_rig");
  otrack::BoardViewsOptions options;
  options.shots = 6;
  const std::vector<Eigen::Isometry3d> shots = otrack::board_shots(scene, options);
  const otrack::BoardDetector detector(options.board);
  double sum_x = 0.0, sum_y = 0.0, sum_sq = 0.0;
  std::size_t n = 0, views = 0;
  for (std::size_t c = 0; c < 2; ++c) {
    otrack::BoardRenderer renderer(scene.rig[c], options.board, 3 + c);
    for (std::size_t s = 0; s < shots.size(); ++s) {
      const Eigen::Isometry3d T = scene.rig[c].T_camera_rig() * shots[s];
      const otrack::BoardView v = detector.detect(renderer.render(T, scene.noise_sigma, 100 + s));
      if (!v.found) continue;
      ++views;
      for (std::size_t k = 0; k < v.size(); ++k) {
        const cv::Point3f& p = v.object_points[k];
        const Eigen::Vector2d truth = scene.rig[c].project(T * Eigen::Vector3d(p.x, p.y, p.z));
        const double dx = v.image_points[k].x - truth.x(), dy = v.image_points[k].y - truth.y();
        sum_x += dx, sum_y += dy, sum_sq += dx * dx + dy * dy, ++n;
      }
    }
  }
  REQUIRE(views >= 10);
  const auto count = static_cast<double>(n);
  const double mean_x = sum_x / count, mean_y = sum_y / count, rms = std::sqrt(sum_sq / count);
  WARN("rendered ChArUco corners: " << n << " in " << views << " views, mean offset (" << mean_x << ", " << mean_y
                                    << ") px, RMS " << rms << " px");
  CHECK(std::abs(mean_x) < 0.03);
  CHECK(std::abs(mean_y) < 0.03);
  CHECK(rms < 0.1);
}

TEST_CASE("chessboard corners are numbered from the same physical corner however the board turns") {
  // A 9x6 board drawn, then turned half a turn: corner 0 must follow the board.
  const otrack::Chessboard board{9, 6, 20.0};
  constexpr int kPx = 40;
  cv::Mat printed(8 * kPx + 7 * kPx, 10 * kPx + 2 * kPx, CV_8U, cv::Scalar(255));
  for (int r = 0; r < 7; ++r)
    for (int c = 0; c < 10; ++c)
      if ((r + c) % 2 == 0) printed(cv::Rect(kPx + c * kPx, 4 * kPx + r * kPx, kPx, kPx)).setTo(0);
  cv::Mat turned;
  cv::rotate(printed, turned, cv::ROTATE_180);
  const otrack::BoardDetector detector(board);
  const otrack::BoardView a = detector.detect(printed), b = detector.detect(turned);
  REQUIRE(a.found);
  REQUIRE(b.found);
  // The same physical corner, seen through the half turn.
  const cv::Point2f a0 = a.image_points[0];
  const cv::Point2f b0_back(static_cast<float>(turned.cols - 1) - b.image_points[0].x,
                            static_cast<float>(turned.rows - 1) - b.image_points[0].y);
  CHECK(cv::norm(a0 - b0_back) < 0.5);
}
