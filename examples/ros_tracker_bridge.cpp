// The C++20 half of otrack's ROS 1 programs: otrack's trackers behind the seam of
// otrack/ros/tracker_bridge.hpp (the ROS half is C++17: ROS 1's messages are not C++20).
#include <otrack/ros/tracker_bridge_impl.hpp>
