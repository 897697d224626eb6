// otrack-track: tracks a tool through a recording and writes its trajectory and a log.
//
//   otrack-track --camera camera.yaml --tool tool.yaml --input session.mp4
//                --tum out.tum --csv out.csv [--range 200 500]
//
// The method follows from the tool file's marker kind: otrack::sphere_tracker, or for
// planar markers otrack::aruco_tracker (OpenCV's ArUco detector) or otrack::apriltag_tracker
// (libapriltag: --detector apriltag, and the default where otrack::planar_detector_for says
// so, for tools whose markers are all AprilTag families, which OpenCV 4.6 decodes poorly).
#include <algorithm>
#include <cstdio>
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

// The method's pipeline followed by the sinks the command line asked for.
template <class Method>
int track(Method method, const otrack::Tool& tool, const char* name, const std::string& tum, const std::string& csv,
          std::uint64_t max_frames) {
  using otrack_examples::MaybeSink;
  MaybeSink<otrack::TumWriter> tum_sink;
  MaybeSink<otrack::CsvLog> csv_sink;
  if (!tum.empty()) tum_sink.sink.emplace(tum);
  if (!csv.empty()) csv_sink.sink.emplace(csv);
  auto tracker = std::move(method) | std::move(csv_sink) | std::move(tum_sink) | otrack_examples::RunSummary{};
  return run(tracker, tool, name, max_frames);
}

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
  CLI11_PARSE(app, argc, argv);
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
        return track(otrack::sphere_tracker(std::move(source), camera, tool, options), tool, "spheres", tum, csv,
                     max_frames);
      }
      case otrack::MarkerKind::aruco: {
        const bool apriltag = detector == "apriltag" ||
                              (detector == "auto" && otrack::planar_detector_for(tool) == otrack::PlanarDetector::apriltag);
#ifdef OTRACK_HAS_APRILTAG
        if (apriltag) {
          otrack::AprilTagMethodOptions options;
          if (range.set()) options.range = {range.min_mm, range.max_mm};
          return track(otrack::apriltag_tracker(std::move(source), camera, tool, options), tool, "apriltag", tum, csv,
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
        return track(otrack::aruco_tracker(std::move(source), camera, tool, options), tool, "aruco", tum, csv, max_frames);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-track: %s\n", e.what());
    return 2;
  }
  return 0;
}
