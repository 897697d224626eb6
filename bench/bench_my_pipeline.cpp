// The worked example of otrack/bench/pipeline_benchmark.hpp: a user's own stage combinations
// against the library's sphere method, over the same frames, with per-stage times and
// ratios to the baseline in one run. This is the whole program a user writes:
//
//   build/bench/bench_my_pipeline --benchmark_repetitions=5
//   build/bench/bench_my_pipeline --input session.mp4 --camera camera.yaml --tool tool.yaml
#include <cstdio>
#include <cstring>
#include <string>

#include <opencv2/core/utility.hpp>

#include <otrack/bench/pipeline_benchmark.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>

namespace {

// A stage of the user's own: counts the blobs it sees and passes them on (a sink).
struct CountBlobs {
  std::uint64_t blobs = 0;
  void consume(const otrack::BlobObservations& o) { blobs += o.blobs.size(); }
};

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  // A recording of one's own (--input --camera --tool), or the "spheres" scene at 1080p.
  std::string input, camera_file, tool_file;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--input") == 0) input = argv[i + 1];
    if (std::strcmp(argv[i], "--camera") == 0) camera_file = argv[i + 1];
    if (std::strcmp(argv[i], "--tool") == 0) tool_file = argv[i + 1];
  }
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 32;
  const otrack::CameraModel camera = input.empty() ? scene.rig[0] : otrack::load_camera(camera_file);
  const otrack::Tool tool = input.empty() ? scene.tools[0] : otrack::load_tool(tool_file);
  const otrack::BenchFrames frames = input.empty() ? otrack::bench_frames(otrack::SyntheticSource{scene})
                                                   : otrack::bench_frames(otrack::VideoSource{input});
  const otrack::BlobLimits limits = otrack::sphere_blob_limits(tool, camera);

  otrack::benchmark_pipeline("sphere_tracker", frames, [&](auto source) {
    return otrack::sphere_tracker(std::move(source), camera, tool);
  }, {.baseline = true});
  otrack::benchmark_pipeline("no windows, no filter", frames, [&](auto source) {
    return std::move(source) | otrack::HsvThreshold{tool.spheres.color} | otrack::Blobs{limits} |
           otrack::SpherePose{tool, camera};
  });
  otrack::benchmark_pipeline("my counting stage", frames, [&](auto source) {
    return std::move(source) | otrack::HsvThreshold{tool.spheres.color} | otrack::Blobs{limits} | CountBlobs{} |
           otrack::SpherePose{tool, camera} | otrack::Kalman{};
  });
  // Strip our own flags before Google Benchmark sees them.
  int n = 1;
  for (int i = 1; i < argc; ++i) {
    if ((std::strcmp(argv[i], "--input") == 0 || std::strcmp(argv[i], "--camera") == 0 ||
         std::strcmp(argv[i], "--tool") == 0) && i + 1 < argc) {
      ++i;
      continue;
    }
    argv[n++] = argv[i];
  }
  return otrack::run_pipeline_benchmarks(n, argv);
}
