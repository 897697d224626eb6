#pragma once
// otrack as a ROS 1 node (C++17; the tracking itself is behind ros/tracker_bridge.hpp).
//
// Subscribes (relative to the node's namespace, remap as usual):
//   image        sensor_msgs/Image, through image_transport (~image_transport: raw, compressed, ...)
//   camera_info  sensor_msgs/CameraInfo beside it (image_transport's sibling topic)
// Publishes, per tool, in the node's private namespace:
//   ~<tool>/pose                  geometry_msgs/PoseStamped
//   ~<tool>/pose_with_covariance  geometry_msgs/PoseWithCovarianceStamped (the estimator's covariance)
//   /tf                           camera -> <tool>, camera -> <tool>_tip (prefix: ~frame_prefix)
//   ~status                       diagnostic_msgs/DiagnosticArray: the camera, and each tool
//                                 (tracked / lost and why, markers, RMS, processing and latency)
// Every pose carries the image's own stamp and its header's frame_id as the parent frame.
// No pose is published for a lost tool, and no work is done while nothing subscribes.
// Parameters: docs/ros.md.

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <tuple>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <ros/ros.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <image_transport/camera_common.h>
#include <image_transport/image_transport.h>
#include <tf2_msgs/TFMessage.h>

#include <otrack/ros/ros_messages.hpp>
#include <otrack/ros/tracker_bridge.hpp>

namespace otrack::ros1 {

// The node's configuration from its private parameters (docs/ros.md). Throws
// std::runtime_error naming the parameter that is wrong.
inline TrackerConfig tracker_config_from(const ::ros::NodeHandle& pnh) {
  TrackerConfig c;
  std::string tool;
  if (pnh.getParam("tool", tool)) c.tool_files.push_back(tool);
  std::vector<std::string> tools;
  if (list_param(pnh, "tools", tools)) c.tool_files.insert(c.tool_files.end(), tools.begin(), tools.end());
  if (c.tool_files.empty())
    throw std::runtime_error("~tool (a tool file) or ~tools (a list of them) is required, e.g. _tool:=pointer.yaml");
  pnh.param<std::string>("method", c.method, "");
  pnh.param<std::string>("camera_file", c.camera_file, "");
  pnh.param("range_min_mm", c.range_min_mm, 0.0);
  pnh.param("range_max_mm", c.range_max_mm, 0.0);
  bool rectified = false;
  pnh.param("rectified", rectified, false);
  c.geometry = rectified ? ImageGeometry::rectified : ImageGeometry::raw;
  // The method's parameters by otrack's names: ~params: {pose: {max_rms_px: 1.5}} is pose.max_rms_px.
  XmlRpc::XmlRpcValue params;
  if (pnh.getParam("params", params)) {
    if (params.getType() != XmlRpc::XmlRpcValue::TypeStruct)
      throw std::runtime_error("~params: expected a map of stages, each a map of parameters ({pose: {max_rms_px: 1.5}})");
    for (auto& [stage, values] : params) {
      if (values.getType() != XmlRpc::XmlRpcValue::TypeStruct)
        throw std::runtime_error("~params/" + stage + ": expected a map of parameters");
      for (auto& [name, value] : values) {
        std::string text;
        switch (value.getType()) {
          case XmlRpc::XmlRpcValue::TypeBoolean: text = static_cast<bool>(value) ? "true" : "false"; break;
          case XmlRpc::XmlRpcValue::TypeInt: text = std::to_string(static_cast<int>(value)); break;
          case XmlRpc::XmlRpcValue::TypeDouble: {  // every digit (std::to_string keeps six decimals)
            char digits[32];
            std::snprintf(digits, sizeof digits, "%.17g", static_cast<double>(value));
            text = digits;
            break;
          }
          case XmlRpc::XmlRpcValue::TypeString: text = static_cast<std::string>(value); break;
          default: throw std::runtime_error("~params/" + stage + "/" + name + ": expected a number, a bool or a string");
        }
        c.parameters.emplace_back(stage + "." + name, text);
      }
    }
  }
  return c;
}

class TrackingNode {
 public:
  // `nh`: where image and camera_info are; `pnh`: the private namespace (parameters, outputs).
  TrackingNode(::ros::NodeHandle nh, ::ros::NodeHandle pnh)
      : nh_(std::move(nh)), pnh_(std::move(pnh)), tracker_(tracker_config_from(pnh_)), it_(nh_) {
    pnh_.param<std::string>("frame_prefix", frame_prefix_, "");
    pnh_.param("camera_timeout_s", camera_timeout_s_, 1.0);
    int queue = 100;  // a burst of frames (and of poses to a slow subscriber) waits rather than being dropped
    pnh_.param("queue_size", queue, 100);
    for (const std::string& name : tracker_.tool_names()) {
      Outputs o;
      o.pose = pnh_.advertise<geometry_msgs::PoseStamped>(name + "/pose", static_cast<std::uint32_t>(queue));
      o.pose_cov = pnh_.advertise<geometry_msgs::PoseWithCovarianceStamped>(name + "/pose_with_covariance",
                                                                           static_cast<std::uint32_t>(queue));
      outputs_.push_back(std::move(o));
    }
    status_ = pnh_.advertise<diagnostic_msgs::DiagnosticArray>("status", static_cast<std::uint32_t>(queue));
    tf_ = nh_.advertise<tf2_msgs::TFMessage>("/tf", 100);
    image_sub_ = it_.subscribe("image", static_cast<std::uint32_t>(queue), &TrackingNode::on_image, this);
    info_sub_ = nh_.subscribe(image_transport::getCameraInfoTopic(image_sub_.getTopic()), 10, &TrackingNode::on_info, this);
    watchdog_ = nh_.createWallTimer(::ros::WallDuration(0.25), &TrackingNode::on_watchdog, this);
    std::string tools;
    for (std::size_t i = 0; i < tracker_.tool_names().size(); ++i)
      tools += (i ? ", " : "") + tracker_.tool_names()[i] + " (" + tracker_.method(i) + ")";
    ROS_INFO("otrack: tracking %s on %s", tools.c_str(), image_sub_.getTopic().c_str());
  }

