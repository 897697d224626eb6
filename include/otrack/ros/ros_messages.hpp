#pragma once
// ROS 1 messages from and to the seam's plain values (ros/tracker_bridge.hpp). C++17: ROS
// 1's message headers do not compile as C++20.

#include <cmath>
#include <cstdint>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <ros/node_handle.h>
#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud.h>
#include <sensor_msgs/image_encodings.h>

#include <otrack/ros/tracker_bridge.hpp>

namespace otrack::ros1 {

// A list parameter: a YAML list (rosparam, a launch file), or one string of names separated
// by commas or spaces, brackets allowed (the command line's _cameras:="[a.yaml, b.yaml]",
// which ROS keeps as a string).
inline bool list_param(const ::ros::NodeHandle& nh, const std::string& name, std::vector<std::string>& out) {
  if (nh.getParam(name, out)) return true;
  std::string text;
  if (!nh.getParam(name, text)) return false;
  out.clear();
  std::string item;
  for (char ch : text + ",") {
    if (ch == ',' || ch == ' ' || ch == '[' || ch == ']' || ch == '\'' || ch == '"') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += ch;
    }
  }
  return true;
}

// Where camera_info is, beside an image topic (/camera/image_raw -> /camera/camera_info), as
// image_transport has it.
inline std::string camera_info_topic_beside(const std::string& image_topic) {
  const auto slash = image_topic.rfind('/');
  return (slash == std::string::npos ? std::string() : image_topic.substr(0, slash + 1)) + "camera_info";
}

inline CameraInfoValues camera_info_values(const sensor_msgs::CameraInfo& m) {
  CameraInfoValues v;
  v.width = static_cast<int>(m.width);
  v.height = static_cast<int>(m.height);
  v.distortion_model = m.distortion_model;
  v.D = m.D;
  for (std::size_t i = 0; i < 9; ++i) {
    v.K[i] = m.K[i];
    v.R[i] = m.R[i];
  }
  for (std::size_t i = 0; i < 12; ++i) v.P[i] = m.P[i];
  v.binning_x = static_cast<int>(m.binning_x);
  v.binning_y = static_cast<int>(m.binning_y);
  // An ROI equal to the whole image is the whole image.
  const bool whole = m.roi.x_offset == 0 && m.roi.y_offset == 0 &&
                     ((m.roi.width == 0 && m.roi.height == 0) || (m.roi.width == m.width && m.roi.height == m.height));
  v.roi_width = whole ? 0 : static_cast<int>(m.roi.width);
  v.roi_height = whole ? 0 : static_cast<int>(m.roi.height);
  return v;
}

inline sensor_msgs::CameraInfo camera_info_message(const CameraInfoValues& v, const std_msgs::Header& header) {
  sensor_msgs::CameraInfo m;
  m.header = header;
  m.width = static_cast<unsigned>(v.width);
  m.height = static_cast<unsigned>(v.height);
  m.distortion_model = v.distortion_model;
  m.D = v.D;
  for (std::size_t i = 0; i < 9; ++i) {
    m.K[i] = v.K[i];
    m.R[i] = v.R[i];
  }
  for (std::size_t i = 0; i < 12; ++i) m.P[i] = v.P[i];
  return m;
}

// The image as 8-bit BGR (a view when it is bgr8 already), or what is wrong with it.
inline std::pair<cv::Mat, std::string> bgr_of(const sensor_msgs::ImageConstPtr& image) {
  namespace enc = sensor_msgs::image_encodings;
  const std::string& e = image->encoding;
  const bool takes = e == enc::BGR8 || e == enc::RGB8 || e == enc::BGRA8 || e == enc::RGBA8 || e == enc::MONO8 ||
                     enc::isBayer(e) || e == enc::YUV422;
  if (!takes || enc::bitDepth(e) != 8)
    return {cv::Mat(), "image encoding '" + e + "' cannot be taken: otrack tracks 8-bit colour or mono images (bgr8, "
                           "rgb8, bgra8, rgba8, mono8, bayer_*8, yuv422)"};
  try {
    cv_bridge::CvImageConstPtr cv = cv_bridge::toCvShare(image, enc::BGR8);
    return {cv->image, {}};
  } catch (const std::exception& ex) {  // a message whose data does not match its size
    return {cv::Mat(), std::string("image cannot be read: ") + ex.what()};
  }
}

