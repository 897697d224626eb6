// The MOTT-style baseline (bench/mott_baseline.hpp) held to its own accuracy, so that the
// comparisons in the demo, otrack-bench and bench_spheres compare two working methods.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <opencv2/calib3d.hpp>

#include <otrack/metrics.hpp>
#include <otrack/synth.hpp>

#include "mott_baseline.hpp"

namespace {

// The baseline as the last stage of an otrack pipeline, scored by the library's metrics.
struct Baseline {
  std::shared_ptr<mott::Pipeline> pipeline;
  otrack::Tool tool;
  otrack::ToolPose process(const otrack::BgrFrame& f) {
    return mott::to_tool_pose(pipeline->execute(f.image.mat(), f.stamp.timestamp), tool, f.stamp);
  }
};

otrack::AccuracySummary score(const char* preset) {
  const otrack::SceneConfig scene = otrack::scene_preset(preset);
  const auto& tool = scene.tools.at(0);
  const auto& camera = scene.rig.at(0);
  auto run = otrack::SyntheticSource{scene} | Baseline{std::make_shared<mott::Pipeline>(tool, camera, 4.0f), tool} |
             otrack::AccuracyMetrics{otrack::scene_truths(scene)};
  run.run();
  const otrack::AccuracySummary a = run.stage<2>().summary();
  std::printf("[mott baseline] %s: %llu/%llu visible frames tracked, tip median %.3f mm, p95 %.3f mm, max %.3f mm, "
              "%llu false poses\n",
              preset, static_cast<unsigned long long>(a.detected), static_cast<unsigned long long>(a.visible_frames),
              a.tip_mm.median, a.tip_mm.p95, a.tip_mm.max, static_cast<unsigned long long>(a.false_poses));
  return a;
}

}  // namespace

TEST_CASE("MOTT-style baseline on the demo's spheres scene: tip median under 1 mm, no false poses") {
  const otrack::AccuracySummary a = score("spheres");
  CHECK(static_cast<double>(a.detected) >= 0.95 * static_cast<double>(a.visible_frames));
  CHECK(a.tip_mm.median < 1.0);
  CHECK(a.false_poses == 0);
}

TEST_CASE("MOTT-style filter: a measured rotation vector is taken on the branch nearest the prediction") {
  const cv::Vec3d axis(0.0, 0.6, 0.8);
  // Just below pi about `axis`, then the same turn a little further, which Rodrigues writes
  // about -axis with an angle just below pi again.
  const cv::Vec3d predicted = axis * (CV_PI - 0.01);
  const cv::Vec3d measured = -axis * (CV_PI - 0.02);
  const cv::Vec3d taken = mott::KalmanFiltering::nearest_branch(measured, predicted);
  CHECK(cv::norm(taken - axis * (CV_PI + 0.02)) < 1e-12);
  cv::Mat R1, R2;
  cv::Rodrigues(measured, R1);
  cv::Rodrigues(taken, R2);
  CHECK(cv::norm(R1, R2, cv::NORM_INF) < 1e-12);  // the same rotation
  // Away from the wrap the measurement is kept as it is.
  CHECK(mott::KalmanFiltering::nearest_branch(axis * 0.5, axis * 0.45) == axis * 0.5);
}
