// otrack-demo: the sphere method on otrack's built-in synthetic scenes, no camera needed.
//
// It tracks a four-sphere pointer along a known trajectory, scores every pose against the
// renderer's ground truth, runs the occlusion scene to count false poses, and times the
// fused pipeline against the plain-OpenCV composition (MOTT-style) on the same frames.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <otrack/aruco.hpp>
#include <otrack/metrics.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>
#include <otrack/viz.hpp>

#include "common/run_summary.hpp"
#include "mott_baseline.hpp"

namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

// Each pose scored against the scene's ground truth by the library's metric (otrack's one
// definition of a false pose: docs/metrics.md).
using SceneAccuracy = otrack::AccuracyMetrics<std::vector<otrack::FrameTruth>>;

// The working range of the built-in scenes (250-450 mm), with margin: the method sizes its
// blob bounds and coarse grid for it.
otrack::SpherePoseOptions working_range() {
  otrack::SpherePoseOptions o;
  o.min_depth_mm = 200.0;
  o.max_depth_mm = 500.0;
  return o;
}

// The sphere method (otrack::sphere_tracker: HsvThreshold | WindowedBlobs | SpherePose | Kalman)
// on a scene, for the scenes' working range.
auto sphere_tracker(otrack::SceneConfig scene) {
  return otrack::sphere_tracker(otrack::SyntheticSource{scene}, scene.rig.at(0), scene.tools.at(0),
                                {.range = {200.0, 500.0}});
}

void accuracy(const char* preset, const char* what) {
  const otrack::SceneConfig scene = otrack::scene_preset(preset);
  auto tracker = sphere_tracker(scene) | SceneAccuracy{otrack::scene_truths(scene)} | otrack_examples::RunSummary{};
  tracker.run();
  const auto& cam = scene.rig.at(0);
  std::printf("\nscene '%s' (%s): %dx%d, %llu frames, noise sigma %.0f grey levels\n", preset, what, cam.width(),
              cam.height(), static_cast<unsigned long long>(scene.frame_count), scene.noise_sigma);
  tracker.stage<otrack_examples::RunSummary>().print();
  std::printf("%s", otrack::format_table(tracker.stage<SceneAccuracy>().summary()).c_str());
}

// The planar-marker method on the ArUco scene: search windows fed by the filter's prediction.
void accuracy_aruco() {
  const otrack::SceneConfig scene = otrack::scene_preset("aruco");
  const otrack::Tool tool = scene.tools.at(0);
  const otrack::CameraModel camera = scene.rig.at(0);
  auto tracker = otrack::aruco_tracker(otrack::SyntheticSource{scene}, camera, tool) | SceneAccuracy{otrack::scene_truths(scene)} |
                 otrack_examples::RunSummary{};
  tracker.run();
  std::printf("\nscene 'aruco' (a 50 mm ArUco marker, tracked by ArucoExtract | PlanarPose | Kalman): %dx%d, %llu frames\n",
              camera.width(), camera.height(), static_cast<unsigned long long>(scene.frame_count));
  tracker.stage<otrack_examples::RunSummary>().print();
  std::printf("%s", otrack::format_table(tracker.stage<SceneAccuracy>().summary()).c_str());
}

