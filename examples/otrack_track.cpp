// otrack-track: tracks a tool through a recording and writes its trajectory and a log.
//
//   otrack-track --camera camera.yaml --tool tool.yaml --input session.mp4
//                --tum out.tum --csv out.csv [--range 200 500]
//                [--igtl-server 18944 | --igtl slicer-host:18944] [--igtl-name Stylus]
//
// A rig: one --camera / --input pair per camera, in order (2 to 4 cameras; the first is the
// reference, the poses are in its frame, the others' files carry rotation / translation):
//
//   otrack-track --camera cam0.yaml --input cam0/frame_%05d.png
//                --camera cam1.yaml --input cam1/frame_%05d.png ... --tool tool.yaml
//                --tum out.tum --csv out.csv [--threads N]
//
// The method follows from the tool file's marker kind: otrack::sphere_tracker, or for
// planar markers otrack::aruco_tracker (OpenCV's ArUco detector) or otrack::apriltag_tracker
// (libapriltag: --detector apriltag, and the default where otrack::planar_detector_for says
// so, for tools whose markers are all AprilTag families, which OpenCV 4.6 decodes poorly).
// A tool without markers (its file gives an edge model: formats.md) runs the edge method
// (otrack::edge_tracker, docs/edges.md) from --init-pose, or from a learned detector's boxes
// (--init-detector, with --init-pose as the pose prior). A tool with an ArUco marker and an
// edge model runs both: the marker starts the edges, which track (otrack::EdgesWithMarkers,
// the aruco-edges pipeline). --pipeline aruco-klt fuses an ArUco tool's pose with a KLT pose
// on its marker (otrack::MarkersWithKlt), which carries it where the marker is partly hidden.
// --pipeline NAME picks one by name
// (otrack::PipelineMenu: one dispatch per run).
//
// Parameters by name (docs/runtime.md): --list-params prints the method's for a camera and
// a tool (no --input needed); --params file.yaml and --set stage.param=value set them, and a
// value out of range or unknown ends the program with exit 2 before anything is opened:
//
//   otrack-track --camera camera.yaml --tool tool.yaml --list-params
//   otrack-track ... --input session.mp4 --set pose.max_rms_px=1.5 --set windows.enabled=false
//
// An IMU on the tool (docs/runtime.md): --imu imu.csv fuses its samples with the camera's
// poses (otrack::ImuFusion) and writes a pose per sample into --tum: 200 Hz from a 30 Hz camera.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <exception>
#include <stdexcept>
#include <utility>
#include <string>
#include <variant>
#include <vector>

// GCC 12 sees a null dereference in std::vector<std::string>'s reallocation inside CLI11's
// Option::results (a known false positive of its -Wnull-dereference at -O2 and above).
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <otrack/aruco.hpp>
#include <otrack/edges.hpp>
#include <otrack/tracking/markers_with_klt.hpp>
#include <otrack/multiview.hpp>
#include <otrack/otrack.hpp>
#include <otrack/viz/tuning_window.hpp>
#ifdef OTRACK_HAS_APRILTAG
#include <otrack/apriltag.hpp>
#endif
#ifdef OTRACK_HAS_IGTL
#include <otrack/igtl.hpp>
#endif

#include "common/run_summary.hpp"
#include "common/stop_on_signal.hpp"

namespace {

// The tool's working range (mm from the camera); unset: the method's default.
struct Range {
  double min_mm = 0.0, max_mm = 0.0;
  [[nodiscard]] bool set() const { return max_mm > 0.0; }
};

// --imu: the IMU filter after the method (filter/imu_fusion.hpp), its poses at the IMU's
// rate into the --tum file. One type with or without it, so that otrack-track compiles each
// method once; without it, poses pass through untouched.
struct MaybeImu {
  using Fusion = otrack::ImuFusion<otrack::ImuReplay, otrack_examples::MaybeSink<otrack::TumWriter>>;
  std::optional<Fusion> fusion;

