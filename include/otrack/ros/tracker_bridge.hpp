#pragma once
// The seam between ROS 1 and otrack: plain values on both sides, valid C++17 and C++20.
//
// ROS 1's generated messages do not compile as C++20 (they name
// std::allocator<void>::rebind, which C++20 removed), and otrack's headers need C++20. So
// a ROS 1 program keeps its ROS code in C++17 translation units and otrack's in C++20
// ones, and they meet here: this header includes neither ROS nor the rest of otrack.
//
//   // tracker.cpp, compiled as C++20, once per program:
//   #include <otrack/ros/tracker_bridge_impl.hpp>
//   // node.cpp, compiled as C++17, with ROS:
//   #include <otrack/ros/tracking_node.hpp>
//
// The per-frame work is otrack's typed pipeline, as in otrack-track; crossing the seam is
// one call per frame (RosTracker::track), through a pointer to its implementation.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace otrack::ros1 {

// A sensor_msgs/CameraInfo's numbers, as the message has them.
struct CameraInfoValues {
  int width = 0, height = 0;
  std::string distortion_model;  // plumb_bob, rational_polynomial (others are refused)
  std::vector<double> D;
  std::array<double, 9> K{};
  std::array<double, 9> R{};
  std::array<double, 12> P{};
  int binning_x = 0, binning_y = 0;
  int roi_width = 0, roi_height = 0;  // 0: the whole image
};

// Which of camera_info's matrices describe the images: raw images (K and D), or images
// rectified by image_proc (P, and no distortion). apriltag_ros took K for rectified images.
enum class ImageGeometry { raw, rectified };

struct TrackerConfig {
  std::vector<std::string> tool_files;  // one tracker per tool, all on the same frames
  std::string method;                   // by name (spheres, spheres-whole-frame, aruco, apriltag); empty: the tool's
  double range_min_mm = 0.0, range_max_mm = 0.0;  // 0: the method's default working range
  // The method's parameters by name ("pose.max_rms_px", "1.5"), as otrack-track --set takes them.
  std::vector<std::pair<std::string, std::string>> parameters;
  ImageGeometry geometry = ImageGeometry::raw;
  std::string camera_file;  // an otrack or ROS camera file instead of camera_info (empty: camera_info)
};

// One tool's result on one frame, in ROS's units: metres, a unit quaternion (x y z w) and
// ROS's covariance (row-major 6x6: x y z, then rotations about the parent's fixed x y z axes).
struct PoseValues {
  std::string tool;  // the tool's name (frame ids and topics derive from it)
  bool tracked = false;
  std::string lost_reason;  // "none" when tracked
  std::array<double, 3> position_m{};
  std::array<double, 4> orientation_xyzw{0.0, 0.0, 0.0, 1.0};
  std::array<double, 3> tip_m{};  // the tool tip, camera frame
  std::array<double, 36> covariance{};
  int markers = 0;  // used when tracked, seen when lost
  double rms_reprojection_px = 0.0;
  double processing_ms = 0.0;  // this frame, all of its stages
};

// otrack's trackers for a list of tools, fed frame by frame. Not thread-safe: one caller.
class RosTracker {
 public:
  // Loads the tool files (and the camera file, if any). Throws std::runtime_error with the
  // file and what is wrong; parameters are checked once the camera is known.
  explicit RosTracker(TrackerConfig config);
  ~RosTracker();
  RosTracker(RosTracker&&) noexcept;
  RosTracker& operator=(RosTracker&&) noexcept;

  // Takes the camera from camera_info (a repeat of the same values is free). Returns what is
  // wrong with it (empty when taken): then the trackers keep the camera they had, if any.
  // With a camera file in the config, camera_info is only checked against its image size.
  std::string set_camera(const CameraInfoValues& info);
  [[nodiscard]] bool has_camera() const;
  [[nodiscard]] int width() const;   // the camera's image size (0 before a camera)
  [[nodiscard]] int height() const;

