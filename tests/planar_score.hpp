#pragma once
// Scoring a planar-marker tracker against the scene's ground truth: tip errors on fully
// visible frames, flips (> 5 degrees off), false poses (> 5 mm off), and poses on frames where
// the truth calls a marker not fully visible (part-hidden, or within the view's margin):
// those must be as right as the others, never invented.
#include <algorithm>
#include <cstdio>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include <otrack/core/pose.hpp>
#include <otrack/synth/scene.hpp>

namespace planar_test {

struct Score {
  explicit Score(const otrack::SceneConfig* s, const char* m = "aruco") : scene(s), method(m) {}
  const otrack::SceneConfig* scene;
  const char* method;
  std::vector<double> tip;
  int frames = 0, fully_visible = 0, detected = 0, false_poses = 0, flips = 0, ambiguous = 0, part_visible_poses = 0;
  double part_visible_worst_mm = 0.0;
  void consume(const otrack::ToolPose& p) {
    ++frames;
    const auto t = scene->truth(p.stamp.sequence).tools[0];
    fully_visible += t.fully_visible;
    if (p.lost_reason == otrack::LostReason::ambiguous) ++ambiguous;
    if (!p.tracked()) return;
    const double e = (p.tip_camera - t.tip_camera).norm();
    const double angle =
        Eigen::AngleAxisd(p.T_camera_tool.linear().transpose() * t.T_camera_tool.linear()).angle() * 180.0 / std::numbers::pi;
    if (angle > 5.0) ++flips;
    if (e > 5.0) {
      ++false_poses;
      std::printf("[%s] false pose at frame %llu: tip %.2f mm off\n", method, static_cast<unsigned long long>(p.stamp.sequence), e);
    }
    if (!t.fully_visible) {
      ++part_visible_poses;
      part_visible_worst_mm = std::max(part_visible_worst_mm, e);
    }
    if (t.fully_visible) { ++detected; tip.push_back(e); }
  }
  double quantile(double q) const {
    std::vector<double> v = tip;
    std::sort(v.begin(), v.end());
    return v.empty() ? 1e9 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
  }
  void print(const char* what) const {
    std::printf("[%s] %s: %d frames, %d fully visible, %d tracked, %d ambiguous, %d flips, %d false; tip median %.3f p95 %.3f mm;"
                " %d poses while not fully visible (worst tip %.2f mm)\n",
                method, what, frames, fully_visible, detected, ambiguous, flips, false_poses, quantile(0.5), quantile(0.95),
                part_visible_poses, part_visible_worst_mm);
  }
};

}  // namespace planar_test