  otrack::ToolPose process(const otrack::ToolPose& pose) { return fusion ? fusion->process(pose) : pose; }
  template <class F>
  void for_each_part(F&& f) {
    if (fusion) f(std::string_view{}, *fusion);
  }
  void finalize() noexcept {
    if (fusion) fusion->finalize();
  }
  void close() {
    if (fusion) fusion->close();
  }
  void report() const {
    if (!fusion) return;
    const otrack::ImuFilter& f = fusion->filter();
    std::printf("imu      %llu samples, %llu poses at their times", static_cast<unsigned long long>(fusion->samples()),
                static_cast<unsigned long long>(fusion->poses()));
    if (f.initialized()) {
      const Eigen::Vector3d bg = f.gyro_bias(), ba = f.accel_bias(), g = f.gravity_camera();
      std::printf("; gyro bias %.4f %.4f %.4f rad/s, accel bias %.3f %.3f %.3f m/s^2, gravity %.3f %.3f %.3f m/s^2 "
                  "(camera frame)", bg.x(), bg.y(), bg.z(), ba.x(), ba.y(), ba.z(), g.x(), g.y(), g.z());
    }
    std::printf("\n");
    if (!std::isnan(fusion->imu_missing_since()))
      std::printf("warning  the IMU's samples end at %.3f s: the frames after it have the camera's poses only\n",
                  fusion->imu_missing_since());
  }
};

// What a source said about its input, after the run.
void report_source(const otrack::VideoSource& source) {
  if (source.ended_early()) std::printf("warning  %s\n", source.last_problem().c_str());
  if (source.live())
    std::printf("camera   timestamps from %s\n", source.granted().driver_timestamps ? "the driver (on the steady clock)"
                                                                                   : "the steady clock at arrival");
}
template <std::size_t N>
void report_source(const otrack::RigSource<otrack::VideoSource, N>& rig) {
  for (std::size_t c = 0; c < N; ++c) {
    const otrack::RigCameraStats& st = rig.stats(c);
    std::printf("camera %zu %llu frames", c, static_cast<unsigned long long>(st.frames));
    if (st.missed > 0) std::printf(", missed %llu instants", static_cast<unsigned long long>(st.missed));
    if (st.ended && st.ended_at < rig.bundles())
      std::printf(", its input ended at bundle %llu (the others went on)", static_cast<unsigned long long>(st.ended_at));
    if (!st.error.empty()) std::printf(", failed: %s", st.error.c_str());
    if (rig.camera(c).bad_frames() > 0)
      std::printf(", %llu bad frames", static_cast<unsigned long long>(rig.camera(c).bad_frames()));
    std::printf("\n");
    report_source(rig.camera(c));
  }
  std::printf("skew     at most %.3f ms between the frames of one bundle\n", 1e3 * rig.max_skew_s());
}

// Any tracker (a method from otrack/methods/, then the sinks): runs it and prints its summary.
// Exit status: 0 the input was tracked to its end (bad frames are counted, not fatal); 1 the
// run ended early (the source or an output failed, or SIGINT/SIGTERM), the outputs holding
// every frame up to there.
template <class Tracker>
int run(Tracker& tracker, const otrack::Tool& tool, const char* method, std::uint64_t max_frames) {
  otrack::RunReport report;
  std::string failure;
  try {
    report = tracker.run({}, {.max_frames = max_frames, .stop = &otrack_examples::stop_signal});
    // finalize() flushed without throwing; closing says whether the data reached the files.
    std::apply([](auto&... stage) { (otrack_examples::close_output(stage), ...); }, tracker.stages());
    if (report.reason == otrack::StopReason::source_failed) failure = "the source failed: " + report.error;
  } catch (const std::exception& e) {  // an output failed (disk full, a closed pipe): finalized, then here
    failure = e.what();
  }
  const auto& summary = tracker.template stage<otrack_examples::RunSummary>();
  if (!failure.empty())
    std::printf("otrack-track: %s, %s: failed after %zu frames: %s\n", tool.name.c_str(), method, summary.frames(),
                failure.c_str());
  else
    std::printf("otrack-track: %s, %s: %llu frames in %.2f s (%s)\n", tool.name.c_str(), method,
                static_cast<unsigned long long>(report.frames), report.seconds, otrack::to_string(report.reason));
  summary.print();
  report_source(std::get<0>(tracker.stages()));
  if (summary.frames() > 0 && summary.lost(otrack::LostReason::bad_frame) == summary.frames()) {
    std::printf("error    no frame could be read (is the camera file's image size the recording's?)\n");
    return 1;
  }
  const bool complete = failure.empty() && report.reason != otrack::StopReason::stop_requested;
  return complete ? 0 : 1;
}

// Parameters by name from the command line: a file, single values, or the list.
struct Parameters {
  std::string file;
  std::vector<std::string> sets;  // "stage.param=value"
  bool list = false;
};

// Sets the command line's parameters on the tracker, or lists them. Returns the exit status
// when the program ends here (listed: 0, refused: 2), -1 to go on and track.
template <class Tracker>
int set_parameters(Tracker& tracker, const Parameters& parameters) {
  try {
    if (!parameters.file.empty()) otrack::apply_parameter_file(tracker, parameters.file);
    for (const std::string& set : parameters.sets) {
      const auto eq = set.find('=');
      if (eq == std::string::npos || eq == 0) {
        std::fprintf(stderr, "otrack-track: --set %s: expected stage.param=value\n", set.c_str());
        return 2;
      }
      try {
        tracker.set_parameter(set.substr(0, eq), set.substr(eq + 1));
      } catch (const otrack::ParameterError& e) {
        std::fprintf(stderr, "otrack-track: --set %s: %s\n", set.c_str(), e.what());
        return 2;
      }
    }
  } catch (const otrack::FileError& e) {
    std::fprintf(stderr, "otrack-track: --params: %s\n", e.what());
    return 2;
  }
  if (parameters.list) {
    for (const otrack::ParameterRef& p : tracker.parameters())
      std::printf("%-32s %-6s %-10s %-16s %s\n", p.name.c_str(), std::string(p.type).c_str(),
                  otrack::current_value(p).c_str(), otrack::describe_range(p).c_str(),
                  std::string(p.description).c_str());
    return 0;
  }
  return -1;
}

// The image the current pose is of (the tuning window shows it): the first camera's.
inline const cv::Mat& frame_image(const otrack::VideoSource& source) { return source.last_image(); }
template <std::size_t N>
const cv::Mat& frame_image(const otrack::RigSource<otrack::VideoSource, N>& rig) {
  return rig.camera(0).last_image();
}

// What the command line asked to be written or streamed.
struct Outputs {
  Parameters parameters;
  std::optional<otrack::CameraModel> tune;  // --tune: the tuning window, for this camera
  std::string record;                       // --record: a folder for what the source reads
  std::string tum, csv;
  std::vector<otrack::ImuSample> imu;  // --imu: its samples (the TUM file then has a pose per sample)
  bool rig = false;                    // the CSV's rig columns
#ifdef OTRACK_HAS_IGTL
  std::optional<otrack::IgtlOptions> igtl;
#endif
};

// The method's pipeline followed by the sinks the command line asked for.
template <class Method>
int track(Method method, const otrack::Tool& tool, const char* name, const Outputs& outputs, std::uint64_t max_frames) {
  MaybeImu imu;
  if (!outputs.imu.empty()) {
    // The IMU filter wants the method's poses raw: smoothed ones are not independent.
    try {
      method.set_parameter("filter.smooth", "false");
    } catch (const otrack::ParameterError&) {  // a method without a filter (edges): its poses are raw already
    }
    imu.fusion.emplace(otrack::ImuFilter({}, tool.T_tool_imu, tool.tip), otrack::ImuReplay{outputs.imu},
                       otrack_examples::MaybeSink<otrack::TumWriter>{});
  }
  auto fused = std::move(method) | std::move(imu);
  // Before any output is opened: a refused parameter overwrites no earlier results.
  if (const int status = set_parameters(fused, outputs.parameters); status >= 0) return status;
  if (!outputs.record.empty()) {
    if constexpr (requires { std::get<0>(fused.stages()).record_to(outputs.record); })
      std::get<0>(fused.stages()).record_to(outputs.record);
  }
  using otrack_examples::MaybeSink;
  MaybeSink<otrack::TumWriter> tum_sink;
  MaybeSink<otrack::CsvLog> csv_sink;
  if (!outputs.tum.empty()) {
    if (auto& fusion = fused.template stage<MaybeImu>().fusion)
      fusion->rate_sink().sink.emplace(outputs.tum);
    else
      tum_sink.sink.emplace(outputs.tum);
  }
  if (!outputs.csv.empty())
    csv_sink.sink.emplace(outputs.csv, outputs.rig ? otrack::CsvColumns::rig : otrack::CsvColumns::single_camera);
  MaybeSink<otrack::TuningWindow> tune_sink;
  if (outputs.tune) tune_sink.sink.emplace(*outputs.tune);
  // The window's trackbars post to the tracker, which does not move after this.
  const auto attach_tuning = [](auto& tracker) {
    if (auto& window = tracker.template stage<MaybeSink<otrack::TuningWindow>>().sink)
      window->attach(tracker, [&tracker]() -> const cv::Mat& { return frame_image(std::get<0>(tracker.stages())); });
  };
#ifdef OTRACK_HAS_IGTL
  MaybeSink<otrack::IgtlSink> igtl_sink;
  if (outputs.igtl) igtl_sink.sink.emplace(tool.name, *outputs.igtl);
  auto tracker = std::move(fused) | std::move(csv_sink) | std::move(tum_sink) |
                 std::move(igtl_sink) | std::move(tune_sink) | otrack_examples::RunSummary{};
  attach_tuning(tracker);
  const int status = run(tracker, tool, name, max_frames);
  tracker.template stage<MaybeImu>().report();
  if (const auto& igtl = tracker.template stage<MaybeSink<otrack::IgtlSink>>().sink) {
    const auto st = igtl->stats();
    std::printf("igtl     %llu of %llu poses reached a receiver (%llu with none connected, %llu dropped: receivers "
                "behind); %zu connections\n",
                static_cast<unsigned long long>(st.sent), static_cast<unsigned long long>(st.frames - st.lost_not_sent),
                static_cast<unsigned long long>(st.no_receiver), static_cast<unsigned long long>(st.dropped),
                st.connections);
  }
  return status;
#else
  auto tracker = std::move(fused) | std::move(csv_sink) | std::move(tum_sink) |
                 std::move(tune_sink) | otrack_examples::RunSummary{};
  attach_tuning(tracker);
  const int status = run(tracker, tool, name, max_frames);
  tracker.template stage<MaybeImu>().report();
  return status;
#endif
}

// The rig method over N recordings (one per camera, in the order of the cameras).
template <std::size_t N>
int track_rig(const std::vector<otrack::CameraModel>& cameras, const std::vector<std::string>& inputs, double fps,
              const otrack::Tool& tool, const otrack::RigSphereMethodOptions& options, Outputs outputs,
              std::uint64_t max_frames) {
  auto open = [&](std::size_t c) {
    otrack::VideoSource s = inputs.empty() ? otrack::VideoSource{} : otrack::VideoSource(inputs[c], fps, static_cast<int>(c));
    s.expect_size(cameras[c].width(), cameras[c].height());
    return s;
  };
  auto sources = [&]<std::size_t... K>(std::index_sequence<K...>) {
    return std::array<otrack::VideoSource, N>{open(K)...};
  }(std::make_index_sequence<N>{});
  // Frames of one instant lie within half a frame interval of each other; --threads reads
  // and decodes the cameras' frames at once as well (most of the time on recordings).
  const otrack::RigSyncOptions sync{.tolerance_s = 0.5 / sources[0].fps(), .threads = options.threads.threads};
  outputs.rig = true;
  const std::string name = "spheres, " + std::to_string(N) + " cameras";
  return track(otrack::rig_sphere_tracker(otrack::RigSource{std::move(sources), sync}, cameras, tool, options), tool,
               name.c_str(), outputs, max_frames);
}

// Loads a rig's camera files and checks what the rig method needs of them: the others'
// poses in the rig, and views that overlap. Throws what is wrong, naming the file.
std::vector<otrack::CameraModel> load_rig(const std::vector<std::string>& paths, const otrack::WorkingRange& range) {
  std::vector<otrack::CameraModel> cameras;
  for (std::size_t c = 0; c < paths.size(); ++c) {
    cameras.push_back(otrack::load_camera(paths[c]));
    if (c > 0 && cameras.back().T_camera_rig().isApprox(Eigen::Isometry3d::Identity(), 1e-12))
      throw std::runtime_error(paths[c] + ": no rotation / translation: every camera of a rig but the first needs "
                               "its pose relative to the first (T_camera_reference; otrack-calibrate --rig writes it)");
  }
  if (!cameras[0].T_camera_rig().isApprox(Eigen::Isometry3d::Identity(), 1e-12))
    std::printf("note     %s has a rotation / translation: poses are given in that camera's frame all the same\n",
                paths[0].c_str());
  const otrack::RigGeometry rig(cameras);  // refuses two cameras at one place
  std::vector<int> partners(cameras.size(), 0);
  for (std::size_t a = 0; a < cameras.size(); ++a)
    for (std::size_t b = a + 1; b < cameras.size(); ++b)
      if (rig.share_view(a, b, range.min_mm, range.max_mm)) {
        ++partners[a];
        ++partners[b];
      }
  if (std::all_of(partners.begin(), partners.end(), [](int p) { return p == 0; }))
    throw std::runtime_error("no two cameras share a view between " + std::to_string(static_cast<int>(range.min_mm)) +
                             " and " + std::to_string(static_cast<int>(range.max_mm)) +
                             " mm of the first: nothing can be triangulated (check each file's rotation / translation, "
                             "or --range)");
  for (std::size_t c = 0; c < cameras.size(); ++c)
    if (partners[c] == 0)
      std::printf("warning  %s shares no view with any other camera within the range: it cannot contribute\n",
                  paths[c].c_str());
  return cameras;
}

// Where the frames come from: a recording, or a live camera (and where to record it).
struct Input {
  std::string path;    // a recording; empty with no device: no frames (--list-params)
  std::string device;  // a live camera: index, /dev/videoN or a GStreamer pipeline
  otrack::CameraRequest request;
  double fps = 0.0;
};

// What every one-camera pipeline is made from.
struct MonoSetup {
  const otrack::CameraModel& camera;
  const otrack::Tool& tool;
  Range range;
  Input input;
  std::optional<Eigen::Isometry3d> init_pose;  // --init-pose: where the edge method starts
  bool listing = false;                        // --list-params: nothing will be tracked
  std::optional<otrack::HogModel> init_detector;  // --init-detector: its boxes start the edge method

