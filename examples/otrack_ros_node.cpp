// otrack-ros-node: otrack as a ROS 1 node. Subscribes to an image topic and its camera_info,
// publishes each tool's pose, pose with covariance, tf and a status (docs/ros.md).
//
//   roscore &
//   otrack-ros-node image:=/camera/image_raw _tool:=/path/sphere_pointer.yaml
//   rostopic echo /otrack/sphere_pointer/pose
//
// Without a roscore it says so and waits for one; without images or camera_info it says so
// on ~status and runs on. A wrong parameter or tool file ends it with exit 2.
#include <cstdio>
#include <exception>

#include <otrack/ros/tracking_node.hpp>

#include "common/ros_master.hpp"

int main(int argc, char** argv) {
  otrack_examples::wait_for_master("otrack-ros-node", argc, argv);
  ::ros::init(argc, argv, "otrack");
  try {
    otrack::ros1::TrackingNode node(::ros::NodeHandle(), ::ros::NodeHandle("~"));
    ::ros::spin();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-ros-node: %s\n", e.what());
    return 2;
  }
  return 0;
}
