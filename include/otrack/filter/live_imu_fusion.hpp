#pragma once
// The IMU filter live: a component of its own (core/component.hpp) that takes each IMU
// sample as the sensor hands it over, at the sensor's rate, and gives a pose for it, while
// the camera's pipeline runs on its own thread at the camera's rate and hands over its
// poses through a Latest (core/latest.hpp): the camera's frame loop never waits for the
// IMU, nor the IMU for the camera.
//
//   otrack::LiveImuFusion fusion{otrack::ImuFilter{{}, tool.T_tool_imu, tool.tip}, imu_reader, pose_sender};
//   fusion.start();                                   // the IMU's thread
//   auto tracker = otrack::sphere_tracker(camera, cam, tool, {.filter = {.smooth = false}})
//                | std::ref(fusion) ...;              // or call fusion.consume(pose) per frame
//
// Every stamp is on otrack's clock (core/clock.hpp): the camera's frames and the sensor's
// samples. A camera pose is applied once a sample at or after its time is in, at its own
// time (the filter keeps a short history for that), so a frame that took 20 ms to process
// still counts where it belongs.
//
// If the IMU fails (its reader throws: unplugged), the camera's side goes on untouched,
// status() says the IMU is missing and why, and restart() runs it again; the filter then
// starts afresh from the next camera pose, keeping what it learnt of the sensor's biases.

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <otrack/core/clock.hpp>
#include <otrack/core/component.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/latest.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/filter/imu_filter.hpp>
#include <otrack/sources/imu_csv.hpp>

namespace otrack {

// A live sensor: next() waits for the next sample and returns it (nullopt: it has no more;
// throws: it failed).
template <class I>
concept LiveImuInput = requires(I& input) {
  { input.next() } -> std::same_as<std::optional<ImuSample>>;
};

template <LiveImuInput Input, Sink<ToolPose> RateSink>
class LiveImuFusion {
 public:
  LiveImuFusion(ImuFilter filter, Input input, RateSink rate_sink, std::string name = "imu")
      : filter_(std::move(filter)),
        input_(std::move(input)),
        sink_(std::move(rate_sink)),
        component_(std::move(name), Step{this}) {}
  LiveImuFusion(const LiveImuFusion&) = delete;
  LiveImuFusion& operator=(const LiveImuFusion&) = delete;
  ~LiveImuFusion() { component_.stop(); }

  void start() { component_.start(); }
  void stop() { component_.stop(); }
  void restart() { component_.restart(); }
  [[nodiscard]] ComponentStatus status() const { return component_.status(); }

  // The camera's side (its pipeline's thread): hands a pose over, never waits.
  void consume(const ToolPose& camera) { camera_.publish(camera); }

  // Only while the IMU's thread does not run.
  [[nodiscard]] const ImuFilter& filter() const { return filter_; }
  Input& input() { return input_; }
  RateSink& rate_sink() { return sink_; }
  [[nodiscard]] std::uint64_t poses() const { return poses_.load(std::memory_order_relaxed); }

 private:
  struct Step {
    LiveImuFusion* self;
    bool operator()() { return self->step(); }
  };

  bool step() {
    const std::optional<ImuSample> sample = input_.next();
    if (!sample) return false;
    (void)filter_.add_imu(*sample);
    ToolPose camera;
    if (camera_.take(camera)) pending_ = camera;
    if (pending_ && pending_->stamp.timestamp <= sample->timestamp) {
      (void)filter_.add_pose(*pending_);
      pending_.reset();
    }
    const ToolPose pose = filter_.current();
    if (pose.tracked()) poses_.fetch_add(1, std::memory_order_relaxed);
    sink_.consume(pose);
    return true;
  }

  ImuFilter filter_;
  Input input_;
  RateSink sink_;
  Latest<ToolPose> camera_;
  std::optional<ToolPose> pending_;  // a camera pose newer than the last sample
  std::atomic<std::uint64_t> poses_{0};
  Component<Step> component_;  // last: its thread stops before the rest goes
};

// A recording's samples handed out at their times on otrack's clock, as a sensor would:
// sample time t is due at `start_s + t - first sample's time` (core/clock.hpp).
class PacedImuReplay {
 public:
  PacedImuReplay(std::vector<ImuSample> samples, double start_s) : replay_(std::move(samples)), start_s_(start_s) {}

  std::optional<ImuSample> next() {
    std::optional<ImuSample> s = replay_.next();
    if (!s) return s;
    if (!first_) first_ = s->timestamp;
    s->timestamp = start_s_ + (s->timestamp - *first_);
    std::this_thread::sleep_until(clock_time_point(s->timestamp));
    return s;
  }

 private:
  ImuReplay replay_;
  double start_s_;
  std::optional<double> first_;
};

}  // namespace otrack
