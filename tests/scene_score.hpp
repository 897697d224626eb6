#pragma once
// The tests score trackers with the library's own metric: AccuracyMetrics over a scene's
// truths, with otrack's one definition of a false pose (metrics/accuracy.hpp). One line per
// run is printed, and every false pose with its frame.
#include <cstdio>
#include <vector>

#include <otrack/metrics/accuracy.hpp>
#include <otrack/synth/scene.hpp>

namespace otrack_test {

using SceneScore = otrack::AccuracyMetrics<std::vector<otrack::FrameTruth>>;

inline SceneScore scene_score(const otrack::SceneConfig& scene) { return SceneScore{otrack::scene_truths(scene)}; }

inline otrack::AccuracySummary print_score(const SceneScore& score, const char* method, const char* what) {
  const otrack::AccuracySummary a = score.summary();
  const auto n = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("[%s] %s: %llu frames, %llu fully visible, %llu detected, %llu false (%llu beyond bounds, %llu unseen); "
              "tip median %.3f p95 %.3f mm, rotation max %.2f deg; %llu poses from partial views (worst tip %.2f mm)\n",
              method, what, n(a.frames), n(a.visible_frames), n(a.detected), n(a.false_poses), n(a.false_far),
              n(a.false_unseen), a.tip_mm.median, a.tip_mm.p95, a.rotation_deg.max, n(a.partial_poses),
              a.partial_poses == 0 ? 0.0 : a.partial_worst_tip_mm);
  for (const otrack::FrameScore& f : score.frames())
    if (f.false_pose)
      std::printf("[%s] false pose at frame %llu: tip %.2f mm, %.2f deg off%s\n", method, n(f.sequence), f.tip_mm,
                  f.rotation_deg, f.has_truth && !f.fully_visible ? " (tool not fully visible)" : "");
  return a;
}

// Poses from partial views, if any, within `mm` at the tip.
inline bool partial_poses_within(const otrack::AccuracySummary& a, double mm) {
  return a.partial_poses == 0 || a.partial_worst_tip_mm <= mm;
}

}  // namespace otrack_test
