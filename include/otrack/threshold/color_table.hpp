#pragma once
// A one-bit-per-colour table over all 2^24 BGR colours: the fastest exact per-pixel
// classifier for any colour-space threshold (HSV, YUV, ...).
//
// The table is filled by running the reference classifier (OpenCV's own cvtColor and
// inRange) once over every colour, so a table lookup agrees with OpenCV bit for bit.

#include <cstddef>
#include <cstdint>
#include <memory>

#include <opencv2/core.hpp>

namespace otrack::detail {

class ColorTable {
 public:
  ColorTable() = default;

  // `mask_of(const cv::Mat& bgr, cv::Mat& mask)` classifies a BGR image.
  template <class MaskOf>
  static ColorTable build(MaskOf&& mask_of) {
    ColorTable t;
    t.bits_ = std::shared_ptr<std::uint8_t[]>(new std::uint8_t[kBytes]());
    // All colours as one 4096 x 4096 image, pixel index b << 16 | g << 8 | r.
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
    const std::uint8_t* m = mask.ptr<std::uint8_t>(0);
    for (std::size_t i = 0; i < kColours; ++i)
      if (m[i]) t.bits_[i >> 3] = static_cast<std::uint8_t>(t.bits_[i >> 3] | (1u << (i & 7)));
    return t;
  }

  [[nodiscard]] bool operator()(const std::uint8_t* bgr) const {
    const std::uint32_t i = (std::uint32_t{bgr[0]} << 16) | (std::uint32_t{bgr[1]} << 8) | bgr[2];
    return (bits_[i >> 3] >> (i & 7)) & 1u;
  }

  // Writes the mask of a BGR view (0 / 255) with the same table.
  void write_mask(const std::uint8_t* bgr, std::size_t bgr_stride, int width, int height, cv::Mat& mask) const {
    mask.create(height, width, CV_8UC1);
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* src = bgr + static_cast<std::size_t>(y) * bgr_stride;
      std::uint8_t* dst = mask.ptr<std::uint8_t>(y);
      for (int x = 0; x < width; ++x) dst[x] = (*this)(src + 3 * x) ? 255 : 0;
    }
  }

 private:
  static constexpr std::size_t kColours = std::size_t{1} << 24;
  static constexpr std::size_t kBytes = kColours / 8;
  std::shared_ptr<std::uint8_t[]> bits_;  // 2 MiB, read-only, shared by copies
};

}  // namespace otrack::detail
