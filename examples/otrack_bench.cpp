// otrack-bench: tracking methods and stage combinations side by side, on the same input.
//
//   otrack-bench                                   # the 'spheres' scene, fused / unfused / mott
//   otrack-bench --scene occluded --methods fused,mott --out bench-out
//   otrack-bench --camera cam.yaml --tool tool.yaml --input session.mp4 [--truth gt.tum]
//   otrack-bench --scene aruco                     # a planar tool: aruco (and apriltag)
//
// The input is decoded (a scene rendered) once, into memory, and every method then replays
// those same frames in turn (one at a time: CPU and memory are the process's), so that no
// method pays for decoding and all see exactly the same pixels; the decoding's own time is
// printed once. It prints a table — FPS, latency median and p95, CPU %, peak RSS and, where
// the scene has ground truth, the accuracy — and the per-stage latencies; it writes the
// figures as JSON (bench.json) and the plots (process_usage.png, tracking_error.png,
// stage_latency.png) into the --out folder. Long runs show their progress: a bar on a
// terminal, plain lines otherwise.
//
// The methods (the replay of the decoded frames is timed as "source (decoded once)" in each):
//   fused              HsvThreshold | Blobs (fused, decimated) | SpherePose | Kalman
//   unfused            HsvThreshold | (mask written) | Blobs | SpherePose | Kalman
//   mott               the MOTT-style baseline: cvtColor + inRange | findContours |
//                      solvePnPRansac | cv::KalmanFilter, virtual modules (bench/mott_baseline.hpp)
//   fused+overlay      fused, with the overlay drawing every frame (in memory)
//   fused+overlay-off  fused, with the overlay's taps and a disabled overlay in the pipeline
//   aruco              planar markers: otrack::aruco_tracker (OpenCV's ArUco detector)
//   aruco-whole-frame  the same, every frame searched whole (no search windows)
//   apriltag           planar markers: otrack::apriltag_tracker (libapriltag), where built in
//
// The default methods follow from the tool: fused, unfused, mott for spheres; aruco,
// aruco-whole-frame (and apriltag, for AprilTag families) for planar markers. A recording is scored against
// --truth (TUM, line i the pose of frame i) as a scene is against its own truth.
//
// The core is run_bench(), which the tests call; main() only parses the command line.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <otrack/aruco.hpp>
#include <otrack/metrics.hpp>
#include <otrack/otrack.hpp>
#include <otrack/sources/decoded_frames.hpp>
#include <otrack/synth.hpp>
#include <otrack/viz.hpp>
#ifdef OTRACK_HAS_APRILTAG
#include <otrack/apriltag.hpp>
#endif

#include "mott_baseline.hpp"

namespace otrack_bench {

struct Config {
  std::string scene = "spheres";                 // a scene preset, when no --input
  std::string camera, tool, input;               // a recording instead
  double fps = 0.0;                              // of an image sequence (0: the video's, or 30)
  std::vector<std::string> methods;              // empty: the tool's (default_methods)
  std::string truth;                             // a recording's ground truth (TUM), optional
  std::uint64_t frames = 0;                      // decoded, and given to each method (0: the whole input)
  double seconds = 0.0;                          // per method (0: no limit)
  std::filesystem::path out = "otrack-bench-output";
  bool plots = true;
  bool terminal = false;                         // progress as a bar (else plain lines)
  bool quiet = false;                            // no progress at all
};

inline std::vector<std::string> sphere_method_names() {
  return {"fused", "unfused", "mott", "fused+overlay", "fused+overlay-off"};
}
inline std::vector<std::string> planar_method_names() {
#ifdef OTRACK_HAS_APRILTAG
  return {"aruco", "aruco-whole-frame", "apriltag"};
#else
  return {"aruco", "aruco-whole-frame"};
#endif
}
inline std::vector<std::string> method_names() {
  std::vector<std::string> all = sphere_method_names();
  for (std::string& m : planar_method_names()) all.push_back(std::move(m));
  return all;
}
// What is compared when --methods is not given.
inline std::vector<std::string> default_methods(const otrack::Tool& tool) {
  if (tool.kind == otrack::MarkerKind::spheres) return {"fused", "unfused", "mott"};
  std::vector<std::string> planar = {"aruco", "aruco-whole-frame"};
#ifdef OTRACK_HAS_APRILTAG
  // libapriltag decodes AprilTag families only.
  if (otrack::planar_detector_for(tool) == otrack::PlanarDetector::apriltag) planar.push_back("apriltag");
#endif
  return planar;
}

// A sink between threshold and blobs keeps them apart: the mask is written (unfused).
struct KeepMask {
  void consume(const otrack::MaskFrame&) const {}
};
static_assert(otrack::Sink<KeepMask, otrack::MaskFrame>);
static_assert(!std::is_polymorphic_v<KeepMask>);

// The MOTT-style baseline as one stage of an otrack pipeline, its modules timed one by one
// (the baseline's own classes, called in its order; the stage itself has no virtuals).
class MottStage {
 public:
  MottStage(const otrack::Tool& tool, const otrack::CameraModel& camera)
      : tool_(tool),
        modules_(std::make_shared<Modules>(tool, camera)) {}

