// ROS 1's camera_info and pose numbers against otrack's types (otrack/ros/ros_values.hpp):
// the whole distortion model kept, K for raw images and P for rectified ones, a camera_info
// that cannot be used refused with what is wrong, poses and covariances in ROS's units.
#include <array>
#include <limits>
#include <string>
#include <variant>

#include <catch2/catch.hpp>

#include <otrack/ros/ros_values.hpp>

namespace {

otrack::ros1::CameraInfoValues info_720p() {
  otrack::ros1::CameraInfoValues v;
  v.width = 1280;
  v.height = 720;
  v.distortion_model = "rational_polynomial";
  v.D = {-0.1, 0.02, 0.001, -0.002, 0.003, 0.01, -0.02, 0.03};
  v.K = {900, 0, 640, 0, 905, 360, 0, 0, 1};
  v.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  v.P = {880, 0, 630, 0, 0, 885, 350, 0, 0, 0, 1, 0};
  return v;
}

std::string problem_of(const otrack::ros1::CameraInfoValues& v,
                       otrack::ros1::ImageGeometry g = otrack::ros1::ImageGeometry::raw) {
  const auto r = otrack::ros1::camera_from_info(v, g);
  return std::holds_alternative<std::string>(r) ? std::get<std::string>(r) : std::string();
}

}  // namespace

TEST_CASE("camera_info: raw images take K and every distortion coefficient", "[ros]") {
  const auto r = otrack::ros1::camera_from_info(info_720p(), otrack::ros1::ImageGeometry::raw);
  REQUIRE(std::holds_alternative<otrack::CameraModel>(r));
  const auto& cam = std::get<otrack::CameraModel>(r);
  CHECK(cam.width() == 1280);
  CHECK(cam.fx() == 900.0);
  CHECK(cam.fy() == 905.0);
  CHECK(cam.cy() == 360.0);
  // All eight (aruco_ros keeps four and zeroes the rest).
  REQUIRE(cam.distortion_count() == 8);
  CHECK(cam.distortion()[5] == 0.01);
  CHECK(cam.distortion()[7] == 0.03);
}

TEST_CASE("camera_info: rectified images take P and no distortion", "[ros]") {
  const auto r = otrack::ros1::camera_from_info(info_720p(), otrack::ros1::ImageGeometry::rectified);
  REQUIRE(std::holds_alternative<otrack::CameraModel>(r));
  const auto& cam = std::get<otrack::CameraModel>(r);
  CHECK(cam.fx() == 880.0);
  CHECK(cam.fy() == 885.0);
  CHECK(cam.cx() == 630.0);
  CHECK_FALSE(cam.has_distortion());
}

TEST_CASE("camera_info: a rectified stereo camera (R not the identity) is refused", "[ros]") {
  auto v = info_720p();
  v.R = {0.9998, -0.02, 0, 0.02, 0.9998, 0, 0, 0, 1};
  CHECK_THAT(problem_of(v, otrack::ros1::ImageGeometry::rectified), Catch::Contains("R is not the identity"));
  CHECK(problem_of(v, otrack::ros1::ImageGeometry::raw).empty());  // raw images: R plays no part
  v.R = {};  // not given
  CHECK(problem_of(v, otrack::ros1::ImageGeometry::rectified).empty());
}

TEST_CASE("camera_info that cannot be used is refused, saying why", "[ros]") {
  auto v = info_720p();
  v.K = {};  // what an uncalibrated driver publishes
  CHECK_THAT(problem_of(v), Catch::Contains("the camera is not calibrated"));
  v = info_720p();
  v.distortion_model = "equidistant";
  CHECK_THAT(problem_of(v), Catch::Contains("fisheye") && Catch::Contains("rectified"));
  v = info_720p();
  v.distortion_model = "plumb_bob";
  CHECK_THAT(problem_of(v), Catch::Contains("plumb_bob has 5 coefficients") && Catch::Contains("got 8"));
  v = info_720p();
  v.distortion_model = "weird";
  CHECK_THAT(problem_of(v), Catch::Contains("'weird' is unknown"));
  v = info_720p();
  v.binning_x = 2;
  CHECK_THAT(problem_of(v), Catch::Contains("binning"));
  v = info_720p();
  v.roi_width = 320;
  v.roi_height = 240;
  CHECK_THAT(problem_of(v), Catch::Contains("region of interest"));
  v = info_720p();
  v.width = 0;
  CHECK_THAT(problem_of(v), Catch::Contains("no image size"));
  v = info_720p();
  v.P = {};
  CHECK_THAT(problem_of(v, otrack::ros1::ImageGeometry::rectified), Catch::Contains("camera_info's P"));
  v = info_720p();
  v.D[2] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(problem_of(v), Catch::Contains("not finite"));
  // No model and no coefficients: a camera without distortion.
  v = info_720p();
  v.distortion_model.clear();
  v.D.clear();
  CHECK(problem_of(v).empty());
}

TEST_CASE("a pose in ROS's units: metres, otrack's quaternion, the covariance scaled", "[ros]") {
  otrack::PoseCovariance cov = otrack::PoseCovariance::Zero();
  cov(0, 0) = 4.0;    // mm^2
  cov(0, 3) = 2.0;    // mm rad
  cov(3, 0) = 2.0;
  cov(5, 5) = 1e-4;   // rad^2
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(10.0, -20.0, 400.0);
  const auto pose = otrack::ToolPose::tracked_pose({}, T, {0.0, -120.0, 0.0}, 4, 0.3, cov);
  const otrack::ros1::PoseValues v = otrack::ros1::pose_values("pointer", pose);
  CHECK(v.tracked);
  CHECK(v.lost_reason == "none");
  CHECK(v.position_m[0] == Approx(0.010));
  CHECK(v.position_m[2] == Approx(0.400));
  CHECK(v.tip_m[0] == Approx(pose.tip_camera.x() * 1e-3));
  const Eigen::Quaterniond q = otrack::detail::unit_quaternion(T);  // the sign otrack's TUM files have
  CHECK(v.orientation_xyzw[0] == q.x());
  CHECK(v.orientation_xyzw[3] == q.w());
  CHECK(v.covariance[0] == Approx(4e-6));        // m^2
  CHECK(v.covariance[3] == Approx(2e-3));        // m rad, row 0 column 3
  CHECK(v.covariance[3 * 6 + 0] == Approx(2e-3));
  CHECK(v.covariance[35] == Approx(1e-4));       // rad^2 unchanged
  CHECK(v.markers == 4);
}

TEST_CASE("a lost pose carries its reason and no numbers", "[ros]") {
  const auto lost = otrack::ToolPose::lost({}, otrack::LostReason::too_few_markers, 2);
  const otrack::ros1::PoseValues v = otrack::ros1::pose_values("pointer", lost);
  CHECK_FALSE(v.tracked);
  CHECK(v.lost_reason == "too_few_markers");
  CHECK(v.markers == 2);
  CHECK(v.position_m == std::array<double, 3>{});
  CHECK(v.covariance == std::array<double, 36>{});
}
