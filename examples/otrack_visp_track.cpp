// otrack-visp-track: ViSP's model-based trackers on a recording, written as a TUM trajectory,
// so that otrack-evaluate scores ViSP exactly as it scores otrack's own markerless tracker.
//
//   otrack-visp-track --camera camera.yaml --model tool.cao --input frames/frame_%05d.png
//                     --init-pose "tx ty tz qx qy qz qw" | --init-pose-file groundtruth.tum
//                     --tracker edge|edge-klt --tum visp.tum [--fps 30] [--max-frames N]
//                     [--times times.csv] [--max-projection-error 25] [--range 100 2000]
//   otrack-evaluate --estimate visp.tum --truth groundtruth.tum
//
// The peer: ViSP 3.5's vpMbEdgeTracker (moving edges along the model's projected contours)
// or vpMbEdgeKltTracker (the same, plus KLT points on the model's faces), initialised once,
// from the given pose on the first frame, and never again from outside. Millimetres
// throughout: the .cao model, the poses, the clipping distances (see setup_tracker).
//
// Which frames are written. ViSP's trackers have no "lost" state of their own: track()
// either throws (too few features) or returns a pose, good or not. A frame is lost here,
// with no TUM line, when
//   - track() throws: the next frame re-seeds ViSP from its own last pose (the one before the
//     failure) with initFromPose, then tracks (never from the truth: the comparison is after
//     one initialisation); or
//   - ViSP's own quality measure, getProjectionError() (the mean angle, 0 to 90 degrees,
//     between the image gradient and the projected model's contour normals at its sample
//     points: a few degrees on the contours it tracks, towards 45 on unrelated texture), exceeds --max-projection-error (default 25,
//     the threshold of ViSP's own tutorials for re-initialising), or the pose is out of the
//     working range (--range, the depth of the tool's origin, 100 to 2000 mm by default as in
//     otrack-track: otrack's trackers call such a pose implausible): ViSP keeps its pose and
//     goes on from it on the next frame (a diverged edge-KLT tracker was seen to settle 3 mm
//     in front of the camera with a projection error of 22 to 29 degrees);
//   - the frame cannot be read, or is not the camera's size.
// The first frame is tracked too (initFromPose, then track on the same image), so every
// line written is ViSP's estimate, none is the given initial pose.
//
// Timing: the steady clock around track() alone (not the image conversion, nor a re-seed,
// which is timed apart); printed at the end with the frame counts, and per frame with --times.
//
// Build note: ViSP 3.5's headers do not compile as C++20 (its template-id constructors,
// vpArray2D<Type>(), are ill-formed since C++20, and g++ 12 refuses them even with
// -fpermissive), and otrack's headers need C++20. So this one program is C++17 and includes
// none of otrack's headers: it reads the camera file with cv::FileStorage, the recording with
// OpenCV, and writes TUM as otrack::TumWriter does (the same header, the same precision), with
// otrack's conventions mirrored here: docs/formats.md.
//
// Exit codes: 0 done, 1 stopped early (a signal: the trajectory is complete up to there), 2 bad
// input or a failed write.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#pragma GCC diagnostic ignored "-Wnull-dereference"  // CLI11 under GCC 12 (see otrack_track.cpp)
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpImageConvert.h>
#include <visp3/core/vpMath.h>
#include <visp3/core/vpPolygon3D.h>
#include <visp3/klt/vpKltOpencv.h>
#include <visp3/mbt/vpMbEdgeKltTracker.h>
#include <visp3/mbt/vpMbEdgeTracker.h>
#include <visp3/me/vpMe.h>

#include "common/stop_on_signal.hpp"

namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------
// The camera: otrack's camera file (docs/formats.md), read with cv::FileStorage as otrack
// reads it. ViSP's perspective model without distortion (u = px x + u0) is OpenCV's pinhole
// (the same pixel centres); with distortion the two models differ (ViSP's is a one-
// coefficient radial model of its own), so a camera with distortion is refused.

