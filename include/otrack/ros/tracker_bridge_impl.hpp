#pragma once
// The C++20 side of the ROS 1 seam (ros/tracker_bridge.hpp): RosTracker and
// RecordingReader on otrack's own methods. Include it in exactly one C++20 translation unit
// of a program (it defines the seam's functions, not inline), linked with otrack::compiled
// (or otrack::otrack) and OpenCV.

#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <otrack/aruco.hpp>
#include <otrack/core/pipeline_menu.hpp>
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/ros_camera_info.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/methods/planar_method.hpp>
#include <otrack/methods/rig_sphere_method.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/ros/ros_values.hpp>
#include <otrack/ros/tracker_bridge.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/sources/video_source.hpp>
#ifdef OTRACK_HAS_APRILTAG
#include <otrack/apriltag.hpp>
#endif

namespace otrack::ros1 {

namespace detail {

// What every tool's pipeline is made from. Frames are pushed (Pipeline::process), so the
// source is an empty one.
struct BridgeSetup {
  const CameraModel& camera;
  const Tool& tool;
  double range_min_mm, range_max_mm;

  template <class Options>
  [[nodiscard]] Options options() const {
    Options o;
    if (range_max_mm > 0.0) o.range = {range_min_mm, range_max_mm};
    return o;
  }
  static MemorySource<Bgr8> source() { return MemorySource<Bgr8>{{}}; }
};

inline auto bridge_menu() {
  auto spheres = [](const BridgeSetup& s) {
    return sphere_tracker(BridgeSetup::source(), s.camera, s.tool, s.options<SphereMethodOptions>());
  };
  auto spheres_whole_frame = [](const BridgeSetup& s) {
    auto o = s.options<SphereMethodOptions>();
    o.windows.enabled = false;
    return sphere_tracker(BridgeSetup::source(), s.camera, s.tool, o);
  };
  auto aruco = [](const BridgeSetup& s) {
    return aruco_tracker(BridgeSetup::source(), s.camera, s.tool, s.options<ArucoMethodOptions>());
  };
#ifdef OTRACK_HAS_APRILTAG
  auto apriltag = [](const BridgeSetup& s) {
    return apriltag_tracker(BridgeSetup::source(), s.camera, s.tool, s.options<AprilTagMethodOptions>());
  };
  return pipeline_menu(named("spheres", spheres), named("spheres-whole-frame", spheres_whole_frame),
                       named("aruco", aruco), named("apriltag", apriltag));
#else
  return pipeline_menu(named("spheres", spheres), named("spheres-whole-frame", spheres_whole_frame),
                       named("aruco", aruco));
#endif
}
using BridgeMenu = decltype(bridge_menu());
using BridgePipeline = decltype(std::declval<const BridgeMenu&>().make(
    std::string_view{}, std::declval<const BridgeSetup&>()));

inline std::string default_method(const Tool& tool) {
  if (tool.kind == MarkerKind::spheres) return "spheres";
  return planar_detector_for(tool) == PlanarDetector::apriltag ? "apriltag" : "aruco";
}

// An otrack camera file (OpenCV's YAML, "%YAML:1.0" first), or a ROS camera_info file.
inline CameraModel load_any_camera(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  if (in && first.rfind("%YAML:1.0", 0) != 0) return load_ros_camera_info(path);
  return load_camera(path);  // (also the one to say what is wrong with a file that cannot be read)
}

}  // namespace detail

struct RosTracker::Impl {
  TrackerConfig config;
  std::vector<Tool> tools;
  std::vector<std::string> methods;
  detail::BridgeMenu menu = detail::bridge_menu();
  std::optional<CameraModel> file_camera;
  std::optional<CameraModel> camera;
  std::optional<CameraInfoValues> info;  // the camera_info the trackers were made for
  std::vector<detail::BridgePipeline> trackers;
  std::uint64_t sequence = 0;
  std::optional<std::uint64_t> first_stamp, last_stamp;  // ns
  std::uint64_t restarts = 0;
  std::vector<PoseValues> results;  // track()'s, frame after frame

