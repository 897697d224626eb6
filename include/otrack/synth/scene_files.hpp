#pragma once
// A synthetic scene on disk, in the formats of formats.md, so that any program (otrack's
// own sources and tools, evo, your own) can read it back:
//
//   camera.yaml            the (first) camera; camera_<c>.yaml for every camera of a rig,
//                          camera 0 the reference (formats.md)
//   tool.yaml              the (first) tool;   tool_<k>.yaml for every tool
//   frames/frame_%05d.png  camera 0 (frames_<c>/ for camera c), or frames.avi with `video`
//   groundtruth.tum        T_camera_tool of tool 0 in camera 0, every frame
//                          (groundtruth_cam<c>_tool<k>.tum for the others)
//   visibility.csv         frame,timestamp,camera,tool,fully_visible,visible_mask,partly_visible_mask
//   boxes.csv              image,x,y,w,h: tool 0's image box in camera 0 (core/tool_box.hpp),
//                          frames where it is in view
//   imu.csv                with an IMU (SceneConfig::imu): its samples (formats.md)
//   groundtruth_imu.tum    then also T_camera_tool of tool 0 at every IMU sample's time

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/errors.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/io/tum_writer.hpp>
#include <otrack/synth/imu_simulation.hpp>
#include <otrack/synth/render_frames.hpp>
#include <otrack/synth/scene.hpp>
#include <otrack/synth/synthetic_source.hpp>

namespace otrack {

struct SceneFileOptions {
  std::uint64_t max_frames = 0;  // 0: the scene's frame_count
  bool video = false;            // an MJPG .avi instead of PNG frames (lossy: for demos, not for tests)
};

namespace detail {
inline std::string numbered(const char* stem, std::size_t i, const char* ext) {
  return std::string(stem) + "_" + std::to_string(i) + ext;
}
}  // namespace detail

// Renders the scene and writes it under `dir` (created). Throws FileError on a write failure.
inline void write_scene(const SceneConfig& scene, const std::filesystem::path& dir, SceneFileOptions options = {}) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const std::uint64_t frames = options.max_frames ? std::min(options.max_frames, scene.frame_count) : scene.frame_count;
  // A rig's files as formats.md has them: camera 0 the reference, the others' rotation /
  // translation T_camera_reference (the scene's own rig frame is its centre).
  const Eigen::Isometry3d T_rig_reference = scene.rig.at(0).T_camera_rig().inverse();
  for (std::size_t c = 0; c < scene.rig.size(); ++c) {
    CameraModel camera = scene.rig[c];
    camera.set_T_camera_rig(c == 0 ? Eigen::Isometry3d::Identity() : Eigen::Isometry3d(camera.T_camera_rig() * T_rig_reference));
    save_camera(dir / detail::numbered("camera", c, ".yaml"), camera);
  }
  CameraModel reference = scene.rig.at(0);
  reference.set_T_camera_rig(Eigen::Isometry3d::Identity());
  save_camera(dir / "camera.yaml", reference);
  for (std::size_t k = 0; k < scene.tools.size(); ++k) save_tool(dir / detail::numbered("tool", k, ".yaml"), scene.tools[k]);
  save_tool(dir / "tool.yaml", scene.tools.at(0));

  std::ofstream vis(dir / "visibility.csv");
  if (!vis) throw FileError(dir / "visibility.csv", "cannot open for writing");
  vis << "frame,timestamp,camera,tool,fully_visible,visible_mask,partly_visible_mask\n";
  // The box truth of tool 0 in camera 0, as a detector's training file has it (formats.md):
  // image (relative to this file; a video's frame as frames.avi#index), x, y, w, h in pixels.
  std::ofstream boxes(dir / "boxes.csv");
  if (!boxes) throw FileError(dir / "boxes.csv", "cannot open for writing");
  boxes << "image,x,y,w,h\n";

