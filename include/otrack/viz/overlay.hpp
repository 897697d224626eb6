#pragma once
// MOTT's ScreenView as a sink: the frame with the detected blobs or planar markers, the
// tool's axes, its tip, a trail of recent tips, the status (or why it is lost) and the
// frame's latency.
//
//   otrack::OverlayFeed feed;
//   auto tracker = source | otrack::FrameTap{&feed} | HsvThreshold{...} | Blobs{...}
//                | otrack::BlobTap{&feed} | SpherePose{tool, camera} | Kalman{}
//                | otrack::Overlay{camera, &feed, {.every = 5, .png_dir = "overlay"}};
//
//   // ArUco: MarkerTap notes the markers' corners and ids between extractor and pose.
//   auto aruco = source | otrack::FrameTap{&feed} | ArucoExtract{tool, camera, {}, &state}
//              | otrack::MarkerTap{&feed} | PlanarPose{tool, camera, {}, &state} | Kalman{}
//              | otrack::Overlay{camera, &feed, {.every = 5, .png_dir = "overlay"}};
//
// Output (OverlayOptions::output): a window where a display exists, PNG frames, a video,
// or only the image in memory (image()). `automatic` picks the window when DISPLAY or
// WAYLAND_DISPLAY is set, else PNG frames into png_dir (else memory only). highgui is
// touched only for a window, so a headless program never opens a display; link
// opencv_highgui (and opencv_videoio for a video) where you use this header.
//
// Off costs nothing on the tracked path: a disabled overlay returns at its first branch, and
// between drawn frames (every N) it only notes the tip in a fixed ring. Without an Overlay
// in the pipeline type there is no overlay code at all.

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/videoio.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/viz/display.hpp>
#include <otrack/viz/overlay_draw.hpp>
#include <otrack/viz/overlay_feed.hpp>
#include <otrack/viz/write_png.hpp>

namespace otrack {

enum class OverlayOutput : std::uint8_t { automatic, window, png, video, memory };

constexpr const char* to_string(OverlayOutput o) {
  switch (o) {
    case OverlayOutput::automatic: return "automatic";
    case OverlayOutput::window: return "window";
    case OverlayOutput::png: return "png";
    case OverlayOutput::video: return "video";
    case OverlayOutput::memory: return "memory";
  }
  return "unknown";
}

struct OverlayOptions {
  bool enabled = true;
  std::uint64_t every = 1;                 // draw frames whose sequence is a multiple of this
  OverlayOutput output = OverlayOutput::automatic;
  std::filesystem::path png_dir{};         // PNG frames: png_dir/overlay_000042.png
  std::filesystem::path video{};           // a video file (MJPG in .avi)
  double video_fps = 30.0;
  std::string window = "otrack";
  std::string label{};                     // the method's name on the status line
  double axis_length_mm = 30.0;
  std::size_t trail = 60;                  // tips kept (at most kMaxTrail)
  OverlayColors colors{};
};

class Overlay {
 public:
  static constexpr std::size_t kMaxTrail = 512;

  Overlay(const CameraModel& camera, const OverlayFeed* feed = nullptr, OverlayOptions options = {})
      : camera_(camera), cv_camera_(camera), feed_(feed), options_(std::move(options)) {
    options_.every = std::max<std::uint64_t>(1, options_.every);
    options_.trail = std::clamp<std::size_t>(options_.trail, 1, kMaxTrail);
    output_ = resolve(options_);
    if (output_ == OverlayOutput::png && options_.png_dir.empty())
      throw std::invalid_argument("otrack::Overlay: PNG output needs OverlayOptions::png_dir");
    if (output_ == OverlayOutput::video && options_.video.empty())
      throw std::invalid_argument("otrack::Overlay: video output needs OverlayOptions::video");
  }

  // Where `options` sends the images on this machine (automatic resolved; a window asked
  // for without a display falls back to PNG frames, or memory).
  static OverlayOutput resolve(const OverlayOptions& options) {
    const OverlayOutput fallback = options.png_dir.empty() ? OverlayOutput::memory : OverlayOutput::png;
    switch (options.output) {
      case OverlayOutput::automatic:
        return has_display() ? OverlayOutput::window : options.video.empty() ? fallback : OverlayOutput::video;
      case OverlayOutput::window: return has_display() ? OverlayOutput::window : fallback;
      default: return options.output;
    }
  }

  void initialize() {
    if (!options_.enabled) return;
    if (output_ == OverlayOutput::png) std::filesystem::create_directories(options_.png_dir);
  }

  void consume(const ToolPose& pose) {
    if (!options_.enabled) return;
    note_tip(pose);
    if (pose.stamp.sequence % options_.every != 0) return;
    const auto now = std::chrono::steady_clock::now();
    const double latency_ms = pose.stamp.arrival == std::chrono::steady_clock::time_point{}
                                  ? 0.0
                                  : std::chrono::duration<double, std::milli>(now - pose.stamp.arrival).count();
    draw(pose, latency_ms);
    show(pose.stamp.sequence);
  }