  otrack::ToolPose process(const otrack::BgrFrame& frame) {
    Modules& m = *modules_;
    m.data.image = frame.image.mat();
    m.data.timestamp = frame.stamp.timestamp;
    time(m.threshold, 0);
    time(m.contours, 1);
    time(m.pose, 2);
    time(m.filter, 3);
    return mott::to_tool_pose(m.data, tool_, frame.stamp);
  }

  [[nodiscard]] std::vector<otrack::StageTiming> stage_timings() const {
    static const char* const kNames[4] = {"  mott threshold (cvtColor+inRange)", "  mott contours", "  mott pnp ransac",
                                          "  mott kalman"};
    std::vector<otrack::StageTiming> out;
    for (std::size_t i = 0; i < 4; ++i) out.push_back({kNames[i], otrack::summarize(modules_->durations_ms[i])});
    return out;
  }

 private:
  struct Modules {
    Modules(const otrack::Tool& tool, const otrack::CameraModel& camera)
        : threshold(tool.spheres.color), contours(4.0f), pose(tool, camera) {
      for (auto& d : durations_ms) d.reserve(10'000);
    }
    mott::HsvThresholding threshold;
    mott::ContourExtraction contours;
    mott::PnpRansacPose pose;
    mott::KalmanFiltering filter;
    mott::FrameData data;
    std::vector<double> durations_ms[4];
  };

  template <class Module>
  void time(Module& module, std::size_t i) {
    const auto t0 = std::chrono::steady_clock::now();
    module.execute(modules_->data);
    modules_->durations_ms[i].push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }

