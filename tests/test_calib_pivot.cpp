// Pivot calibration on synthetic poses: a known tip, tracker noise, a few glitches; and the
// refusals (too little rotation, rotation about one axis only, too few poses).

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include <otrack/calib/pivot.hpp>

using Catch::Matchers::Contains;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
const Eigen::Vector3d kTip(1.5, -2.0, -150.0);      // tool frame
const Eigen::Vector3d kPivot(20.0, -30.0, 400.0);   // camera frame

// Poses of a tool rocked about its tip within a cone of `cone_deg` around a start
// orientation, twisting up to `twist_deg` about its own axis, with tracker noise.
std::vector<Eigen::Isometry3d> rock(std::size_t n, double cone_deg, double twist_deg, double noise_mm, double noise_deg,
                                    unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  std::vector<Eigen::Isometry3d> poses;
  for (std::size_t i = 0; i < n; ++i) {
    const double tilt = cone_deg * std::sqrt(0.5 * (uniform(rng) + 1.0)) * kDeg;  // area-uniform in the cone
    const double azimuth = 3.14159265358979323846 * uniform(rng);
    const Eigen::Vector3d axis(std::cos(azimuth), std::sin(azimuth), 0.0);
    Eigen::Matrix3d R = R0 * Eigen::AngleAxisd(tilt, axis).toRotationMatrix() *
                        Eigen::AngleAxisd(twist_deg * kDeg * uniform(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = kPivot - R * kTip;
    // Tracker noise: a little on the orientation, more on the position.
    const Eigen::Vector3d w(gauss(rng), gauss(rng), gauss(rng));
    T.linear() = Eigen::AngleAxisd(noise_deg * kDeg * w.norm(), w.normalized()).toRotationMatrix() * T.linear();
    T.translation() += noise_mm * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    poses.push_back(T);
  }
  return poses;
}

}  // namespace

TEST_CASE("pivot calibration recovers a known tip from noisy poses, dropping glitches") {
  auto poses = rock(300, 30.0, 20.0, 0.05, 0.02, 7);
  // Ten glitches: the tool slipped or the tracker jumped by a few mm.
  for (std::size_t i = 5; i < 300; i += 30) poses[i].translation() += Eigen::Vector3d(4.0, -3.0, 2.0);

  const otrack::PivotResult r = otrack::pivot_calibrate(poses);
  const double tip_error = (r.tip_tool - kTip).norm(), pivot_error = (r.pivot_ref - kPivot).norm();
  WARN("pivot: tip error " << tip_error << " mm, pivot error " << pivot_error << " mm, rms " << r.rms_mm
                           << " mm, spread " << r.rotation_spread_deg << " deg, rejected " << r.rejected.size()
                           << " of " << poses.size());
  CHECK(tip_error < 0.1);
  CHECK(pivot_error < 0.1);
  CHECK(r.rms_mm < 0.15);
  CHECK(r.rotation_spread_deg > 15.0);
  REQUIRE(r.rejected.size() >= 10);
  for (std::size_t i = 5; i < 300; i += 30) CHECK(std::find(r.rejected.begin(), r.rejected.end(), i) != r.rejected.end());
  CHECK(r.rejected.size() <= 14);  // and hardly any good pose
  CHECK(r.used_poses + r.rejected.size() == poses.size());
  CHECK(r.residuals_mm.size() == poses.size());

  // Without the robust refit the glitches pull the tip.
  otrack::PivotOptions plain;
  plain.reject_outliers = false;
  const otrack::PivotResult p = otrack::pivot_calibrate(poses, plain);
  CHECK(p.rejected.empty());
  CHECK(p.rms_mm > r.rms_mm);
}

TEST_CASE("pivot calibration is exact on noise-free poses") {
  const otrack::PivotResult r = otrack::pivot_calibrate(rock(50, 25.0, 10.0, 0.0, 0.0, 3));
  CHECK((r.tip_tool - kTip).norm() < 1e-9);
  CHECK((r.pivot_ref - kPivot).norm() < 1e-9);
  CHECK(r.rms_mm < 1e-9);
  CHECK(r.rejected.empty());
}

TEST_CASE("pivot calibration refuses poses that do not rotate enough") {
  SECTION("a small cone") {
    const auto poses = rock(200, 6.0, 3.0, 0.05, 0.02, 11);
    CHECK_THROWS_WITH(otrack::pivot_calibrate(poses), Contains("least-rotated direction") && Contains("Rock the tool further"));
    // Asked explicitly, the same poses do calibrate (and the spread says why not to trust it).
    otrack::PivotOptions lax;
    lax.min_rotation_spread_deg = 0.0;
    const auto r = otrack::pivot_calibrate(poses, lax);
    CHECK(r.rotation_spread_deg < 15.0);
  }
  SECTION("rotation about one axis only, however large") {
    // Swinging 60 deg about the x axis alone: the tip along x is not observable.
    std::vector<Eigen::Isometry3d> poses;
    for (int i = 0; i < 60; ++i) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd((i - 30) * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
      T.translation() = kPivot - T.linear() * kTip;
      poses.push_back(T);
    }
    CHECK_THROWS_AS(otrack::pivot_calibrate(poses), otrack::CalibrationError);
    CHECK_THROWS_WITH(otrack::pivot_calibrate(poses), Contains("rotate 0 deg"));
  }
  SECTION("too few poses") {
    CHECK_THROWS_WITH(otrack::pivot_calibrate(rock(5, 30.0, 10.0, 0.0, 0.0, 1)), Contains("5 poses; at least 10"));
  }
}