// Per-frame time of the fused pipeline and of the MOTT-style baseline, same frames, one thread.
void speed(int repeats) {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 30;
  std::vector<cv::Mat> frames;
  otrack::SyntheticSource source(scene);
  while (auto f = source.next()) frames.push_back(f->image.mat().clone());
  const auto& tool = scene.tools[0];
  const auto& camera = scene.rig[0];

  auto tracker = otrack::MemorySource<otrack::Bgr8>(frames, scene.fps) | otrack::HsvThreshold{tool.spheres.color} |
                 otrack::Blobs{otrack::sphere_blob_limits(tool, camera, working_range())} | otrack::SpherePose{tool, camera, working_range()} | otrack::Kalman{};
  mott::Pipeline baseline(tool, camera, 4.0f);
  using clock = std::chrono::steady_clock;
  std::vector<double> ours, theirs;
  for (int r = 0; r < repeats; ++r)
    for (std::size_t i = 0; i < frames.size(); ++i) {
      otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(frames[i]), {}};
      f.stamp.sequence = i;
      f.stamp.timestamp = static_cast<double>(i) / scene.fps;
      auto t0 = clock::now();
      tracker.process(f, [](const otrack::ToolPose&) {});
      auto t1 = clock::now();
      baseline.execute(frames[i], f.stamp.timestamp);
      auto t2 = clock::now();
      ours.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      theirs.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
  const double a = quantile(ours, 0.5), b = quantile(theirs, 0.5);
  std::printf("\nspeed, %dx%d, median per frame over %zu frames (this machine, one thread, same run):\n", camera.width(),
              camera.height(), ours.size());
  std::printf("  otrack fused pipeline     %.3f ms\n", a);
  std::printf("  MOTT-style OpenCV modules %.3f ms\n", b);
  std::printf("  otrack is %.1fx faster (for the full figures: scripts/build, then build/bench/bench_spheres)\n", b / a);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"otrack-demo: the sphere method on built-in synthetic scenes"};
  int repeats = 3;
  app.add_option("--repeats", repeats, "passes over the 30 frames of the speed comparison")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    cv::setNumThreads(1);
    std::printf("otrack demo: a four-sphere pointer tracked by\n"
                "  SyntheticSource | HsvThreshold | Blobs | SpherePose | Kalman  (threshold and blobs fused)\n");
    accuracy("spheres", "tool in view throughout, distractors in the background");
    accuracy("occluded", "spheres hidden by occluders, tool leaves the view");
    accuracy_aruco();
    speed(repeats);

    // The pictures (otrack/viz.hpp): an overlay frame and the plots of otrack against the
    // MOTT-style baseline on the 'spheres' scene, written into ./otrack-demo-output/.
    const std::filesystem::path out_dir = "otrack-demo-output";
    const otrack::SceneConfig scene = otrack::scene_preset("spheres");
    const otrack::Tool& tool = scene.tools.at(0);
    const otrack::CameraModel& camera = scene.rig.at(0);
    otrack::OverlayFeed feed;
    auto shown = otrack::SyntheticSource{scene} | otrack::FrameTap{&feed} | otrack::HsvThreshold{tool.spheres.color} |
                 otrack::Blobs{otrack::sphere_blob_limits(tool, camera, working_range())} | otrack::BlobTap{&feed} |
                 otrack::SpherePose{tool, camera, working_range()} | otrack::Kalman{} |
                 otrack::Overlay{camera, &feed, {.output = otrack::OverlayOutput::memory, .label = "otrack fused"}};
    shown.run({}, {.max_frames = 45});
    otrack::write_png(out_dir / "overlay.png", shown.stage<otrack::Overlay>().image());

    // The baseline as a stage, so that both run under the same metrics.
    struct MottAsStage {
      std::shared_ptr<mott::Pipeline> pipeline;
      otrack::Tool tool;
      otrack::ToolPose process(const otrack::BgrFrame& f) {
        return mott::to_tool_pose(pipeline->execute(f.image.mat(), f.stamp.timestamp), tool, f.stamp);
      }
    };
    otrack::SceneConfig short_scene = scene;  // half the scene keeps the demo quick
    short_scene.frame_count = 60;
    const std::vector<otrack::FrameTruth> truths = otrack::scene_truths(short_scene);
    otrack::ComparisonReport report;
    report.input = "scene 'spheres', 60 frames";
    report.methods.push_back(otrack::measure_method(
        "otrack fused", "HsvThreshold | Blobs (fused) | SpherePose | Kalman",
        otrack::timed("source (render)", otrack::SyntheticSource{short_scene}) | otrack::HsvThreshold{tool.spheres.color} |
            otrack::timed("threshold+blobs", otrack::Blobs{otrack::sphere_blob_limits(tool, camera, working_range())}) |
            otrack::timed("pose", otrack::SpherePose{tool, camera, working_range()}) | otrack::timed("filter", otrack::Kalman{}),
        truths));
    report.methods.push_back(otrack::measure_method(
        "MOTT-style", "cvtColor+inRange | findContours | solvePnPRansac | cv::KalmanFilter",
        otrack::timed("source (render)", otrack::SyntheticSource{short_scene}) |
            otrack::timed("all modules", MottAsStage{std::make_shared<mott::Pipeline>(tool, camera, 4.0f), tool}),
        truths));
    otrack::write_comparison_plots(report, out_dir);
    std::printf("\nboth methods under the same metrics (fps includes rendering the scene):\n%s",
                otrack::format_comparison_table(report).c_str());
    std::printf("\npictures written:\n  %s  (frame 44: blobs, tool axes, tip, trail, status, latency)\n",
                (out_dir / "overlay.png").c_str());
    for (const std::string& p : report.plots) std::printf("  %s\n", p.c_str());
    std::printf("for every method and stage combination: otrack-bench --help\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-demo: %s\n", e.what());
    return 1;
  }
  return 0;
}