struct Pinhole {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

cv::FileNode first_key(const cv::FileStorage& fs, std::initializer_list<const char*> names, std::string& found) {
  for (const char* n : names) {
    cv::FileNode node = fs[n];
    if (!node.empty()) {
      found = n;
      return node;
    }
  }
  found.clear();
  return {};
}

Pinhole read_camera(const std::string& path) {
  const auto fail = [&](const std::string& what) { throw std::runtime_error(path + ": " + what); };
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) fail("cannot open as an OpenCV FileStorage file");
  } catch (const cv::Exception& e) {
    fail(std::string("cannot parse: ") + e.what());
  }
  Pinhole cam;
  try {
    const cv::FileNode w = fs["image_width"], h = fs["image_height"];
    if (w.empty() || h.empty() || !w.isInt() || !h.isInt()) fail("image_width and image_height (whole numbers) are required");
    cam.width = static_cast<int>(w);
    cam.height = static_cast<int>(h);
    if (cam.width <= 0 || cam.height <= 0) fail("image_width and image_height must be positive");
    std::string key;
    cv::Mat K, D;
    first_key(fs, {"camera_matrix", "cameraMatrix"}, key) >> K;
    if (key.empty()) fail("key 'camera_matrix' is required");
    if (K.rows != 3 || K.cols != 3) fail("key '" + key + "': expected a 3x3 matrix");
    K.convertTo(K, CV_64F);
    first_key(fs, {"distortion_coefficients", "distCoeffs", "dist_coeffs"}, key) >> D;
    if (key.empty()) fail("key 'distortion_coefficients' is required");
    D.convertTo(D, CV_64F);
    for (int i = 0; i < static_cast<int>(D.total()); ++i)
      if (D.at<double>(i) != 0.0)
        fail("key '" + key + "': the camera has lens distortion; otrack-visp-track takes distortion-free cameras only "
             "(ViSP's distortion model is not OpenCV's: undistort the images and write a camera without distortion)");
    cam.fx = K.at<double>(0, 0);
    cam.fy = K.at<double>(1, 1);
    cam.cx = K.at<double>(0, 2);
    cam.cy = K.at<double>(1, 2);
    for (int i = 0; i < 9; ++i)
      if (!std::isfinite(K.at<double>(i / 3, i % 3))) fail("key 'camera_matrix': not a finite number");
    if (!(cam.fx > 0.0 && cam.fy > 0.0)) fail("key 'camera_matrix': fx and fy must be positive");
    if (K.at<double>(0, 1) != 0.0) fail("key 'camera_matrix': a skewed camera (K[0][1] != 0); ViSP's model has no skew");
    if (K.at<double>(1, 0) != 0.0 || K.at<double>(2, 0) != 0.0 || K.at<double>(2, 1) != 0.0 || K.at<double>(2, 2) != 1.0)
      fail("key 'camera_matrix': expected [fx 0 cx; 0 fy cy; 0 0 1]");
  } catch (const cv::Exception& e) {
    fail(std::string("cannot read: ") + e.what());
  }
  return cam;
}

// ---------------------------------------------------------------------------------------
// Poses. A TUM line: tx ty tz (mm) qx qy qz qw, T_camera_tool (= ViSP's cMo, the .cao's
// frame being the tool's).

Eigen::Isometry3d pose_from_numbers(const double* v, const std::string& where) {
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // text: scalar last; Eigen: w first
  const double norm = q.norm();
  if (!(norm > 1e-6)) throw std::runtime_error(where + ": the quaternion (qx qy qz qw) is zero");
  q.coeffs() /= norm;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

// Whitespace-separated finite numbers, exactly `count` of them.
std::optional<std::vector<double>> numbers(const std::string& text, std::size_t count) {
  std::istringstream in(text);
  std::vector<double> v;
  std::string field;
  while (in >> field) {
    if (!field.empty() && field.front() == '+') field.erase(0, 1);
    double x = 0.0;
    const auto r = std::from_chars(field.data(), field.data() + field.size(), x);
    if (r.ec != std::errc() || r.ptr != field.data() + field.size() || !std::isfinite(x)) return std::nullopt;
    v.push_back(x);
  }
  if (v.size() != count) return std::nullopt;
  return v;
}

// The first pose line of a TUM file ('#' comments and blank lines skipped).
Eigen::Isometry3d first_tum_pose(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open for reading");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    const auto v = numbers(line, 8);
    if (!v) throw std::runtime_error(path + ":" + std::to_string(number) +
                                     ": expected 8 numbers 'timestamp tx ty tz qx qy qz qw'");
    return pose_from_numbers(v->data() + 1, path + ":" + std::to_string(number));
  }
  throw std::runtime_error(path + ": no pose line");
}

