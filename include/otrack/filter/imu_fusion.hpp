#pragma once
// The IMU filter as a pipeline stage: after a method's pose stage, it takes the IMU samples
// up to each frame's time from a recording (sources/imu_csv.hpp), hands a pose for every
// one of them to a sink of its own (poses at the IMU's rate: a TumWriter, a network
// sender), and returns the fused pose at the frame's time to the stages after it.
//
//   auto tracker = otrack::sphere_tracker(source, camera, tool, {.filter = {.smooth = false}})
//                | otrack::ImuFusion{otrack::ImuFilter{{}, tool.T_tool_imu, tool.tip},
//                                    otrack::ImuReplay{"imu.csv"}, otrack::TumWriter{"imu_rate.tum"}}
//                | otrack::CsvLog{"frames.csv"};
//
// The method's own filter should pass its poses on raw (smooth = false): a smoothed pose
// is not an independent measurement. Samples and frames share one clock (formats.md). If
// the samples end before the frames do (a sensor unplugged), the frames go on as the
// camera's poses alone, and imu_missing_since() says from when.

#include <cstdint>
#include <limits>
#include <string_view>
#include <utility>

#include <otrack/core/concepts.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/filter/imu_filter.hpp>
#include <otrack/sources/imu_csv.hpp>

namespace otrack {

// Samples in time order: next(), and peek_time() to see how far they reach.
template <class I>
concept ImuInput = requires(I& input) {
  { input.next() } -> std::same_as<std::optional<ImuSample>>;
  { input.peek_time() } -> std::same_as<std::optional<double>>;
};

template <ImuInput Input, Sink<ToolPose> RateSink>
class ImuFusion {
 public:
  ImuFusion(ImuFilter filter, Input input, RateSink rate_sink)
      : filter_(std::move(filter)), input_(std::move(input)), sink_(std::move(rate_sink)) {}

  // Its parameters are the filter's, imu.*.
  template <class F>
  void for_each_part(F&& f) {
    f(std::string_view{}, filter_);
  }

  ToolPose process(const ToolPose& camera) {
    feed_until(camera.stamp.timestamp);
    if (!input_.peek_time() && camera.stamp.timestamp - filter_.last_sample_time() > filter_.options().max_coast_s &&
        missing_since_ == kNever)
      missing_since_ = filter_.last_sample_time();
    ++frames_;
    return filter_.add_pose(camera);
  }

  // The poses the IMU still gives after the last frame (while it may coast), then the sink's end.
  void finalize() noexcept {
    try {
      feed_until(filter_.last_camera_time() + filter_.options().max_coast_s);
    } catch (...) {  // the sink failed: close() says so
    }
    if constexpr (requires { sink_.finalize(); }) sink_.finalize();
  }
  void close() {
    if constexpr (requires { sink_.close(); }) sink_.close();
  }

  [[nodiscard]] const ImuFilter& filter() const { return filter_; }
  [[nodiscard]] RateSink& rate_sink() { return sink_; }
  [[nodiscard]] std::uint64_t samples() const { return samples_; }
  [[nodiscard]] std::uint64_t poses() const { return poses_; }  // tracked poses handed to the sink
  [[nodiscard]] std::uint64_t frames() const { return frames_; }
  // The time of the last sample before the IMU fell silent for good; NaN while it has not.
  [[nodiscard]] double imu_missing_since() const {
    return missing_since_ == kNever ? std::numeric_limits<double>::quiet_NaN() : missing_since_;
  }

 private:
  static constexpr double kNever = std::numeric_limits<double>::infinity();

  void feed_until(double t) {
    while (const auto next = input_.peek_time()) {
      if (*next > t) break;
      const ToolPose pose = filter_.add_imu(*input_.next());
      ++samples_;
      if (pose.tracked()) ++poses_;
      sink_.consume(pose);
    }
  }

  ImuFilter filter_;
  Input input_;
  RateSink sink_;
  std::uint64_t samples_ = 0, poses_ = 0, frames_ = 0;
  double missing_since_ = kNever;
};

}  // namespace otrack
