#pragma once
// Frames through OpenCV: a recording (a video file, a printf pattern of images, a folder of
// images) or a live camera (VideoSource::camera: a device index, a V4L2 device or a
// GStreamer pipeline), optionally recorded as it is read (record_to) so that the session
// can be replayed exactly.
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
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include <otrack/core/clock.hpp>
#include <otrack/core/concepts.hpp>

namespace otrack {

// What a live camera is asked for; 0: the driver's choice.
struct CameraRequest {
  int width = 0, height = 0;
  double fps = 0.0;
};

// What it gave: the size and rate it reports after opening, its OpenCV backend, and
// whether its frames carry the driver's timestamps (known after the first frames).
struct CameraGrant {
  int width = 0, height = 0;
  double fps = 0.0;
  std::string backend;
  bool driver_timestamps = false;
};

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
      read_recorded_times(input_.has_parent_path() ? input_.parent_path() : std::filesystem::path("."));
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

  // A live camera through cv::VideoCapture: `device` is an index ("0"), a V4L2 device
  // ("/dev/video0") or a GStreamer pipeline ending in appsink ("videotestsrc ! videoconvert !
  // appsink"). `request` is asked for, granted() says what was given. Timestamps are seconds
  // on otrack's one clock (core/clock.hpp, which every live component shares), taken from
  // the driver's own stamps where it gives them (shifted once onto that clock), else when a
  // frame arrives. Unlike a
  // recording, a camera that stops delivering has failed: next() throws, naming it (a
  // pipeline's run then ends as source_failed, with what was tracked kept). Throws
  // std::runtime_error naming the device when it cannot be opened.
  static VideoSource camera(const std::string& device, CameraRequest request = {}, int camera_id = 0) {
    VideoSource s;
    s.input_ = device;
    s.camera_id_ = camera_id;
    s.live_ = true;
    const bool index = !device.empty() && device.find_first_not_of("0123456789") == std::string::npos;
    const bool gstreamer = device.find('!') != std::string::npos;
    bool opened = false;
    if (index) opened = s.capture_.open(std::stoi(device), cv::CAP_ANY);
    else if (gstreamer) opened = s.capture_.open(device, cv::CAP_GSTREAMER);
    else opened = std::filesystem::exists(device) && s.capture_.open(device, cv::CAP_V4L2);
    if (!opened || !s.capture_.isOpened())
      throw std::runtime_error("otrack::VideoSource: cannot open camera '" + device + "' (" +
                               (index || !gstreamer ? (std::filesystem::exists(device) || index
                                                           ? "no such camera, or it is busy"
                                                           : "no such device")
                                                    : "GStreamer could not build or start the pipeline; it must end in appsink") +
                               ")");
    if (request.width > 0) s.capture_.set(cv::CAP_PROP_FRAME_WIDTH, request.width);
    if (request.height > 0) s.capture_.set(cv::CAP_PROP_FRAME_HEIGHT, request.height);
    if (request.fps > 0.0) s.capture_.set(cv::CAP_PROP_FPS, request.fps);
    s.grant_.width = static_cast<int>(s.capture_.get(cv::CAP_PROP_FRAME_WIDTH));
    s.grant_.height = static_cast<int>(s.capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
    s.grant_.fps = s.capture_.get(cv::CAP_PROP_FPS);
    s.grant_.backend = s.capture_.getBackendName();
    s.fps_ = s.grant_.fps > 0.0 ? s.grant_.fps : 30.0;
    return s;
  }

  // Writes every frame handed out into `dir` (frame_00000.png, ...: PNG, lossless) with its
  // timestamp (timestamps.csv), so that VideoSource{dir / "frame_%05d.png"} replays the
  // session exactly: the same pixels at the same times, a bad frame as a missing number.
  // Throws std::runtime_error when the folder cannot be written.
  VideoSource& record_to(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    record_dir_ = dir;
    record_times_.open(dir / "timestamps.csv", std::ios::trunc);
    if (!record_times_) throw std::runtime_error("otrack::VideoSource: cannot write a recording into '" + dir.string() + "'");
    record_times_ << "frame,timestamp\n";
    return *this;
  }

  // The image of the last frame handed out (empty for a bad one), valid until the next.
  [[nodiscard]] const cv::Mat& last_image() const { return image_; }
  [[nodiscard]] bool live() const { return live_; }
  [[nodiscard]] const CameraGrant& granted() const { return grant_; }

  // Frames of another size are bad frames (e.g. the camera file's image size). Without
  // this, the first good frame sets the size.
  VideoSource& expect_size(int width, int height) {
    width_ = width;
    height_ = height;
    return *this;
  }

  std::optional<BgrFrame> next() {
    auto frame = read_next();
    if (frame && record_times_.is_open()) record(*frame);
    return frame;
  }

  [[nodiscard]] double fps() const { return fps_; }
  // Frames handed out as bad, and what was wrong with the last one.
  [[nodiscard]] std::uint64_t bad_frames() const { return bad_frames_; }
  [[nodiscard]] const std::string& last_problem() const { return last_problem_; }
  // A video that stopped before the frame count in its header.
  [[nodiscard]] bool ended_early() const { return ended_early_; }

 private:
  std::optional<BgrFrame> read_next() {
    if (live_) {
      if (!capture_.read(image_))
        throw std::runtime_error("otrack::VideoSource: camera '" + input_.string() + "' stopped delivering frames after " +
                                 std::to_string(sequence_) + " (unplugged, or its stream ended)");
      if (const std::string problem = check_image(); !problem.empty()) {
        report(input_.string() + " frame " + std::to_string(sequence_), problem);
        return stamped(true);
      }
      return stamped(false);
    }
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
      if (index_ >= files_.size()) {
        // A recording whose last frames were bad: timestamps.csv has their rows, no file.
        if (recorded_end_ && expected_ <= *recorded_end_) {
          number_ = expected_;
          report(input_.string() + " number " + std::to_string(expected_++), "missing from the recorded sequence");
          return stamped(true);
        }
        return std::nullopt;
      }
      if (count_gaps_ && files_[index_].number > expected_) {  // a number missing: a bad frame in its place
        number_ = expected_;
        report(input_.string() + " number " + std::to_string(expected_++), "missing from the numbered sequence");
        return stamped(true);
      }
      const Numbered& file = files_[index_++];
      expected_ = file.number + 1;
      number_ = file.number;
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

  [[nodiscard]] bool video() const { return capture_.isOpened(); }

  BgrFrame stamped(bool bad) {
    if (bad) image_.release();
    BgrFrame frame{ImageView<Bgr8>::from(image_), {}};
    frame.stamp.timestamp = live_ ? live_time() : recorded_time();
    frame.stamp.sequence = sequence_++;
    frame.stamp.camera_id = camera_id_;
    frame.stamp.bad_frame = bad;
    return frame;
  }

  // A recording's time: the one timestamps.csv gives the frame's number, else its place / fps.
  double recorded_time() const {
    if (const auto it = recorded_times_.find(number_); it != recorded_times_.end()) return it->second;
    return static_cast<double>(sequence_) / fps_;
  }

  // A camera's time (see camera()): the driver's stamp while it gives increasing ones.
  double live_time() {
    const double now = clock_seconds();
    const double driver_s = 1e-3 * capture_.get(cv::CAP_PROP_POS_MSEC);
    if (sequence_ == 0 && driver_s >= 0.0) {
      driver_offset_ = now - driver_s;
      grant_.driver_timestamps = true;
    } else if (grant_.driver_timestamps && !(driver_s > last_driver_s_)) {
      grant_.driver_timestamps = false;  // not increasing: not a clock to keep
    }
    last_driver_s_ = driver_s;
    // Never backwards (a driver that stops stamping hands over to the arrival time).
    last_live_s_ = std::max(last_live_s_, grant_.driver_timestamps ? driver_s + driver_offset_ : now);
    return last_live_s_;
  }

  void record(const BgrFrame& frame) {
    if (!frame.stamp.bad_frame) {  // a bad frame stays a gap: replayed as a missing number
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05llu.png", static_cast<unsigned long long>(frame.stamp.sequence));
      if (!cv::imwrite((record_dir_ / name).string(), frame.image.mat(), {cv::IMWRITE_PNG_COMPRESSION, 1}))
        throw std::runtime_error("otrack::VideoSource: cannot write " + (record_dir_ / name).string());
    }
    char t[40];
    const auto r = std::to_chars(t, t + sizeof t, frame.stamp.timestamp);  // shortest exact text
    record_times_ << frame.stamp.sequence << ',' << std::string_view(t, static_cast<std::size_t>(r.ptr - t)) << '\n';
    if (!record_times_) throw std::runtime_error("otrack::VideoSource: cannot write " + (record_dir_ / "timestamps.csv").string());
  }

  // timestamps.csv beside a numbered pattern (a recording made by record_to): number -> time.
  void read_recorded_times(const std::filesystem::path& dir) {
    std::ifstream in(dir / "timestamps.csv");
    if (!in) return;
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line_no == 1 && line.rfind("frame", 0) == 0) continue;
      const auto comma = line.find(',');
      std::uint64_t n = 0;
      double t = 0.0;
      const char* end = line.data() + line.size();
      if (comma == std::string::npos ||
          std::from_chars(line.data(), line.data() + comma, n).ptr != line.data() + comma ||
          std::from_chars(line.data() + comma + 1, end, t).ptr != end)
        throw std::runtime_error("otrack::VideoSource: " + (dir / "timestamps.csv").string() + ":" +
                                 std::to_string(line_no) + ": expected frame,timestamp");
      recorded_times_[n] = t;
    }
    // The recording's first and last frames are its rows', whether their images exist or not
    // (a bad frame left none): those missing are bad frames in their places.
    if (!recorded_times_.empty() && !files_.empty()) {
      expected_ = std::min(expected_, recorded_times_.begin()->first);
      recorded_end_ = recorded_times_.rbegin()->first;
      count_gaps_ = true;
    }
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
  std::uint64_t number_ = 0;                         // a pattern's number of the frame being read
  std::map<std::uint64_t, double> recorded_times_;  // a replayed pattern's timestamps.csv
  std::optional<std::uint64_t> recorded_end_;        // its last row's number
  // A live camera:
  bool live_ = false;
  CameraGrant grant_;
  double driver_offset_ = 0.0, last_driver_s_ = -1.0, last_live_s_ = 0.0;
  // Recording what is read:
  std::filesystem::path record_dir_;
  std::ofstream record_times_;
};
static_assert(Source<VideoSource>);
static_assert(!std::is_polymorphic_v<VideoSource>);

}  // namespace otrack