inline geometry_msgs::Pose pose_message(const std::array<double, 3>& p, const std::array<double, 4>& q) {
  geometry_msgs::Pose m;
  m.position.x = p[0];
  m.position.y = p[1];
  m.position.z = p[2];
  m.orientation.x = q[0];
  m.orientation.y = q[1];
  m.orientation.z = q[2];
  m.orientation.w = q[3];
  return m;
}

inline geometry_msgs::PoseStamped pose_stamped(const PoseValues& v, const std_msgs::Header& header) {
  geometry_msgs::PoseStamped m;
  m.header = header;
  m.pose = pose_message(v.position_m, v.orientation_xyzw);
  return m;
}

inline geometry_msgs::PoseWithCovarianceStamped pose_with_covariance(const PoseValues& v,
                                                                      const std_msgs::Header& header) {
  geometry_msgs::PoseWithCovarianceStamped m;
  m.header = header;
  m.pose.pose = pose_message(v.position_m, v.orientation_xyzw);
  for (std::size_t i = 0; i < 36; ++i) m.pose.covariance[i] = v.covariance[i];
  return m;
}

// camera -> tool, and camera -> tool tip (the tool's orientation at the tip).
inline geometry_msgs::TransformStamped transform(const std_msgs::Header& header, const std::string& child,
                                                 const std::array<double, 3>& p, const std::array<double, 4>& q) {
  geometry_msgs::TransformStamped t;
  t.header = header;
  t.child_frame_id = child;
  t.transform.translation.x = p[0];
  t.transform.translation.y = p[1];
  t.transform.translation.z = p[2];
  t.transform.rotation.x = q[0];
  t.transform.rotation.y = q[1];
  t.transform.rotation.z = q[2];
  t.transform.rotation.w = q[3];
  return t;
}

inline diagnostic_msgs::KeyValue key_value(std::string key, std::string value) {
  diagnostic_msgs::KeyValue kv;
  kv.key = std::move(key);
  kv.value = std::move(value);
  return kv;
}

// One tool's status: OK when tracked, WARN with the reason when lost.
inline diagnostic_msgs::DiagnosticStatus tool_status(const PoseValues& v, const std::string& node, double latency_ms) {
  diagnostic_msgs::DiagnosticStatus s;
  s.name = node + ": " + v.tool;
  s.hardware_id = v.tool;
  s.level = v.tracked ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::WARN;
  s.message = v.tracked ? "tracked" : "lost: " + v.lost_reason;
  s.values.push_back(key_value("tracked", v.tracked ? "true" : "false"));
  s.values.push_back(key_value("lost_reason", v.lost_reason));
  s.values.push_back(key_value("markers", std::to_string(v.markers)));
  s.values.push_back(key_value("rms_reprojection_px", v.tracked ? std::to_string(v.rms_reprojection_px) : "nan"));
  s.values.push_back(key_value("processing_ms", std::to_string(v.processing_ms)));
  s.values.push_back(key_value("latency_ms", std::to_string(latency_ms)));
  return s;
}

// A camera's blobs as the rig's processes exchange them (docs/ros.md, formats.md): a
// sensor_msgs/PointCloud with the image's header, a point per blob (x, y: the centroid in
// pixels; z: 0) and a channel per shape value, each with a value per blob.
inline constexpr const char* kBlobChannels[] = {"area", "radius", "roundness", "fill", "kurtosis",
                                                "x_min", "y_min", "x_max", "y_max", "color"};

