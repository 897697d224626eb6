// Components at their own rates (core/latest.hpp, core/component.hpp,
// filter/live_imu_fusion.hpp): the newest value handed between threads whole and in order,
// components that keep their rate, fail alone, say what is missing and restart, and the IMU
// filter live on its own thread at 200 Hz beside a 30 Hz camera thread.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <otrack/core/clock.hpp>
#include <otrack/core/component.hpp>
#include <otrack/core/latest.hpp>
#include <otrack/filter/live_imu_fusion.hpp>
#include <otrack/synth/detail/random.hpp>
#include <otrack/synth/imu_simulation.hpp>
#include <otrack/synth/presets.hpp>

namespace {

using namespace std::chrono_literals;

struct Pair {
  std::uint64_t a = 0, b = 0;  // always equal: a torn read would show
};

}  // namespace

TEST_CASE("Latest: the newest value, once, whole, in order, across threads") {
  otrack::Latest<Pair> latest;
  Pair p;
  CHECK_FALSE(latest.take(p));
  latest.publish({1, 1});
  latest.publish({2, 2});
  REQUIRE(latest.take(p));
  CHECK(p.a == 2);  // the older one was dropped, not queued
  CHECK_FALSE(latest.take(p));
  CHECK(latest.published() == 2);

  constexpr std::uint64_t kValues = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 3; i <= kValues; ++i) latest.publish({i, i});
    done = true;
  });
  std::uint64_t last = 2, taken = 0;
  bool whole = true, ordered = true;
  for (;;) {
    const bool finished = done.load();  // before the take: all published by then is there to take
    if (latest.take(p)) {
      whole = whole && p.a == p.b;
      ordered = ordered && p.a > last;
      last = p.a;
      ++taken;
    } else if (finished) {
      break;
    }
  }
  writer.join();
  CHECK(whole);
  CHECK(ordered);
  CHECK(last == kValues);  // the last value is never lost
  CHECK(taken > 0);
}

TEST_CASE("Component: its own rate, fails alone, says what is missing, restarts") {
  std::atomic<int> ticks{0};
  otrack::Component beat("beat", [&] { ++ticks; return true; }, {.rate_hz = 200.0});
  int calls = 0;
  bool unplug = true;
  otrack::Component sensor("sensor", [&] {
    std::this_thread::sleep_for(2ms);
    if (++calls == 10 && unplug) throw std::runtime_error("device unplugged");
    return true;
  });
  CHECK(otrack::missing_components(beat, sensor) == std::vector<std::string>{"beat: stopped", "sensor: stopped"});
  beat.start();
  sensor.start();
  std::this_thread::sleep_for(300ms);
  // The sensor failed on its 10th read; the beat goes on at its rate.
  CHECK(sensor.status().state == otrack::ComponentState::failed);
  CHECK(sensor.status().steps == 9);
  CHECK(otrack::missing_components(beat, sensor) == std::vector<std::string>{"sensor: failed: device unplugged"});
  const int before = ticks.load();
  CHECK(before > 30);   // 60 at 200 Hz in 0.3 s, on a busy machine fewer
  CHECK(before <= 62);  // never a burst above the rate
  std::this_thread::sleep_for(50ms);
  CHECK(ticks.load() > before);
  CHECK(beat.running());

  // Restarted on its own: the beat is not touched.
  unplug = false;
  sensor.restart();
  std::this_thread::sleep_for(50ms);
  CHECK(sensor.running());
  CHECK(sensor.status().starts == 2);
  CHECK(sensor.status().steps > 3);
  CHECK(otrack::missing_components(beat, sensor).empty());
  CHECK(beat.status().starts == 1);
  beat.stop();
  sensor.stop();
  CHECK(beat.status().state == otrack::ComponentState::stopped);

  // A step that has no more ends it.
  int left = 3;
  otrack::Component recording("recording", [&] { return --left > 0; });
  recording.start();
  std::this_thread::sleep_for(20ms);
  CHECK(recording.status().state == otrack::ComponentState::ended);
  CHECK(recording.status().steps == 3);
}

