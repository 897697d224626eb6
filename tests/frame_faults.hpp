#pragma once
// Frames that go wrong, for any method's tests: a bad frame in the middle of a track, and
// random or odd-sized images (the method must neither crash nor find a pose in them).
#include <catch2/catch.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/core/frame.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/synth/synthetic_source.hpp>

namespace otrack_test {

// The first `n` frames of a scene, rendered.
inline std::vector<cv::Mat> rendered_frames(const otrack::SceneConfig& scene, std::size_t n) {
  std::vector<cv::Mat> frames;
  for (otrack::SyntheticSource s{scene}; frames.size() < n;) {
    auto f = s.next();
    REQUIRE(f);
    frames.push_back(f->image.mat().clone());
  }
  return frames;
}

// Good, bad, good, good (frames[0..2] are the good ones): the bad frame is lost as bad_frame,
// and the method tracks again on the next good frame (its windows and feedback recover).
template <class Tracker>
void check_bad_frame_mid_track(Tracker tracker, std::vector<cv::Mat> frames) {
  REQUIRE(frames.size() >= 3);
  std::vector<otrack::ToolPose> poses;
  cv::Mat none;
  for (int i = 0; i < 4; ++i) {
    cv::Mat& image = i == 1 ? none : frames[static_cast<std::size_t>(i == 0 ? 0 : i - 1)];
    otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(image), {}};
    frame.stamp.sequence = static_cast<std::uint64_t>(i);
    frame.stamp.timestamp = i / 30.0;
    frame.stamp.bad_frame = i == 1;
    tracker.process(frame, [&](const otrack::ToolPose& p) { poses.push_back(p); });
  }
  REQUIRE(poses.size() == 4);
  CHECK(poses[0].tracked());
  CHECK(poses[1].lost_reason == otrack::LostReason::bad_frame);
  CHECK(poses[2].tracked());
  CHECK(poses[3].tracked());
}

// Empty, 1-pixel, one-row, one-column, small, and larger-than-the-camera images, flat and
// random: a pose for every frame, none of them tracked.
template <class Tracker>
void check_odd_frames(Tracker tracker) {
  std::mt19937 rng(11);
  int poses = 0, tracked = 0;
  const std::vector<cv::Size> sizes{{0, 0},   {1, 1},     {3, 2},       {1, 900},    {900, 1},
                                    {64, 48}, {640, 480}, {1920, 1080}, {2000, 1200}};
  std::uint64_t n = 0;
  for (const auto& size : sizes) {
    for (int noise = 0; noise < 3; ++noise) {
      cv::Mat img(size, CV_8UC3);
      if (!img.empty()) {
        if (noise == 0) img.setTo(cv::Scalar::all(static_cast<double>(rng() % 256)));
        else cv::randu(img, 0, 256);
      }
      otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(img), {}};
      frame.stamp.sequence = n;
      frame.stamp.timestamp = static_cast<double>(n++) / 30.0;
      INFO(size.width << "x" << size.height << (noise == 0 ? ", flat" : ", noise"));
      tracker.process(frame, [&](const otrack::ToolPose& p) {
        ++poses;
        tracked += p.tracked() ? 1 : 0;
      });
    }
  }
  CHECK(poses == static_cast<int>(n));
  CHECK(tracked == 0);
}

}  // namespace otrack_test
