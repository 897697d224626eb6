// otrack-ros-rig: a camera rig spread over processes (or machines), on ROS 1 (docs/ros.md).
//
//   otrack-ros-rig camera __name:=cam0 image:=/cam0/image_raw _tool:=tool.yaml _camera_file:=camera_0.yaml
//       one per camera: the rig method's per-camera stage; its blobs on ~observations
//   otrack-ros-rig fusion _tool:=tool.yaml _cameras:="[camera_0.yaml, camera_1.yaml, ...]"
//                         _observations:="[/cam0/observations, /cam1/observations, ...]"
//       the rig method's 3D stages on the blobs of each instant: ~<tool>/pose, tf, ~status
//   otrack-ros-rig publish --camera camera_0.yaml --input cam0/frame_%05d.png --topic /cam0/image_raw
//                          [--camera ... --input ... --topic ...] [--fps 30]
//       recordings as a synchronised rig of live cameras: each instant's images and
//       camera_info, all stamped with the time they are sent
//
// Without a roscore each says so and waits for one; a wrong parameter or file ends it with exit 2.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#pragma GCC diagnostic ignored "-Wnull-dereference"  // CLI11 under GCC 12 (see otrack_track.cpp)
#include <CLI/CLI.hpp>

#include <otrack/ros/rig_nodes.hpp>

#include "common/ros_master.hpp"

namespace {

namespace r1 = otrack::ros1;

int publish(int argc, char** argv) {
  CLI::App app{"otrack-ros-rig publish: recordings as a synchronised rig of live cameras"};
  std::vector<std::string> cameras, inputs, topics, frame_ids;
  double fps = 30.0, wait_s = 30.0;
  std::uint64_t max_frames = 0;
  std::string stamps_path;
  app.add_option("--camera", cameras, "a camera file (repeat: one per camera, in order)")->required();
  app.add_option("--input", inputs, "its recording (video, image pattern or folder)")->required();
  app.add_option("--topic", topics, "its image topic (default /camK/image_raw; camera_info beside it)");
  app.add_option("--frame-id", frame_ids, "its frame_id (default camK)");
  app.add_option("--fps", fps, "instants per second")->check(CLI::PositiveNumber);
  app.add_option("--wait", wait_s, "seconds to wait for a subscriber on every image topic before starting (0: none)");
  app.add_option("--max-frames", max_frames, "stop after this many instants (0: all)");
  app.add_option("--stamps", stamps_path,
                 "write each instant's stamp here: 'index recording_time_s stamp_s' (to pair the poses with the "
                 "recording's truth)");
  CLI11_PARSE(app, argc, argv);
  if (inputs.size() != cameras.size() || (!topics.empty() && topics.size() != cameras.size()) ||
      (!frame_ids.empty() && frame_ids.size() != cameras.size())) {
    std::fprintf(stderr, "otrack-ros-rig publish: give one --input (and --topic, --frame-id if any) per --camera\n");
    return 2;
  }
  for (std::size_t c = topics.size(); c < cameras.size(); ++c) topics.push_back("/cam" + std::to_string(c) + "/image_raw");
  for (std::size_t c = frame_ids.size(); c < cameras.size(); ++c) frame_ids.push_back("cam" + std::to_string(c));
  std::vector<r1::RecordingReader> readers;
  std::vector<r1::CameraInfoValues> infos;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    readers.emplace_back(inputs[c], fps);
    infos.push_back(r1::RosTracker::camera_info_of(cameras[c]));
  }
  ::ros::NodeHandle nh;
  std::vector<::ros::Publisher> images, camera_infos;
  for (const std::string& t : topics) {
    images.push_back(nh.advertise<sensor_msgs::Image>(t, 100));
    camera_infos.push_back(nh.advertise<sensor_msgs::CameraInfo>(r1::camera_info_topic_beside(t), 100));
  }
  const ::ros::WallTime give_up = ::ros::WallTime::now() + ::ros::WallDuration(wait_s);
  for (const ::ros::Publisher& p : images)
    while (wait_s > 0.0 && p.getNumSubscribers() == 0) {
      if (::ros::WallTime::now() > give_up || !::ros::ok()) {
        std::fprintf(stderr, "otrack-ros-rig publish: nobody subscribed to %s within %g s\n", p.getTopic().c_str(), wait_s);
        return 1;
      }
      ::ros::WallDuration(0.05).sleep();
    }
  ::ros::WallDuration(0.3).sleep();  // the connections' handshakes
  std::FILE* stamps = nullptr;
  if (!stamps_path.empty() && !(stamps = std::fopen(stamps_path.c_str(), "w"))) {
    std::fprintf(stderr, "otrack-ros-rig publish: --stamps %s: cannot write\n", stamps_path.c_str());
    return 2;
  }
  ::ros::WallRate rate(fps);
  std::uint64_t sent = 0;
  std::vector<cv::Mat> frames(cameras.size());
  for (; ::ros::ok() && (max_frames == 0 || sent < max_frames); ++sent) {
    double t = 0.0;
    bool all = true;
    for (std::size_t c = 0; c < readers.size(); ++c) all = readers[c].next(frames[c], t) && all;
    if (!all) break;
    std_msgs::Header header;
    header.stamp = ::ros::Time::now();  // the instant's, as a hardware-triggered rig's driver stamps it
    if (stamps) std::fprintf(stamps, "%llu %.6f %u.%09u\n", static_cast<unsigned long long>(sent), t, header.stamp.sec,
                             header.stamp.nsec);
    for (std::size_t c = 0; c < readers.size(); ++c) {
      header.frame_id = frame_ids[c];
      camera_infos[c].publish(r1::camera_info_message(infos[c], header));
      if (!frames[c].empty()) images[c].publish(cv_bridge::CvImage(header, "bgr8", frames[c]).toImageMsg());
    }
    rate.sleep();
  }
  if (stamps) std::fclose(stamps);
  ::ros::WallDuration(1.0).sleep();  // the last messages leave before the process ends
  std::printf("otrack-ros-rig publish: %llu instants of %zu cameras at %g Hz\n", static_cast<unsigned long long>(sent),
              cameras.size(), fps);
  return sent > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const char* modes = "camera, fusion or publish";
  if (argc < 2 || (std::strcmp(argv[1], "camera") != 0 && std::strcmp(argv[1], "fusion") != 0 &&
                   std::strcmp(argv[1], "publish") != 0)) {
    std::fprintf(stderr, "otrack-ros-rig: the first argument is the part to run: %s (docs/ros.md)\n", modes);
    return 2;
  }
  const std::string mode = argv[1];
  // The part's own arguments after the program's name, as ROS and CLI11 expect them.
  std::vector<char*> args{argv[0]};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  otrack_examples::wait_for_master(("otrack-ros-rig " + mode).c_str(), n, args.data());
  try {
    if (mode == "publish") {
      ::ros::init(n, args.data(), "otrack_rig_publish", ::ros::init_options::AnonymousName);
      return publish(n, args.data());
    }
    ::ros::init(n, args.data(), mode == "camera" ? "otrack_rig_camera" : "otrack_rig_fusion");
    if (mode == "camera") {
      r1::RigCameraNode node(::ros::NodeHandle(), ::ros::NodeHandle("~"));
      ::ros::spin();
    } else {
      r1::RigFusionNode node(::ros::NodeHandle(), ::ros::NodeHandle("~"));
      ::ros::spin();
      std::printf("otrack-ros-rig fusion: %s\n", node.summary().c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-ros-rig %s: %s\n", mode.c_str(), e.what());
    return 2;
  }
  return 0;
}