namespace {

// The scene's IMU live: its samples paced onto otrack's clock from `start_s`; the reader
// throws once, at sample `fail_at` (a sensor unplugged), if asked to.
struct LiveSceneImu {
  otrack::PacedImuReplay replay;
  int fail_at = -1;
  int reads = 0;
  std::optional<otrack::ImuSample> next() {
    if (reads++ == fail_at) throw std::runtime_error("device unplugged");
    return replay.next();
  }
};

struct Collect {
  std::vector<otrack::ToolPose>* out;
  void consume(const otrack::ToolPose& p) { out->push_back(p); }
};

}  // namespace

TEST_CASE("LiveImuFusion: 200 Hz poses on the IMU's thread beside a 30 Hz camera thread, an unplugged IMU restarted") {
  otrack::SceneConfig scene = otrack::scene_preset("imu");
  const otrack::Trajectory trajectory = scene.trajectory(0);
  const double start_s = otrack::clock_seconds() + 0.05;
  std::vector<otrack::ToolPose> poses;
  otrack::LiveImuFusion fusion{otrack::ImuFilter{}, LiveSceneImu{{otrack::simulate_imu(scene), start_s}, 240},
                               Collect{&poses}};
  fusion.start();
  // The camera: a pose per frame, stamped with the frame's time, handed over 12 ms later
  // (its processing), for 2 s. The IMU fails at sample 240 (1.2 s).
  otrack::detail::Rng rng(9);
  bool restarted = false;
  std::size_t poses_at_failure = 0;
  for (std::uint64_t f = 0; f < 60; ++f) {
    const double t = start_s + scene.timestamp(f);
    std::this_thread::sleep_until(otrack::clock_time_point(t + 0.012));
    otrack::PoseIncrement d;
    for (int i = 0; i < 6; ++i) d[i] = (i < 3 ? 0.1 : 1e-3) * rng.normal();
    otrack::PoseCovariance cov = otrack::PoseCovariance::Zero();
    cov.diagonal() << 0.01, 0.01, 0.01, 1e-6, 1e-6, 1e-6;
    otrack::Stamp stamp;
    stamp.timestamp = t;
    fusion.consume(otrack::ToolPose::tracked_pose(
        stamp, otrack::apply_increment(d, otrack::scene_pose_at(scene, trajectory, t - start_s)), Eigen::Vector3d::Zero(), 4,
        0.3, cov));
    if (!restarted && fusion.status().state == otrack::ComponentState::failed) {
      CHECK(fusion.status().error == "device unplugged");
      poses_at_failure = fusion.poses();
      fusion.restart();  // the camera loop did not stop for it
      restarted = true;
    }
  }
  fusion.stop();
  CHECK(restarted);
  CHECK(fusion.status().starts == 2);
  // Poses at the IMU's rate: ~400 samples in 2 s, less the start and the restart's gap.
  std::size_t tracked = 0;
  std::vector<double> errors;
  for (const otrack::ToolPose& p : poses) {
    if (!p.tracked()) continue;
    ++tracked;
    const double t = p.stamp.timestamp - start_s;
    if (t > 0.5)
      errors.push_back(
          (p.T_camera_tool.translation() - otrack::scene_pose_at(scene, trajectory, t).translation()).norm());
  }
  double sum = 0.0;
  for (double e : errors) sum += e * e;
  const double rms = std::sqrt(sum / static_cast<double>(errors.size()));
  std::printf("live IMU fusion: %zu samples, %zu poses (%zu before the IMU failed), position RMS %.3f mm\n", poses.size(),
              tracked, poses_at_failure, rms);
  CHECK(poses_at_failure > 180);  // 240 samples, the first frames' warm-up off
  CHECK(tracked > poses_at_failure + 100);
  CHECK(rms < 0.5);
}
