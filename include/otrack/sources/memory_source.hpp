#pragma once
// Frames from images already in memory: for tests, benchmarks and replaying a decoded clip.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/core/concepts.hpp>

namespace otrack {

template <PixelFormat F>
class MemorySource {
 public:
  // Hands out `images` in order, `loops` times over (0: forever), at `fps`.
  // The images are shared, not copied (cv::Mat headers), so stages see the same pixels.
  explicit MemorySource(std::vector<cv::Mat> images, double fps = 30.0, std::uint64_t loops = 1,
                        int camera_id = 0)
      : images_(std::move(images)), fps_(fps), loops_(loops), camera_id_(camera_id) {
    if (fps_ <= 0.0) throw std::invalid_argument("otrack::MemorySource: fps must be positive");
    for (std::size_t i = 0; i < images_.size(); ++i)
      if (images_[i].type() != F::kCvType || images_[i].empty())
        throw std::invalid_argument("otrack::MemorySource: image " + std::to_string(i) +
                                    " is empty or not of format " + F::kName);
  }

  std::optional<Frame<F>> next() {
    if (images_.empty()) return std::nullopt;
    const std::uint64_t loop = sequence_ / images_.size();
    if (loops_ != 0 && loop >= loops_) return std::nullopt;
    cv::Mat& img = images_[sequence_ % images_.size()];
    Frame<F> frame{ImageView<F>::from(img), {}};
    frame.stamp.timestamp = static_cast<double>(sequence_) / fps_;
    frame.stamp.sequence = sequence_++;
    frame.stamp.camera_id = camera_id_;
    return frame;
  }

 private:
  std::vector<cv::Mat> images_;
  double fps_;
  std::uint64_t loops_;
  int camera_id_;
  std::uint64_t sequence_ = 0;
};
static_assert(Source<MemorySource<Bgr8>>);
static_assert(!std::is_polymorphic_v<MemorySource<Bgr8>>);

}  // namespace otrack
