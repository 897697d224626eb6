#pragma once
// rosbag as a source and a sink (C++17, ROS 1):
//
//   BagImages   reads an image topic and its camera_info from a bag, in the bag's order, with
//               the images' own stamps: a recording replayed without a roscore;
//   BagPoses    writes what the tracking node publishes (poses, poses with covariance, tf,
//               status) into a bag, on the node's topic names: `rosbag play` replays it.
//
// Errors are std::runtime_error naming the bag and the topic.

#include <optional>
#include <set>
#include <string>
#include <vector>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <tf2_msgs/TFMessage.h>

#include <otrack/ros/ros_messages.hpp>
#include <otrack/ros/tracker_bridge.hpp>

namespace otrack::ros1 {

class BagImages {
 public:
  struct Item {
    sensor_msgs::ImageConstPtr image;
    sensor_msgs::CameraInfoConstPtr info;  // the latest camera_info before it (null: none yet)
  };

  // `info_topic` empty: image_topic's sibling camera_info (/camera/image_raw -> /camera/camera_info).
  BagImages(const std::string& path, std::string image_topic, std::string info_topic = {})
      : path_(path), image_topic_(std::move(image_topic)), info_topic_(std::move(info_topic)) {
    if (info_topic_.empty()) info_topic_ = camera_info_topic_beside(image_topic_);
    try {
      bag_.open(path, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      throw std::runtime_error(path + ": cannot open as a bag: " + e.what());
    }
    view_.addQuery(bag_, rosbag::TopicQuery(std::vector<std::string>{image_topic_, info_topic_}));
    std::set<std::string> images;
    for (const rosbag::ConnectionInfo* c : view_.getConnections())
      if (c->topic == image_topic_) {
        if (c->datatype != "sensor_msgs/Image")
          throw std::runtime_error(path + ": topic " + image_topic_ + " holds " + c->datatype +
                                   ", not sensor_msgs/Image");
        images.insert(c->topic);
      }
    if (images.empty()) {
      std::string topics;
      rosbag::View all(bag_);
      for (const rosbag::ConnectionInfo* c : all.getConnections()) topics += " " + c->topic + " (" + c->datatype + ")";
      throw std::runtime_error(path + ": no topic " + image_topic_ + "; the bag has" + (topics.empty() ? " none" : topics));
    }
    it_ = view_.begin();
  }

  // The next image, with the latest camera_info; nullopt at the end.
  std::optional<Item> next() {
    for (; it_ != view_.end(); ++it_) {
      const rosbag::MessageInstance& m = *it_;
      if (m.getTopic() == info_topic_) {
        if (auto info = m.instantiate<sensor_msgs::CameraInfo>()) info_ = info;
        continue;
      }
      if (auto image = m.instantiate<sensor_msgs::Image>()) {
        ++it_;
        // Its camera_info may come right after it at the same time (a bag has no order
        // between messages of one time on two topics).
        if (it_ != view_.end() && it_->getTopic() == info_topic_ && it_->getTime() == m.getTime()) {
          if (auto info = it_->instantiate<sensor_msgs::CameraInfo>()) info_ = info;
          ++it_;
        }
        return Item{image, info_};
      }
    }
    return std::nullopt;
  }

  [[nodiscard]] const std::string& info_topic() const { return info_topic_; }

 private:
  std::string path_, image_topic_, info_topic_;
  rosbag::Bag bag_;
  rosbag::View view_;
  rosbag::View::iterator it_;
  sensor_msgs::CameraInfoConstPtr info_;
};

class BagPoses {
 public:
  // `ns`: the topics' namespace, as the node's private one (/otrack).
  BagPoses(const std::string& path, std::string ns) : path_(path), ns_(std::move(ns)) {
    try {
      bag_.open(path, rosbag::bagmode::Write);
    } catch (const rosbag::BagException& e) {
      throw std::runtime_error(path + ": cannot write a bag: " + e.what());
    }
  }

  // One frame's results at its image's header, and the camera's status.
  void write(const std::vector<PoseValues>& poses, const std_msgs::Header& header,
             const diagnostic_msgs::DiagnosticStatus& camera, const std::string& node) {
    const ::ros::Time t = header.stamp;
    tf2_msgs::TFMessage tf;
    diagnostic_msgs::DiagnosticArray status;
    status.header = header;
    for (const PoseValues& v : poses) {
      if (v.tracked) {
        bag_.write(ns_ + "/" + v.tool + "/pose", t, pose_stamped(v, header));
        bag_.write(ns_ + "/" + v.tool + "/pose_with_covariance", t, pose_with_covariance(v, header));
        tf.transforms.push_back(transform(header, v.tool, v.position_m, v.orientation_xyzw));
        tf.transforms.push_back(transform(header, v.tool + "_tip", v.tip_m, v.orientation_xyzw));
      }
      status.status.push_back(tool_status(v, node, 0.0));
    }
    status.status.push_back(camera);
    if (!tf.transforms.empty()) bag_.write("/tf", t, tf);
    bag_.write(ns_ + "/status", t, status);
  }

  void close() { bag_.close(); }

 private:
  std::string path_, ns_;
  rosbag::Bag bag_;
};

}  // namespace otrack::ros1
