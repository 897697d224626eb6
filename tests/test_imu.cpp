// The inertial sensor (sources/imu_csv.hpp, synth/imu_simulation.hpp, filter/imu_filter.hpp,
// filter/imu_fusion.hpp): the file format and its errors, a simulated IMU that integrates
// back to the scene's motion, and the filter's poses at the IMU's rate between camera
// frames, against the scene's exact truth.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <otrack/core/pipeline.hpp>
#include <otrack/filter/imu_filter.hpp>
#include <otrack/filter/imu_fusion.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/sources/imu_csv.hpp>
#include <otrack/synth/detail/random.hpp>
#include <otrack/synth/imu_simulation.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/synth/synthetic_source.hpp>

#include "test_support.hpp"

namespace {

std::string error_of(const std::filesystem::path& p) {
  try {
    (void)otrack::read_imu_csv(p);
  } catch (const otrack::FileError& e) {
    return e.what();
  }
  return "no error";
}

// The pose a camera method would give at frame time t: the truth with noise of the
// method's kind (depth worse than lateral), and that noise as its covariance.
otrack::ToolPose camera_pose(const Eigen::Isometry3d& truth, double t, otrack::detail::Rng& rng) {
  const Eigen::Vector3d sigma_p(0.08, 0.08, 0.3);  // mm
  const double sigma_r = 1.5e-3;                   // rad
  otrack::PoseIncrement d;
  for (int i = 0; i < 3; ++i) d[i] = sigma_p[i] * rng.normal();
  for (int i = 3; i < 6; ++i) d[i] = sigma_r * rng.normal();
  otrack::PoseCovariance cov = otrack::PoseCovariance::Zero();
  cov.diagonal() << sigma_p.cwiseAbs2(), Eigen::Vector3d::Constant(sigma_r * sigma_r);
  otrack::Stamp stamp;
  stamp.timestamp = t;
  return otrack::ToolPose::tracked_pose(stamp, otrack::apply_increment(d, truth), Eigen::Vector3d::Zero(), 4, 0.3, cov);
}

struct Errors {
  std::vector<double> at_frames, between;
  std::vector<double> between_cv;  // a constant-velocity filter's prediction, no IMU
  std::vector<double> camera;      // the camera poses themselves, at the frames
  std::size_t imu_poses = 0, samples = 0;
  static double rms(const std::vector<double>& e) {
    double s = 0.0;
    for (double x : e) s += x * x;
    return e.empty() ? 0.0 : std::sqrt(s / static_cast<double>(e.size()));
  }
};

// Camera poses at the scene's frames (delayed by `late` IMU samples: they reach the filter
// that much after their time), the scene's IMU; errors after a warm-up of one second.
Errors run_filter(const otrack::SceneConfig& scene, otrack::ImuFilter& filter, int late = 0) {
  const auto samples = otrack::simulate_imu(scene);
  const otrack::Trajectory trajectory = scene.trajectory(0);
  otrack::detail::Rng rng(11);
  otrack::Kalman cv;  // the baseline: what the camera alone predicts between frames
  Errors e;
  std::uint64_t frame = 0;
  std::vector<otrack::ToolPose> pending;  // camera poses not yet delivered
  std::vector<std::size_t> due;
  const double warm_up = 1.0;
  const auto deliver = [&](const otrack::ToolPose& p) {
    const otrack::ToolPose fused = filter.add_pose(p);
    if (p.stamp.timestamp > warm_up) {
      const Eigen::Vector3d truth = otrack::scene_pose_at(scene, trajectory, p.stamp.timestamp).translation();
      e.at_frames.push_back((fused.T_camera_tool.translation() - truth).norm());
      e.camera.push_back((p.T_camera_tool.translation() - truth).norm());
    }
    (void)cv.process(p);
  };
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double t = samples[k].timestamp;
    // Late poses reach the filter `late` samples after their time.
    while (!pending.empty() && due.front() <= k) {
      deliver(pending.front());
      pending.erase(pending.begin());
      due.erase(due.begin());
    }
    const otrack::ToolPose pose = filter.add_imu(samples[k]);
    ++e.samples;
    if (pose.tracked()) {
      ++e.imu_poses;
      const double phase = std::fmod(t * scene.fps, 1.0);
      if (t > warm_up && phase > 0.05 && phase < 0.95) {
        const Eigen::Vector3d truth = otrack::scene_pose_at(scene, trajectory, t).translation();
        e.between.push_back((pose.T_camera_tool.translation() - truth).norm());
        e.between_cv.push_back((cv.predict_pose(t).translation() - truth).norm());
      }
    }
    // The frames up to this sample's time (the sample first, as ImuFusion does).
    while (frame < scene.frame_count && scene.timestamp(frame) <= t) {
      const double tf = scene.timestamp(frame);
      const otrack::ToolPose p = camera_pose(otrack::scene_pose_at(scene, trajectory, tf), tf, rng);
      ++frame;
      if (late == 0) {
        deliver(p);
      } else {
        pending.push_back(p);
        due.push_back(k + static_cast<std::size_t>(late));
      }
    }
  }
  return e;
}

