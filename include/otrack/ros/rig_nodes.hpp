#pragma once
// A camera rig spread over machines, on ROS 1 (C++17): otrack::rig_sphere_tracker cut in
// two at its bundle, with ROS carrying the blobs between the halves.
//
//   RigCameraNode  one per camera: its images -> the rig method's per-camera stage (the
//                  thresholds fused with blob extraction) -> ~observations, the blobs as a
//                  sensor_msgs/PointCloud (ros_messages.hpp: blob_message) with the image's header;
//   RigFusionNode  one for the rig: every camera's ~observations, grouped by stamp within
//                  ~tolerance_s -> the rig method's 3D stages -> the tool's pose, pose with
//                  covariance, tf and ~status, which names the cameras it is missing.
//
// A bundle is fused as soon as every camera's blobs are in (and the older ones still open
// with it, without their missing cameras: each camera's blobs come in order), or ~wait_s
// after its first camera's came. Blobs whose bundle was fused already are counted late.
// Parameters: docs/ros.md.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <ros/ros.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <image_transport/image_transport.h>
#include <tf2_msgs/TFMessage.h>

#include <otrack/ros/ros_messages.hpp>
#include <otrack/ros/tracker_bridge.hpp>

namespace otrack::ros1 {

namespace detail {
inline std::string required_param(const ::ros::NodeHandle& pnh, const std::string& name, const char* example) {
  std::string value;
  if (!pnh.getParam(name, value) || value.empty())
    throw std::runtime_error("~" + name + " is required, e.g. _" + name + ":=" + example);
  return value;
}
}  // namespace detail

class RigCameraNode {
 public:
  RigCameraNode(::ros::NodeHandle nh, ::ros::NodeHandle pnh)
      : nh_(std::move(nh)),
        pnh_(std::move(pnh)),
        observer_(detail::required_param(pnh_, "tool", "tool.yaml"),
                  detail::required_param(pnh_, "camera_file", "camera_0.yaml"), pnh_.param("range_min_mm", 0.0),
                  pnh_.param("range_max_mm", 0.0)),
        it_(nh_) {
    observations_ = pnh_.advertise<sensor_msgs::PointCloud>("observations", 100);
    status_ = pnh_.advertise<diagnostic_msgs::DiagnosticArray>("status", 100);
    image_sub_ = it_.subscribe("image", 100, &RigCameraNode::on_image, this);
    ROS_INFO("otrack: the rig's per-camera stage on %s, %dx%d", image_sub_.getTopic().c_str(), observer_.width(),
             observer_.height());
  }

 private:
  void on_image(const sensor_msgs::ImageConstPtr& image) {
    try {
      observe(image);
    } catch (const std::exception& e) {  // nothing may leave a ROS callback
      ROS_ERROR_THROTTLE(5.0, "otrack: %s", e.what());
    }
  }

  void observe(const sensor_msgs::ImageConstPtr& image) {
    ++images_;
    if (observations_.getNumSubscribers() == 0 && status_.getNumSubscribers() == 0) return;  // nobody listens
    std::string problem;
    cv::Mat bgr;
    if (static_cast<int>(image->width) != observer_.width() || static_cast<int>(image->height) != observer_.height())
      problem = "the image is " + std::to_string(image->width) + "x" + std::to_string(image->height) +
                ", the camera file is for " + std::to_string(observer_.width()) + "x" + std::to_string(observer_.height());
    if (problem.empty()) std::tie(bgr, problem) = bgr_of(image);
    if (problem.empty() && !observer_.observe(bgr, blobs_)) problem = "the image could not be read";
    diagnostic_msgs::DiagnosticArray status;
    status.header = image->header;
    if (problem.empty()) {
      ++observed_;
      observations_.publish(blob_message(blobs_, image->header));
    } else {
      ROS_ERROR_THROTTLE(5.0, "otrack: %s", problem.c_str());
    }
    status.status.push_back(camera_status(::ros::this_node::getName(), image_sub_.getTopic(), problem, images_, observed_));
    status_.publish(status);
  }

