#pragma once
// A frame: an image view plus when and where it was taken.

#include <chrono>
#include <cstdint>

#include <otrack/core/image.hpp>

namespace otrack {

// Every value flowing through a pipeline carries the stamp of the frame it came from.
struct Stamp {
  double timestamp = 0.0;        // seconds, source time
  std::uint64_t sequence = 0;    // frame number from the source, 0-based
  int camera_id = 0;
  // Steady-clock time when the source handed the frame over (for latency).
  std::chrono::steady_clock::time_point arrival{};
  // The source could not read this frame (a corrupt file, the wrong size, ...): its image is
  // empty, and it flows through the stages only so that the frame is accounted for; every
  // pose stage reports it lost (LostReason::bad_frame).
  bool bad_frame = false;
};

template <PixelFormat F>
struct Frame {
  using format = F;
  ImageView<F> image;
  Stamp stamp;
};

// A frame a camera of width x height can measure: read, not empty, and of that size (a frame
// of another size would be measured with the wrong K).
template <PixelFormat F>
bool measurable(const Frame<F>& frame, int width, int height) {
  return !frame.stamp.bad_frame && !frame.image.empty() && frame.image.width() == width && frame.image.height() == height;
}

using BgrFrame = Frame<Bgr8>;
using GrayFrame = Frame<Gray8>;
using MaskFrame = Frame<Mask8>;

}  // namespace otrack
