#pragma once
// Grey-level threshold: a pixel belongs to a marker when its level is in [low, high].

#include <cstdint>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include <otrack/core/concepts.hpp>

namespace otrack {

class GrayThreshold {
 public:
  GrayThreshold() = default;
  GrayThreshold(int low, int high) : low_(low), high_(high) {
    if (low < 0 || high > 255 || low > high)
      throw std::invalid_argument("otrack::GrayThreshold: need 0 <= low <= high <= 255");
  }

  [[nodiscard]] bool classify(const std::uint8_t* gray) const {
    return *gray >= low_ && *gray <= high_;
  }

  MaskFrame process(const GrayFrame& frame) {
    cv::inRange(frame.image.mat(), cv::Scalar(low_), cv::Scalar(high_), mask_);
    return {ImageView<Mask8>::from(mask_), frame.stamp};
  }

 private:
  int low_ = 128;
  int high_ = 255;
  cv::Mat mask_;
};
static_assert(Thresholder<GrayThreshold, Gray8>);
static_assert(PixelClassifier<GrayThreshold, Gray8>);
static_assert(!std::is_polymorphic_v<GrayThreshold>);

}  // namespace otrack