  [[nodiscard]] otrack::VideoSource source() const {
    otrack::VideoSource s = !input.device.empty() ? otrack::VideoSource::camera(input.device, input.request)
                            : input.path.empty()  ? otrack::VideoSource{}
                                                  : otrack::VideoSource(input.path, input.fps);
    if (s.live()) {
      const otrack::CameraGrant& g = s.granted();
      std::printf("camera   %s: requested %s, granted %dx%d @ %.3g fps (%s)\n", input.device.c_str(),
                  requested(input.request).c_str(), g.width, g.height, g.fps, g.backend.c_str());
      if (g.width > 0 && (g.width != camera.width() || g.height != camera.height()))
        throw std::runtime_error("camera '" + input.device + "' gives " + std::to_string(g.width) + "x" +
                                 std::to_string(g.height) + " frames, the camera file is for " +
                                 std::to_string(camera.width()) + "x" + std::to_string(camera.height()) +
                                 ": --request that size, or calibrate at this one");
    }
    s.expect_size(camera.width(), camera.height());  // a frame of another size would be tracked with the wrong K
    return s;
  }
  static std::string requested(const otrack::CameraRequest& r) {
    if (r.width <= 0 && r.fps <= 0.0) return "the driver's default";
    std::string out = r.width > 0 ? std::to_string(r.width) + "x" + std::to_string(r.height) : std::string("any size");
    if (r.fps > 0.0) out += " @ " + std::to_string(static_cast<int>(r.fps)) + " fps";
    return out;
  }
  template <class Options>
  [[nodiscard]] Options options() const {
    Options o;
    if (range.set()) o.range = {range.min_mm, range.max_mm};
    return o;
  }
};

// The one-camera pipelines, by name (--pipeline): made once, run by one std::visit.
auto mono_pipelines() {
  auto spheres = [](const MonoSetup& s) {
    return otrack::sphere_tracker(s.source(), s.camera, s.tool, s.options<otrack::SphereMethodOptions>());
  };
  auto spheres_whole_frame = [](const MonoSetup& s) {
    auto o = s.options<otrack::SphereMethodOptions>();
    o.windows.enabled = false;
    return otrack::sphere_tracker(s.source(), s.camera, s.tool, o);
  };
  auto aruco = [](const MonoSetup& s) {
    return otrack::aruco_tracker(s.source(), s.camera, s.tool, s.options<otrack::ArucoMethodOptions>());
  };
  auto edges = [](const MonoSetup& s) {
    if (!s.init_pose && !s.listing)
      throw std::invalid_argument("tool '" + s.tool.name + "': the edge method starts from a pose: --init-pose "
                                  "\"tx ty tz qx qy qz qw\" (T_camera_tool, mm, TUM's order) or a TUM file");
    return otrack::edge_tracker(s.source(), s.camera, s.tool, s.init_pose, s.options<otrack::EdgeMethodOptions>());
  };
  // A tool with an ArUco marker and an edge model: the marker method starts the edges and
  // restarts them after a loss; the edges (with KLT) track, also where the marker is hidden.
  // The ArUco method's extractor and pose stage as one stage, for the methods built on it.
  const auto aruco_chain = [](const MonoSetup& s, const otrack::ArucoMethodOptions& o) {
    return otrack::chain(otrack::ArucoExtract{s.tool, s.camera, o.extract},
                         otrack::PlanarPose{s.tool, s.camera, otrack::planar_pose_options(o)});
  };
  auto aruco_edges = [aruco_chain](const MonoSetup& s) {
    return s.source() |
           otrack::EdgesWithMarkers{aruco_chain(s, s.options<otrack::ArucoMethodOptions>()),
                                    otrack::edge_method_tracker(s.camera, s.tool, s.init_pose, s.options<otrack::EdgeMethodOptions>())};
  };
  // ArUco with KLT on the marker (otrack::MarkersWithKlt): the two poses fused, and KLT's
  // alone for a while where the marker is partly hidden and cannot be decoded.
  auto aruco_klt = [aruco_chain](const MonoSetup& s) {
    const auto o = s.options<otrack::ArucoMethodOptions>();
    return s.source() | otrack::MarkersWithKlt{aruco_chain(s, o), s.tool, s.camera} | otrack::Kalman{o.filter};
  };
  auto edges_detector = [](const MonoSetup& s) {
    if (!s.init_detector || !s.init_pose)
      throw std::invalid_argument("tool '" + s.tool.name + "': the edges-detector pipeline needs --init-detector MODEL "
                                  "and --init-pose (the pose prior)");
    return otrack::edge_tracker_with_detector(s.source(), s.camera, s.tool, *s.init_pose, *s.init_detector,
                                              s.options<otrack::EdgeMethodOptions>());
  };
#ifdef OTRACK_HAS_APRILTAG
  auto apriltag = [](const MonoSetup& s) {
    return otrack::apriltag_tracker(s.source(), s.camera, s.tool, s.options<otrack::AprilTagMethodOptions>());
  };
  return otrack::pipeline_menu(otrack::named("spheres", spheres), otrack::named("spheres-whole-frame", spheres_whole_frame),
                               otrack::named("aruco", aruco), otrack::named("apriltag", apriltag), otrack::named("edges", edges),
                               otrack::named("edges-detector", edges_detector), otrack::named("aruco-edges", aruco_edges),
                               otrack::named("aruco-klt", aruco_klt));
#else
  return otrack::pipeline_menu(otrack::named("spheres", spheres), otrack::named("spheres-whole-frame", spheres_whole_frame),
                               otrack::named("aruco", aruco), otrack::named("edges", edges),
                               otrack::named("edges-detector", edges_detector), otrack::named("aruco-edges", aruco_edges),
                               otrack::named("aruco-klt", aruco_klt));
#endif
}

// --init-pose: "tx ty tz qx qy qz qw" (T_camera_tool, mm, TUM's order), or a TUM file whose
// first pose is taken (a recording's groundtruth.tum, a pose written by another tracker).
std::optional<Eigen::Isometry3d> parse_init_pose(const std::string& text, std::string& error) {
  std::string line = text;
  if (std::filesystem::is_regular_file(text)) {
    std::ifstream in(text);
    bool found = false;
    while (std::getline(in, line))
      if (!line.empty() && line[0] != '#') {
        found = true;
        std::istringstream s(line);
        double stamp = 0.0;
        s >> stamp;
        std::getline(s, line);
        break;
      }
    if (!found) {
      error = text + ": no pose in the file";
      return std::nullopt;
    }
  }
  for (char& c : line)
    if (c == ',') c = ' ';
  std::istringstream s(line);
  double v[7];
  for (double& x : v)
    if (!(s >> x) || !std::isfinite(x)) {
      error = "'" + text + "': expected \"tx ty tz qx qy qz qw\" (mm, TUM's order) or a TUM file";
      return std::nullopt;
    }
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    error = "'" + text + "': the quaternion is not of unit length (|q| = " + std::to_string(q.norm()) + ")";
    return std::nullopt;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

#ifdef OTRACK_HAS_IGTL
// "host:port" (the receiver's server) or a bare port (otrack's server); empty on a bad one.
std::optional<otrack::IgtlEndpoint> igtl_endpoint(const std::string& text, otrack::IgtlRole role) {
  otrack::IgtlEndpoint e;
  e.role = role;
  std::string port = text;
  if (role == otrack::IgtlRole::client) {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || colon == 0) return std::nullopt;
    e.host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || p < 1 || p > 65535) return std::nullopt;
  e.port = static_cast<int>(p);
  return e;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"otrack-track: the pose of a tool in every frame of a recording"};
  std::vector<std::string> camera_paths, inputs;
  std::string tool_path, tum, csv;
  double fps = 0.0;
  std::uint64_t max_frames = 0;
  int threads = 0;
  app.add_option("--camera", camera_paths,
                 "camera file (OpenCV YAML); a rig: one per camera, the first the reference, the others with "
                 "rotation / translation")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--tool", tool_path, "tool file (YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--input", inputs,
                 "video file, image pattern (frames/frame_%05d.png) or folder; a rig: one per --camera, in order "
                 "(required but with --list-params)");
  std::string device, request_text, record;
  app.add_option("--device", device,
                 "a live camera instead of --input: an index (0), a V4L2 device (/dev/video0) or a GStreamer pipeline "
                 "ending in appsink ('videotestsrc ! videoconvert ! appsink')");
  app.add_option("--request", request_text, "a live camera: the size and rate to ask for, WxH or WxH@FPS (1280x720@30)");
  app.add_option("--record", record,
                 "write every frame read (PNG) and its timestamp into this folder: --input FOLDER/frame_%05d.png "
                 "replays the session exactly");
  app.add_option("--threads", threads, "a rig: threads for the per-camera work (0: one per core, 1: none in parallel)")
      ->check(CLI::Range(0, 64));
  app.add_option("--fps", fps, "frame rate of an image sequence (default: the video's, or 30)");
  app.add_option("--tum", tum, "write the trajectory (TUM: timestamp tx ty tz qx qy qz qw); with --imu, a pose per IMU sample");
  std::string imu_path;
  app.add_option("--imu", imu_path,
                 "one camera: an IMU on the tool, imu.csv (timestamp,gx,gy,gz,ax,ay,az on the frames' clock, "
                 "formats.md): poses at the IMU's rate, fused with the camera's (the tool file's T_tool_imu places it)")
      ->check(CLI::ExistingFile);
  app.add_option("--csv", csv, "write the per-frame log (CSV)");
  app.add_option("--max-frames", max_frames, "stop after this many frames (0: all)");
  std::string pipeline;
  app.add_option("--pipeline", pipeline,
                 "one camera: the pipeline to run, by name (spheres, spheres-whole-frame, aruco, aruco-klt, apriltag, "
                 "edges, edges-detector, aruco-edges; default: "
                 "the --params file's `pipeline:`, else the tool's: spheres or a planar detector)");
  std::string detector = "auto";
  app.add_option("--detector", detector,
                 "planar markers: aruco (OpenCV), apriltag (libapriltag), or auto (apriltag for AprilTag families)")
      ->check(CLI::IsMember({"auto", "aruco", "apriltag"}));
  std::vector<double> range_mm;
  app.add_option("--range", range_mm,
                 "the tool's working range, mm from the camera: MIN MAX (sizes the sphere method's blob bounds and "
                 "coarse grid; default 100 2000)")
      ->expected(2);
  std::string init_pose_text;
  app.add_option("--init-pose", init_pose_text,
                 "a tool without markers (edge method): the pose to start from, \"tx ty tz qx qy qz qw\" (T_camera_tool, mm, "
                 "TUM's order) or a TUM file whose first pose is taken; a lost track starts from it again");
  std::string init_detector_path;
  app.add_option("--init-detector", init_detector_path,
                 "a tool without markers: a learned detector (otrack-train-detector's model) whose boxes start the edge "
                 "method and restart it after a loss; --init-pose is then the pose prior (the tool's rough turn; its "
                 "position need not be near)");
  bool no_windows = false;
  app.add_flag("--no-windows", no_windows,
               "spheres: search every frame whole (default: only windows around the predicted spheres while tracked)");
  std::string igtl_client, igtl_server, igtl_name;
  bool igtl_status = false;
  auto* igtl_opt = app.add_option("--igtl", igtl_client,
                                  "stream poses over OpenIGTLink to a receiver's server, HOST:PORT (3D Slicer's "
                                  "connector in server mode)");
  app.add_option("--igtl-server", igtl_server,
                 "stream poses over OpenIGTLink as a server on PORT (18944: Slicer's and PLUS's default)")
      ->excludes(igtl_opt);
  app.add_option("--igtl-name", igtl_name,
                 "the tool's OpenIGTLink frame name (default: from the tool's name, sphere_pointer -> SpherePointer); "
                 "device names are <name>ToTracker and <name>TipToTracker, at most 20 characters");
  app.add_flag("--igtl-status", igtl_status,
               "while the tool is lost, send a STATUS message (else nothing, as PLUS's 'send valid transforms only')");
  bool tune = false;
  app.add_flag("--tune", tune,
               "one camera: a tuning window (the frame, the pose, a trackbar for each parameter: a moved one applies "
               "from the next frame); needs a display");
  Parameters parameters;
  app.add_option("--params", parameters.file, "set the method's parameters from a YAML file (stage.param: value)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", parameters.sets, "set one of the method's parameters, stage.param=value (repeatable; after "
                                           "--params)");
  app.add_flag("--list-params", parameters.list,
               "print the method's parameters for this camera and tool, one per line: stage.param type value range "
               "description (after --params and --set), and exit");
  CLI11_PARSE(app, argc, argv);
  Outputs outputs;
  outputs.parameters = parameters;
  outputs.tum = tum;
  outputs.csv = csv;
  if (!igtl_client.empty() || !igtl_server.empty()) {
#ifdef OTRACK_HAS_IGTL
    const bool client = !igtl_client.empty();
    const auto endpoint = igtl_endpoint(client ? igtl_client : igtl_server,
                                        client ? otrack::IgtlRole::client : otrack::IgtlRole::server);
    if (!endpoint) {
      std::fprintf(stderr, "otrack-track: %s %s: expected %s\n", client ? "--igtl" : "--igtl-server",
                   client ? igtl_client.c_str() : igtl_server.c_str(), client ? "HOST:PORT" : "a port, 1 to 65535");
      return 2;
    }
    otrack::IgtlOptions o;
    o.endpoint = *endpoint;
    o.tool_frame = igtl_name;
    o.content.status_when_lost = igtl_status;
    outputs.igtl = o;
#else
    std::fprintf(stderr, "otrack-track: --igtl: this build has no libopenigtlink (apt-get install libopenigtlink-dev, then rebuild)\n");
    return 2;
#endif
  }
  Range range;
  if (!range_mm.empty()) {
    range = {range_mm[0], range_mm[1]};
    if (!(range.min_mm > 0.0 && range.min_mm < range.max_mm)) {
      std::fprintf(stderr, "otrack-track: --range %g %g: expected 0 < MIN < MAX (millimetres)\n", range.min_mm, range.max_mm);
      return 2;
    }
  }
  // OpenCV's warnings about a frame (a decoder's complaint) would repeat what VideoSource
  // says once, naming the file.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);

