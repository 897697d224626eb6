// The Eigen camera model must agree with OpenCV's own projection and undistortion.
#include <catch2/catch.hpp>

#include <vector>

#include <opencv2/calib3d.hpp>

#include <otrack/core/camera.hpp>

namespace {

otrack::CameraModel make_camera(std::size_t n) {
  otrack::CameraModel cam(1920, 1080, 1400.0, 1390.0, 955.0, 545.0);
  const double all[14] = {-0.28, 0.09, 0.0012, -0.0007, -0.012, 0.05, -0.02, 0.01,
                          0.001, -0.0005, 0.0008, 0.0003, 0.01, -0.015};
  cam.set_distortion(all, n);
  return cam;
}

cv::Mat cv_K(const otrack::CameraModel& c) {
  return (cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1);
}
cv::Mat cv_D(const otrack::CameraModel& c) {
  cv::Mat d(1, static_cast<int>(c.distortion_count()), CV_64F);
  for (int i = 0; i < d.cols; ++i) d.at<double>(i) = c.distortion()[static_cast<std::size_t>(i)];
  return d;
}

}  // namespace

TEST_CASE("project agrees with cv::projectPoints for every distortion model") {
  for (std::size_t n : {0u, 4u, 5u, 8u, 12u, 14u}) {
    CAPTURE(n);
    const auto cam = make_camera(n);
    std::vector<cv::Point3d> pts;
    for (double x = -150; x <= 150; x += 50)
      for (double y = -90; y <= 90; y += 45) pts.emplace_back(x, y, 300.0 + x * 0.3);
    std::vector<cv::Point2d> ref;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv_K(cam),
                      n ? cv_D(cam) : cv::Mat(), ref);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector2d p = cam.project({pts[i].x, pts[i].y, pts[i].z});
      REQUIRE(p.x() == Approx(ref[i].x).margin(1e-6));
      REQUIRE(p.y() == Approx(ref[i].y).margin(1e-6));
    }
  }
}

TEST_CASE("distort's Jacobian is its derivative, for every distortion model") {
  for (std::size_t n : {0u, 4u, 5u, 8u, 12u, 14u}) {
    CAPTURE(n);
    const auto cam = make_camera(n);
    for (double x = -0.6; x <= 0.6; x += 0.2)
      for (double y = -0.4; y <= 0.4; y += 0.2) {
        Eigen::Matrix2d J;
        const Eigen::Vector2d xy(x, y);
        const Eigen::Vector2d d = cam.distort(xy, J);
        CHECK((d - cam.distort(xy)).norm() < 1e-15);
        constexpr double h = 1e-6;
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector2d e = Eigen::Vector2d::Unit(k) * h;
          const Eigen::Vector2d numeric = (cam.distort(xy + e) - cam.distort(xy - e)) / (2.0 * h);
          CAPTURE(x, y, k);
          CHECK((J.col(k) - numeric).norm() < 1e-7);
        }
      }
  }
}

TEST_CASE("undistort agrees with cv::undistortPoints and inverts project") {
  for (std::size_t n : {5u, 8u, 12u, 14u}) {
    CAPTURE(n);
    const auto cam = make_camera(n);
    std::vector<cv::Point2d> px;
    for (double u = 20; u < 1920; u += 190)
      for (double v = 20; v < 1080; v += 150) px.emplace_back(u, v);
    std::vector<cv::Point2d> ref;
    cv::undistortPoints(px, ref, cv_K(cam), cv_D(cam), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-14));
    for (std::size_t i = 0; i < px.size(); ++i) {
      const Eigen::Vector2d xy = cam.undistort({px[i].x, px[i].y});
      CHECK(xy.x() == Approx(ref[i].x).margin(1e-7));
      CHECK(xy.y() == Approx(ref[i].y).margin(1e-7));
      // and back again: our own round trip is exact to far below a pixel
      const Eigen::Vector2d back = cam.project({xy.x(), xy.y(), 1.0});
      CHECK((back - Eigen::Vector2d(px[i].x, px[i].y)).norm() < 1e-6);
    }
  }
}

TEST_CASE("a camera rejects a distortion vector OpenCV does not know") {
  otrack::CameraModel cam(640, 480, 500, 500, 320, 240);
  const double d[6] = {};
  REQUIRE_THROWS_WITH(cam.set_distortion(d, 6), Catch::Contains("4, 5, 8, 12 or 14"));
}

TEST_CASE("ray points through the pixel") {
  const auto cam = make_camera(5);
  const Eigen::Vector2d px(1500.25, 200.75);
  const Eigen::Vector3d r = cam.ray(px);
  REQUIRE(r.norm() == Approx(1.0));
  REQUIRE((cam.project(r * 321.0) - px).norm() < 1e-6);
}