vpHomogeneousMatrix to_visp(const Eigen::Isometry3d& T) {
  vpHomogeneousMatrix M;
  for (unsigned r = 0; r < 3; ++r)
    for (unsigned c = 0; c < 4; ++c) M[r][c] = T.matrix()(r, c);
  return M;
}

Eigen::Isometry3d from_visp(const vpHomogeneousMatrix& M) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (unsigned r = 0; r < 3; ++r)
    for (unsigned c = 0; c < 4; ++c) m(r, c) = M[r][c];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = m.topLeftCorner<3, 3>();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

// TUM as otrack::TumWriter writes it (io/tum_writer.hpp): the header, then per tracked frame
// "t tx ty tz qx qy qz qw" with 6 decimals (9 for q), q a unit quaternion with w >= 0.
class TumFile {
 public:
  explicit TumFile(const std::string& path) : path_(path), f_(std::fopen(path.c_str(), "w")) {
    if (!f_) throw std::runtime_error(path + ": cannot open for writing");
    check(std::fputs("# timestamp tx ty tz qx qy qz qw\n", f_.get()));
  }
  void write(double timestamp, const Eigen::Isometry3d& T) {
    Eigen::Quaterniond q(Eigen::Matrix3d(T.linear()));
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d t = T.translation();
    check(std::fprintf(f_.get(), "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", timestamp, t.x(), t.y(), t.z(), q.x(),
                       q.y(), q.z(), q.w()));
  }
  void close() {
    if (!f_) return;
    const bool ok = std::fflush(f_.get()) == 0 && !std::ferror(f_.get());
    f_.reset();
    if (!ok) throw std::runtime_error(path_ + ": write error");
  }

 private:
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  void check(int r) const {
    if (r < 0) throw std::runtime_error(path_ + ": write error");
  }
  std::string path_;
  std::unique_ptr<std::FILE, Closer> f_;
};

// ---------------------------------------------------------------------------------------
// The recording, read as otrack::VideoSource reads it (docs/formats.md, "Recorded input"):
// a numbered pattern is the files that match it, in number order from the first; a number
// missing between them is a bad frame in its place; frame i (counted from 0) is at i / fps,
// unless a timestamps.csv beside the pattern (a session recorded by otrack-track --record)
// gives the number's time. A video: cv::VideoCapture, at its own rate unless --fps.

class Recording {
 public:
  Recording(const std::string& input, double fps) : input_(input) {
    const fs::path p(input);
    if (p.filename().string().find('%') != std::string::npos) {
      scan_pattern(p);
      fps_ = fps > 0.0 ? fps : 30.0;
      read_times(p.has_parent_path() ? p.parent_path() : fs::path("."));
      return;
    }
    std::error_code ec;
    if (!fs::exists(p, ec)) throw std::runtime_error(input + ": does not exist");
    if (!capture_.open(input, cv::CAP_ANY) || !capture_.isOpened())
      throw std::runtime_error(input + ": OpenCV cannot open it as a video");
    const double native = capture_.get(cv::CAP_PROP_FPS);
    fps_ = fps > 0.0 ? fps : (native > 0.0 ? native : 30.0);
  }

  // The next frame: false at the end; `bgr` empty for a frame that could not be read.
  bool next(cv::Mat& bgr, double& timestamp, std::string& problem) {
    problem.clear();
    bgr.release();
    if (capture_.isOpened()) {
      if (!capture_.read(bgr)) return false;
    } else {
      if (number_ > last_) return false;
      const auto it = files_.find(number_);
      if (it == files_.end()) {
        problem = "number " + std::to_string(number_) + " missing from the numbered sequence";
      } else {
        try {
          bgr = cv::imread(it->second.string(), cv::IMREAD_COLOR);
        } catch (const cv::Exception&) {
          bgr.release();
        }
        if (bgr.empty()) problem = it->second.string() + ": cannot be read as an image";
      }
    }
    const auto t = times_.find(number_);
    timestamp = t != times_.end() ? t->second : static_cast<double>(sequence_) / fps_;
    ++sequence_;
    ++number_;
    return true;
  }

  [[nodiscard]] double fps() const { return fps_; }

