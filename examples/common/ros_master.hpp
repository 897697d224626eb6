#pragma once
// Waiting for a ROS master before ros::init, which already talks to it (it sets the
// _param:= arguments) and would only retry in ROS's own words. C++17.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <ros/network.h>
#include <ros/ros.h>
#include <xmlrpcpp/XmlRpcClient.h>

namespace otrack_examples {

// Whether a ROS master answers at `uri` (its getPid call, as ros::master::check makes it).
inline bool master_answers(const std::string& uri) {
  std::string host;
  std::uint32_t port = 0;
  if (!::ros::network::splitURI(uri, host, port)) return false;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue args, result;
  args[0] = "/otrack_master_check";
  // (execute() has no timeout: a port that takes the connection and never answers would
  // hold the program here, as it would hold ros::master::check.)
  const bool ok = client.execute("getPid", args, result);
  client.close();
  return ok && !client.isFault();
}

// The master's URI (ROS_MASTER_URI, or a __master:= argument); says so and waits while none answers.
inline void wait_for_master(const char* program, int argc, char** argv) {
  std::string uri = std::getenv("ROS_MASTER_URI") ? std::getenv("ROS_MASTER_URI") : "http://localhost:11311";
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "__master:=", 10) == 0) uri = argv[i] + 10;
  if (master_answers(uri)) return;
  std::fprintf(stderr, "%s: no roscore at %s: waiting for one (start roscore, or set ROS_MASTER_URI)\n", program,
               uri.c_str());
  while (!master_answers(uri)) ::ros::WallDuration(0.5).sleep();
  std::fprintf(stderr, "%s: roscore found at %s\n", program, uri.c_str());
}

}  // namespace otrack_examples
