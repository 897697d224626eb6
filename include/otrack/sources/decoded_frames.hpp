#pragma once
// Frames decoded (or rendered) once and kept in memory, so that several pipelines see the
// very same frames without decoding them again, and none of them pays for the decoding: the
// comparison of methods side by side (otrack-bench, the MOTT case study).
//
//   auto frames = otrack::DecodedFrames<otrack::Bgr8>::read(source, {.max_frames = 300});
//   auto a = otrack::sphere_tracker(frames.replay(), camera, tool);   // each replay hands out
//   auto b = mott_pipeline(frames.replay());                          // the same frames
//
// Each frame is copied once, when read (a source may reuse its buffer); a replay shares
// those copies. A frame the source could not read stays a bad frame in its place.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>

namespace otrack {

struct DecodeLimits {
  std::uint64_t max_frames = 0;              // 0: the whole input
  std::size_t max_bytes = std::size_t{8} << 30;  // refuse to keep more than this (8 GiB)
};

template <PixelFormat F>
class DecodedFrames {
  struct Kept {
    cv::Mat image;  // empty for a bad frame
    Stamp stamp;
  };

 public:
  // Reads `source` to its end (or the limit). Throws std::runtime_error when the frames
  // would take more than max_bytes, saying how many were read and what to do; a source that
  // throws ends the reading there (what it said is in problem()).
  template <Source S>
  static DecodedFrames read(S& source, DecodeLimits limits = {}) {
    DecodedFrames out;
    out.frames_ = std::make_shared<std::vector<Kept>>();
    const auto start = std::chrono::steady_clock::now();
    while (limits.max_frames == 0 || out.frames_->size() < limits.max_frames) {
      std::optional<Frame<F>> frame;
      try {
        frame = source.next();
      } catch (const std::exception& e) {
        out.problem_ = e.what();
        break;
      }
      if (!frame) break;
      Kept k;
      if (!frame->image.empty()) k.image = frame->image.mat().clone();
      k.stamp = frame->stamp;
      out.bytes_ += k.image.total() * k.image.elemSize();
      if (out.bytes_ > limits.max_bytes)
        throw std::runtime_error("otrack::DecodedFrames: " + std::to_string(out.frames_->size() + 1) +
                                 " decoded frames take more than " + std::to_string(limits.max_bytes >> 20) +
                                 " MiB: compare fewer frames (otrack-bench --frames), or raise the limit");
      out.frames_->push_back(std::move(k));
    }
    out.seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
  }

  // A source over the kept frames, from the first, with their own stamps.
  class Replay {
   public:
    explicit Replay(std::shared_ptr<std::vector<Kept>> frames) : frames_(std::move(frames)) {}
    std::optional<Frame<F>> next() {
      if (!frames_ || next_ >= frames_->size()) return std::nullopt;
      Kept& k = (*frames_)[next_++];
      Frame<F> f;
      if (!k.image.empty()) f.image = ImageView<F>::from(k.image);
      f.stamp = k.stamp;
      return f;
    }

   private:
    std::shared_ptr<std::vector<Kept>> frames_;
    std::size_t next_ = 0;
  };

  [[nodiscard]] Replay replay() const { return Replay(frames_); }
  [[nodiscard]] std::size_t size() const { return frames_ ? frames_->size() : 0; }
  [[nodiscard]] std::size_t bytes() const { return bytes_; }
  [[nodiscard]] double seconds() const { return seconds_; }  // reading them all, once
  [[nodiscard]] const std::string& problem() const { return problem_; }

 private:
  std::shared_ptr<std::vector<Kept>> frames_;
  std::size_t bytes_ = 0;
  double seconds_ = 0.0;
  std::string problem_;
};

}  // namespace otrack