 private:
  void scan_pattern(const fs::path& p) {
    const std::string name = p.filename().string();
    const auto percent = name.find('%');
    const auto d = name.find('d', percent);
    if (d == std::string::npos || name.find_first_not_of("0123456789", percent + 1) != d ||
        name.find('%', d) != std::string::npos)
      throw std::runtime_error(input_ + ": expected one number field like %05d or %d in the file name");
    const std::string prefix = name.substr(0, percent), suffix = name.substr(d + 1);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw std::runtime_error(input_ + ": no folder '" + dir.string() + "'");
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string f = e.path().filename().string();
      if (f.size() <= prefix.size() + suffix.size() || f.compare(0, prefix.size(), prefix) != 0 ||
          f.compare(f.size() - suffix.size(), suffix.size(), suffix) != 0)
        continue;
      const char* first = f.data() + prefix.size();
      const char* last = f.data() + f.size() - suffix.size();
      std::uint64_t n = 0;
      const auto r = std::from_chars(first, last, n);
      if (r.ec == std::errc() && r.ptr == last) files_.emplace(n, e.path());
    }
    if (files_.empty()) throw std::runtime_error(input_ + ": no file matches the pattern");
    number_ = files_.begin()->first;
    last_ = files_.rbegin()->first;
  }

  void read_times(const fs::path& dir) {
    std::ifstream in(dir / "timestamps.csv");
    if (!in) return;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (number == 1 && line.rfind("frame", 0) == 0) continue;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      std::replace(line.begin(), line.end(), ',', ' ');
      const auto v = numbers(line, 2);
      if (!v || (*v)[0] < 0.0)
        throw std::runtime_error((dir / "timestamps.csv").string() + ":" + std::to_string(number) +
                                 ": expected frame,timestamp");
      times_[static_cast<std::uint64_t>((*v)[0])] = (*v)[1];
    }
    // The recording's frames are its rows', whether their images exist or not.
    if (!times_.empty()) {
      number_ = std::min(number_, times_.begin()->first);
      last_ = std::max(last_, times_.rbegin()->first);
    }
  }

  std::string input_;
  double fps_ = 30.0;
  cv::VideoCapture capture_;
  std::map<std::uint64_t, fs::path> files_;
  std::map<std::uint64_t, double> times_;
  std::uint64_t number_ = 0, last_ = 0, sequence_ = 0;
};

// ---------------------------------------------------------------------------------------
// ViSP's tracker and its settings.

struct Settings {
  std::string tracker = "edge";
  // Moving edges (vpMe), for 1280x720 synthetic images.
  unsigned me_range = 10;         // +/- pixels searched along each sample's normal
  double me_threshold = 10000.0;  // likelihood threshold, see below
  double me_sample_step = 4.0;    // pixels between samples along a contour
  // Visibility: a face appears below angle_appear between its normal and the line of sight,
  // disappears above angle_disappear (ViSP's tutorials' 70 / 80 degrees).
  double angle_appear_deg = 70.0, angle_disappear_deg = 80.0;
  double near_mm = 1.0, far_mm = 10000.0;
  double max_projection_error_deg = 25.0;
  double range_min_mm = 100.0, range_max_mm = 2000.0;  // a pose's depth (tz) outside: lost
};

