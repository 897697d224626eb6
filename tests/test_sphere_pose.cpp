// The sphere method's pose stage: the silhouette model, correspondence, and refusals.
#include <catch2/catch.hpp>

#include <algorithm>
#include <random>

#include <otrack/filter/kalman.hpp>
#include <otrack/pose/sphere_pose.hpp>

namespace {

otrack::Tool pointer() {
  otrack::Tool t;
  t.name = "sphere_pointer";
  t.kind = otrack::MarkerKind::spheres;
  t.spheres.radius = 10.0;
  t.spheres.points = {{0, 0, 0}, {75, 0, 0}, {23, 104, 0}, {43, 42, 17}};
  t.tip = {0, -120, 0};
  return t;
}

otrack::CameraModel camera() {
  otrack::CameraModel cam(1920, 1080, 1400, 1400, 960, 540);
  const double d[5] = {-0.12, 0.05, 0.0005, -0.0003, 0.0};
  cam.set_distortion(d, 5);
  return cam;
}

Eigen::Isometry3d pose(double x, double y, double z, double rx, double ry, double rz) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// Blobs as a perfect detector would report them, plus optional centroid noise.
otrack::BlobObservations observe(const otrack::Tool& tool, const otrack::CameraModel& cam,
                                 const Eigen::Isometry3d& T, double noise = 0.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise > 0 ? noise : 1.0);  // used only with noise
  otrack::BlobObservations obs;
  for (const auto& p : tool.spheres.points) {
    otrack::SphereImage img;
    REQUIRE(otrack::sphere_image(cam, T * p, tool.spheres.radius, img));
    otrack::Blob b;
    b.centroid = otrack::distorted_centroid(cam, img);
    if (noise > 0) b.centroid += Eigen::Vector2d(n(rng), n(rng));
    b.radius = img.radius_px;
    b.area = 3.14159 * b.radius * b.radius;
    b.roundness = 0.95;
    b.fill = 1.0;
    obs.blobs.push_back(b);
  }
  std::shuffle(obs.blobs.begin(), obs.blobs.end(), rng);
  return obs;
}

double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / 3.14159265358979;
}

}  // namespace

TEST_CASE("the silhouette model matches a brute-force ray-traced sphere, distortion included") {
  const auto cam = camera();
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(0, 0, 300), Eigen::Vector3d(150, 90, 300), Eigen::Vector3d(-180, 100, 280)}) {
    CAPTURE(c.transpose());
    const double r = 10.0;
    otrack::SphereImage img;
    REQUIRE(otrack::sphere_image(cam, c, r, img));
    // Every pixel whose ray meets the sphere, supersampled 4x4.
    double area = 0, sx = 0, sy = 0;
    const int x0 = static_cast<int>(img.centre_px.x() - 2 * img.radius_px), x1 = static_cast<int>(img.centre_px.x() + 2 * img.radius_px);
    const int y0 = static_cast<int>(img.centre_px.y() - 2 * img.radius_px), y1 = static_cast<int>(img.centre_px.y() + 2 * img.radius_px);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        for (int s = 0; s < 16; ++s) {
          const Eigen::Vector2d px(x - 0.375 + 0.25 * (s % 4), y - 0.375 + 0.25 * (s / 4));
          const Eigen::Vector3d ray = cam.ray(px);
          const double t = ray.dot(c);
          if ((c - t * ray).squaredNorm() <= r * r) { area += 1.0 / 16; sx += px.x() / 16; sy += px.y() / 16; }
        }
    const Eigen::Vector2d centroid(sx / area, sy / area);
    CHECK((centroid - otrack::distorted_centroid(cam, img)).norm() < 0.01);
    CHECK(std::sqrt(area / 3.14159265358979) == Approx(img.radius_px).epsilon(0.01));
    // ... and off axis, the centroid is measurably not the projected centre: the bias is real.
    if (c.x() != 0) CHECK((centroid - cam.project(c)).norm() > 0.1);
  }
}

TEST_CASE("the pose of a four-sphere tool is recovered from unlabelled blobs") {
  const auto tool = pointer();
  const auto cam = camera();
  otrack::SpherePose estimator(tool, cam);
  int n = 0;
  for (double z : {260.0, 350.0, 440.0})
    for (double a : {-0.5, 0.0, 0.5}) {
      const auto T = pose(40 * a, -30 * a, z, 0.6 * a, -0.4 * a, 1.2 * a + 0.3);
      const auto result = estimator.process(observe(tool, cam, T));
      CAPTURE(z, a, otrack::to_string(result.lost_reason));
      REQUIRE(result.tracked());
      CHECK((result.T_camera_tool.translation() - T.translation()).norm() < 1e-3);
      CHECK(rotation_error_deg(result.T_camera_tool, T) < 1e-3);
      CHECK((result.tip_camera - T * tool.tip).norm() < 1e-3);
      CHECK(result.markers_used == 4);
      CHECK(result.rms_reprojection_px < 1e-3);
      ++n;
    }
  REQUIRE(n == 9);
}

TEST_CASE("noisy centroids give a pose close to the truth and an honest covariance") {
  const auto tool = pointer();
  const auto cam = camera();
  otrack::SpherePose estimator(tool, cam);
  const auto T = pose(20, 10, 320, 0.3, 0.2, 0.5);
  const auto result = estimator.process(observe(tool, cam, T, 0.2, 7));
  REQUIRE(result.tracked());
  CHECK((result.tip_camera - T * tool.tip).norm() < 1.5);
  CHECK(result.rms_reprojection_px < 0.5);
  // Depth is the least certain direction of a small tool seen from afar.
  CHECK(result.covariance(2, 2) > result.covariance(0, 0));
}

