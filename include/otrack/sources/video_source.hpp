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
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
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
  // No input: no frames (a pipeline built only to list or check its parameters).
  VideoSource() = default;
  explicit VideoSource(std::filesystem::path input, double fps = 0.0, int camera_id = 0)
      : input_(std::move(input)), fps_(fps), camera_id_(camera_id) {
    namespace fs = std::filesystem;
    if (fs::is_directory(input_)) {
      std::vector<fs::path> found;
      for (const auto& e : fs::directory_iterator(input_)) {
        const auto ext = lower(e.path().extension().string());
        if (e.is_regular_file() && is_image_extension(ext)) found.push_back(e.path());
      }
      std::sort(found.begin(), found.end());
      for (std::size_t i = 0; i < found.size(); ++i) files_.push_back({i, std::move(found[i])});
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
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);  // exact for some containers, estimated in others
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
        // More than 1 % short: not the rounding of a container that only estimates its count.
        if (announced_ != 0 && static_cast<double>(sequence_) + 1.0 < 0.99 * static_cast<double>(announced_) &&
            !ended_early_) {
          ended_early_ = true;
          report(input_.string(), "the video ends after frame " + std::to_string(sequence_) + " of the " +
                                      std::to_string(announced_) + " it announces (cut short or damaged)",
                 false);
        }
        return std::nullopt;
      }
    } else {
      if (index_ >= files_.size()) return std::nullopt;
      if (count_gaps_ && files_[index_].number > expected_) {  // a number missing: a bad frame in its place
        report(input_.string() + " number " + std::to_string(expected_++), "missing from the numbered sequence");
        return stamped(true);
      }
      const Numbered& file = files_[index_++];
      expected_ = file.number + 1;
      if (const std::string problem = load(file.path); !problem.empty()) {
        report(file.path.string(), problem);
        return stamped(true);
      }
    }
    if (const std::string problem = check_image(); !problem.empty()) {
      report(video() ? input_.string() + " frame " + std::to_string(sequence_) : files_[index_ - 1].path.string(),
             problem);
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

  // Reads and decodes one image file into image_ (its bytes into a buffer kept from frame
  // to frame); what is wrong with it, or nothing.
  std::string load(const std::filesystem::path& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return std::string("cannot be opened: ") + std::strerror(errno);
    std::size_t size = 0;
    if (std::fseek(f, 0, SEEK_END) == 0) {
      const long end = std::ftell(f);
      size = end > 0 ? static_cast<std::size_t>(end) : 0;
    }
    std::rewind(f);
    bytes_.resize(size);
    const std::size_t got = size == 0 ? 0 : std::fread(bytes_.data(), 1, size, f);
    std::fclose(f);
    if (size == 0) return "empty file";
    if (got != size) return "cannot be read in full";
    if (is_jpeg(path) && !has_jpeg_end(bytes_)) return "truncated (no JPEG end-of-image marker)";
    image_.release();  // imdecode leaves its target as it was when it cannot decode
    cv::imdecode(bytes_, cv::IMREAD_COLOR, &image_);
    if (image_.empty()) return "cannot be decoded (truncated or corrupt)";
    return {};
  }

  // What is wrong with a decoded frame (empty: nothing).
  std::string check_image() {
    if (image_.empty()) return "cannot be decoded";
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

  void report(const std::string& where, const std::string& problem, bool bad_frame = true) {
    last_problem_ = where + ": " + problem;
    if (bad_frame) ++bad_frames_;
    if (++messages_ <= kMaxMessages)
      std::fprintf(stderr, "otrack::VideoSource: %s%s\n", last_problem_.c_str(), bad_frame ? "; a bad frame, skipped" : "");
    else if (messages_ == kMaxMessages + 1)
      std::fprintf(stderr, "otrack::VideoSource: more problems: counted (bad_frames()), not printed\n");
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
    for (auto& [n, path] : numbered) files_.push_back({n, std::move(path)});
    expected_ = files_.front().number;
    // Numbers that are mostly gaps (timestamps as names) are an order, not frame numbers:
    // the gaps are then not counted as missing frames.
    const std::uint64_t missing = files_.back().number - files_.front().number + 1 - files_.size();
    count_gaps_ = missing <= files_.size();
    if (!count_gaps_)
      std::fprintf(stderr, "otrack::VideoSource: '%s': %llu numbers missing between %zu files: read in number order, "
                   "gaps not counted as missing frames\n", input_.string().c_str(),
                   static_cast<unsigned long long>(missing), files_.size());
  }

  static bool is_jpeg(const std::filesystem::path& path) {
    const auto ext = lower(path.extension().string());
    return ext == ".jpg" || ext == ".jpeg";
  }
  // libjpeg decodes a truncated JPEG into an image grey below the cut, with only a warning.
  // Its end-of-image marker (FF D9) cannot occur in the coded data (an FF there is followed
  // by 00 or a restart marker), so a file without one was cut short. Searched from the end:
  // a camera may pad its frames after the marker.
  static bool has_jpeg_end(const std::vector<unsigned char>& bytes) {
    for (std::size_t i = bytes.size(); i >= 2; --i)
      if (bytes[i - 2] == 0xFF && bytes[i - 1] == 0xD9) return true;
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
  double fps_ = 30.0;
  int camera_id_ = 0;
  cv::VideoCapture capture_;
  struct Numbered {
    std::uint64_t number;  // in a numbered pattern; a folder's files: 0, 1, 2 ...
    std::filesystem::path path;
  };
  std::vector<Numbered> files_;  // in number order
  std::size_t index_ = 0;        // the next file
  std::uint64_t expected_ = 0;   // the number the next frame has
  bool count_gaps_ = false;      // a number missing from a pattern is a bad frame
  std::vector<unsigned char> bytes_;
  cv::Mat image_;
  int width_ = 0, height_ = 0;
  std::uint64_t sequence_ = 0;
  std::uint64_t announced_ = 0;  // the video's frame count (0: unknown)
  std::uint64_t bad_frames_ = 0, messages_ = 0;
  bool ended_early_ = false;
  std::string last_problem_;
};
static_assert(Source<VideoSource>);
static_assert(!std::is_polymorphic_v<VideoSource>);

}  // namespace otrack