inline sensor_msgs::PointCloud blob_message(const std::vector<BlobValues>& blobs, const std_msgs::Header& header) {
  sensor_msgs::PointCloud m;
  m.header = header;
  m.points.resize(blobs.size());
  m.channels.resize(std::size(kBlobChannels));
  for (std::size_t k = 0; k < m.channels.size(); ++k) {
    m.channels[k].name = kBlobChannels[k];
    m.channels[k].values.resize(blobs.size());
  }
  for (std::size_t i = 0; i < blobs.size(); ++i) {
    const BlobValues& b = blobs[i];
    m.points[i].x = static_cast<float>(b.u);
    m.points[i].y = static_cast<float>(b.v);
    const double values[] = {b.area,  b.radius, b.roundness, b.fill,  b.kurtosis,
                             static_cast<double>(b.x_min), static_cast<double>(b.y_min),
                             static_cast<double>(b.x_max), static_cast<double>(b.y_max), static_cast<double>(b.color)};
    for (std::size_t k = 0; k < m.channels.size(); ++k) m.channels[k].values[i] = static_cast<float>(values[k]);
  }
  return m;
}

// The blobs of such a message, or what is wrong with it.
inline std::string blobs_of(const sensor_msgs::PointCloud& m, std::vector<BlobValues>& blobs) {
  blobs.assign(m.points.size(), BlobValues{});
  for (std::size_t k = 0; k < std::size(kBlobChannels); ++k) {
    const sensor_msgs::ChannelFloat32* channel = nullptr;
    for (const auto& c : m.channels)
      if (c.name == kBlobChannels[k]) channel = &c;
    if (channel == nullptr) return std::string("no channel '") + kBlobChannels[k] + "' (not otrack's blobs?)";
    if (channel->values.size() != m.points.size())
      return std::string("channel '") + kBlobChannels[k] + "' has " + std::to_string(channel->values.size()) +
             " values for " + std::to_string(m.points.size()) + " blobs";
    for (std::size_t i = 0; i < blobs.size(); ++i) {
      const double v = channel->values[i];
      if (!std::isfinite(v) || std::abs(v) > 1e8)
        return std::string("channel '") + kBlobChannels[k] + "' has a value that is not a finite number of pixels";
      BlobValues& b = blobs[i];
      switch (k) {
        case 0: b.area = v; break;
        case 1: b.radius = v; break;
        case 2: b.roundness = v; break;
        case 3: b.fill = v; break;
        case 4: b.kurtosis = v; break;
        case 5: b.x_min = static_cast<int>(v); break;
        case 6: b.y_min = static_cast<int>(v); break;
        case 7: b.x_max = static_cast<int>(v); break;
        case 8: b.y_max = static_cast<int>(v); break;
        default: b.color = static_cast<int>(v); break;
      }
    }
  }
  for (std::size_t i = 0; i < blobs.size(); ++i) {
    if (!std::isfinite(m.points[i].x) || !std::isfinite(m.points[i].y)) return "a blob's centroid is not finite";
    blobs[i].u = m.points[i].x;
    blobs[i].v = m.points[i].y;
  }
  return {};
}

// The camera's status: OK while images arrive and are taken, ERROR with what is wrong.
inline diagnostic_msgs::DiagnosticStatus camera_status(const std::string& node, const std::string& image_topic,
                                                       const std::string& problem, std::uint64_t images,
                                                       std::uint64_t tracked_frames) {
  diagnostic_msgs::DiagnosticStatus s;
  s.name = node + ": camera";
  s.hardware_id = image_topic;
  s.level = problem.empty() ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::ERROR;
  s.message = problem.empty() ? "images arrive" : problem;
  s.values.push_back(key_value("images", std::to_string(images)));
  s.values.push_back(key_value("tracked_frames", std::to_string(tracked_frames)));
  return s;
}

}  // namespace otrack::ros1