  ::ros::NodeHandle nh_, pnh_;
  RigCameraObserver observer_;
  image_transport::ImageTransport it_;
  image_transport::Subscriber image_sub_;
  ::ros::Publisher observations_, status_;
  std::vector<BlobValues> blobs_;
  std::uint64_t images_ = 0, observed_ = 0;
};

class RigFusionNode {
 public:
  RigFusionNode(::ros::NodeHandle nh, ::ros::NodeHandle pnh) : nh_(std::move(nh)), pnh_(std::move(pnh)) {
    const std::string tool = detail::required_param(pnh_, "tool", "tool.yaml");
    std::vector<std::string> cameras, topics;
    if (!list_param(pnh_, "cameras", cameras) || cameras.size() < 2)
      throw std::runtime_error("~cameras: the rig's camera files, 2 or more, the first the reference "
                               "(_cameras:=\"[camera_0.yaml, camera_1.yaml]\")");
    if (!list_param(pnh_, "observations", topics) || topics.size() != cameras.size())
      throw std::runtime_error("~observations: one topic per camera, in the order of ~cameras (got " +
                               std::to_string(topics.size()) + " for " + std::to_string(cameras.size()) + " cameras)");
    fusion_.emplace(tool, cameras, pnh_.param("range_min_mm", 0.0), pnh_.param("range_max_mm", 0.0));
    const double tolerance_s = pnh_.param("tolerance_s", 0.004);
    wait_s_ = pnh_.param("wait_s", 0.1);
    if (!(tolerance_s >= 0.0 && tolerance_s < 1.0))
      throw std::runtime_error("~tolerance_s: expected 0 to 1 s (the frames of one instant lie this close), got " +
                               std::to_string(tolerance_s));
    if (!(wait_s_ >= 0.0 && wait_s_ <= 10.0))
      throw std::runtime_error("~wait_s: expected 0 to 10 s, got " + std::to_string(wait_s_));
    tolerance_ns_ = static_cast<std::uint64_t>(std::llround(tolerance_s * 1e9));
    pnh_.param<std::string>("frame_id", frame_id_, "");
    pnh_.param("camera_timeout_s", camera_timeout_s_, 1.0);
    pose_ = pnh_.advertise<geometry_msgs::PoseStamped>(fusion_->tool_name() + "/pose", 100);
    pose_cov_ = pnh_.advertise<geometry_msgs::PoseWithCovarianceStamped>(fusion_->tool_name() + "/pose_with_covariance", 100);
    status_ = pnh_.advertise<diagnostic_msgs::DiagnosticArray>("status", 100);
    tf_ = nh_.advertise<tf2_msgs::TFMessage>("/tf", 100);
    cameras_.resize(cameras.size());
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      cameras_[c].topic = topics[c];
      cameras_[c].sub = nh_.subscribe<sensor_msgs::PointCloud>(
          topics[c], 100, [this, c](const sensor_msgs::PointCloudConstPtr& m) { on_observation(m, c); });
    }
    timer_ = nh_.createWallTimer(::ros::WallDuration(0.005), &RigFusionNode::on_timer, this);
    ROS_INFO("otrack: fusing %zu cameras' blobs for %s", cameras.size(), fusion_->tool_name().c_str());
  }

  // What the run gave: bundles, tracked, the latency from the images' stamp to the pose (the
  // hop through ROS and the work of both halves: median and p95 of the bundles every camera
  // came to, and of those fused after ~wait_s without some), each camera's misses.
  [[nodiscard]] std::string summary() const {
    const auto quantiles = [](std::vector<double> l) {
      std::sort(l.begin(), l.end());
      const auto at = [&](double q) {
        return l.empty() ? 0.0 : l[static_cast<std::size_t>(q * static_cast<double>(l.size() - 1) + 0.5)];
      };
      char text[96];
      std::snprintf(text, sizeof text, "%zu, median %.2f ms, p95 %.2f ms", l.size(), at(0.5), at(0.95));
      return std::string(text);
    };
    char text[96];
    std::snprintf(text, sizeof text, "%llu bundles fused, %llu tracked", static_cast<unsigned long long>(bundles_),
                  static_cast<unsigned long long>(tracked_));
    std::string out = std::string(text) + "; latency from the images' stamp to the pose: every camera " +
                      quantiles(latencies_ms_[0]) + "; cameras missing " + quantiles(latencies_ms_[1]);
    for (const Camera& cam : cameras_)
      out += "\n  " + cam.topic + ": " + std::to_string(cam.observations) + " observations, " +
             std::to_string(cam.missed) + " bundles missed, " + std::to_string(cam.late) + " late, " +
             std::to_string(cam.bad) + " unreadable";
    return out;
  }