void setup_tracker(vpMbEdgeTracker& tracker, vpMbKltTracker* klt_part, const Pinhole& camera, const Settings& s,
                   const std::string& model) {
  tracker.setCameraParameters(vpCameraParameters(camera.fx, camera.fy, camera.cx, camera.cy));

  // Moving edges. vpMe's likelihood is |conv(previous) + conv(current)| with the 5x5 oriented
  // masks of weights +-100 (ten pixels each side of the edge): a step of C grey levels
  // scores about 2 x 100 x 10 x C = 2000 C, so 10000 keeps edges of 5 grey levels and more.
  // mu1 / mu2 0.5: a match's contrast within 50 % of the one tracked so far.
  vpMe me;
  me.setMaskSize(5);
  me.setMaskNumber(180);
  me.setRange(s.me_range);
  me.setThreshold(s.me_threshold);
  me.setMu1(0.5);
  me.setMu2(0.5);
  me.setSampleStep(s.me_sample_step);
  tracker.setMovingEdge(me);

  if (klt_part != nullptr) {
    // KLT (vpKltOpencv over cv::goodFeaturesToTrack and cv::calcOpticalFlowPyrLK): pixels
    // and ratios only. ViSP weighs the two kinds 0.35 (edges) / 0.65 (KLT), on residuals in
    // normalised image coordinates, with Tukey thresholds of 2 pixels (divided by px, the
    // focal length in pixels): no length unit in either.
    vpKltOpencv klt;
    klt.setMaxFeatures(300);
    klt.setWindowSize(5);
    klt.setQuality(0.01);
    klt.setMinDistance(5);
    klt.setHarrisFreeParameter(0.01);
    klt.setBlockSize(3);
    klt.setPyramidLevels(3);
    klt_part->setKltOpencv(klt);
    klt_part->setKltMaskBorder(5);  // features at least 5 px inside a face's projected border
  }

  tracker.setAngleAppear(vpMath::rad(s.angle_appear_deg));
  tracker.setAngleDisappear(vpMath::rad(s.angle_disappear_deg));

  // Units. ViSP computes in whatever unit the model and the poses share (millimetres here:
  // its residuals are in normalised image coordinates and its thresholds in pixels), but its
  // clipping distances default to metres (near 0.001, far 100 = 0.1 m here, which would clip
  // away a tool beyond 10 cm). Near and far are set here in mm (far first: ViSP checks near
  // < far), and clipping to the field of view, so that a contour partly out of the image is
  // sampled only where it is in it.
  tracker.setFarClippingDistance(s.far_mm);
  tracker.setNearClippingDistance(s.near_mm);
  tracker.setClipping(tracker.getClipping() | vpPolygon3D::FOV_CLIPPING);

  // loadModel prints the model's counts on stdout: kept off ours.
  std::streambuf* out = std::cout.rdbuf(nullptr);
  try {
    tracker.loadModel(model, false);
  } catch (...) {
    std::cout.rdbuf(out);
    throw;
  }
  std::cout.rdbuf(out);
  if (tracker.getNbPolygon() == 0) throw std::runtime_error(model + ": no face, line or cylinder in the model");

  tracker.setProjectionErrorComputation(true);
}

