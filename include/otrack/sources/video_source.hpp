#pragma once
// Frames from a recording: a video file, a printf pattern of images, or a folder of images.
//
// A frame that cannot be read is not the end of the recording: it is handed out as a bad
// frame (Stamp::bad_frame, an empty image) in its place in time, so that every stage passes
// it on as lost (LostReason::bad_frame) and a log gets a row for it. What was wrong and where
// is printed to stderr (the first kMaxMessages times) and kept in last_problem().
// Bad: an empty, truncated (also a JPEG, which OpenCV would decode grey below the cut) or
// corrupt image file, a file missing from a numbered sequence,
// a frame of another size than expected (expect_size, or else the first good frame) or of
// another pixel format. A video that ends before the frame count it announces ends there and
// says so (ended_early()): the frames after it do not exist, so none is invented.

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <otrack/core/concepts.hpp>

namespace otrack {

class VideoSource {
 public:
  static constexpr std::uint64_t kMaxMessages = 10;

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
    if (input_.filename().string().find('%') != std::string::npos) {
      expand_pattern();
      if (fps_ <= 0.0) fps_ = 30.0;
      return;
    }
    if (!fs::exists(input_)) throw std::runtime_error("otrack::VideoSource: '" + input_.string() + "' does not exist");
    if (!capture_.open(input_.string(), cv::CAP_ANY) || !capture_.isOpened())
      throw std::runtime_error("otrack::VideoSource: OpenCV cannot open '" + input_.string() + "'");
    if (fps_ <= 0.0) {
      const double native = capture_.get(cv::CAP_PROP_FPS);
      fps_ = native > 0.0 ? native : 30.0;
    }
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    announced_ = count > 0.0 ? static_cast<std::uint64_t>(count) : 0;
  }

  // Frames of another size are bad frames (e.g. the camera file's image size). Without
  // this, the first good frame sets the size.
  VideoSource& expect_size(int width, int height) {
    width_ = width;
    height_ = height;
    return *this;
  }

  std::optional<BgrFrame> next() {
    if (video()) {
      if (!capture_.read(image_)) {
        if (announced_ != 0 && sequence_ + 1 < announced_ && !ended_early_) {  // some headers round by one
          ended_early_ = true;
          report(input_.string(), "the video ends after frame " + std::to_string(sequence_) + " of the " +
                                      std::to_string(announced_) + " it announces (cut short or damaged)",
                 false);
        }
        return std::nullopt;
      }
    } else {
      if (index_ >= files_.size()) return std::nullopt;
      const auto& path = files_[index_++];
      image_.release();
      if (!path.empty()) image_ = cv::imread(path.string(), cv::IMREAD_COLOR);
    }
    if (const std::string problem = check(); !problem.empty()) {
      report(where(), problem);
      return stamped(true);
    }
    return stamped(false);
  }

  [[nodiscard]] double fps() const { return fps_; }
  // Frames handed out as bad, and what was wrong with the last one.
  [[nodiscard]] std::uint64_t bad_frames() const { return bad_frames_; }
  [[nodiscard]] const std::string& last_problem() const { return last_problem_; }
  // A video that stopped before the frame count in its header.
  [[nodiscard]] bool ended_early() const { return ended_early_; }

 private:
  [[nodiscard]] bool video() const { return capture_.isOpened(); }

  BgrFrame stamped(bool bad) {
    if (bad) image_.release();
    BgrFrame frame{ImageView<Bgr8>::from(image_), {}};
    frame.stamp.timestamp = static_cast<double>(sequence_) / fps_;
    frame.stamp.sequence = sequence_++;
    frame.stamp.camera_id = camera_id_;
    frame.stamp.bad_frame = bad;
    return frame;
  }

  // What is wrong with the frame just read (empty: nothing).
  std::string check() {
    if (image_.empty()) {
      if (video()) return "cannot be decoded";
      const auto& path = files_[index_ - 1];
      std::error_code ec;
      if (path.empty()) return "missing from the numbered sequence";
      if (std::filesystem::file_size(path, ec) == 0) return ec ? "cannot be opened" : "empty file";
      return "cannot be decoded (truncated or corrupt)";
    }
    if (!video() && !ends_like_a_jpeg(files_[index_ - 1])) return "truncated (no JPEG end-of-image marker)";
    if (image_.type() != CV_8UC3) return "pixel format is not 8-bit BGR";
    if (width_ == 0) {
      width_ = image_.cols;
      height_ = image_.rows;
    } else if (image_.cols != width_ || image_.rows != height_) {
      return std::to_string(image_.cols) + "x" + std::to_string(image_.rows) + " pixels, expected " +
             std::to_string(width_) + "x" + std::to_string(height_);
    }
    return {};
  }

