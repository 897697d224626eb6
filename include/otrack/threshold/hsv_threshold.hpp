#pragma once
// HSV colour threshold in OpenCV's units, as a mask stage and as a per-pixel classifier.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include <otrack/core/concepts.hpp>
#include <otrack/core/tool.hpp>

namespace otrack {

class HsvThreshold {
 public:
  // A range whose low hue is above its high hue wraps around 180 (reds: 170..10).
  // Builds the classifier table (about 50 ms, once; copies share it).
  explicit HsvThreshold(HsvRange range) : range_(range) {
    validate();
    build_table();
  }

  [[nodiscard]] const HsvRange& range() const { return range_; }

  // One BGR pixel: does it fall in the range?
  [[nodiscard]] bool classify(const std::uint8_t* bgr) const {
    const std::uint32_t i = (std::uint32_t{bgr[0]} << 16) | (std::uint32_t{bgr[1]} << 8) | bgr[2];
    return (lut_[i >> 3] >> (i & 7)) & 1u;
  }

  // The mask form (to look at, and the unfused form): the same classifier, written out.
  MaskFrame process(const BgrFrame& frame) {
    const auto& img = frame.image;
    mask_.create(img.height(), img.width(), CV_8UC1);
    for (int y = 0; y < img.height(); ++y) {
      const std::uint8_t* src = img.row(y);
      std::uint8_t* dst = mask_.ptr<std::uint8_t>(y);
      for (int x = 0; x < img.width(); ++x) dst[x] = classify(src + 3 * x) ? 255 : 0;
    }
    return {ImageView<Mask8>::from(mask_), frame.stamp};
  }

 private:
  static constexpr std::size_t kLutBytes = (std::size_t{1} << 24) / 8;

  // The table is OpenCV's own cvtColor + inRange applied to every 24-bit colour, so
  // classify() and process() agree with OpenCV bit for bit.
  void build_table() {
    lut_ = std::shared_ptr<std::uint8_t[]>(new std::uint8_t[kLutBytes]());
    cv::Mat all(4096, 4096, CV_8UC3);
    for (int b = 0; b < 256; ++b)
      for (int g = 0; g < 256; ++g) {
        auto* row = all.ptr<std::uint8_t>((b << 4) | (g >> 4)) + (g & 15) * 256 * 3;
        for (int r = 0; r < 256; ++r) {
          row[3 * r] = static_cast<std::uint8_t>(b);
          row[3 * r + 1] = static_cast<std::uint8_t>(g);
          row[3 * r + 2] = static_cast<std::uint8_t>(r);
        }
      }
    cv::Mat mask;
    mask_of(all, mask);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(0);  // continuous: 4096*4096 entries, index b<<16|g<<8|r
    for (std::size_t i = 0; i < std::size_t{1} << 24; ++i)
      if (m[i]) lut_[i >> 3] = static_cast<std::uint8_t>(lut_[i >> 3] | (1u << (i & 7)));
  }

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

  void mask_of(const cv::Mat& bgr, cv::Mat& mask) const {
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

  HsvRange range_{};
  std::shared_ptr<std::uint8_t[]> lut_;  // 2 MiB, shared by copies of the stage (read-only)
  cv::Mat mask_;
};
static_assert(Thresholder<HsvThreshold, Bgr8>);
static_assert(PixelClassifier<HsvThreshold, Bgr8>);
static_assert(!std::is_polymorphic_v<HsvThreshold>);

}  // namespace otrack
