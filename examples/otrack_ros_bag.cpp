// otrack-ros-bag: rosbag as otrack's source and sink, without a roscore (docs/ros.md).
//
//   otrack-ros-bag write --input frames/frame_%05d.png --camera camera.yaml --out scene.bag
//       a recording into a bag: sensor_msgs/Image (bgr8) and CameraInfo per frame, stamped
//       --start + the frame's time; `rosbag play scene.bag` then feeds otrack-ros-node
//   otrack-ros-bag track --bag scene.bag --tool tool.yaml --out poses.bag [--tum out.tum]
//       tracks the bag's images with their own stamps, and writes what otrack-ros-node
//       publishes (poses, poses with covariance, tf, status) into poses.bag
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#pragma GCC diagnostic ignored "-Wnull-dereference"  // CLI11 under GCC 12 (see otrack_track.cpp)
#include <CLI/CLI.hpp>

#include <otrack/ros/bag_io.hpp>

namespace {

namespace r1 = otrack::ros1;

int write_bag(const std::string& input, const std::string& camera_file, double fps, const std::string& out,
              const std::string& image_topic, const std::string& frame_id, double start_s) {
  r1::RecordingReader reader(input, fps);
  const r1::CameraInfoValues info = r1::RosTracker::camera_info_of(camera_file);
  rosbag::Bag bag;
  try {
    bag.open(out, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error(out + ": cannot write a bag: " + e.what());
  }
  const std::string info_topic = r1::camera_info_topic_beside(image_topic);
  cv::Mat bgr;
  double t = 0.0;
  std::uint32_t seq = 0, written = 0, skipped = 0;
  while (reader.next(bgr, t)) {
    std_msgs::Header header;
    header.seq = seq++;
    header.stamp = ::ros::Time(start_s) + ::ros::Duration(t);  // (start_s + t would round to 0.2 us)
    header.frame_id = frame_id;
    if (bgr.empty()) {  // a frame the recording could not give: not in the bag
      ++skipped;
      continue;
    }
    if (bgr.cols != info.width || bgr.rows != info.height)
      throw std::runtime_error(input + ": frame " + std::to_string(header.seq) + " is " + std::to_string(bgr.cols) +
                               "x" + std::to_string(bgr.rows) + ", the camera file is for " +
                               std::to_string(info.width) + "x" + std::to_string(info.height));
    // camera_info first: a subscriber then has the camera for the image that follows.
    bag.write(info_topic, header.stamp, r1::camera_info_message(info, header));
    bag.write(image_topic, header.stamp, cv_bridge::CvImage(header, "bgr8", bgr).toImageMsg());
    ++written;
  }
  bag.close();
  std::printf("otrack-ros-bag: %u frames into %s (%s, %s)", written, out.c_str(), image_topic.c_str(),
              info_topic.c_str());
  if (skipped > 0) std::printf(", %u unreadable frames left out", skipped);
  std::printf("\n");
  return written > 0 ? 0 : 1;
}

int track_bag(const std::string& path, const std::string& image_topic, const std::string& info_topic,
              const r1::TrackerConfig& config, const std::string& out, const std::string& ns, const std::string& tum) {
  r1::RosTracker tracker(config);
  r1::BagImages images(path, image_topic, info_topic);
  std::unique_ptr<r1::BagPoses> sink;
  if (!out.empty()) sink = std::make_unique<r1::BagPoses>(out, ns);
  std::FILE* tum_file = nullptr;
  if (!tum.empty() && !(tum_file = std::fopen(tum.c_str(), "w"))) throw std::runtime_error(tum + ": cannot write");
  std::uint64_t n = 0, frames = 0, tracked = 0;
  std::string problem;
  while (auto item = images.next()) {
    ++n;
    problem.clear();
    if (!item->info && !tracker.has_camera())
      problem = "no camera_info on " + images.info_topic() + " before this image";
    else if (item->info)
      problem = tracker.set_camera(r1::camera_info_values(*item->info));
    cv::Mat bgr;
    if (problem.empty() && (static_cast<int>(item->image->width) != tracker.width() ||
                            static_cast<int>(item->image->height) != tracker.height()))
      problem = "image " + std::to_string(n) + " is " + std::to_string(item->image->width) + "x" +
                std::to_string(item->image->height) + ", camera_info is for " + std::to_string(tracker.width()) +
                "x" + std::to_string(tracker.height());
    if (problem.empty()) std::tie(bgr, problem) = r1::bgr_of(item->image);
    std::vector<r1::PoseValues> poses;
    if (problem.empty()) {
      poses = tracker.track(bgr, item->image->header.stamp.toNSec());
      ++frames;
    } else {
      std::fprintf(stderr, "otrack-ros-bag: %s: %s\n", path.c_str(), problem.c_str());
    }
    if (sink)
      sink->write(poses, item->image->header, r1::camera_status("otrack-ros-bag", image_topic, problem, n, frames),
                  "otrack-ros-bag");
    if (!poses.empty() && poses[0].tracked) {
      ++tracked;
      if (tum_file) {
        const r1::PoseValues& v = poses[0];
        std::fprintf(tum_file, "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", item->image->header.stamp.toSec(),
                     1e3 * v.position_m[0], 1e3 * v.position_m[1], 1e3 * v.position_m[2], v.orientation_xyzw[0],
                     v.orientation_xyzw[1], v.orientation_xyzw[2], v.orientation_xyzw[3]);
      }
    }
  }
  if (sink) sink->close();
  if (tum_file && std::fclose(tum_file) != 0) throw std::runtime_error(tum + ": cannot write");
  std::printf("otrack-ros-bag: %s: %llu images, %llu tracked frames, the first tool tracked in %llu\n", path.c_str(),
              static_cast<unsigned long long>(n), static_cast<unsigned long long>(frames),
              static_cast<unsigned long long>(tracked));
  return n > 0 && frames == n ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  ::ros::Time::init();  // stamps without a node
  CLI::App app{"otrack-ros-bag: rosbag as otrack's source and sink"};
  app.require_subcommand(1);
  std::string input, camera, out, image_topic = "/camera/image_raw", frame_id = "camera";
  double fps = 0.0, start_s = 1.0e9;
  CLI::App* write = app.add_subcommand("write", "a recording (video, image pattern or folder) into a bag");
  write->add_option("--input", input, "the recording, as otrack-track --input takes it")->required();
  write->add_option("--camera", camera, "its camera file (otrack or ROS camera_info YAML)")->required()->check(CLI::ExistingFile);
  write->add_option("--out", out, "the bag to write")->required();
  write->add_option("--image-topic", image_topic, "the image topic (camera_info beside it)");
  write->add_option("--frame-id", frame_id, "the images' frame_id (the camera's tf frame)");
  write->add_option("--fps", fps, "frame rate of an image sequence (default: the recording's, or 30)");
  write->add_option("--start", start_s, "the first frame's stamp, seconds (ROS time; 0 is not a valid stamp)");

  std::string bag, info_topic, tum, ns = "/otrack";
  r1::TrackerConfig config;
  std::vector<double> range;
  std::vector<std::string> sets;
  bool rectified = false;
  CLI::App* track = app.add_subcommand("track", "track a bag's images; poses and status into a bag");
  track->add_option("--bag", bag, "the bag with the images")->required()->check(CLI::ExistingFile);
  track->add_option("--image-topic", image_topic, "the image topic");
  track->add_option("--camera-info-topic", info_topic, "camera_info (default: beside the image topic)");
  track->add_option("--tool", config.tool_files, "a tool file (repeatable: one tracker per tool)")->required();
  track->add_option("--method", config.method, "the pipeline by name (default: the tool's)");
  track->add_option("--camera", config.camera_file, "a camera file instead of the bag's camera_info");
  track->add_flag("--rectified", rectified, "the images are rectified: camera_info's P, no distortion");
  track->add_option("--range", range, "the working range, mm: MIN MAX")->expected(2);
  track->add_option("--set", sets, "a method parameter, stage.param=value (repeatable)");
  track->add_option("--out", out, "the bag to write the poses and status into");
  track->add_option("--ns", ns, "the output topics' namespace (as the node's private one)");
  track->add_option("--tum", tum, "the first tool's trajectory (TUM, mm, the images' stamps)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (write->parsed()) return write_bag(input, camera, fps, out, image_topic, frame_id, start_s);
    if (range.size() == 2) {
      config.range_min_mm = range[0];
      config.range_max_mm = range[1];
    }
    config.geometry = rectified ? r1::ImageGeometry::rectified : r1::ImageGeometry::raw;
    for (const std::string& s : sets) {
      const auto eq = s.find('=');
      if (eq == std::string::npos || eq == 0) {
        std::fprintf(stderr, "otrack-ros-bag: --set %s: expected stage.param=value\n", s.c_str());
        return 2;
      }
      config.parameters.emplace_back(s.substr(0, eq), s.substr(eq + 1));
    }
    return track_bag(bag, image_topic, info_topic, config, out, ns, tum);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-ros-bag: %s\n", e.what());
    return 2;
  }
}