 private:
  struct Outputs {
    ::ros::Publisher pose, pose_cov;
  };

  [[nodiscard]] bool anyone_listening() const {
    if (status_.getNumSubscribers() > 0 || tf_.getNumSubscribers() > 0) return true;
    return std::any_of(outputs_.begin(), outputs_.end(), [](const Outputs& o) {
      return o.pose.getNumSubscribers() > 0 || o.pose_cov.getNumSubscribers() > 0;
    });
  }

  // Nothing may leave a ROS callback (an exception would end the node): what a stage or a
  // new camera throws becomes the camera's status.
  void on_info(const sensor_msgs::CameraInfoConstPtr& info) {
    try {
      take_info(info);
    } catch (const std::exception& e) {
      info_problem_ = std::string("camera_info: ") + e.what();
      ROS_ERROR_THROTTLE(5.0, "otrack: %s", info_problem_.c_str());
    }
  }

  void on_image(const sensor_msgs::ImageConstPtr& image) {
    try {
      take_image(image);
    } catch (const std::exception& e) {
      camera_problem(std::string("tracking failed: ") + e.what());
    }
  }

  void take_info(const sensor_msgs::CameraInfoConstPtr& info) {
    const std::string problem = tracker_.set_camera(camera_info_values(*info));
    if (!problem.empty() && problem != info_problem_) ROS_ERROR("otrack: %s", problem.c_str());
    info_problem_ = problem;
    // The image that came before its camera_info (two topics, no order between them).
    if (pending_ && tracker_.has_camera()) {
      const sensor_msgs::ImageConstPtr image = std::move(pending_);
      pending_.reset();
      if (image->header.stamp == info->header.stamp) track(image);
    }
  }

  void take_image(const sensor_msgs::ImageConstPtr& image) {
    last_image_ = ::ros::WallTime::now();
    ++images_;
    if (!anyone_listening()) return;  // lazy: nothing to do for nobody
    if (!tracker_.has_camera() && info_problem_.empty()) pending_ = image;  // until its camera_info comes
    track(image);
  }

