#pragma once
// A non-owning view of an image whose pixel format is part of its type.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

namespace otrack {

// Pixel formats are tags: the format travels in the type, so a stage that wants BGR
// cannot be handed a grey image by mistake.
struct Bgr8 {
  static constexpr int kChannels = 3;
  static constexpr int kCvType = CV_8UC3;
  static constexpr const char* kName = "Bgr8";
};
struct Gray8 {
  static constexpr int kChannels = 1;
  static constexpr int kCvType = CV_8UC1;
  static constexpr const char* kName = "Gray8";
};
// A binary mask: 0 for background, 255 for a classified pixel.
struct Mask8 {
  static constexpr int kChannels = 1;
  static constexpr int kCvType = CV_8UC1;
  static constexpr const char* kName = "Mask8";
};

template <class F>
concept PixelFormat = requires {
  { F::kChannels } -> std::convertible_to<int>;
  { F::kCvType } -> std::convertible_to<int>;
};

template <PixelFormat F>
class ImageView {
 public:
  using format = F;

  constexpr ImageView() = default;
  constexpr ImageView(std::uint8_t* data, int width, int height, std::size_t stride_bytes)
      : data_(data), width_(width), height_(height), stride_(stride_bytes) {}

  // Wraps a cv::Mat without copying; the Mat must outlive the view.
  static ImageView from(cv::Mat& mat) {
    if (mat.empty()) return {};
    if (mat.type() != F::kCvType)
      throw std::invalid_argument(std::string("otrack::ImageView<") + F::kName +
                                  ">: cv::Mat has type " + cv::typeToString(mat.type()) +
                                  ", expected " + cv::typeToString(F::kCvType));
    return {mat.data, mat.cols, mat.rows, mat.step[0]};
  }

  // A cv::Mat header over the same pixels (no copy).
  [[nodiscard]] cv::Mat mat() const {
    if (empty()) return {};
    return {height_, width_, F::kCvType, data_, stride_};
  }

  [[nodiscard]] constexpr int width() const { return width_; }
  [[nodiscard]] constexpr int height() const { return height_; }
  [[nodiscard]] constexpr std::size_t stride() const { return stride_; }
  [[nodiscard]] constexpr bool empty() const { return data_ == nullptr || width_ <= 0 || height_ <= 0; }
  [[nodiscard]] constexpr std::uint8_t* data() const { return data_; }
  [[nodiscard]] constexpr std::uint8_t* row(int y) const { return data_ + static_cast<std::size_t>(y) * stride_; }
  [[nodiscard]] constexpr std::uint8_t* pixel(int x, int y) const { return row(y) + x * F::kChannels; }

 private:
  std::uint8_t* data_ = nullptr;
  int width_ = 0;
  int height_ = 0;
  std::size_t stride_ = 0;
};

}  // namespace otrack