  // The frame just read, for a message: its file, or the video and frame number.
  [[nodiscard]] std::string where() const {
    if (video()) return input_.string() + " frame " + std::to_string(sequence_);
    const auto& path = files_[index_ - 1];
    if (!path.empty()) return path.string();
    return input_.string() + " number " + std::to_string(first_number_ + index_ - 1);
  }

  void report(const std::string& where, const std::string& problem, bool bad_frame = true) {
    last_problem_ = where + ": " + problem;
    if (bad_frame) ++bad_frames_;
    if (++messages_ <= kMaxMessages)
      std::fprintf(stderr, "otrack::VideoSource: %s%s\n", last_problem_.c_str(), bad_frame ? "; a bad frame, skipped" : "");
    if (messages_ == kMaxMessages) std::fprintf(stderr, "otrack::VideoSource: further problems are counted, not printed\n");
  }

  // "dir/frame_%05d.png": the files in dir that match, in number order from the first one;
  // a number missing between them is a bad frame in its place (an empty path).
  void expand_pattern() {
    namespace fs = std::filesystem;
    const std::string name = input_.filename().string();
    const auto percent = name.find('%');
    auto spec_end = name.find('d', percent);
    if (spec_end == std::string::npos ||
        name.find_first_not_of("0123456789", percent + 1) != spec_end || name.find('%', spec_end) != std::string::npos)
      throw std::runtime_error("otrack::VideoSource: '" + input_.string() +
                               "': expected one number field like %05d or %d in the file name");
    const std::string prefix = name.substr(0, percent), suffix = name.substr(spec_end + 1);
    const fs::path dir = input_.has_parent_path() ? input_.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
      throw std::runtime_error("otrack::VideoSource: '" + input_.string() + "': no folder '" + dir.string() + "'");
    std::map<std::uint64_t, fs::path> numbered;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string f = e.path().filename().string();
      if (f.size() <= prefix.size() + suffix.size() || f.compare(0, prefix.size(), prefix) != 0 ||
          f.compare(f.size() - suffix.size(), suffix.size(), suffix) != 0)
        continue;
      const char* first = f.data() + prefix.size();
      const char* last = f.data() + f.size() - suffix.size();
      std::uint64_t n = 0;
      const auto r = std::from_chars(first, last, n);
      if (r.ec == std::errc() && r.ptr == last && *first != '-' && *first != '+') numbered.emplace(n, e.path());
    }
    if (numbered.empty())
      throw std::runtime_error("otrack::VideoSource: no file matches '" + input_.string() + "'");
    first_number_ = numbered.begin()->first;
    std::uint64_t expected = first_number_;
    for (const auto& [n, path] : numbered) {
      for (; expected < n; ++expected) files_.emplace_back();  // a gap: a missing frame
      files_.push_back(path);
      ++expected;
    }
  }

  // libjpeg decodes a truncated JPEG into an image grey below the cut, with only a warning.
  // Its end-of-image marker (FF D9) cannot occur in the coded data (an FF there is followed
  // by 00), so a file whose last bytes lack it was cut short. Other files: true.
  static bool ends_like_a_jpeg(const std::filesystem::path& path) {
    const auto ext = lower(path.extension().string());
    if (ext != ".jpg" && ext != ".jpeg") return true;
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return false;
    unsigned char tail[4096];
    if (std::fseek(f, -static_cast<long>(sizeof tail), SEEK_END) != 0) std::rewind(f);  // a small file: all of it
    const std::size_t n = std::fread(tail, 1, sizeof tail, f);
    std::fclose(f);
    for (std::size_t i = 0; i + 1 < n; ++i)
      if (tail[i] == 0xFF && tail[i + 1] == 0xD9) return true;
    return false;
  }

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
  std::vector<std::filesystem::path> files_;  // an empty path: missing from the sequence
  std::size_t index_ = 0;
  cv::Mat image_;
  int width_ = 0, height_ = 0;
  std::uint64_t sequence_ = 0;
  std::uint64_t first_number_ = 0;  // of a numbered sequence's first file
  std::uint64_t announced_ = 0;  // the video's frame count (0: unknown)
  std::uint64_t bad_frames_ = 0, messages_ = 0;
  bool ended_early_ = false;
  std::string last_problem_;
};
static_assert(Source<VideoSource>);
static_assert(!std::is_polymorphic_v<VideoSource>);

}  // namespace otrack