  if (inputs.empty() && device.empty() && !parameters.list) {
    std::fprintf(stderr, "otrack-track: --input (or --device) is required\n");
    return 2;
  }
  if (!device.empty() && (!inputs.empty() || camera_paths.size() > 1)) {
    std::fprintf(stderr, "otrack-track: --device: one live camera, instead of --input (a rig reads recordings)\n");
    return 2;
  }
  if (tune && camera_paths.size() > 1) {
    std::fprintf(stderr, "otrack-track: --tune: one camera (a rig's parameters: --list-params, --set)\n");
    return 2;
  }
  if (!imu_path.empty() && (camera_paths.size() > 1 || !device.empty())) {
    std::fprintf(stderr, "otrack-track: --imu: one camera's recording (the samples' timestamps must be on its frames' "
                 "clock, which a rig's fusion or a live camera's is not here)\n");
    return 2;
  }
  if (!imu_path.empty()) {
    try {
      outputs.imu = otrack::read_imu_csv(imu_path);
    } catch (const otrack::FileError& e) {
      std::fprintf(stderr, "otrack-track: --imu: %s\n", e.what());
      return 2;
    }
  }
  if (!record.empty() && camera_paths.size() > 1) {
    std::fprintf(stderr, "otrack-track: --record: one camera's frames (a rig's recordings are recordings already)\n");
    return 2;
  }
  otrack::CameraRequest request;
  if (!request_text.empty()) {
    int w = 0, h = 0, f = 0, used = 0, used_fps = 0;
    const int n = std::sscanf(request_text.c_str(), "%dx%d%n@%d%n", &w, &h, &used, &f, &used_fps);
    const bool whole = (n == 2 && used == static_cast<int>(request_text.size())) ||
                       (n == 3 && used_fps == static_cast<int>(request_text.size()) && f > 0);
    if (!whole || w <= 0 || h <= 0) {
      std::fprintf(stderr, "otrack-track: --request %s: expected WxH or WxH@FPS, like 1280x720@30\n",
                   request_text.c_str());
      return 2;
    }
    request = {w, h, static_cast<double>(f)};
  }
  if (!inputs.empty() && camera_paths.size() != inputs.size()) {
    std::fprintf(stderr, "otrack-track: %zu --camera and %zu --input: give one --input per --camera, in the same order\n",
                 camera_paths.size(), inputs.size());
    return 2;
  }
  if (camera_paths.size() > 4) {
    std::fprintf(stderr, "otrack-track: %zu cameras: this program tracks rigs of 2 to 4 (otrack::rig_sphere_tracker "
                 "takes up to 8 in your own program)\n", camera_paths.size());
    return 2;
  }

