#pragma once
// What the overhead benchmarks (bench_overlay, bench_igtl) run: the sphere method on the
// "spheres" preset's first 16 frames at 1080p, rendered once, fed to a pipeline one frame per
// iteration. A row that adds stages to sphere_method() measures what they cost.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/filter/kalman.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/synth/synthetic_source.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

namespace otrack_bench {

inline const otrack::SceneConfig& sphere_scene() {
  static const otrack::SceneConfig s = [] {
    otrack::SceneConfig c = otrack::scene_preset("spheres");
    c.frame_count = 16;
    return c;
  }();
  return s;
}

inline const std::vector<cv::Mat>& sphere_frames() {
  static const std::vector<cv::Mat> f = [] {
    std::vector<cv::Mat> v;
    otrack::SyntheticSource source(sphere_scene());
    while (auto frame = source.next()) v.push_back(frame->image.mat().clone());
    return v;
  }();
  return f;
}

// HsvThreshold | Blobs (fused) | SpherePose | Kalman over the frames.
inline auto sphere_method() {
  const auto& tool = sphere_scene().tools[0];
  const auto& cam = sphere_scene().rig[0];
  return otrack::MemorySource<otrack::Bgr8>(sphere_frames()) | otrack::HsvThreshold{tool.spheres.color} |
         otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} | otrack::SpherePose{tool, cam} | otrack::Kalman{};
}

// One frame per iteration; the share tracked as a counter.
template <class Pipeline>
void run_sphere_frames(benchmark::State& state, Pipeline& pipeline) {
  auto& f = const_cast<std::vector<cv::Mat>&>(sphere_frames());
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(f[i % f.size()]), {}};
    frame.stamp.sequence = i;
    frame.stamp.timestamp = static_cast<double>(i++) / sphere_scene().fps;
    pipeline.process(frame, [&](const otrack::ToolPose& p) { tracked += p.tracked() ? 1 : 0; });
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
}

}  // namespace otrack_bench