  // One BGR frame (8-bit, 3 channels, the camera's size) through every tool's tracker.
  // `stamp_ns`: the image's stamp, nanoseconds (ros::Time::toNSec). The trackers see time
  // from the first image on, so that intervals keep their nanoseconds (as seconds since
  // 1970 in a double they would keep a quarter of a microsecond). One result per tool, in
  // the config's order. A stamp earlier than the last one (a bag played again) restarts the
  // trackers first.
  // The results are valid until the next call.
  const std::vector<PoseValues>& track(const cv::Mat& bgr, std::uint64_t stamp_ns);
  [[nodiscard]] std::uint64_t restarts() const;  // how often time went back

  [[nodiscard]] std::vector<std::string> tool_names() const;
  [[nodiscard]] std::string method(std::size_t tool) const;  // the pipeline's name
  // A camera file's camera as camera_info values (for writing bags from recordings).
  static CameraInfoValues camera_info_of(const std::string& camera_file);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A rig spread over several processes (docs/ros.md): each camera's process runs the rig
// method's per-camera stage (its thresholds fused with blob extraction) and publishes the
// blobs; one process groups them by stamp and runs the rig method's 3D stages.
struct BlobValues {
  double u = 0.0, v = 0.0;  // the centroid, pixels
  double area = 0.0, radius = 0.0, roundness = 0.0, fill = 0.0, kurtosis = 0.0;
  int x_min = 0, y_min = 0, x_max = 0, y_max = 0;
  int color = -1;
};

// One camera's part: what otrack::rig_sphere_tracker runs in that camera's branch.
class RigCameraObserver {
 public:
  // Throws std::runtime_error naming the file that is wrong.
  RigCameraObserver(const std::string& tool_file, const std::string& camera_file, double range_min_mm = 0.0,
                    double range_max_mm = 0.0);
  ~RigCameraObserver();
  RigCameraObserver(RigCameraObserver&&) noexcept;
  RigCameraObserver& operator=(RigCameraObserver&&) noexcept;
  // The blobs of one BGR frame of the camera's size (another size: none, and false).
  bool observe(const cv::Mat& bgr, std::vector<BlobValues>& blobs);
  [[nodiscard]] int width() const;
  [[nodiscard]] int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The 3D stages (otrack::RigSpheres) on the cameras' blobs of one instant.
class RigFusion {
 public:
  // `camera_files`: the rig's, in order, the first the reference (as otrack-track takes them).
  RigFusion(const std::string& tool_file, const std::vector<std::string>& camera_files, double range_min_mm = 0.0,
            double range_max_mm = 0.0);
  ~RigFusion();
  RigFusion(RigFusion&&) noexcept;
  RigFusion& operator=(RigFusion&&) noexcept;
  // views[c]: camera c's blobs, or null when its observation did not come (a missing frame).
  PoseValues fuse(const std::vector<const std::vector<BlobValues>*>& views, std::uint64_t stamp_ns);
  [[nodiscard]] std::size_t cameras() const;
  [[nodiscard]] std::string tool_name() const;
  [[nodiscard]] double tip_error_expected_mm() const;  // the last pose's (NaN when lost)
  [[nodiscard]] int cameras_used() const;                // the last pose's

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A recording read the way otrack-track reads it (otrack::VideoSource: the same frames and
// timestamps), for programs on the C++17 side.
class RecordingReader {
 public:
  // Throws std::runtime_error naming the input when it cannot be opened.
  RecordingReader(const std::string& input, double fps);
  ~RecordingReader();
  RecordingReader(RecordingReader&&) noexcept;
  RecordingReader& operator=(RecordingReader&&) noexcept;
  // The next frame (BGR) and its timestamp, seconds from the recording's start; false at the
  // end. A frame the source could not read comes back empty.
  bool next(cv::Mat& bgr, double& timestamp_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace otrack::ros1