  try {
    const auto tool = otrack::load_tool(tool_path);
    if (camera_paths.size() > 1) {
      if (tool.kind != otrack::MarkerKind::spheres) {
        std::fprintf(stderr, "otrack-track: %s: a rig tracks sphere tools; this tool carries %s\n", tool_path.c_str(),
                     tool.kind == otrack::MarkerKind::none ? "no markers (its edge model is tracked by one camera)"
                                                           : "planar markers");
        return 2;
      }
      if (!pipeline.empty()) {
        std::fprintf(stderr, "otrack-track: --pipeline %s: a rig runs the rig sphere method (its parameters are "
                     "branchN.* and rig.*: --list-params)\n", pipeline.c_str());
        return 2;
      }
      otrack::RigSphereMethodOptions options;
      if (range.set()) options.range = {range.min_mm, range.max_mm};
      options.threads.threads = threads;
      const auto cameras = load_rig(camera_paths, options.range);
      otrack_examples::install_stop_on_signal();
      switch (cameras.size()) {
        case 2: return track_rig<2>(cameras, inputs, fps, tool, options, outputs, max_frames);
        case 3: return track_rig<3>(cameras, inputs, fps, tool, options, outputs, max_frames);
        default: return track_rig<4>(cameras, inputs, fps, tool, options, outputs, max_frames);
      }
    }
    const auto camera = otrack::load_camera(camera_paths[0]);
    // The tool's own method unless --pipeline names one: spheres, or for planar markers
    // OpenCV's ArUco detector or libapriltag (--detector, and the default where
    // otrack::planar_detector_for says so).
    if (pipeline.empty() && !parameters.file.empty()) pipeline = otrack::pipeline_named_in(parameters.file);
    std::optional<Eigen::Isometry3d> init_pose;
    if (!init_pose_text.empty()) {
      std::string error;
      init_pose = parse_init_pose(init_pose_text, error);
      if (!init_pose) {
        std::fprintf(stderr, "otrack-track: --init-pose %s\n", error.c_str());
        return 2;
      }
    }
    if (pipeline.empty()) {
      if (tool.kind == otrack::MarkerKind::none) {
        pipeline = init_detector_path.empty() ? "edges" : "edges-detector";
      } else if (tool.kind == otrack::MarkerKind::spheres) {
        pipeline = no_windows ? "spheres-whole-frame" : "spheres";
      } else {
        const bool apriltag = detector == "apriltag" || (detector == "auto" && otrack::planar_detector_for(tool) ==
                                                                                   otrack::PlanarDetector::apriltag);
        pipeline = apriltag ? "apriltag" : (tool.model.empty() ? "aruco" : "aruco-edges");
      }
    }
    const auto menu = mono_pipelines();
    if (!menu.contains(pipeline)) {
      std::fprintf(stderr, "otrack-track: --pipeline %s: %s\n", pipeline.c_str(),
                   pipeline == "apriltag" ? "this build has no libapriltag (apt-get install libapriltag-dev, then rebuild)"
                                          : ("expected one of " + menu.list()).c_str());
      return 2;
    }
    // Listing the parameters opens no camera.
    Input input{inputs.empty() ? std::string() : inputs[0], parameters.list ? std::string() : device, request, fps};
    if (tune) outputs.tune = camera;
    outputs.record = record;
    std::optional<otrack::HogModel> init_detector;
    if (!init_detector_path.empty()) init_detector = otrack::load_hog_model(init_detector_path);
    auto method = menu.make(pipeline, MonoSetup{camera, tool, range, input, init_pose, parameters.list, init_detector});
    otrack_examples::install_stop_on_signal();
    return std::visit([&](auto& m) { return track(std::move(m), tool, pipeline.c_str(), outputs, max_frames); }, method);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-track: %s\n", e.what());
    return 2;
  }
  return 0;
}
