#pragma once
// HSV colour threshold in OpenCV's units, as a mask stage and as a per-pixel classifier.

#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include <otrack/core/concepts.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/threshold/color_table.hpp>

namespace otrack {

class HsvThreshold {
 public:
  // A range whose low hue is above its high hue wraps around 180 (reds: 170..10).
  // Builds the classifier table (about 100 ms, once; copies share it).
  explicit HsvThreshold(HsvRange range) : range_(range) { parameters_changed(); }

  [[nodiscard]] const HsvRange& range() const { return range_; }

  // Parameters by name (core/parameters.hpp): threshold.h_min ... threshold.v_max.
  static constexpr std::string_view stage_name = "threshold";
  static constexpr auto parameters() {
    using T = HsvThreshold;
    return std::tuple{
        param<T>("h_min", [](T& t) -> int& { return t.range_.low[0]; }, {0, 179}, "lowest hue (above h_max: wraps around 180)"),
        param<T>("h_max", [](T& t) -> int& { return t.range_.high[0]; }, {0, 179}, "highest hue"),
        param<T>("s_min", [](T& t) -> int& { return t.range_.low[1]; }, {0, 255}, "lowest saturation"),
        param<T>("s_max", [](T& t) -> int& { return t.range_.high[1]; }, {0, 255}, "highest saturation"),
        param<T>("v_min", [](T& t) -> int& { return t.range_.low[2]; }, {0, 255}, "lowest value (brightness)"),
        param<T>("v_max", [](T& t) -> int& { return t.range_.high[2]; }, {0, 255}, "highest value (brightness)")};
  }
  // A new range: checked, and the classifier table built again (about 100 ms).
  void parameters_changed() {
    validate();
    table_ = detail::ColorTable::build([this](const cv::Mat& bgr, cv::Mat& mask) { reference_mask(bgr, mask); });
  }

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
