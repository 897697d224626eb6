#pragma once
// HSV colour threshold in OpenCV's units, as a mask stage and as a per-pixel classifier.

#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include <otrack/core/concepts.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/threshold/color_table.hpp>

namespace otrack {

class HsvThreshold {
 public:
  // A range whose low hue is above its high hue wraps around 180 (reds: 170..10).
  // Builds the classifier table (about 100 ms, once; copies share it).
  explicit HsvThreshold(HsvRange range) : range_(range) {
    validate();
    table_ = detail::ColorTable::build([this](const cv::Mat& bgr, cv::Mat& mask) { reference_mask(bgr, mask); });
  }

  [[nodiscard]] const HsvRange& range() const { return range_; }

  // One BGR pixel: does it fall in the range?
  [[nodiscard]] bool classify(const std::uint8_t* bgr) const { return table_(bgr); }

  // The mask form (to look at, and the unfused form): the same classifier, written out.
  MaskFrame process(const BgrFrame& frame) {
    table_.write_mask(frame.image.data(), frame.image.stride(), frame.image.width(), frame.image.height(), mask_);
    return {ImageView<Mask8>::from(mask_), frame.stamp};
  }

  // OpenCV's cvtColor + inRange: the definition the table reproduces.
  void reference_mask(const cv::Mat& bgr, cv::Mat& mask) const {
    cv::Mat hsv, wrap;
    cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
    const auto& lo = range_.low;
    const auto& hi = range_.high;
    if (lo[0] <= hi[0]) {
      cv::inRange(hsv, cv::Scalar(lo[0], lo[1], lo[2]), cv::Scalar(hi[0], hi[1], hi[2]), mask);
    } else {  // hue wraps: [low, 179] or [0, high]
      cv::inRange(hsv, cv::Scalar(lo[0], lo[1], lo[2]), cv::Scalar(179, hi[1], hi[2]), mask);
      cv::inRange(hsv, cv::Scalar(0, lo[1], lo[2]), cv::Scalar(hi[0], hi[1], hi[2]), wrap);
      cv::bitwise_or(mask, wrap, mask);
    }
  }

 private:
  void validate() const {
    for (int c = 0; c < 3; ++c) {
      const int hi = c == 0 ? 179 : 255;
      if (range_.low[c] < 0 || range_.low[c] > hi || range_.high[c] < 0 || range_.high[c] > hi)
        throw std::invalid_argument("otrack::HsvThreshold: channel " + std::to_string(c) +
                                    " out of OpenCV's HSV range (H 0..179, S and V 0..255)");
      if (c > 0 && range_.low[c] > range_.high[c])
        throw std::invalid_argument("otrack::HsvThreshold: S or V low above high");
    }
  }

  HsvRange range_{};
  detail::ColorTable table_;
  cv::Mat mask_;
};
static_assert(Thresholder<HsvThreshold, Bgr8>);
static_assert(PixelClassifier<HsvThreshold, Bgr8>);
static_assert(!std::is_polymorphic_v<HsvThreshold>);

}  // namespace otrack
