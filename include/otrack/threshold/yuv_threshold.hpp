#pragma once
// YUV colour threshold (the JHU tracker's choice: chroma is steadier than hue under a
// change of light), in OpenCV's COLOR_BGR2YUV units, as a mask stage and a classifier.

#include <array>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include <otrack/core/concepts.hpp>
#include <otrack/threshold/color_table.hpp>

namespace otrack {

struct YuvRange {
  std::array<int, 3> low{0, 0, 0};       // Y, U, V, each 0..255
  std::array<int, 3> high{255, 255, 255};
};

class YuvThreshold {
 public:
  explicit YuvThreshold(YuvRange range) : range_(range) {
    for (int c = 0; c < 3; ++c)
      if (range_.low[c] < 0 || range_.high[c] > 255 || range_.low[c] > range_.high[c])
        throw std::invalid_argument("otrack::YuvThreshold: need 0 <= low <= high <= 255 per channel");
    table_ = detail::ColorTable::build([this](const cv::Mat& bgr, cv::Mat& mask) { reference_mask(bgr, mask); });
  }

  [[nodiscard]] const YuvRange& range() const { return range_; }
  [[nodiscard]] bool classify(const std::uint8_t* bgr) const { return table_(bgr); }

  MaskFrame process(const BgrFrame& frame) {
    table_.write_mask(frame.image.data(), frame.image.stride(), frame.image.width(), frame.image.height(), mask_);
    return {ImageView<Mask8>::from(mask_), frame.stamp};
  }

  void reference_mask(const cv::Mat& bgr, cv::Mat& mask) const {
    cv::Mat yuv;
    cv::cvtColor(bgr, yuv, cv::COLOR_BGR2YUV);
    cv::inRange(yuv, cv::Scalar(range_.low[0], range_.low[1], range_.low[2]),
                cv::Scalar(range_.high[0], range_.high[1], range_.high[2]), mask);
  }

 private:
  YuvRange range_{};
  detail::ColorTable table_;
  cv::Mat mask_;
};
static_assert(Thresholder<YuvThreshold, Bgr8>);
static_assert(PixelClassifier<YuvThreshold, Bgr8>);
static_assert(!std::is_polymorphic_v<YuvThreshold>);

}  // namespace otrack
