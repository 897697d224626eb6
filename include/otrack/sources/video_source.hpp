#pragma once
// Frames from a recording: a video file, a printf pattern of images, or a folder of images.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <otrack/core/concepts.hpp>

namespace otrack {

class VideoSource {
 public:
  // `input`: a video file cv::VideoCapture opens, a pattern like "frames/frame_%05d.png",
  // or a folder whose images are read in name order. `fps` <= 0: the video's own rate
  // (30 for images). Throws std::runtime_error naming the input when it cannot be opened.
  explicit VideoSource(std::filesystem::path input, double fps = 0.0, int camera_id = 0)
      : input_(std::move(input)), fps_(fps), camera_id_(camera_id) {
    namespace fs = std::filesystem;
    if (fs::is_directory(input_)) {
      for (const auto& e : fs::directory_iterator(input_)) {
        const auto ext = lower(e.path().extension().string());
        if (e.is_regular_file() && is_image_extension(ext)) files_.push_back(e.path());
      }
      std::sort(files_.begin(), files_.end());
      if (files_.empty())
        throw std::runtime_error("otrack::VideoSource: folder '" + input_.string() + "' holds no images");
      if (fps_ <= 0.0) fps_ = 30.0;
      return;
    }
    const bool pattern = input_.string().find('%') != std::string::npos;
    if (!pattern && !fs::exists(input_))
      throw std::runtime_error("otrack::VideoSource: '" + input_.string() + "' does not exist");
    if (!capture_.open(input_.string(), pattern ? cv::CAP_IMAGES : cv::CAP_ANY) || !capture_.isOpened())
      throw std::runtime_error("otrack::VideoSource: OpenCV cannot open '" + input_.string() + "'");
    if (fps_ <= 0.0) {
      const double native = capture_.get(cv::CAP_PROP_FPS);
      fps_ = native > 0.0 && !pattern ? native : 30.0;
    }
  }

  std::optional<BgrFrame> next() {
    for (;;) {
      if (files_.empty()) {
        if (!capture_.read(image_) || image_.empty()) return std::nullopt;
      } else {
        if (index_ >= files_.size()) return std::nullopt;
        image_ = cv::imread(files_[index_++].string(), cv::IMREAD_COLOR);
        if (image_.empty()) {  // a corrupt file: say which, skip it, keep going
          std::fprintf(stderr, "otrack::VideoSource: cannot read '%s', skipped\n",
                       files_[index_ - 1].string().c_str());
          ++skipped_;
          ++sequence_;
          continue;
        }
      }
      BgrFrame frame{ImageView<Bgr8>::from(image_), {}};
      frame.stamp.timestamp = static_cast<double>(sequence_) / fps_;
      frame.stamp.sequence = sequence_++;
      frame.stamp.camera_id = camera_id_;
      return frame;
    }
  }

  [[nodiscard]] double fps() const { return fps_; }
  [[nodiscard]] std::uint64_t skipped() const { return skipped_; }

 private:
  static std::string lower(std::string s) {
    for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  }
  static bool is_image_extension(const std::string& ext) {
    for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"})
      if (ext == e) return true;
    return false;
  }

  std::filesystem::path input_;
  double fps_;
  int camera_id_;
  cv::VideoCapture capture_;
  std::vector<std::filesystem::path> files_;
  std::size_t index_ = 0;
  cv::Mat image_;
  std::uint64_t sequence_ = 0;
  std::uint64_t skipped_ = 0;
};
static_assert(Source<VideoSource>);
static_assert(!std::is_polymorphic_v<VideoSource>);

}  // namespace otrack
