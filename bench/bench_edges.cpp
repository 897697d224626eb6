// What the edge tracker costs per frame (docs/edges.md): the rendered instrument at
// 1280x720 (brisk motion, blur), tracked from the true first pose through 60 frames held in
// memory: edges alone, and edges with KLT on the surface (the default). A row's time is a
// whole 60-frame run; the summary prints it per frame, the ratio between the two, and the
// share of frames tracked. The edges alone lose this motion at its first fast move
// (docs/edges.md), so their row is the cost of a lost track, every frame a re-start from
// up to four poses, not of tracking.
//
//   build/bench/bench_edges
#include <benchmark/benchmark.h>

#include <cstdio>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/edges.hpp>
#include <otrack/synth/instrument_source.hpp>

#include "row_times.hpp"

namespace {

constexpr std::uint64_t kFrames = 60;

struct Recording {
  otrack::InstrumentScene scene = otrack::instrument_preset("instrument");
  std::vector<cv::Mat> images;
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
};

const Recording& recording() {
  static const Recording r = [] {
    Recording out;
    out.scene.frame_count = kFrames;
    otrack::InstrumentSource source{out.scene};
    out.start = source.truth(0).tools[0].T_camera_tool;
    while (auto f = source.next()) out.images.push_back(f->image.mat().clone());
    return out;
  }();
  return r;
}

void run(benchmark::State& state, bool klt) {
  const Recording& r = recording();
  otrack::EdgeTrackerOptions o;
  o.klt = klt;
  std::uint64_t tracked = 0, seen = 0;
  for (auto _ : state) {
    otrack::EdgeTracker tracker(r.scene.tool(), r.scene.camera, o);
    tracker.initialize(r.start);
    for (std::uint64_t i = 0; i < r.images.size(); ++i) {
      cv::Mat image = r.images[i];  // a header: ImageView views it
      otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(image), {}};
      f.stamp.sequence = i;
      f.stamp.timestamp = static_cast<double>(i) / r.scene.fps;
      tracked += tracker.process(f).tracked() ? 1 : 0;
      ++seen;
    }
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(seen);
}

void BM_EdgesAlone(benchmark::State& state) { run(state, false); }
void BM_EdgesKlt(benchmark::State& state) { run(state, true); }

BENCHMARK(BM_EdgesAlone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EdgesKlt)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  (void)recording();  // rendered before any row is timed
  RowTimes rows;
  benchmark::RunSpecifiedBenchmarks(&rows);
  const double alone = rows.cpu("BM_EdgesAlone") / kFrames, klt = rows.cpu("BM_EdgesKlt") / kFrames;
  if (alone > 0.0 && klt > 0.0)
    std::printf("\nCPU per frame, 1280x720: edges alone %.2f ms, edges + KLT %.2f ms (%.2fx the edges alone)\n", alone, klt,
                klt / alone);
  benchmark::Shutdown();
  return 0;
}