TEST_CASE("distractor blobs of the right size do not steal a sphere") {
  const auto tool = pointer();
  const auto cam = camera();
  otrack::SpherePose estimator(tool, cam);
  const auto T = pose(-30, 20, 300, -0.3, 0.4, 2.0);
  auto obs = observe(tool, cam, T);
  const double r = obs.blobs[0].radius;
  for (const Eigen::Vector2d& px : {Eigen::Vector2d(300, 200), Eigen::Vector2d(1500, 800), Eigen::Vector2d(1000, 300)}) {
    otrack::Blob d;
    d.centroid = px;
    d.radius = r;
    d.roundness = 0.95;
    d.fill = 1.0;
    obs.blobs.push_back(d);
  }
  const auto result = estimator.process(obs);
  REQUIRE(result.tracked());
  CHECK((result.tip_camera - T * tool.tip).norm() < 1e-3);
}

TEST_CASE("a hidden or part-hidden sphere gives lost, never a pose") {
  const auto tool = pointer();
  const auto cam = camera();
  otrack::SpherePose estimator(tool, cam);
  const auto T = pose(10, 0, 330, 0.2, -0.3, 0.8);

  SECTION("one sphere hidden") {
    auto obs = observe(tool, cam, T);
    obs.blobs.pop_back();
    const auto r = estimator.process(obs);
    REQUIRE_FALSE(r.tracked());
    REQUIRE(r.lost_reason == otrack::LostReason::too_few_markers);
  }
  SECTION("one sphere hidden, a distractor where it might be") {
    auto obs = observe(tool, cam, T);
    obs.blobs[3].centroid += Eigen::Vector2d(12, -9);
    REQUIRE_FALSE(estimator.process(obs).tracked());
  }
  SECTION("half a sphere hidden: its centroid shifts and its blob shrinks") {
    auto obs = observe(tool, cam, T);
    obs.blobs[1].radius *= std::sqrt(0.5);
    obs.blobs[1].centroid += Eigen::Vector2d(0.42 * obs.blobs[1].radius, 0);
    REQUIRE_FALSE(estimator.process(obs).tracked());
  }
  SECTION("nothing at all") {
    REQUIRE(estimator.process(otrack::BlobObservations{}).lost_reason == otrack::LostReason::no_markers);
  }
}

TEST_CASE("blobs that cannot be spheres of this radius in the working range are ignored") {
  const auto tool = pointer();
  const auto cam = camera();
  otrack::SpherePose estimator(tool, cam, {.min_depth_mm = 200, .max_depth_mm = 600});
  auto obs = observe(tool, cam, pose(0, 0, 300, 0.1, 0.1, 0.1));
  for (auto& b : obs.blobs) b.radius *= 3.0;  // far too big for a 10 mm sphere at >= 200 mm
  REQUIRE(estimator.process(obs).lost_reason == otrack::LostReason::too_few_markers);
}

TEST_CASE("a tool file of the wrong kind is refused with its name") {
  auto tool = pointer();
  tool.kind = otrack::MarkerKind::aruco;
  REQUIRE_THROWS_WITH(otrack::SpherePose(tool, camera()), Catch::Contains("sphere_pointer"));
}

TEST_CASE("the Kalman filter smooths a still tool and resets on loss") {
  const auto tool = pointer();
  const auto cam = camera();
  otrack::SpherePose estimator(tool, cam);
  // A still tool: low process noise says so.
  otrack::Kalman kalman({.translation_accel_sigma = 20.0, .rotation_accel_sigma = 0.2});
  const auto T = pose(5, -5, 350, 0.2, 0.1, 0.4);
  double raw_err = 0, filtered_err = 0;
  for (int i = 0; i < 60; ++i) {
    auto obs = observe(tool, cam, T, 0.3, static_cast<unsigned>(i + 100));
    obs.stamp.timestamp = i / 30.0;
    const auto raw = estimator.process(obs);
    REQUIRE(raw.tracked());
    const auto filtered = kalman.process(raw);
    if (i >= 20) {
      raw_err += (raw.tip_camera - T * tool.tip).squaredNorm();
      filtered_err += (filtered.tip_camera - T * tool.tip).squaredNorm();
    }
  }
  CHECK(filtered_err < 0.5 * raw_err);
  CHECK(kalman.velocity().norm() < 20.0);

  const auto lost = kalman.process(otrack::ToolPose::lost({}, otrack::LostReason::too_few_markers));
  CHECK_FALSE(lost.tracked());
  CHECK_FALSE(kalman.initialized());
}

TEST_CASE("the Kalman filter follows a moving tool and predicts ahead") {
  otrack::Kalman kalman;
  otrack::ToolPose p;
  p.lost_reason = otrack::LostReason::none;
  p.covariance = otrack::PoseCovariance::Identity() * 0.01;
  for (int i = 0; i <= 30; ++i) {
    p.stamp.timestamp = i / 30.0;
    p.T_camera_tool = pose(100.0 * p.stamp.timestamp, 0, 300, 0, 0, 0.5 * p.stamp.timestamp);
    kalman.process(p);
  }
  CHECK(kalman.velocity().x() == Approx(100.0).margin(2.0));
  CHECK(kalman.angular_velocity().z() == Approx(0.5).margin(0.02));
  const auto ahead = kalman.predict_pose(1.1);
  CHECK(ahead.translation().x() == Approx(110.0).margin(0.5));
}