// The faces ViSP sees at its current pose (a model whose faces are wound inwards shows none).
unsigned visible_faces(vpMbTracker& tracker) {
  unsigned n = 0;
  for (const vpMbtPolygon* p : tracker.getFaces().getPolygon())
    if (p != nullptr && p->isVisible()) ++n;
  return n;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double rank = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(rank));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (rank - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

int run(const Pinhole& camera, const std::string& model, const std::string& input, double fps,
        const Eigen::Isometry3d& init_pose, const Settings& s, const std::string& tum_path,
        const std::string& times_path, std::uint64_t max_frames) {
  const bool hybrid = s.tracker == "edge-klt";
  std::unique_ptr<vpMbEdgeTracker> tracker;
  vpMbKltTracker* klt_part = nullptr;
  if (hybrid) {
    auto t = std::make_unique<vpMbEdgeKltTracker>();
    klt_part = t.get();
    tracker = std::move(t);
  } else {
    tracker = std::make_unique<vpMbEdgeTracker>();
  }
  setup_tracker(*tracker, klt_part, camera, s, model);

  Recording recording(input, fps);
  TumFile tum(tum_path);
  std::ofstream times;
  if (!times_path.empty()) {
    times.open(times_path, std::ios::trunc);
    if (!times) throw std::runtime_error(times_path + ": cannot open for writing");
    times << "frame,ms\n";
  }
  std::printf("otrack-visp-track: %s (%s) on %s, model %s (%u faces), %dx%d camera\n", s.tracker.c_str(),
              hybrid ? "vpMbEdgeKltTracker" : "vpMbEdgeTracker", input.c_str(), model.c_str(),
              tracker->getNbPolygon(), camera.width, camera.height);

  using clock = std::chrono::steady_clock;
  const auto ms_since = [](clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(clock::now() - t0).count();
  };
  std::vector<double> track_ms, written_error_deg;
  std::uint64_t frames = 0, written = 0, bad = 0, thrown = 0, over_error = 0, out_of_range = 0, reseeds = 0, messages = 0;
  double reseed_ms = 0.0;
  bool initialised = false, reseed = false;
  vpHomogeneousMatrix cMo = to_visp(init_pose), last_cMo = cMo;
  cv::Mat bgr;
  vpImage<unsigned char> I;
  double timestamp = 0.0;
  std::string problem;
  const auto say = [&](const std::string& text) {
    std::fflush(stdout);
    if (messages++ < 10) std::fprintf(stderr, "otrack-visp-track: frame %llu: %s\n", static_cast<unsigned long long>(frames), text.c_str());
  };

  while ((max_frames == 0 || frames < max_frames) && !otrack_examples::stop_signal.load()) {
    if (!recording.next(bgr, timestamp, problem)) break;
    if (bgr.empty() || bgr.cols != camera.width || bgr.rows != camera.height) {
      say(bgr.empty() ? problem
                      : "a " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) + " frame, the camera's is " +
                            std::to_string(camera.width) + "x" + std::to_string(camera.height));
      ++bad;
      ++frames;
      continue;
    }
    vpImageConvert::convert(bgr, I);  // BGR -> grey

    if (!initialised || reseed) {
      // Once from the given pose; afterwards only from ViSP's own last pose, after a throw.
      const auto t0 = clock::now();
      try {
        tracker->initFromPose(I, initialised ? last_cMo : cMo);
        if (!initialised) {
          const unsigned faces = visible_faces(*tracker);
          std::printf("initial pose: %u of the model's %u faces visible\n", faces, tracker->getNbPolygon());
          if (faces == 0)
            std::fprintf(stderr, "otrack-visp-track: no face of the model is visible at the initial pose (are its "
                                 "faces' points in counter-clockwise order seen from outside, and the pose "
                                 "T_camera_tool in mm?)\n");
        } else {
          ++reseeds;
          reseed_ms += ms_since(t0);
        }
        initialised = true;
        reseed = false;
      } catch (const vpException& e) {
        say(std::string("ViSP could not be initialised: ") + e.what());
        if (!initialised) throw std::runtime_error(std::string("ViSP's initFromPose failed: ") + e.what());
        ++thrown;
        ++frames;
        continue;
      }
    }

    bool ok = true;
    const auto t0 = clock::now();
    try {
      tracker->track(I);
    } catch (const vpException& e) {
      ok = false;
      say(std::string("ViSP's track() failed: ") + e.getStringMessage());
    }
    const double ms = ms_since(t0);
    track_ms.push_back(ms);
    if (times) times << frames << ',' << ms << '\n';

    if (ok) {
      tracker->getPose(cMo);
      last_cMo = cMo;
      const double error = tracker->getProjectionError();
      const Eigen::Isometry3d T = from_visp(cMo);
      const double depth = T.translation().z();
      if (!(std::isfinite(error) && error <= s.max_projection_error_deg)) {
        ++over_error;
      } else if (!(depth >= s.range_min_mm && depth <= s.range_max_mm)) {
        ++out_of_range;
      } else {
        tum.write(timestamp, T);
        written_error_deg.push_back(error);
        ++written;
      }
    } else {
      ++thrown;
      reseed = true;  // the next frame starts again from last_cMo (ViSP's pose before this one)
    }
    ++frames;
  }
  tum.close();
  if (times) {
    times.close();
    if (!times) throw std::runtime_error(times_path + ": write error");
  }

  std::printf("frames %llu, written %llu (lost: %llu over --max-projection-error %g deg, %llu out of --range %g %g mm, "
              "%llu track() failures, %llu unreadable or not the camera's size)\n",
              static_cast<unsigned long long>(frames), static_cast<unsigned long long>(written),
              static_cast<unsigned long long>(over_error), s.max_projection_error_deg,
              static_cast<unsigned long long>(out_of_range), s.range_min_mm, s.range_max_mm,
              static_cast<unsigned long long>(thrown), static_cast<unsigned long long>(bad));
  std::printf("track(): median %.3f ms, p95 %.3f ms per frame over %zu frames\n", percentile(track_ms, 0.5),
              percentile(track_ms, 0.95), track_ms.size());
  if (!written_error_deg.empty())
    std::printf("projection error of the frames written: median %.2f deg, max %.2f deg\n",
                percentile(written_error_deg, 0.5), percentile(written_error_deg, 1.0));
  if (reseeds > 0)
    std::printf("re-seeded from ViSP's own last pose %llu times (%.3f ms in all)\n",
                static_cast<unsigned long long>(reseeds), reseed_ms);
  std::printf("trajectory: %s\n", tum_path.c_str());
  return otrack_examples::stop_signal.load() ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"otrack-visp-track: ViSP's model-based tracker (the peer of otrack's edge tracker) on a recording, "
               "written as TUM for otrack-evaluate"};
  std::string camera_path, model, input, init_text, init_file, tum, times;
  double fps = 0.0;
  std::uint64_t max_frames = 0;
  Settings s;
  app.add_option("--camera", camera_path, "camera file (OpenCV YAML, docs/formats.md); without lens distortion")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--model", model, "the tool's model, ViSP's .cao (V1), in mm in the tool's frame")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--input", input, "image pattern (frames/frame_%05d.png) or video file")->required();
  auto* pose_opt = app.add_option("--init-pose", init_text,
                                  "T_camera_tool on the first frame: \"tx ty tz qx qy qz qw\" (mm, quaternion scalar "
                                  "last, as in TUM)");
  auto* file_opt = app.add_option("--init-pose-file", init_file, "take the initial pose from a TUM file's first line")
                       ->check(CLI::ExistingFile);
  pose_opt->excludes(file_opt);
  app.add_option("--tracker", s.tracker, "edge: vpMbEdgeTracker; edge-klt: vpMbEdgeKltTracker (edges and KLT points)")
      ->check(CLI::IsMember({"edge", "edge-klt"}))
      ->capture_default_str();
  app.add_option("--tum", tum, "write the trajectory here (TUM: timestamp tx ty tz qx qy qz qw)")->required();
  app.add_option("--fps", fps, "frame rate of an image sequence: frame i is at i / fps (default: the video's, or 30)");
  app.add_option("--max-frames", max_frames, "stop after this many frames (0: all)");
  app.add_option("--times", times, "write track()'s time per frame as CSV (frame,ms)");
  app.add_option("--max-projection-error", s.max_projection_error_deg,
                 "a frame whose ViSP projection error (0-90 deg) exceeds this is lost (no TUM line)")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  std::vector<double> range_mm;
  app.add_option("--range", range_mm,
                 "working range, mm from the camera: MIN MAX; a pose whose depth is outside is lost (default 100 2000, "
                 "as otrack-track's)")
      ->expected(2);
  app.add_option("--me-range", s.me_range, "moving edges: pixels searched each side of a contour")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--me-threshold", s.me_threshold, "moving edges: likelihood threshold (about 2000 per grey level of contrast)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--me-sample-step", s.me_sample_step, "moving edges: pixels between samples along a contour")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "otrack-visp-track: %s\n(run with --help for the options)\n", e.what());
    return 2;
  }

  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  try {
    if (init_text.empty() == init_file.empty()) {
      std::fprintf(stderr, "otrack-visp-track: give the initial pose, --init-pose or --init-pose-file (one of them)\n");
      return 2;
    }
    if (!range_mm.empty()) {
      s.range_min_mm = range_mm[0];
      s.range_max_mm = range_mm[1];
      if (!(s.range_min_mm > 0.0 && s.range_min_mm < s.range_max_mm)) {
        std::fprintf(stderr, "otrack-visp-track: --range %g %g: expected 0 < MIN < MAX (millimetres)\n", s.range_min_mm,
                     s.range_max_mm);
        return 2;
      }
    }
    if (fps < 0.0 || !std::isfinite(fps)) {
      std::fprintf(stderr, "otrack-visp-track: --fps %g: expected a positive rate\n", fps);
      return 2;
    }
    Eigen::Isometry3d init = Eigen::Isometry3d::Identity();
    if (!init_text.empty()) {
      const auto v = numbers(init_text, 7);
      if (!v) {
        std::fprintf(stderr, "otrack-visp-track: --init-pose needs 7 numbers \"tx ty tz qx qy qz qw\", got \"%s\"\n",
                     init_text.c_str());
        return 2;
      }
      init = pose_from_numbers(v->data(), "--init-pose");
    } else {
      init = first_tum_pose(init_file);
    }
    if (!(init.translation().z() > 0.0)) {
      std::fprintf(stderr, "otrack-visp-track: the initial pose puts the tool's origin behind the camera (tz %g mm)\n",
                   init.translation().z());
      return 2;
    }
    const Pinhole camera = read_camera(camera_path);
    otrack_examples::install_stop_on_signal();
    return run(camera, model, input, fps, init, s, tum, times, max_frames);
  } catch (const vpException& e) {
    std::fprintf(stderr, "otrack-visp-track: ViSP: %s\n", e.getStringMessage().c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-visp-track: %s\n", e.what());
    return 2;
  }
}