 private:
  struct Camera {
    std::string topic;
    ::ros::Subscriber sub;
    ::ros::WallTime last;
    std::uint64_t observations = 0, missed = 0, late = 0, bad = 0;
  };
  struct Bundle {
    std::vector<std::optional<std::vector<BlobValues>>> views;
    std::size_t in = 0;
    ::ros::WallTime first;
    ::ros::Time stamp;  // the reference camera's, else the first camera's that came
    bool reference = false;
  };

  // Nothing may leave a ROS callback: an exception would end the node.
  void on_observation(const sensor_msgs::PointCloudConstPtr& m, std::size_t c) {
    try {
      observe(m, c);
    } catch (const std::exception& e) {
      ROS_ERROR_THROTTLE(5.0, "otrack: %s: %s", cameras_[c].topic.c_str(), e.what());
    }
  }

  void observe(const sensor_msgs::PointCloudConstPtr& m, std::size_t c) {
    Camera& cam = cameras_[c];
    cam.last = ::ros::WallTime::now();
    ++cam.observations;
    std::vector<BlobValues> blobs;
    if (const std::string problem = blobs_of(*m, blobs); !problem.empty()) {
      ++cam.bad;
      ROS_ERROR_THROTTLE(5.0, "otrack: %s: %s", cam.topic.c_str(), problem.c_str());
      return;
    }
    if (c == 0) reference_frame_ = m->header.frame_id;
    const std::uint64_t stamp = m->header.stamp.toNSec();
    // Time going back by more than a second (a recording played again): start over.
    if (fused_any_ && stamp + 1'000'000'000ULL < last_fused_) {
      ROS_WARN("otrack: the blobs' stamps went back in time (a recording played again?): the bundles start over");
      bundles_by_stamp_.clear();
      fused_any_ = false;
    }
    if (fused_any_ && stamp <= last_fused_ + tolerance_ns_) {  // its bundle was fused without it
      ++cam.late;
      return;
    }
    // The bundle within the tolerance of this stamp, or a new one.
    auto it = bundles_by_stamp_.lower_bound(stamp > tolerance_ns_ ? stamp - tolerance_ns_ : 0);
    if (it == bundles_by_stamp_.end() || it->first > stamp + tolerance_ns_) {
      Bundle b;
      b.views.resize(cameras_.size());
      b.first = cam.last;
      it = bundles_by_stamp_.emplace(stamp, std::move(b)).first;
    }
    Bundle& b = it->second;
    if (!b.views[c]) ++b.in;
    b.views[c] = std::move(blobs);
    if (c == 0 || (!b.reference && b.in == 1)) {
      b.stamp = m->header.stamp;
      b.reference = c == 0;
    }
    if (b.in == cameras_.size()) flush_through(it->first);
  }

  // Fuses every bundle up to `stamp`, in order (the older ones without their missing cameras).
  void flush_through(std::uint64_t stamp) {
    while (!bundles_by_stamp_.empty() && bundles_by_stamp_.begin()->first <= stamp) {
      auto node = bundles_by_stamp_.extract(bundles_by_stamp_.begin());
      fuse(node.key(), node.mapped());
    }
  }

  void on_timer(const ::ros::WallTimerEvent&) {
    try {
      tick();
    } catch (const std::exception& e) {
      ROS_ERROR_THROTTLE(5.0, "otrack: %s", e.what());
    }
  }

  void tick() {
    const ::ros::WallTime now = ::ros::WallTime::now();
    while (!bundles_by_stamp_.empty() && (now - bundles_by_stamp_.begin()->second.first).toSec() >= wait_s_)
      flush_through(bundles_by_stamp_.begin()->first);
    // Cameras that stopped: said on ~status, twice a second.
    if ((now - last_status_).toSec() >= 0.5) {
      last_status_ = now;
      std::string silent;
      for (const Camera& cam : cameras_)
        if (cam.observations == 0 || (now - cam.last).toSec() > camera_timeout_s_) silent += (silent.empty() ? "" : ", ") + cam.topic;
      if (!silent.empty()) {
        ROS_WARN_THROTTLE(5.0, "otrack: no blobs from %s", silent.c_str());
        diagnostic_msgs::DiagnosticArray status;
        status.header.stamp = ::ros::Time::now();
        status.status.push_back(rig_status(silent));
        status_.publish(status);
      }
    }
  }