  void track(const sensor_msgs::ImageConstPtr& image) {
    std::string problem;
    if (!info_problem_.empty()) {
      problem = info_problem_;
    } else if (!tracker_.has_camera()) {
      problem = "no camera_info on " + info_sub_.getTopic() + " yet (or set ~camera_file)";
    } else if (static_cast<int>(image->width) != tracker_.width() || static_cast<int>(image->height) != tracker_.height()) {
      problem = "the image is " + std::to_string(image->width) + "x" + std::to_string(image->height) +
                ", camera_info is for " + std::to_string(tracker_.width()) + "x" + std::to_string(tracker_.height());
    }
    cv::Mat bgr;
    if (problem.empty()) std::tie(bgr, problem) = bgr_of(image);
    if (!problem.empty()) {
      camera_problem(problem);  // (a pending image is still tracked when its camera_info comes)
      return;
    }
    camera_problem_.clear();
    const std::uint64_t restarts = tracker_.restarts();
    const std::vector<PoseValues>& poses = tracker_.track(bgr, image->header.stamp.toNSec());
    if (tracker_.restarts() != restarts)
      ROS_WARN("otrack: the image stamps went back in time (a bag played again?): the trackers start over");
    ++frames_;
    tf2_msgs::TFMessage tf;
    diagnostic_msgs::DiagnosticArray status;
    status.header = image->header;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const PoseValues& v = poses[i];
      if (v.tracked) {
        outputs_[i].pose.publish(pose_stamped(v, image->header));
        outputs_[i].pose_cov.publish(pose_with_covariance(v, image->header));
        tf.transforms.push_back(transform(image->header, frame_prefix_ + v.tool, v.position_m, v.orientation_xyzw));
        tf.transforms.push_back(transform(image->header, frame_prefix_ + v.tool + "_tip", v.tip_m, v.orientation_xyzw));
      }
      const double latency_ms = (::ros::Time::now() - image->header.stamp).toSec() * 1e3;
      status.status.push_back(tool_status(v, ::ros::this_node::getName(), latency_ms));
    }
    status.status.push_back(camera_status());
    if (!tf.transforms.empty()) tf_.publish(tf);
    status_.publish(status);
  }

  void camera_problem(const std::string& problem) {
    if (problem != camera_problem_) ROS_ERROR("otrack: %s", problem.c_str());
    camera_problem_ = problem;
    publish_camera_status();
  }

  [[nodiscard]] diagnostic_msgs::DiagnosticStatus camera_status() const {
    return otrack::ros1::camera_status(::ros::this_node::getName(), image_sub_.getTopic(), camera_problem_, images_,
                                       frames_);
  }

  void publish_camera_status() {
    diagnostic_msgs::DiagnosticArray status;
    status.header.stamp = ::ros::Time::now();
    status.status.push_back(camera_status());
    status_.publish(status);
  }

  // A camera that stops (or never starts) is said so, four times a second; the node runs on.
  void on_watchdog(const ::ros::WallTimerEvent&) {
    const ::ros::WallTime now = ::ros::WallTime::now();
    const double silent = (now - (images_ > 0 ? last_image_ : started_)).toSec();
    if (silent < camera_timeout_s_) return;
    char text[64];
    std::snprintf(text, sizeof text, "%.1f s", silent);
    camera_problem_ = images_ > 0 ? "no image on " + image_sub_.getTopic() + " for " + text
                                  : "no image on " + image_sub_.getTopic() + " yet (" + text + ")";
    ROS_ERROR_THROTTLE(5.0, "otrack: %s", camera_problem_.c_str());
    publish_camera_status();
  }

  ::ros::NodeHandle nh_, pnh_;
  RosTracker tracker_;
  image_transport::ImageTransport it_;
  image_transport::Subscriber image_sub_;
  ::ros::Subscriber info_sub_;
  std::vector<Outputs> outputs_;
  ::ros::Publisher status_, tf_;
  ::ros::WallTimer watchdog_;
  std::string frame_prefix_;
  double camera_timeout_s_ = 1.0;
  std::string info_problem_, camera_problem_;
  sensor_msgs::ImageConstPtr pending_;  // the last image before any camera_info
  ::ros::WallTime started_ = ::ros::WallTime::now(), last_image_;
  std::uint64_t images_ = 0, frames_ = 0;
};

}  // namespace otrack::ros1
