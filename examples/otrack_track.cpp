// otrack-track: tracks a tool through a recording and writes its trajectory and a log.
//
//   otrack-track --camera camera.yaml --tool tool.yaml --input session.mp4
//                --tum out.tum --csv out.csv [--range 200 500]
//                [--igtl-server 18944 | --igtl slicer-host:18944] [--igtl-name Stylus]
//
// The method follows from the tool file's marker kind: otrack::sphere_tracker, or for
// planar markers otrack::aruco_tracker (OpenCV's ArUco detector) or otrack::apriltag_tracker
// (libapriltag: --detector apriltag, and the default where otrack::planar_detector_for says
// so, for tools whose markers are all AprilTag families, which OpenCV 4.6 decodes poorly).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <otrack/aruco.hpp>
#include <otrack/otrack.hpp>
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
  const otrack::VideoSource& source = std::get<0>(tracker.stages());  // what it said about the input
  if (source.ended_early()) std::printf("warning  %s\n", source.last_problem().c_str());
  if (summary.frames() > 0 && summary.lost(otrack::LostReason::bad_frame) == summary.frames()) {
    std::printf("error    no frame could be read (is the camera file's image size the recording's?)\n");
    return 1;
  }
  const bool complete = failure.empty() && report.reason != otrack::StopReason::stop_requested;
  return complete ? 0 : 1;
}

// What the command line asked to be written or streamed.
struct Outputs {
  std::string tum, csv;
#ifdef OTRACK_HAS_IGTL
  std::optional<otrack::IgtlOptions> igtl;
#endif
};

// The method's pipeline followed by the sinks the command line asked for.
template <class Method>
int track(Method method, const otrack::Tool& tool, const char* name, const Outputs& outputs, std::uint64_t max_frames) {
  using otrack_examples::MaybeSink;
  MaybeSink<otrack::TumWriter> tum_sink;
  MaybeSink<otrack::CsvLog> csv_sink;
  if (!outputs.tum.empty()) tum_sink.sink.emplace(outputs.tum);
  if (!outputs.csv.empty()) csv_sink.sink.emplace(outputs.csv);
#ifdef OTRACK_HAS_IGTL
  MaybeSink<otrack::IgtlSink> igtl_sink;
  if (outputs.igtl) igtl_sink.sink.emplace(tool.name, *outputs.igtl);
  auto tracker = std::move(method) | std::move(csv_sink) | std::move(tum_sink) | std::move(igtl_sink) |
                 otrack_examples::RunSummary{};
  const int status = run(tracker, tool, name, max_frames);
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
  auto tracker = std::move(method) | std::move(csv_sink) | std::move(tum_sink) | otrack_examples::RunSummary{};
  return run(tracker, tool, name, max_frames);
#endif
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
  std::string camera_path, tool_path, input, tum, csv;
  double fps = 0.0;
  std::uint64_t max_frames = 0;
  app.add_option("--camera", camera_path, "camera file (OpenCV YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--tool", tool_path, "tool file (YAML)")->required()->check(CLI::ExistingFile);
  app.add_option("--input", input, "video file, image pattern (frames/frame_%05d.png) or folder")->required();
  app.add_option("--fps", fps, "frame rate of an image sequence (default: the video's, or 30)");
  app.add_option("--tum", tum, "write the trajectory (TUM: timestamp tx ty tz qx qy qz qw)");
  app.add_option("--csv", csv, "write the per-frame log (CSV)");
  app.add_option("--max-frames", max_frames, "stop after this many frames (0: all)");
  std::string detector = "auto";
  app.add_option("--detector", detector,
                 "planar markers: aruco (OpenCV), apriltag (libapriltag), or auto (apriltag for AprilTag families)")
      ->check(CLI::IsMember({"auto", "aruco", "apriltag"}));
  std::vector<double> range_mm;
  app.add_option("--range", range_mm,
                 "the tool's working range, mm from the camera: MIN MAX (sizes the sphere method's blob bounds and "
                 "coarse grid; default 100 2000)")
      ->expected(2);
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
  CLI11_PARSE(app, argc, argv);
  Outputs outputs;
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

  try {
    const auto camera = otrack::load_camera(camera_path);
    const auto tool = otrack::load_tool(tool_path);
    otrack::VideoSource source(input, fps);
    source.expect_size(camera.width(), camera.height());  // a frame of another size would be tracked with the wrong K
    otrack_examples::install_stop_on_signal();
    switch (tool.kind) {
      case otrack::MarkerKind::spheres: {
        // The range sizes the blob bounds and the coarse grid: the nearer the far end, the
        // coarser the grid and the faster the frame.
        otrack::SphereMethodOptions options;
        if (range.set()) options.range = {range.min_mm, range.max_mm};
        options.windows.enabled = !no_windows;
        return track(otrack::sphere_tracker(std::move(source), camera, tool, options), tool, "spheres", outputs,
                     max_frames);
      }
      case otrack::MarkerKind::aruco: {
        const bool apriltag = detector == "apriltag" ||
                              (detector == "auto" && otrack::planar_detector_for(tool) == otrack::PlanarDetector::apriltag);
#ifdef OTRACK_HAS_APRILTAG
        if (apriltag) {
          otrack::AprilTagMethodOptions options;
          if (range.set()) options.range = {range.min_mm, range.max_mm};
          return track(otrack::apriltag_tracker(std::move(source), camera, tool, options), tool, "apriltag", outputs,
                       max_frames);
        }
#else
        if (apriltag && detector == "apriltag") {
          std::fprintf(stderr, "otrack-track: --detector apriltag: this build has no libapriltag (apt-get install libapriltag-dev, then rebuild)\n");
          return 2;
        }
#endif
        otrack::ArucoMethodOptions options;
        if (range.set()) options.range = {range.min_mm, range.max_mm};
        return track(otrack::aruco_tracker(std::move(source), camera, tool, options), tool, "aruco", outputs, max_frames);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-track: %s\n", e.what());
    return 2;
  }
  return 0;
}
