// PlanarPose on projected corners (no rendering): the choice between the two IPPE
// solutions, through fronto-parallel views and in the cases where it is unsafe.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include <opencv2/aruco.hpp>

#include <otrack/aruco.hpp>
#include <otrack/synth.hpp>

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

otrack::CameraModel camera() {
  otrack::CameraModel cam(1920, 1080, 1400.0, 1400.0, 962.5, 538.0);
  const double d[5] = {-0.12, 0.09, 0.0004, -0.0003, -0.02};
  cam.set_distortion(d, 5);
  return cam;
}

// The marker at `distance` on the optical axis, tilted by `tilt` about its x axis (and a
// little about y), turned to face the camera.
Eigen::Isometry3d marker_pose(double distance, double tilt, double tilt_y = 3.0 * kDeg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(20.0, -10.0, distance);
  T.linear() = (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  return T;
}

otrack::MarkerObservations observe(const otrack::Tool& tool, const otrack::CameraModel& cam, const Eigen::Isometry3d& T,
                                   double t, std::mt19937& rng, double sigma) {
  std::normal_distribution<double> noise(0.0, sigma);
  otrack::MarkerObservations obs;
  obs.stamp.timestamp = t;
  for (std::size_t i = 0; i < tool.aruco.size(); ++i) {
    const double h = 0.5 * tool.aruco[i].size;
    const Eigen::Vector3d c[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    otrack::MarkerCorners mc;
    mc.id = tool.aruco[i].id;
    mc.marker = static_cast<int>(i);
    for (std::size_t k = 0; k < 4; ++k)
      mc.corners[k] = cam.project(T * tool.aruco[i].T_tool_marker * c[k]) + Eigen::Vector2d(noise(rng), noise(rng));
    obs.markers.push_back(mc);
  }
  return obs;
}

double angle_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg;
}

}  // namespace

TEST_CASE("aruco pose: 600 frames through fronto-parallel views, no flips") {
  const otrack::Tool tool = otrack::aruco_pointer_tool();
  const otrack::CameraModel cam = camera();
  otrack::PlanarPose pose(tool, cam);  // its own last poses predict the next
  std::mt19937 rng(5);
  int tracked = 0, flips = 0, ambiguous = 0, fronto_tracked = 0, fronto = 0;
  for (int f = 0; f < 600; ++f) {
    const double t = f / 30.0;
    // Tilts swing between -35 and +35 deg: through 0 four times, at 250 to 450 mm.
    const double tilt = 35.0 * kDeg * std::cos(2.0 * std::numbers::pi * t / 10.0);
    const double tilt_y = 4.0 * kDeg * std::sin(2.0 * std::numbers::pi * t / 7.0);
    const Eigen::Isometry3d T = marker_pose(350.0 + 100.0 * std::sin(2.0 * std::numbers::pi * t / 13.0), tilt, tilt_y);
    const auto p = pose.process(observe(tool, cam, T, t, rng, 0.1));
    const bool near_fronto = std::abs(tilt) < 5.0 * kDeg;
    fronto += near_fronto;
    if (p.lost_reason == otrack::LostReason::ambiguous) ++ambiguous;
    if (!p.tracked()) continue;
    ++tracked;
    fronto_tracked += near_fronto;
    if (angle_deg(p.T_camera_tool, T) > 3.0) ++flips;
  }
  std::printf("[aruco pose] 600 frames via fronto-parallel: %d tracked, %d ambiguous, %d flips; %d of %d near-fronto frames tracked\n",
              tracked, ambiguous, flips, fronto_tracked, fronto);
  CHECK(flips == 0);
  CHECK(tracked >= 590);
  CHECK(fronto_tracked == fronto);  // the prediction carries it through
}

TEST_CASE("aruco pose: without a prediction, a near fronto-parallel marker is ambiguous, not guessed") {
  const otrack::Tool tool = otrack::aruco_pointer_tool();
  const otrack::CameraModel cam = camera();
  std::mt19937 rng(11);
  int ambiguous = 0, flips = 0;
  for (int trial = 0; trial < 50; ++trial) {
    otrack::PlanarPoseOptions o;
    o.pixel_sigma = 0.3;  // the corner noise of this test
    otrack::PlanarPose pose(tool, cam, o);  // a new stage: no last poses, a cold start
    const Eigen::Isometry3d T = marker_pose(900.0, 6.0 * kDeg, 2.0 * kDeg);
    const auto p = pose.process(observe(tool, cam, T, 0.0, rng, 0.3));
    ambiguous += p.lost_reason == otrack::LostReason::ambiguous;
    // A flip: the pose returned is the candidate farther from the truth (with this much
    // noise both may be a few degrees off, and near-coincident candidates are one answer).
    const auto& c = pose.candidates();
    const double nearest = std::min(angle_deg(c[0].T, T), c[1].valid ? angle_deg(c[1].T, T) : 1e9);
    if (p.tracked() && angle_deg(p.T_camera_tool, T) > nearest + 2.0) ++flips;
  }
  std::printf("[aruco pose] 50 cold starts at 900 mm, 6 deg tilt: %d ambiguous, %d flips\n", ambiguous, flips);
  CHECK(flips == 0);
  CHECK(ambiguous >= 25);  // most cold starts are refused; the rest had one clear answer
}