  diagnostic_msgs::DiagnosticStatus rig_status(const std::string& missing) const {
    diagnostic_msgs::DiagnosticStatus s;
    s.name = ::ros::this_node::getName() + ": cameras";
    s.level = missing.empty() ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::WARN;
    s.message = missing.empty() ? "every camera's blobs came" : "missing: " + missing;
    s.values.push_back(key_value("missing", missing));
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
      const Camera& cam = cameras_[c];
      s.values.push_back(key_value("camera" + std::to_string(c), cam.topic + ": " + std::to_string(cam.observations) +
                                                                  " observations, " + std::to_string(cam.missed) +
                                                                  " bundles missed, " + std::to_string(cam.late) +
                                                                  " late, " + std::to_string(cam.bad) + " unreadable"));
    }
    return s;
  }

  void fuse(std::uint64_t stamp, const Bundle& b) {
    std::vector<const std::vector<BlobValues>*> views(b.views.size(), nullptr);
    std::string missing;
    for (std::size_t c = 0; c < views.size(); ++c) {
      if (b.views[c]) {
        views[c] = &*b.views[c];
      } else {
        ++cameras_[c].missed;
        missing += (missing.empty() ? "" : ", ") + cameras_[c].topic;
      }
    }
    const PoseValues v = fusion_->fuse(views, stamp);
    ++bundles_;
    fused_any_ = true;
    last_fused_ = stamp;
    // The pose is in the reference camera's frame, whichever cameras saw the tool.
    std_msgs::Header header;
    header.stamp = b.stamp;
    header.frame_id = !frame_id_.empty() ? frame_id_ : reference_frame_;
    diagnostic_msgs::DiagnosticArray status;
    status.header = header;
    if (v.tracked && header.frame_id.empty()) {
      ROS_WARN_THROTTLE(5.0, "otrack: no frame_id for the reference camera yet (no blobs from %s): set ~frame_id",
                        cameras_[0].topic.c_str());
    } else if (v.tracked) {
      pose_.publish(pose_stamped(v, header));
      pose_cov_.publish(pose_with_covariance(v, header));
      tf2_msgs::TFMessage tf;
      tf.transforms.push_back(transform(header, v.tool, v.position_m, v.orientation_xyzw));
      tf.transforms.push_back(transform(header, v.tool + "_tip", v.tip_m, v.orientation_xyzw));
      tf_.publish(tf);
    }
    const double latency_ms = (::ros::Time::now() - header.stamp).toSec() * 1e3;
    auto& latencies = latencies_ms_[missing.empty() ? 0 : 1];
    if (latencies.size() < kLatencySamples) latencies.push_back(latency_ms);  // the first ones: bounded memory
    if (v.tracked) ++tracked_;
    diagnostic_msgs::DiagnosticStatus s = tool_status(v, ::ros::this_node::getName(), latency_ms);
    s.values.push_back(key_value("cameras_used", std::to_string(fusion_->cameras_used())));
    s.values.push_back(key_value("tip_error_expected_mm", std::to_string(fusion_->tip_error_expected_mm())));
    s.values.push_back(key_value("waited_ms", std::to_string((::ros::WallTime::now() - b.first).toSec() * 1e3)));
    status.status.push_back(s);
    status.status.push_back(rig_status(missing));
    status_.publish(status);
  }

  ::ros::NodeHandle nh_, pnh_;
  std::optional<RigFusion> fusion_;
  std::vector<Camera> cameras_;
  std::map<std::uint64_t, Bundle> bundles_by_stamp_;
  ::ros::Publisher pose_, pose_cov_, status_, tf_;
  ::ros::WallTimer timer_;
  std::uint64_t tolerance_ns_ = 0, last_fused_ = 0, bundles_ = 0, tracked_ = 0;
  static constexpr std::size_t kLatencySamples = 100000;
  std::vector<double> latencies_ms_[2];  // bundles every camera came to; bundles with cameras missing
  std::string reference_frame_;           // the frame_id of camera 0's blobs
  bool fused_any_ = false;
  double wait_s_ = 0.1, camera_timeout_s_ = 1.0;
  std::string frame_id_;
  ::ros::WallTime last_status_;
};

}  // namespace otrack::ros1