otrack::SceneConfig imu_scene(double rate_hz = 200.0) {
  otrack::SceneConfig s = otrack::scene_preset("imu");
  s.imu.rate_hz = rate_hz;
  return s;
}

}  // namespace

TEST_CASE("imu.csv: read back as written, a bad line is named with its file and line") {
  otrack_test::TempDir tmp;
  const std::vector<otrack::ImuSample> samples{{0.0, {0.1, -0.2, 0.3}, {0.01, 9.8, -0.5}},
                                               {0.005, {0.11, -0.21, 0.31}, {0.02, 9.79, -0.4}}};
  otrack::write_imu_csv(tmp.dir / "imu.csv", samples);
  const auto back = otrack::read_imu_csv(tmp.dir / "imu.csv");
  REQUIRE(back.size() == 2);
  CHECK(back[1].timestamp == Approx(0.005));
  CHECK((back[1].gyro - samples[1].gyro).norm() < 1e-9);
  CHECK((back[0].accel - samples[0].accel).norm() < 1e-6);
  // No header, comments and CRLF are fine.
  CHECK(otrack::read_imu_csv(tmp.write("plain.csv", "# from a logger\r\n0,0,0,0,0,0,9.8\r\n0.01,0,0,0,0,0,9.8\r\n"))
            .size() == 2);

  CHECK(error_of(tmp.write("a.csv", "timestamp,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,zero,0,0,0,9.8\n")) ==
        (tmp.dir / "a.csv").string() + ":3: field 3 ('zero') is not a finite number; expected timestamp,gx,gy,gz,ax,ay,az");
  CHECK(error_of(tmp.write("b.csv", "0,0,0,0,0,0,9.8\n0.01,0,0,0,0,9.8\n")).find("b.csv:2: expected 7 fields") !=
        std::string::npos);
  CHECK(error_of(tmp.write("c.csv", "0.02,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n")).find("c.csv:2: timestamp 0.010000 does not increase") !=
        std::string::npos);
  CHECK(error_of(tmp.write("d.csv", "timestamp,gx,gy,gz,ax,ay,az\n")).find("holds no samples") != std::string::npos);
  CHECK(error_of(tmp.dir / "missing.csv").find("no such file") != std::string::npos);
  CHECK(error_of(tmp.write("e.csv", "0,0,0,0,0,0,9.8,1\n")).find("e.csv:1: more than 7 fields") != std::string::npos);
}

TEST_CASE("tool files: T_tool_imu is read, written back, and identity when absent") {
  otrack::Tool tool = otrack::sphere_pointer_tool();
  CHECK(otrack::parse_tool(otrack::format_tool(tool), "t.yaml").T_tool_imu.isApprox(Eigen::Isometry3d::Identity()));
  tool.T_tool_imu.translation() = Eigen::Vector3d(5.0, -12.0, 3.0);
  tool.T_tool_imu.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const otrack::Tool back = otrack::parse_tool(otrack::format_tool(tool), "t.yaml");
  CHECK(back.T_tool_imu.isApprox(tool.T_tool_imu, 1e-6));
}