TEST_CASE("aruco pose: a clearly tilted marker is unambiguous on its own") {
  const otrack::Tool tool = otrack::aruco_pointer_tool();
  const otrack::CameraModel cam = camera();
  std::mt19937 rng(3);
  otrack::PlanarPose pose(tool, cam);
  const Eigen::Isometry3d T = marker_pose(350.0, 35.0 * kDeg);
  const auto p = pose.process(observe(tool, cam, T, 0.0, rng, 0.1));
  REQUIRE(p.tracked());
  CHECK(angle_deg(p.T_camera_tool, T) < 1.0);
  CHECK(p.rms_reprojection_px < 0.3);
  CHECK(p.markers_used == 1);
  CHECK((p.tip_camera - T * tool.tip).norm() < 2.0);
  // The covariance is a covariance: symmetric, positive, depth the least certain.
  CHECK((p.covariance - p.covariance.transpose()).norm() < 1e-9 * p.covariance.norm());
  CHECK(p.covariance(2, 2) > p.covariance(0, 0));
  CHECK(p.covariance.ldlt().isPositive());
}

TEST_CASE("aruco pose: a prediction that the image clearly contradicts gives ambiguous, not a flip") {
  const otrack::Tool tool = otrack::aruco_pointer_tool();
  const otrack::CameraModel cam = camera();
  std::mt19937 rng(9);
  otrack::PlanarPose pose(tool, cam);  // its own last poses predict the next
  REQUIRE(pose.process(observe(tool, cam, marker_pose(350.0, 30.0 * kDeg, 0.0), 0.0, rng, 0.1)).tracked());
  // One frame later the marker shows the mirror tilt: the prediction points at the wrong
  // IPPE solution, the image at the other.
  const auto p = pose.process(observe(tool, cam, marker_pose(350.0, -30.0 * kDeg, 0.0), 1.0 / 30.0, rng, 0.1));
  CHECK(p.lost_reason == otrack::LostReason::ambiguous);
  CHECK_FALSE(p.tracked());
}

TEST_CASE("aruco pose: several markers are used jointly, and no markers is lost") {
  otrack::Tool tool = otrack::aruco_pointer_tool();
  otrack::ArucoMarker b = tool.aruco[0];
  b.id = 3;
  b.T_tool_marker.translate(Eigen::Vector3d(60.0, 0.0, 0.0));
  tool.aruco.push_back(b);  // coplanar, side by side
  const otrack::CameraModel cam = camera();
  std::mt19937 rng(1);
  otrack::PlanarPose pose(tool, cam);
  const Eigen::Isometry3d T = marker_pose(400.0, 25.0 * kDeg);
  const auto p = pose.process(observe(tool, cam, T, 0.0, rng, 0.1));
  REQUIRE(p.tracked());
  CHECK(p.markers_used == 2);
  CHECK(angle_deg(p.T_camera_tool, T) < 0.5);
  otrack::MarkerObservations none;
  CHECK(pose.process(none).lost_reason == otrack::LostReason::no_markers);
  // One of the two is enough.
  auto one = observe(tool, cam, T, 0.0, rng, 0.1);
  one.markers[0] = one.markers[1];
  one.markers.pop_back();
  const auto q = pose.process(one);
  REQUIRE(q.tracked());
  CHECK(q.markers_used == 1);
  CHECK((q.tip_camera - T * tool.tip).norm() < 3.0);
}

TEST_CASE("aruco: a printed marker, a tool sheet and a board are detected, at the size asked for") {
  const cv::Mat m = otrack::marker_image("DICT_4X4_50", 7, 50.0, 300.0, 50.0 / 6.0);
  const int side = otrack::mm_to_px(50.0, 300.0);
  CHECK(m.cols == side + 2 * otrack::mm_to_px(50.0 / 6.0, 300.0));
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(m, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  REQUIRE(ids.size() == 1);
  CHECK(ids[0] == 7);
  CHECK(std::abs(cv::norm(corners[0][1] - corners[0][0]) - side) < 2.0);

  const cv::Mat board = otrack::board_image("DICT_4X4_50", 10, 2, 3, 30.0, 6.0, 200.0, 5.0);
  cv::aruco::detectMarkers(board, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  std::sort(ids.begin(), ids.end());
  CHECK(ids == std::vector<int>{10, 11, 12, 13, 14, 15});

  otrack::Tool tool = otrack::aruco_pointer_tool();
  otrack::ArucoMarker b = tool.aruco[0];
  b.id = 3;
  tool.aruco.push_back(b);
  const cv::Mat sheet = otrack::tool_sheet(tool, 150.0, 5.0);
  cv::aruco::detectMarkers(sheet, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  std::sort(ids.begin(), ids.end());
  CHECK(ids == std::vector<int>{3, 7});
  CHECK_THROWS_AS(otrack::marker_image("DICT_4X4_50", 50, 50.0, 300.0, 5.0), std::invalid_argument);
}