  void finalize() noexcept {
    if (writer_.isOpened()) writer_.release();
  }

  // Draws one pose on its frame (from the feed, or a grey canvas the camera's size) into
  // image(); consume() calls it for every drawn frame.
  void draw(const ToolPose& pose, double latency_ms) {
    const BgrFrame* frame = feed_ ? feed_->frame_of(pose.stamp.sequence) : nullptr;
    if (frame != nullptr) frame->image.mat().copyTo(canvas_);
    else canvas_.create(std::max(1, camera_.height()), std::max(1, camera_.width()), CV_8UC3);
    if (frame == nullptr) canvas_.setTo(cv::Scalar(64, 64, 64));
    if (const BlobObservations* blobs = feed_ ? feed_->blobs_of(pose.stamp.sequence) : nullptr)
      draw_blobs(canvas_, *blobs, options_.colors);
    if (const MarkerObservations* markers = feed_ ? feed_->markers_of(pose.stamp.sequence) : nullptr)
      draw_markers(canvas_, *markers, options_.colors);
    if (pose.tracked()) {
      draw_trail(canvas_, trail(), camera_, options_.colors);
      draw_tool_pose(canvas_, pose, camera_, cv_camera_, options_.axis_length_mm, options_.colors);
    }
    draw_status(canvas_, pose, latency_ms, options_.label, options_.colors);
    ++drawn_;
  }

  // The last image drawn (empty before the first).
  [[nodiscard]] const cv::Mat& image() const { return canvas_; }
  [[nodiscard]] std::uint64_t frames_drawn() const { return drawn_; }
  [[nodiscard]] std::uint64_t files_written() const { return written_; }
  [[nodiscard]] OverlayOutput output() const { return output_; }
  [[nodiscard]] const OverlayOptions& options() const { return options_; }
  [[nodiscard]] bool enabled() const { return options_.enabled; }
  void set_enabled(bool on) { options_.enabled = on; }

  // Recent tips, oldest first (camera frame, mm); cleared when the tool is lost.
  [[nodiscard]] std::span<const Eigen::Vector3d> trail() const {
    linear_.clear();
    for (std::size_t i = 0; i < trail_size_; ++i)
      linear_.push_back(trail_ring_[(trail_head_ + kMaxTrail - trail_size_ + i) % kMaxTrail]);
    return linear_;
  }

  // The PNG file frame `sequence` goes to.
  [[nodiscard]] std::filesystem::path png_path(std::uint64_t sequence) const {
    char name[48];
    std::snprintf(name, sizeof name, "overlay_%06llu.png", static_cast<unsigned long long>(sequence));
    return options_.png_dir / name;
  }

 private:
  // A fixed ring, no heap: this is all a non-drawn frame costs.
  void note_tip(const ToolPose& pose) {
    if (!pose.tracked()) {
      trail_size_ = 0;  // a trail across a gap would join unrelated positions
      return;
    }
    trail_ring_[trail_head_] = pose.tip_camera;
    trail_head_ = (trail_head_ + 1) % kMaxTrail;
    trail_size_ = std::min(trail_size_ + 1, options_.trail);
  }

  void show(std::uint64_t sequence) {
    switch (output_) {
      case OverlayOutput::window:
        cv::imshow(options_.window, canvas_);
        cv::waitKey(1);
        break;
      case OverlayOutput::png:
        write_png(png_path(sequence), canvas_);
        ++written_;
        break;
      case OverlayOutput::video:
        if (!writer_.isOpened()) {
          if (options_.video.has_parent_path()) std::filesystem::create_directories(options_.video.parent_path());
          if (!writer_.open(options_.video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), options_.video_fps,
                            canvas_.size()))
            throw std::runtime_error("otrack::Overlay: cannot write the video " + options_.video.string());
        }
        writer_.write(canvas_);
        ++written_;
        break;
      default: break;
    }
  }

  CameraModel camera_;
  CvCamera cv_camera_;
  const OverlayFeed* feed_ = nullptr;
  OverlayOptions options_;
  OverlayOutput output_ = OverlayOutput::memory;
  cv::Mat canvas_;
  cv::VideoWriter writer_;
  std::array<Eigen::Vector3d, kMaxTrail> trail_ring_{};
  std::size_t trail_head_ = 0, trail_size_ = 0;
  mutable std::vector<Eigen::Vector3d> linear_;  // trail() in order, for drawing
  std::uint64_t drawn_ = 0, written_ = 0;
};
static_assert(Sink<Overlay, ToolPose>);
static_assert(!std::is_polymorphic_v<Overlay>);

}  // namespace otrack