TEST_CASE("simulated IMU: noiseless readings integrate back to the scene's motion") {
  otrack::SceneConfig scene = imu_scene(1000.0);
  scene.imu.gyro_noise_density = scene.imu.accel_noise_density = 0.0;
  scene.imu.gyro_bias_walk = scene.imu.accel_bias_walk = 0.0;
  scene.imu.gyro_bias.setZero();
  scene.imu.accel_bias.setZero();
  scene.tools[0].T_tool_imu.translation() = Eigen::Vector3d(10.0, 20.0, -5.0);  // off the origin: the lever arm
  const auto samples = otrack::simulate_imu(scene);
  REQUIRE(samples.size() == 4967);  // 0 .. 149/30 s at 1 kHz
  const otrack::Trajectory trajectory = scene.trajectory(0);
  const auto truth = [&](double t) { return otrack::scene_pose_at(scene, trajectory, t) * scene.tools[0].T_tool_imu; };
  const Eigen::Vector3d g = otrack::scene_gravity_camera(scene) * 1000.0;
  // Strapdown integration from the true state at 1 s, for 0.5 s (midpoint rule).
  const std::size_t k0 = 1000, k1 = 1500;
  Eigen::Isometry3d T = truth(1.0);
  Eigen::Vector3d v = (truth(1.0 + 1e-4).translation() - truth(1.0 - 1e-4).translation()) / 2e-4;
  for (std::size_t k = k0; k < k1; ++k) {
    const double dt = samples[k + 1].timestamp - samples[k].timestamp;
    const Eigen::Vector3d w = 0.5 * (samples[k].gyro + samples[k + 1].gyro);
    const Eigen::Matrix3d R_mid = T.linear() * otrack::so3_exp(0.5 * w * dt);
    const Eigen::Matrix3d R1 = T.linear() * otrack::so3_exp(w * dt);
    const Eigen::Vector3d a0 = T.linear() * samples[k].accel * 1000.0 + g;
    const Eigen::Vector3d a1 = R1 * samples[k + 1].accel * 1000.0 + g;
    (void)R_mid;
    T.translation() += v * dt + (a0 / 3.0 + a1 / 6.0) * dt * dt;
    v += 0.5 * (a0 + a1) * dt;
    T.linear() = R1;
  }
  const Eigen::Isometry3d end = truth(samples[k1].timestamp);
  CHECK((T.translation() - end.translation()).norm() < 0.05);                 // mm after 0.5 s
  CHECK(otrack::rotation_angle(T.linear(), end.linear()) < 1e-4);              // rad
  // Still, the accelerometer reads gravity's length, upward.
  CHECK(std::abs(otrack::scene_gravity_camera(scene).norm() - 9.80665) < 1e-9);
  // The preset moves at up to about 0.5 m/s.
  const double peak = otrack::scene_peak_speed(scene);
  CHECK(peak > 350.0);
  CHECK(peak < 600.0);
}

TEST_CASE("IMU filter: 200 Hz poses between 30 Hz frames within 2x the error at the frames") {
  const otrack::SceneConfig scene = imu_scene(200.0);
  otrack::ImuFilter filter;
  const Errors e = run_filter(scene, filter);
  // Every sample from the third frame on gives a pose: the IMU's rate (before, the speed
  // and gravity are not known well enough yet, and those samples say so: lost, uncertain).
  const auto samples = otrack::simulate_imu(scene);
  const auto after = [&](double t0) {
    return static_cast<std::size_t>(
        std::count_if(samples.begin(), samples.end(), [&](const otrack::ImuSample& s) { return s.timestamp > t0; }));
  };
  CHECK(e.imu_poses >= after(scene.timestamp(2)));
  CHECK(e.imu_poses < after(scene.timestamp(1)));
  REQUIRE(e.at_frames.size() > 100);
  REQUIRE(e.between.size() > 600);
  const double at = Errors::rms(e.at_frames), between = Errors::rms(e.between), cv = Errors::rms(e.between_cv);
  std::printf("imu filter, 200 Hz IMU, 30 Hz camera, peak speed %.0f mm/s: position RMS at frames %.3f mm (the camera "
              "alone %.3f), between frames %.3f mm (%.2fx); a constant-velocity prediction between frames %.3f mm\n",
              otrack::scene_peak_speed(scene), at, Errors::rms(e.camera), between, between / at, cv);
  std::printf("  gravity error %.4f m/s^2, gyro bias error %.5f rad/s, accel bias error %.4f m/s^2\n",
              (filter.gravity_camera() - otrack::scene_gravity_camera(scene)).norm(),
              (filter.gyro_bias() - scene.imu.gyro_bias).norm(), (filter.accel_bias() - scene.imu.accel_bias).norm());
  CHECK(between <= 2.0 * at);
  CHECK(cv > between);  // the IMU is worth having
  // The sensor's biases and gravity, learned on the way.
  CHECK((filter.gravity_camera() - otrack::scene_gravity_camera(scene)).norm() < 0.15);
  CHECK((filter.gyro_bias() - scene.imu.gyro_bias).norm() < 2e-3);
}