  otrack::Tool tool_;
  std::shared_ptr<Modules> modules_;  // the modules are not movable; the stage is
};
static_assert(otrack::StageFor<MottStage, otrack::BgrFrame>);
static_assert(!std::is_polymorphic_v<MottStage>);

// What is tracked: a scene (with its truth) or a recording.
struct Input {
  std::optional<otrack::SceneConfig> scene;
  otrack::CameraModel camera;
  otrack::Tool tool;
  std::string label;
  std::vector<otrack::FrameTruth> truths;  // empty for a recording
  std::uint64_t total = 0;                 // frames each method sees (0: unknown)
};

inline Input load_input(const Config& c) {
  Input in;
  if (!c.input.empty()) {
    if (c.camera.empty() || c.tool.empty()) throw std::invalid_argument("--input needs --camera and --tool");
    in.camera = otrack::load_camera(c.camera);
    in.tool = otrack::load_tool(c.tool);
    in.label = "recording " + c.input;
    in.total = c.frames;
    if (!c.truth.empty()) {
      in.truths = otrack::truths_from_tum(otrack::read_tum(c.truth), in.tool.tip);
      in.label += ", scored against " + c.truth;
    }
  } else {
    otrack::SceneConfig scene = otrack::scene_preset(c.scene);
    if (c.frames != 0 && c.frames < scene.frame_count) scene.frame_count = c.frames;
    in.camera = scene.rig.at(0);
    in.tool = scene.tools.at(0);
    in.truths = otrack::scene_truths(scene);
    in.total = scene.frame_count;
    in.label = "scene '" + c.scene + "' (" + std::to_string(in.camera.width()) + "x" +
               std::to_string(in.camera.height()) + ", " + std::to_string(scene.frame_count) + " frames)";
    in.scene = std::move(scene);
  }
  if (!c.truth.empty() && c.input.empty()) throw std::invalid_argument("--truth scores a recording (--input); a scene has its own");
  return in;
}

using Decoded = otrack::DecodedFrames<otrack::Bgr8>;

// Runs `method` over the decoded frames.
inline otrack::MethodRun run_method(const std::string& method, const Input& in, const Decoded& frames,
                                    const otrack::MeasureOptions& options, otrack::OverlayFeed& feed,
                                    cv::Mat& overlay_image) {
  using namespace otrack;
  const auto make_source = [&] { return timed("source (decoded once)", frames.replay()); };
  const Tool& tool = in.tool;
  const CameraModel& camera = in.camera;
  const BlobLimits limits = sphere_blob_limits(tool, camera);
  const std::span<const FrameTruth> truths = in.truths;
  if (method == "fused")
    return measure_method(method, "HsvThreshold | Blobs (fused, decimation " + std::to_string(limits.decimation) + ") | SpherePose | Kalman",
                          make_source() | HsvThreshold{tool.spheres.color} | timed("threshold+blobs (fused)", Blobs{limits}) |
                              timed("pose", SpherePose{tool, camera}) | timed("filter", Kalman{}),
                          truths, options);
  if (method == "unfused")
    return measure_method(method, "HsvThreshold | (mask written) | Blobs | SpherePose | Kalman",
                          make_source() | timed("threshold (mask)", HsvThreshold{tool.spheres.color}) | KeepMask{} |
                              timed("blobs", Blobs{limits}) | timed("pose", SpherePose{tool, camera}) |
                              timed("filter", Kalman{}),
                          truths, options);
  if (method == "mott")
    return measure_method(method, "MOTT-style OpenCV modules: cvtColor+inRange | findContours | solvePnPRansac | cv::KalmanFilter",
                          make_source() | timed("mott (all modules)", MottStage{tool, camera}), truths, options);
  if (method == "fused+overlay" || method == "fused+overlay-off") {
    const bool on = method == "fused+overlay";
    OverlayOptions o{.enabled = on, .output = OverlayOutput::memory, .label = method};
    auto run = measure_method(
        method, std::string("fused, with FrameTap | BlobTap taps and an Overlay ") + (on ? "drawing every frame" : "disabled"),
        make_source() | FrameTap{&feed} | HsvThreshold{tool.spheres.color} |
            timed("threshold+blobs (fused)", Blobs{limits}) | BlobTap{&feed} | timed("pose", SpherePose{tool, camera}) |
            timed("filter", Kalman{}) | timed("overlay", Overlay{camera, &feed, o}),
        truths, options, [&](auto& pipeline) {
          // The last image the overlay drew (Timed<Overlay> is the method's last stage).
          auto& timed_overlay = pipeline.template stage<Timed<Overlay>>();
          if (!timed_overlay.stage().image().empty()) overlay_image = timed_overlay.stage().image().clone();
        });
    return run;
  }
  if (method == "aruco" || method == "aruco-whole-frame") {
    ArucoMethodOptions o;
    o.extract.search_windows = method == "aruco";
    return measure_method(method, method == "aruco" ? "ArucoExtract (search windows) | PlanarPose | Kalman"
                                                    : "ArucoExtract (every frame whole) | PlanarPose | Kalman",
                          time_each_stage(aruco_tracker(make_source(), camera, tool, o)), truths, options);
  }
#ifdef OTRACK_HAS_APRILTAG
  if (method == "apriltag")
    return measure_method(method, "AprilTagExtract (libapriltag) | PlanarPose | Kalman",
                          time_each_stage(apriltag_tracker(make_source(), camera, tool)), truths, options);
#endif
  throw std::invalid_argument("unknown method '" + method + "'");
}

// The whole benchmark: runs every method, prints the tables to `out` (progress too, unless
// quiet), writes bench.json and the plots into config.out. Returns the exit code.
inline int run_bench(const Config& config, std::ostream& out, std::ostream& err,
                     otrack::ComparisonReport* report_out = nullptr) {
  try {
    Input in = load_input(config);
    const std::vector<std::string> methods = config.methods.empty() ? default_methods(in.tool) : config.methods;
    for (const std::string& m : methods) {
      bool known = false;
      for (const std::string& n : method_names()) known = known || n == m;
      if (!known) {
        std::string names;
        for (const std::string& n : method_names()) names += (names.empty() ? "" : ", ") + n;
        err << "otrack-bench: unknown method '" << m << "'; valid: " << names << '\n';
        return 2;
      }
      const auto& fitting = in.tool.kind == otrack::MarkerKind::spheres ? sphere_method_names() : planar_method_names();
      if (std::find(fitting.begin(), fitting.end(), m) == fitting.end()) {
        std::string names;
        for (const std::string& n : fitting) names += (names.empty() ? "" : ", ") + n;
        err << "otrack-bench: method '" << m << "' does not track '" << in.tool.name << "' ("
            << (in.tool.kind == otrack::MarkerKind::spheres ? "spheres" : "planar markers") << "); its methods: " << names
            << '\n';
        return 2;
      }
    }
    // Decoded (rendered) once: every method replays the same frames.
    const auto decode = [&](auto&& source) {
      Decoded d = Decoded::read(source, {.max_frames = config.frames});
      if (!d.problem().empty()) err << "otrack-bench: the input ended early: " << d.problem() << '\n';
      return d;
    };
    const Decoded frames = in.scene ? decode(otrack::SyntheticSource{*in.scene})
                                    : decode(otrack::VideoSource{config.input, config.fps});
    if (frames.size() == 0) {
      err << "otrack-bench: " << in.label << ": no frame could be read\n";
      return 2;
    }
    otrack::ComparisonReport report;
    report.input = in.label;
    report.frames = frames.size();
    report.decode_seconds = frames.seconds();
    report.decoded_mib = static_cast<double>(frames.bytes()) / (1024.0 * 1024.0);
    in.total = frames.size();
    char line[160];
    std::snprintf(line, sizeof line, "%zu frames %s once in %.2f s (%.1f ms a frame), %.0f MiB kept", frames.size(),
                  in.scene ? "rendered" : "decoded", frames.seconds(), 1e3 * frames.seconds() / static_cast<double>(frames.size()),
                  report.decoded_mib);
    out << "otrack-bench: " << in.label << "; " << line << "; the methods replay them one after another\n";

    otrack::OverlayFeed feed;
    cv::Mat overlay_image;
    for (const std::string& method : methods) {
      otrack::Progress progress(out, method, in.total, config.terminal);
      otrack::MeasureOptions options;
      options.limits = {.max_frames = config.frames, .max_seconds = config.seconds};
      options.performance.expected_frames = in.total != 0 ? static_cast<std::size_t>(in.total) : 10'000;
      options.performance.sample_period_s = 0.1;
      if (!config.quiet) options.on_frame = [&](std::uint64_t done) { progress.update(done); };
      otrack::MethodRun run = run_method(method, in, frames, options, feed, overlay_image);
      if (!config.quiet) progress.finish();
      report.methods.push_back(std::move(run));
    }

    out << '\n' << otrack::format_comparison_table(report) << '\n' << otrack::format_stage_table(report);
    std::filesystem::create_directories(config.out);
    if (config.plots) {
      otrack::write_comparison_plots(report, config.out);
      if (!overlay_image.empty()) {
        const std::filesystem::path p = config.out / "overlay.png";
        otrack::write_png(p, overlay_image);
        report.plots.push_back(p.string());
      }
      out << "\nplots:\n";
      for (const std::string& p : report.plots) out << "  " << p << '\n';
    }
    const std::filesystem::path json_path = config.out / "bench.json";
    nlohmann::json j = report;
    std::ofstream f(json_path);
    f << j.dump(2) << '\n';
    f.close();
    if (!f) {
      err << "otrack-bench: cannot write " << json_path.string() << '\n';
      return 2;
    }
    out << "json:\n  " << json_path.string() << '\n';
    if (report_out != nullptr) *report_out = std::move(report);
    return 0;
  } catch (const std::exception& e) {
    err << "otrack-bench: " << e.what() << '\n';
    return 2;
  }
}

}  // namespace otrack_bench

#ifndef OTRACK_BENCH_NO_MAIN
#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
  CLI::App app{"otrack-bench: tracking methods side by side (FPS, latency, CPU, memory, accuracy), with plots"};
  otrack_bench::Config c;
  std::string out = c.out.string();
  app.add_option("--scene", c.scene, "scene preset (spheres, occluded, ...) when no --input")->capture_default_str();
  app.add_option("--camera", c.camera, "camera file of a recording (OpenCV YAML)")->check(CLI::ExistingFile);
  app.add_option("--tool", c.tool, "tool file of a recording (YAML)")->check(CLI::ExistingFile);
  app.add_option("--input", c.input, "a recording instead of a scene: video, frames/frame_%05d.png or a folder");
  app.add_option("--fps", c.fps, "frame rate of an image sequence");
  app.add_option("--methods", c.methods,
                 "methods to compare: spheres fused, unfused, mott, fused+overlay, fused+overlay-off; planar markers "
                 "aruco, aruco-whole-frame, apriltag (default: fused,unfused,mott or aruco,aruco-whole-frame,apriltag)")
      ->delimiter(',');
  app.add_option("--truth", c.truth, "a recording's ground truth, TUM (line i: frame i), to score it against")
      ->check(CLI::ExistingFile);
  app.add_option("--frames", c.frames, "frames to decode once and give to every method (0: the whole input, up to 8 GiB decoded)");
  app.add_option("--seconds", c.seconds, "seconds per method at most (0: no limit)");
  app.add_option("--out", out, "folder for bench.json and the plots")->capture_default_str();
  app.add_flag("--no-plots", [&](std::int64_t) { c.plots = false; }, "write no plots");
  app.add_flag("--quiet", c.quiet, "no progress output");
  CLI11_PARSE(app, argc, argv);
  c.out = out;
  c.terminal = otrack::stdout_is_terminal();
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  cv::setNumThreads(1);  // one thread for every method: the comparison is per core
  return otrack_bench::run_bench(c, std::cout, std::cerr);
}
#endif
