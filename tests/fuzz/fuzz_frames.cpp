// Any image through each method's stages: random sizes (the camera's, smaller, larger, one
// pixel), random pixels, random bytes pasted over a real frame, a bad frame, and each of
// these while the method is tracking (its search windows and feedback in play). A method
// may lose the tool; it must not crash, read outside the image, or return a pose that is
// not finite.
//
// Input: byte 0 the method, bytes 1..4 the size, byte 5 flags (bit 0: track a real frame
// first; bit 1: paste the bytes over the real frame rather than fill a frame with them;
// bit 2: a bad frame), bytes 6..7 where the paste starts; the rest are pixels.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/aruco.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>
#ifdef OTRACK_FUZZ_APRILTAG
#include <otrack/apriltag.hpp>
#endif

namespace {

struct Scene {
  otrack::SceneConfig config;
  cv::Mat frame;  // the first frame, the tool in view
};

// A preset at 640x480 (the same field of view): small frames keep the fuzzer fast.
Scene scene(const char* preset, const char* dictionary = nullptr) {
  Scene s{otrack::scene_preset(preset), {}};
  if (dictionary != nullptr) s.config.tools[0].aruco[0].dictionary = dictionary;
  const otrack::CameraModel base = s.config.rig.at(0);
  const double k = 640.0 / base.width();
  otrack::CameraModel camera(640, 480, base.fx() * k, base.fy() * k, base.cx() * k, base.cy() * k);
  camera.set_distortion(base.distortion().data(), base.distortion_count());
  s.config.rig = {camera};
  otrack::SyntheticSource source(s.config);
  s.frame = source.next()->image.mat().clone();
  return s;
}

otrack::MemorySource<otrack::Bgr8> source_of(const Scene& s) {
  return otrack::MemorySource<otrack::Bgr8>(std::vector<cv::Mat>{s.frame});
}

void check(const otrack::ToolPose& p) {
  if (p.tracked() && (!p.T_camera_tool.matrix().allFinite() || !p.tip_camera.allFinite() || p.markers_used < 1))
    __builtin_trap();
}

otrack::BgrFrame frame_of(cv::Mat& image, std::uint64_t sequence, bool bad) {
  otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(image), {}};
  f.stamp.sequence = sequence;
  f.stamp.timestamp = static_cast<double>(sequence) / 30.0;
  f.stamp.bad_frame = bad;
  return f;
}

// `make()`: a new tracker (each input starts afresh, so a finding replays).
template <class Make>
void run(Make make, Scene& s, const std::uint8_t* data, std::size_t size) {
  auto tracker = make();
  const int width = 1 + (data[1] | data[2] << 8) % 800;  // up to a little more than the camera's
  const int height = 1 + (data[3] | data[4] << 8) % 600;
  const std::uint8_t flags = data[5];
  const std::size_t offset = static_cast<std::size_t>(data[6] | data[7] << 8) * 16;
  const std::uint8_t* pixels = data + 8;
  const std::size_t n = size - 8;
  std::uint64_t sequence = 0;
  if (flags & 1)  // on the tool first: the real frame must be tracked, or the windows are never fuzzed
    tracker.process(frame_of(s.frame, sequence++, false), [](const otrack::ToolPose& p) {
      check(p);
      if (!p.tracked()) __builtin_trap();
    });

  cv::Mat image;
  if (flags & 4) {
    // a bad frame: no pixels
  } else if (flags & 2) {
    image = s.frame.clone();
    auto* dst = image.data;
    const std::size_t total = image.total() * image.elemSize();
    for (std::size_t i = 0; i < n && offset + i < total; ++i) dst[offset + i] = pixels[i];
  } else {
    image.create(height, width, CV_8UC3);
    const std::size_t total = image.total() * image.elemSize();
    for (std::size_t i = 0; i < total; ++i) image.data[i] = n == 0 ? 0 : pixels[i % n];
  }
  tracker.process(frame_of(image, sequence++, (flags & 4) != 0), check);
  tracker.process(frame_of(s.frame, sequence++, false), check);  // and back to a real frame
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 8) return 0;
  static Scene spheres = scene("spheres");
  static Scene planar = scene("aruco");
  // A tracker per input; the sphere method's colour table is built once (a copy of the
  // thresholder shares it: it is immutable). The source is not used.
  static const otrack::HsvThreshold sphere_colour{spheres.config.tools[0].spheres.color};
  const auto sphere_method = [] {
    const auto& tool = spheres.config.tools[0];
    const auto& camera = spheres.config.rig[0];
    const otrack::SphereMethodOptions options;  // what sphere_tracker composes, by hand
    otrack::SpherePoseOptions pose = options.pose;
    pose.min_depth_mm = options.range.min_mm;
    pose.max_depth_mm = options.range.max_mm;
    return source_of(spheres) | otrack::HsvThreshold{sphere_colour} |
           otrack::Blobs{otrack::sphere_blob_limits(tool, camera, pose)} | otrack::SpherePose{tool, camera, pose} |
           otrack::Kalman{options.filter};
  };
  const auto aruco_method = [] {
    return otrack::aruco_tracker(source_of(planar), planar.config.rig[0], planar.config.tools[0]);
  };
#ifdef OTRACK_FUZZ_APRILTAG
  static Scene tag = scene("aruco", "DICT_APRILTAG_36h11");
#endif
  switch (data[0] % 3) {
    case 0: run(sphere_method, spheres, data, size); break;
    case 1: run(aruco_method, planar, data, size); break;
    default:
#ifdef OTRACK_FUZZ_APRILTAG
      run([] { return otrack::apriltag_tracker(source_of(tag), tag.config.rig[0], tag.config.tools[0]); }, tag, data, size);
#endif
      break;
  }
  return 0;
}
