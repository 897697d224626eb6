// otrack-ros-node: otrack as a ROS 1 node. Subscribes to an image topic and its camera_info,
// publishes each tool's pose, pose with covariance, tf and a status (docs/ros.md).
//
//   roscore &
//   otrack-ros-node image:=/camera/image_raw _tool:=/path/sphere_pointer.yaml
//   rostopic echo /otrack/sphere_pointer/pose
//
// Without a roscore it says so and waits for one; without images or camera_info it says so
// on ~status and runs on. A wrong parameter or tool file ends it with exit 2.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include <ros/network.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include <otrack/ros/tracking_node.hpp>

namespace {

// Whether a ROS master answers at `uri` (its getPid call, as ros::master::check makes it).
bool master_answers(const std::string& uri) {
  std::string host;
  std::uint32_t port = 0;
  if (!::ros::network::splitURI(uri, host, port)) return false;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue args, result;
  args[0] = "/otrack_ros_node_check";
  const bool ok = client.execute("getPid", args, result);
  client.close();
  return ok && !client.isFault();
}

}  // namespace

int main(int argc, char** argv) {
  // Asked before ros::init, which already talks to the master (it sets the _param:=
  // arguments) and would only retry in ROS's own words.
  std::string uri = std::getenv("ROS_MASTER_URI") ? std::getenv("ROS_MASTER_URI") : "http://localhost:11311";
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "__master:=", 10) == 0) uri = argv[i] + 10;
  if (!master_answers(uri)) {
    std::fprintf(stderr, "otrack-ros-node: no roscore at %s: waiting for one (start roscore, or set ROS_MASTER_URI)\n",
                 uri.c_str());
    while (!master_answers(uri)) ::ros::WallDuration(0.5).sleep();
    std::fprintf(stderr, "otrack-ros-node: roscore found at %s\n", uri.c_str());
  }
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