  for (std::size_t c = 0; c < scene.rig.size(); ++c) {
    std::vector<TumWriter> truth;
    for (std::size_t k = 0; k < scene.tools.size(); ++k)
      truth.emplace_back(c == 0 && k == 0 ? dir / "groundtruth.tum"
                                          : dir / ("groundtruth_cam" + std::to_string(c) + "_tool" + std::to_string(k) + ".tum"));
    const fs::path frame_dir = dir / (c == 0 ? std::string("frames") : "frames_" + std::to_string(c));
    // PNG frames render in parallel (synth/render_frames.hpp); a video's, in order.
    std::vector<FrameTruth> truths;
    if (options.video) {
      cv::VideoWriter video;
      SyntheticSource source(scene, static_cast<int>(c));
      for (std::uint64_t i = 0; i < frames; ++i) {
        const auto frame = source.next();
        if (!frame) break;
        const cv::Mat image = frame->image.mat();
        if (!video.isOpened()) {
          const fs::path file = frame_dir.string() + ".avi";
          if (!video.open(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), scene.fps, image.size()))
            throw FileError(file, "OpenCV cannot write an MJPG video here");
        }
        video.write(image);
        truths.push_back(source.truth());
      }
    } else {
      fs::create_directories(frame_dir);
      truths = render_frames(
          frames, [&] { return SyntheticSource(scene, static_cast<int>(c)); },
          [&](std::uint64_t i, const cv::Mat& image) {
            const fs::path file = frame_dir / detail::frame_file_name(i);
            if (!cv::imwrite(file.string(), image)) throw FileError(file, "cannot write the frame");
          });
    }
    for (std::uint64_t i = 0; i < truths.size(); ++i) {
      const FrameTruth& t = truths[i];
      if (c == 0 && !t.tools.empty() && t.tools[0].box) {
        const Box& b = *t.tools[0].box;
        const std::string file = options.video ? "frames.avi#" + std::to_string(i) : "frames/" + detail::frame_file_name(i);
        char row[96];
        std::snprintf(row, sizeof row, ",%.2f,%.2f,%.2f,%.2f\n", b.x, b.y, b.w, b.h);
        boxes << file << row;
      }
      for (std::size_t k = 0; k < t.tools.size(); ++k) {
        Stamp stamp;
        stamp.timestamp = t.timestamp;
        stamp.sequence = t.sequence;
        const Eigen::Isometry3d& T = t.tools[k].T_camera_tool;
        truth[k].consume(ToolPose::tracked_pose(stamp, T, T.inverse() * t.tools[k].tip_camera, 0));
        vis << t.sequence << ',' << std::to_string(t.timestamp) << ',' << c << ',' << k << ','
            << (t.tools[k].fully_visible ? 1 : 0) << ',' << t.tools[k].visible_mask << ','
            << t.tools[k].partly_visible_mask << '\n';
      }
    }
    for (auto& w : truth) w.close();
  }
  if (!vis.flush()) throw FileError(dir / "visibility.csv", "write error");
  if (!boxes.flush()) throw FileError(dir / "boxes.csv", "write error");
  if (scene.imu.rate_hz > 0.0) {
    std::vector<ImuSample> samples = simulate_imu(scene);
    const double last = scene.timestamp(frames > 0 ? frames - 1 : 0);
    while (!samples.empty() && samples.back().timestamp > last + 1e-9) samples.pop_back();
    write_imu_csv(dir / "imu.csv", samples);
    TumWriter truth(dir / "groundtruth_imu.tum");
    const Trajectory trajectory = scene.trajectory(0);
    for (const ImuSample& sample : samples) {
      Stamp stamp;
      stamp.timestamp = sample.timestamp;
      truth.consume(ToolPose::tracked_pose(stamp, scene_pose_at(scene, trajectory, sample.timestamp),
                                           scene.tools[0].tip, 0));
    }
    truth.close();
  }
}

struct VisibilityRow {
  std::uint64_t frame = 0;
  double timestamp = 0.0;
  int camera = 0, tool = 0;
  bool fully_visible = false;
  std::uint32_t visible_mask = 0, partly_visible_mask = 0;
};

// Reads visibility.csv back. Throws FileError naming the line of a malformed row.
inline std::vector<VisibilityRow> read_visibility(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open for reading");
  std::vector<VisibilityRow> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 || line.empty()) continue;
    for (char& ch : line)
      if (ch == ',') ch = ' ';
    std::istringstream s(line);
    VisibilityRow r;
    int full = 0;
    if (!(s >> r.frame >> r.timestamp >> r.camera >> r.tool >> full >> r.visible_mask >> r.partly_visible_mask))
      throw FileError(path, {}, number, "expected 7 numbers: frame,timestamp,camera,tool,fully_visible,visible_mask,partly_visible_mask");
    r.fully_visible = full != 0;
    rows.push_back(r);
  }
  return rows;
}

}  // namespace otrack
