#pragma once
// A one-bit-per-colour table over all 2^24 BGR colours: the fastest exact per-pixel
// classifier for any colour-space threshold (HSV, YUV, ...).
//
// The table is filled by running the reference classifier (OpenCV's own cvtColor and
// inRange) once over every colour, so a table lookup agrees with OpenCV bit for bit.
// In front of it sits a coarse table over 32^3 colour cells (8 KiB, stays in L1) that
// answers for every cell whose colours are all in or all out; only pixels in a cell on
// the range's border read the 2 MiB table. Most pixels of a frame never do.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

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
    std::vector<std::uint16_t> inside(kCells, 0);  // colours in range, per cell (of 512)
    for (std::size_t i = 0; i < kColours; ++i)
      if (m[i]) {
        t.bits_[i >> 3] = static_cast<std::uint8_t>(t.bits_[i >> 3] | (1u << (i & 7)));
        ++inside[cell_of(static_cast<std::uint32_t>(i >> 16), static_cast<std::uint32_t>((i >> 8) & 255),
                         static_cast<std::uint32_t>(i & 255))];
      }
    t.cells_ = std::shared_ptr<std::uint8_t[]>(new std::uint8_t[kCells / 4]());
    for (std::size_t c = 0; c < kCells; ++c) {
      const unsigned state = inside[c] == 0 ? kOut : inside[c] == 512 ? kIn : kMixed;
      t.cells_[c >> 2] = static_cast<std::uint8_t>(t.cells_[c >> 2] | (state << ((c & 3) * 2)));
    }
    return t;
  }

  [[nodiscard]] bool operator()(const std::uint8_t* bgr) const {
    const std::uint32_t b = bgr[0], g = bgr[1], r = bgr[2];
    const std::uint32_t c = cell_of(b, g, r);
    const unsigned state = (cells_[c >> 2] >> ((c & 3) * 2)) & 3u;
    if (state != kMixed) return state == kIn;
    const std::uint32_t i = (b << 16) | (g << 8) | r;
    return (bits_[i >> 3] >> (i & 7)) & 1u;
  }

  // Writes the mask of a BGR view (0 / 255) with the same table.
  void write_mask(const std::uint8_t* bgr, std::size_t bgr_stride, int width, int height, cv::Mat& mask) const {
    mask.create(height, width, CV_8UC1);
    const ColorTable local = *this;  // the tables' pointers in registers: mask stores alias them
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* src = bgr + static_cast<std::size_t>(y) * bgr_stride;
      std::uint8_t* dst = mask.ptr<std::uint8_t>(y);
      for (int x = 0; x < width; ++x) dst[x] = local(src + 3 * x) ? 255 : 0;
    }
  }

 private:
  static constexpr std::size_t kColours = std::size_t{1} << 24;
  static constexpr std::size_t kBytes = kColours / 8;
  static constexpr std::size_t kCells = std::size_t{1} << 15;  // 32^3 cells of 8^3 colours
  static constexpr unsigned kOut = 0, kIn = 1, kMixed = 2;

  static constexpr std::uint32_t cell_of(std::uint32_t b, std::uint32_t g, std::uint32_t r) {
    return ((b >> 3) << 10) | ((g >> 3) << 5) | (r >> 3);
  }

  std::shared_ptr<std::uint8_t[]> bits_;   // 2 MiB, one bit per colour; read-only, shared by copies
  std::shared_ptr<std::uint8_t[]> cells_;  // 8 KiB, two bits per cell
};

}  // namespace otrack::detail