  void build(const CameraModel& cam) {
    std::vector<detail::BridgePipeline> made;
    for (std::size_t i = 0; i < tools.size(); ++i) {
      made.push_back(menu.make(methods[i], detail::BridgeSetup{cam, tools[i], config.range_min_mm, config.range_max_mm}));
      for (const auto& [name, value] : config.parameters) {
        try {
          std::visit([&](auto& p) { p.set_parameter(name, value); }, made.back());
        } catch (const std::exception& e) {
          throw std::runtime_error("parameter " + name + "=" + value + " (" + tools[i].name + ", " + methods[i] +
                                   "): " + e.what());
        }
      }
    }
    trackers = std::move(made);
    camera = cam;
    first_stamp.reset();
    last_stamp.reset();
  }
};

RosTracker::RosTracker(TrackerConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.config = std::move(config);
  if (m.config.tool_files.empty()) throw std::runtime_error("no tool file: give at least one");
  if (m.config.range_max_mm > 0.0) WorkingRange{m.config.range_min_mm, m.config.range_max_mm}.check();
  for (const std::string& path : m.config.tool_files) {
    m.tools.push_back(load_tool(path));  // FileError names the file and line
    const std::string method = m.config.method.empty() ? detail::default_method(m.tools.back()) : m.config.method;
    if (!m.menu.contains(method))
      throw std::runtime_error("method '" + method + "': " +
                               (method == "apriltag" ? std::string("this build has no libapriltag")
                                                     : "expected one of " + m.menu.list()));
    m.methods.push_back(method);
  }
  if (!m.config.camera_file.empty()) {
    m.file_camera = detail::load_any_camera(m.config.camera_file);
    m.build(*m.file_camera);
  } else {
    // The parameters are checked now, on a stand-in camera: a wrong one stops the program at
    // its start rather than at its first image.
    const CameraModel stand_in(640, 480, 500.0, 500.0, 320.0, 240.0);
    m.build(stand_in);
    m.trackers.clear();
    m.camera.reset();
  }
}
RosTracker::~RosTracker() = default;
RosTracker::RosTracker(RosTracker&&) noexcept = default;
RosTracker& RosTracker::operator=(RosTracker&&) noexcept = default;

std::string RosTracker::set_camera(const CameraInfoValues& info) {
  Impl& m = *impl_;
  if (m.file_camera) {
    if (info.width != m.file_camera->width() || info.height != m.file_camera->height())
      return "camera_info is for " + std::to_string(info.width) + "x" + std::to_string(info.height) +
             " images, the camera file " + m.config.camera_file + " for " + std::to_string(m.file_camera->width()) + "x" +
             std::to_string(m.file_camera->height());
    return {};
  }
  if (m.info && m.info->width == info.width && m.info->height == info.height && m.info->K == info.K &&
      m.info->P == info.P && m.info->R == info.R && m.info->D == info.D &&
      m.info->distortion_model == info.distortion_model && m.info->binning_x == info.binning_x &&
      m.info->binning_y == info.binning_y && m.info->roi_width == info.roi_width && m.info->roi_height == info.roi_height)
    return {};
  auto camera = camera_from_info(info, m.config.geometry);
  if (auto* problem = std::get_if<std::string>(&camera)) return *problem;
  m.build(std::get<CameraModel>(camera));  // a new camera: the trackers start over
  m.info = info;
  return {};
}

bool RosTracker::has_camera() const { return impl_->camera.has_value(); }
int RosTracker::width() const { return impl_->camera ? impl_->camera->width() : 0; }
int RosTracker::height() const { return impl_->camera ? impl_->camera->height() : 0; }

const std::vector<PoseValues>& RosTracker::track(const cv::Mat& bgr, std::uint64_t stamp_ns) {
  Impl& m = *impl_;
  std::vector<PoseValues>& out = m.results;  // reused: no allocation per frame once warm
  out.clear();
  if (!m.camera) return out;
  // Time going back (a bag played again, a replay looping): the filters' state is of
  // another time, so the trackers start over, as tf's buffers do.
  if (m.last_stamp && stamp_ns < *m.last_stamp) {
    m.build(*m.camera);
    ++m.restarts;
  }
  if (!m.first_stamp) m.first_stamp = stamp_ns;
  m.last_stamp = stamp_ns;
  const auto start = std::chrono::steady_clock::now();
  cv::Mat image = bgr;  // a header: the view below points into the caller's pixels
  Frame<Bgr8> frame;
  frame.stamp.timestamp = static_cast<double>(stamp_ns - *m.first_stamp) * 1e-9;
  frame.stamp.sequence = m.sequence++;
  frame.stamp.arrival = start;
  if (!image.empty() && image.type() == Bgr8::kCvType && image.cols == m.camera->width() &&
      image.rows == m.camera->height())
    frame.image = ImageView<Bgr8>::from(image);
  else
    frame.stamp.bad_frame = true;  // every tracker reports it lost (bad_frame)
  for (std::size_t i = 0; i < m.trackers.size(); ++i) {
    ToolPose pose = ToolPose::lost(frame.stamp, LostReason::bad_frame);
    std::visit([&](auto& p) { p.process(frame, [&](const ToolPose& result) { pose = result; }); }, m.trackers[i]);
    out.push_back(pose_values(m.tools[i].name, pose));
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  for (PoseValues& v : out) v.processing_ms = ms;
  return out;
}

std::uint64_t RosTracker::restarts() const { return impl_->restarts; }

std::vector<std::string> RosTracker::tool_names() const {
  std::vector<std::string> names;
  for (const Tool& t : impl_->tools) names.push_back(t.name);
  return names;
}
std::string RosTracker::method(std::size_t tool) const { return impl_->methods.at(tool); }

CameraInfoValues RosTracker::camera_info_of(const std::string& camera_file) {
  const CameraModel camera = detail::load_any_camera(camera_file);
  const RosCameraInfo ros = RosCameraInfo::monocular(camera, "");
  CameraInfoValues v;
  v.width = camera.width();
  v.height = camera.height();
  const std::size_t n = camera.distortion_count();
  v.distortion_model = n > 5 ? "rational_polynomial" : "plumb_bob";
  v.D.assign(camera.distortion().begin(), camera.distortion().begin() + static_cast<std::ptrdiff_t>(n == 0 ? 5 : n));
  for (int i = 0; i < 9; ++i) {
    v.K[static_cast<std::size_t>(i)] = camera.K()(i / 3, i % 3);
    v.R[static_cast<std::size_t>(i)] = ros.rectification(i / 3, i % 3);
  }
  for (int i = 0; i < 12; ++i) v.P[static_cast<std::size_t>(i)] = ros.projection(i / 4, i % 4);
  return v;
}

namespace detail {

inline SpherePoseOptions rig_blob_limits(double range_min_mm, double range_max_mm) {
  WorkingRange range;
  if (range_max_mm > 0.0) range = {range_min_mm, range_max_mm};
  range.check();
  SpherePoseOptions limits = RigSphereMethodOptions{}.blobs;
  limits.min_depth_mm = range.min_mm;
  limits.max_depth_mm = range.max_mm;
  return limits;
}

inline Tool load_sphere_tool(const std::string& path) {
  Tool tool = load_tool(path);
  if (tool.kind != MarkerKind::spheres)
    throw std::runtime_error(path + ": a rig tracks sphere tools; this tool carries planar markers");
  return tool;
}

}  // namespace detail

struct RigCameraObserver::Impl {
  CameraModel camera;
  RigCameraBranch branch;
  cv::Mat image;
};

RigCameraObserver::RigCameraObserver(const std::string& tool_file, const std::string& camera_file, double range_min_mm,
                                     double range_max_mm) {
  const Tool tool = detail::load_sphere_tool(tool_file);
  const CameraModel camera = detail::load_any_camera(camera_file);
  impl_ = std::make_unique<Impl>(Impl{
      camera, RigCameraBranch{tool.spheres, sphere_blob_limits(tool, camera, detail::rig_blob_limits(range_min_mm, range_max_mm))},
      {}});
}
RigCameraObserver::~RigCameraObserver() = default;
RigCameraObserver::RigCameraObserver(RigCameraObserver&&) noexcept = default;
RigCameraObserver& RigCameraObserver::operator=(RigCameraObserver&&) noexcept = default;
int RigCameraObserver::width() const { return impl_->camera.width(); }
int RigCameraObserver::height() const { return impl_->camera.height(); }

bool RigCameraObserver::observe(const cv::Mat& bgr, std::vector<BlobValues>& blobs) {
  blobs.clear();
  if (bgr.empty() || bgr.type() != Bgr8::kCvType || bgr.cols != width() || bgr.rows != height()) return false;
  impl_->image = bgr;  // a header: the view points into the caller's pixels
  BgrFrame frame{ImageView<Bgr8>::from(impl_->image), {}};
  const BlobObservations obs = impl_->branch.process(frame);
  for (const Blob& b : obs.blobs)
    blobs.push_back({b.centroid.x(), b.centroid.y(), b.area, b.radius, b.roundness, b.fill, b.kurtosis, b.x_min,
                     b.y_min, b.x_max, b.y_max, b.color});
  return true;
}

struct RigFusion::Impl {
  Tool tool;
  RigSpheres<> spheres;
  std::vector<BlobObservations> views;
  ToolPose last;
};

RigFusion::RigFusion(const std::string& tool_file, const std::vector<std::string>& camera_files, double range_min_mm,
                     double range_max_mm) {
  if (camera_files.size() < 2) throw std::runtime_error("a rig needs 2 or more camera files, got " +
                                                        std::to_string(camera_files.size()));
  (void)detail::rig_blob_limits(range_min_mm, range_max_mm);  // checks the range
  Tool tool = detail::load_sphere_tool(tool_file);
  std::vector<CameraModel> cameras;
  for (const std::string& f : camera_files) cameras.push_back(detail::load_any_camera(f));
  RigSpheres<> spheres(RigGeometry{cameras}, tool, RigSphereMethodOptions{}.spheres);
  impl_ = std::make_unique<Impl>(Impl{std::move(tool), std::move(spheres), std::vector<BlobObservations>(cameras.size()), {}});
}
RigFusion::~RigFusion() = default;
RigFusion::RigFusion(RigFusion&&) noexcept = default;
RigFusion& RigFusion::operator=(RigFusion&&) noexcept = default;
std::size_t RigFusion::cameras() const { return impl_->views.size(); }
std::string RigFusion::tool_name() const { return impl_->tool.name; }
double RigFusion::tip_error_expected_mm() const { return impl_->last.tip_error_expected_mm; }
int RigFusion::cameras_used() const { return impl_->last.cameras; }

PoseValues RigFusion::fuse(const std::vector<const std::vector<BlobValues>*>& views, std::uint64_t stamp_ns) {
  Impl& m = *impl_;
  if (views.size() != m.views.size())
    throw std::invalid_argument("otrack::ros1::RigFusion: " + std::to_string(views.size()) + " views for a rig of " +
                                std::to_string(m.views.size()));
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t c = 0; c < views.size(); ++c) {
    BlobObservations& o = m.views[c];
    o = BlobObservations{};
    o.stamp.timestamp = static_cast<double>(stamp_ns) * 1e-9;  // RigSpheres keeps no state over time
    o.stamp.camera_id = static_cast<int>(c);
    o.stamp.arrival = start;
    if (views[c] == nullptr) {
      o.stamp.bad_frame = true;  // a camera whose observation did not come: no view
      continue;
    }
    for (const BlobValues& b : *views[c]) {
      if (o.blobs.size() == o.blobs.capacity()) {
        ++o.dropped;
        continue;
      }
      Blob blob;
      blob.centroid = {b.u, b.v};
      blob.area = b.area;
      blob.radius = b.radius;
      blob.roundness = b.roundness;
      blob.fill = b.fill;
      blob.kurtosis = b.kurtosis;
      blob.x_min = b.x_min;
      blob.y_min = b.y_min;
      blob.x_max = b.x_max;
      blob.y_max = b.y_max;
      blob.color = b.color;
      o.blobs.push_back(blob);
    }
  }
  m.last = m.spheres.solve(m.views);
  PoseValues v = pose_values(m.tool.name, m.last);
  v.processing_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return v;
}

struct RecordingReader::Impl {
  VideoSource source;
};

RecordingReader::RecordingReader(const std::string& input, double fps)
    : impl_(std::make_unique<Impl>(Impl{VideoSource(input, fps)})) {}
RecordingReader::~RecordingReader() = default;
RecordingReader::RecordingReader(RecordingReader&&) noexcept = default;
RecordingReader& RecordingReader::operator=(RecordingReader&&) noexcept = default;

bool RecordingReader::next(cv::Mat& bgr, double& timestamp_s) {
  auto frame = impl_->source.next();
  if (!frame) return false;
  timestamp_s = frame->stamp.timestamp;
  bgr = frame->stamp.bad_frame ? cv::Mat() : impl_->source.last_image();
  return true;
}

}  // namespace otrack::ros1