TEST_CASE("IMU filter: a camera pose that arrives late counts at its own time") {
  const otrack::SceneConfig scene = imu_scene(200.0);
  otrack::ImuFilter in_order, late;
  const Errors a = run_filter(scene, in_order, 0);
  const Errors b = run_filter(scene, late, 5);  // 25 ms late: a frame's processing time
  REQUIRE(a.at_frames.size() == b.at_frames.size());
  // The same estimate once the late pose is in (the final state), and the same accuracy at frames.
  CHECK((in_order.velocity() - late.velocity()).norm() < 1e-6);
  CHECK((in_order.gyro_bias() - late.gyro_bias()).norm() < 1e-9);
  CHECK(Errors::rms(b.at_frames) == Approx(Errors::rms(a.at_frames)).epsilon(1e-6));
  // Between frames it runs ahead of the pose it has not seen yet: worse, but bounded.
  CHECK(Errors::rms(b.between) < 3.0 * Errors::rms(a.between));
}

TEST_CASE("IMU fusion stage: poses at the IMU's rate to its sink, the camera's alone once the IMU stops") {
  otrack::SceneConfig scene = imu_scene(200.0);
  auto samples = otrack::simulate_imu(scene);
  samples.resize(samples.size() / 2);  // the sensor is unplugged halfway
  const otrack::Trajectory trajectory = scene.trajectory(0);
  struct Collect {
    std::vector<otrack::ToolPose>* out;
    void consume(const otrack::ToolPose& p) { out->push_back(p); }
  };
  std::vector<otrack::ToolPose> rate;
  otrack::ImuFusion fusion{otrack::ImuFilter{}, otrack::ImuReplay{samples}, Collect{&rate}};
  otrack::detail::Rng rng(3);
  std::size_t passed_through = 0;
  for (std::uint64_t f = 0; f < scene.frame_count; ++f) {
    const double t = scene.timestamp(f);
    const otrack::ToolPose camera = camera_pose(otrack::scene_pose_at(scene, trajectory, t), t, rng);
    const otrack::ToolPose out = fusion.process(camera);
    REQUIRE(out.tracked());
    if (out.T_camera_tool.isApprox(camera.T_camera_tool, 1e-12)) ++passed_through;
  }
  fusion.finalize();
  CHECK(fusion.samples() == samples.size());
  // From the first frame to the last sample, a pose per sample; a lost one never.
  // No pose before the second frame (the speed is unknown: lost, uncertain).
  const auto first = std::find_if(rate.begin(), rate.end(), [](const otrack::ToolPose& p) { return p.tracked(); });
  REQUIRE(first != rate.end());
  CHECK(first->stamp.timestamp > scene.timestamp(1));
  CHECK(first->stamp.timestamp <= scene.timestamp(2) + 0.005);
  // Within a few frames the filter knows enough for every sample.
  const auto settled = std::find_if(rate.begin(), rate.end(), [&](const otrack::ToolPose& p) {
    return p.stamp.timestamp > scene.timestamp(4);
  });
  CHECK(std::all_of(settled, rate.end(), [](const otrack::ToolPose& p) { return p.tracked(); }));
  CHECK(fusion.poses() >= static_cast<std::size_t>(rate.end() - settled));
  // After the IMU stops, the frames are the camera's poses, and the stage says since when.
  CHECK(fusion.imu_missing_since() == Approx(samples.back().timestamp));
  CHECK(passed_through >= scene.frame_count / 2 - 4);
  CHECK(passed_through <= scene.frame_count / 2 + 4);
}

TEST_CASE("IMU filter: never a pose before the camera saw the tool, nor long after it lost it") {
  const otrack::SceneConfig scene = imu_scene(200.0);
  const auto samples = otrack::simulate_imu(scene);
  otrack::ImuFilter filter;
  CHECK_FALSE(filter.add_imu(samples[0]).tracked());
  otrack::detail::Rng rng(5);
  const otrack::Trajectory trajectory = scene.trajectory(0);
  (void)filter.add_pose(camera_pose(otrack::scene_pose_at(scene, trajectory, 0.0), 0.0, rng));
  std::size_t tracked = 0;
  for (std::size_t k = 1; k < 200; ++k) tracked += filter.add_imu(samples[k]).tracked() ? 1 : 0;
  // One camera pose gives no speed: no pose from the IMU (lost, uncertain) ...
  CHECK(tracked == 0);
  otrack::ImuFilter one;
  (void)one.add_imu(samples[0]);
  (void)one.add_pose(camera_pose(otrack::scene_pose_at(scene, trajectory, 0.0), 0.0, rng));
  CHECK(one.add_imu(samples[1]).lost_reason == otrack::LostReason::uncertain);
  // ... and with a second one, the IMU coasts until it is too uncertain or max_coast_s
  // (0.1 s) has passed, then lost.
  otrack::ImuFilter two;
  (void)two.add_imu(samples[0]);
  (void)two.add_pose(camera_pose(otrack::scene_pose_at(scene, trajectory, 0.0), 0.0, rng));
  for (std::size_t k = 1; k <= 6; ++k) (void)two.add_imu(samples[k]);
  (void)two.add_pose(camera_pose(otrack::scene_pose_at(scene, trajectory, 0.03), 0.03, rng));
  tracked = 0;
  for (std::size_t k = 7; k < 200; ++k) tracked += two.add_imu(samples[k]).tracked() ? 1 : 0;
  CHECK(tracked >= 3);
  CHECK(tracked <= 14);  // 0.035 .. 0.130 s at most
  otrack::Stamp stamp;
  stamp.timestamp = samples[199].timestamp;
  CHECK_FALSE(two.add_pose(otrack::ToolPose::lost(stamp, otrack::LostReason::too_few_markers)).tracked());
  CHECK(two.add_imu(samples[200]).lost_reason == otrack::LostReason::too_few_markers);
}

TEST_CASE("the 'imu' scene rendered: the sphere method and the IMU, 200 Hz poses against the truth") {
  const otrack::SceneConfig scene = imu_scene(200.0);
  const otrack::Trajectory trajectory = scene.trajectory(0);
  struct Collect {
    std::vector<otrack::ToolPose>* out;
    void consume(const otrack::ToolPose& p) { out->push_back(p); }
  };
  std::vector<otrack::ToolPose> rate, frames;
  otrack::SphereMethodOptions options;
  options.filter.smooth = false;  // raw poses into the IMU filter
  auto tracker = otrack::sphere_tracker(otrack::SyntheticSource{scene}, scene.rig[0], scene.tools[0], options) |
                 otrack::ImuFusion{otrack::ImuFilter{{}, scene.tools[0].T_tool_imu, scene.tools[0].tip},
                                   otrack::ImuReplay{otrack::simulate_imu(scene)}, Collect{&rate}};
  const otrack::RunReport report = tracker.run([&](const otrack::ToolPose& p) { frames.push_back(p); });
  REQUIRE(report.frames == scene.frame_count);
  // After a second's warm-up: the fused poses at the frames, the IMU's between them.
  const auto error = [&](const otrack::ToolPose& p) {
    return (p.T_camera_tool.translation() - otrack::scene_pose_at(scene, trajectory, p.stamp.timestamp).translation()).norm();
  };
  std::vector<double> at_frames, between;
  for (const otrack::ToolPose& p : frames)
    if (p.tracked() && p.stamp.timestamp >= 1.0) at_frames.push_back(error(p));
  for (const otrack::ToolPose& p : rate) {
    const double phase = std::fmod(p.stamp.timestamp * scene.fps + 1e-6, 1.0);
    if (p.tracked() && p.stamp.timestamp >= 1.0 && phase > 2e-6) between.push_back(error(p));
  }
  REQUIRE(at_frames.size() == 120);
  REQUIRE(between.size() > 700);
  const double rms_at = Errors::rms(at_frames), rms_between = Errors::rms(between);
  std::printf("'imu' scene, sphere method + IMU: %zu poses at 200 Hz from %llu frames; position RMS at the frames %.3f mm, "
              "between them %.3f mm (%.2fx)\n",
              rate.size(), static_cast<unsigned long long>(report.frames), rms_at, rms_between, rms_between / rms_at);
  CHECK(rms_between <= 2.0 * rms_at);
}
