// The sphere method, stage combination against stage combination, and against the
// plain-OpenCV composition a user would otherwise write (MOTT-style, mott_baseline.hpp).
//
// One fixture template over the stages (thresholder x extraction x fusion); every row is
// measured in the same run, and the ratios printed at the end compare rows of this run
// only: these machines are noisy, absolute times are not comparable across runs.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <array>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/core/branches.hpp>
#include <otrack/otrack.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/synth.hpp>

#include "mott_baseline.hpp"
#include "row_times.hpp"

namespace {

struct Scene {
  otrack::Tool tool;
  otrack::CameraModel camera;
  std::vector<cv::Mat> frames;
  otrack::YuvRange yuv;  // the YUV box of the sphere colours (for the YUV rows)
};

// The "spheres" preset at another resolution: same field of view, same motion.
const Scene& scene(int width, int height) {
  static std::map<int, Scene> cache;
  auto it = cache.find(width);
  if (it != cache.end()) return it->second;
  otrack::SceneConfig cfg = otrack::scene_preset("spheres");
  const otrack::CameraModel base = cfg.rig.at(0);
  const double s = static_cast<double>(width) / base.width();
  otrack::CameraModel cam(width, height, base.fx() * s, base.fy() * s, base.cx() * s, base.cy() * s);
  cam.set_distortion(base.distortion().data(), base.distortion_count());
  cfg.rig = {cam};
  cfg.frame_count = 24;
  Scene sc;
  sc.tool = cfg.tools.at(0);
  sc.camera = cam;
  otrack::SyntheticSource source(cfg);
  while (auto f = source.next()) sc.frames.push_back(f->image.mat().clone());
  // YUV box of the pixels the HSV range admits, over all frames.
  otrack::HsvThreshold hsv(sc.tool.spheres.color);
  sc.yuv = {{255, 255, 255}, {0, 0, 0}};
  for (const cv::Mat& f : sc.frames) {
    cv::Mat yuv, mask;
    cv::cvtColor(f, yuv, cv::COLOR_BGR2YUV);
    hsv.reference_mask(f, mask);
    for (int y = 0; y < f.rows; ++y)
      for (int x = 0; x < f.cols; ++x)
        if (mask.at<std::uint8_t>(y, x))
          for (int c = 0; c < 3; ++c) {
            const int v = yuv.at<cv::Vec3b>(y, x)[c];
            sc.yuv.low[static_cast<std::size_t>(c)] = std::min(sc.yuv.low[static_cast<std::size_t>(c)], v);
            sc.yuv.high[static_cast<std::size_t>(c)] = std::max(sc.yuv.high[static_cast<std::size_t>(c)], v);
          }
  }
  return cache.emplace(width, std::move(sc)).first->second;
}

otrack::BgrFrame frame_of(cv::Mat& image, std::uint64_t i) {
  otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(image), {}};
  f.stamp.sequence = i;
  f.stamp.timestamp = static_cast<double>(i) / 30.0;
  return f;
}

// ---- the methods: each makes a per-frame callable for a scene --------------------------

struct Hsv {
  static otrack::HsvThreshold make(const Scene& s) { return otrack::HsvThreshold{s.tool.spheres.color}; }
  static constexpr const char* kName = "Hsv";
};
struct Yuv {
  static otrack::YuvThreshold make(const Scene& s) { return otrack::YuvThreshold{s.yuv}; }
  static constexpr const char* kName = "Yuv";
};

// The sphere method set up for the scene's working range (250-450 mm, with margin).
otrack::SpherePoseOptions pose_options() {
  otrack::SpherePoseOptions o;
  o.min_depth_mm = 200.0;
  o.max_depth_mm = 500.0;
  return o;
}

// The method's blob bounds for this tool, camera and range (sizes, shape), with the row's
// decimation (0: the method's own choice, sphere_blob_limits').
otrack::BlobLimits limits(const Scene& s, int decimation) {
  otrack::BlobLimits l = otrack::sphere_blob_limits(s.tool, s.camera, pose_options());
  if (decimation > 0) l.decimation = decimation;
  return l;
}

// A sink between threshold and blobs keeps them apart: the mask is written (unfused).
struct KeepMask {
  void consume(const otrack::MaskFrame&) {}
};

template <class Threshold, int Decimation, bool Fused>
struct Otrack {
  static std::string name() {
    return std::string("otrack/") + Threshold::kName + (Fused ? "/fused" : "/unfused") + "/decimation:" +
           std::to_string(Decimation);
  }
  static auto make(const Scene& s) {
    auto src = otrack::MemorySource<otrack::Bgr8>(std::vector<cv::Mat>{s.frames.front()});
    if constexpr (Fused)
      return src | Threshold::make(s) | otrack::Blobs{limits(s, Decimation)} | otrack::SpherePose{s.tool, s.camera, pose_options()} |
             otrack::Kalman{};
    else
      return src | Threshold::make(s) | KeepMask{} | otrack::Blobs{limits(s, Decimation)} |
             otrack::SpherePose{s.tool, s.camera, pose_options()} | otrack::Kalman{};
  }
};

void run_rows(benchmark::State& state, const Scene& sc, auto&& per_frame) {
  auto& frames = const_cast<std::vector<cv::Mat>&>(sc.frames);
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    const bool ok = per_frame(frame_of(frames[i % frames.size()], i));
    tracked += ok ? 1 : 0;
    ++i;
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
  state.SetLabel(std::to_string(sc.camera.width()) + "x" + std::to_string(sc.camera.height()));
}

template <class Method>
void BM_Spheres(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto pipeline = Method::make(sc);
  run_rows(state, sc, [&](const otrack::BgrFrame& f) {
    bool ok = false;
    pipeline.process(f, [&](const otrack::ToolPose& p) { ok = p.tracked(); });
    return ok;
  });
}

// The same stages called by hand in one function: what the pipeline abstraction costs.
template <class Threshold, int Decimation>
void BM_HandWritten(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto threshold = Threshold::make(sc);
  otrack::Blobs blobs{limits(sc, Decimation)};
  otrack::SpherePose pose{sc.tool, sc.camera, pose_options()};
  otrack::Kalman kalman;
  run_rows(state, sc, [&](const otrack::BgrFrame& f) {
    const otrack::ToolPose p = kalman.process(pose.process(blobs.process_fused(f, threshold)));
    benchmark::DoNotOptimize(p);
    return p.tracked();
  });
}

void BM_MottBaseline(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  mott::Pipeline pipeline(sc.tool, sc.camera, 4.0f);
  run_rows(state, sc, [&](const otrack::BgrFrame& f) { return pipeline.execute(f.image.mat(), f.stamp.timestamp).found; });
}

// The hand-written row as otrack-track meets it: each frame is first decoded from PNG (as
// otrack-make-scene writes recordings), untimed, as VideoSource does before the frame's
// arrival. The decoder's working set (its buffers, zlib's window, the frame it writes)
// evicts the tracker's tables and state from the caches between frames.
void BM_AfterDecode(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::vector<std::vector<std::uint8_t>> png(sc.frames.size());
  for (std::size_t i = 0; i < sc.frames.size(); ++i) cv::imencode(".png", sc.frames[i], png[i]);
  auto threshold = Hsv::make(sc);
  otrack::Blobs blobs{limits(sc, 0)};
  otrack::SpherePose pose{sc.tool, sc.camera, pose_options()};
  otrack::Kalman kalman;
  cv::Mat image;
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    state.PauseTiming();
    cv::imdecode(png[i % png.size()], cv::IMREAD_COLOR, &image);
    state.ResumeTiming();
    const otrack::ToolPose p = kalman.process(pose.process(blobs.process_fused(frame_of(image, i), threshold)));
    benchmark::DoNotOptimize(p);
    tracked += p.tracked() ? 1 : 0;
    ++i;
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
  state.SetLabel(std::to_string(sc.camera.width()) + "x" + std::to_string(sc.camera.height()));
}

// A two-camera bundle (the scene's frames i and i+1 stand for two cameras' views), each
// camera's threshold + blobs + pose in its own branch (BranchArray, core/branches.hpp),
// with `Threads` threads of oneTBB. Wall time per bundle: the point is the two cores.
template <int Threads>
void BM_TwoBranches(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto per_camera = otrack::chain(Hsv::make(sc), otrack::Blobs{limits(sc, 0)},
                                  otrack::SpherePose{sc.tool, sc.camera, pose_options()});
  otrack::BranchArray<decltype(per_camera), 2> rig{per_camera, {Threads}};
  auto& frames = const_cast<std::vector<cv::Mat>&>(sc.frames);
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    const std::array<otrack::BgrFrame, 2> bundle{frame_of(frames[i % frames.size()], i),
                                                 frame_of(frames[(i + 1) % frames.size()], i)};
    const auto poses = rig.process(bundle);
    benchmark::DoNotOptimize(poses);
    tracked += poses[0].tracked() && poses[1].tracked();
    ++i;
  }
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
  state.SetLabel(std::to_string(sc.camera.width()) + "x" + std::to_string(sc.camera.height()));
}

// The memory floor: one copy of the frame.
void BM_Memcpy(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  cv::Mat dst(sc.frames[0].size(), sc.frames[0].type());
  std::size_t i = 0;
  for (auto _ : state) {
    const cv::Mat& src = sc.frames[i++ % sc.frames.size()];
    std::memcpy(dst.data, src.data, src.total() * src.elemSize());
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::to_string(sc.camera.width()) + "x" + std::to_string(sc.camera.height()));
}

// The sphere method as sphere_tracker composes it, with search windows from Kalman's
// prediction while tracking, or (Windows false) every frame searched whole. The frames are
// played forward and back, so that the motion stays continuous. EveryRow: the spheres read
// on every row (max_rows 0), for what the bounded rows save.
template <bool Windows, bool EveryRow = false>
void BM_SphereMethod(benchmark::State& state) {
  const Scene& sc = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  otrack::SphereWindowOptions w;
  w.enabled = Windows;
  otrack::BlobLimits blob_limits = limits(sc, 0);
  if (EveryRow) blob_limits.max_rows = 0;
  auto pipeline = otrack::MemorySource<otrack::Bgr8>(std::vector<cv::Mat>{sc.frames.front()}) | Hsv::make(sc) |
                  otrack::WindowedBlobs{blob_limits, sc.tool, sc.camera, w} |
                  otrack::SpherePose{sc.tool, sc.camera, pose_options()} | otrack::Kalman{};
  auto& frames = const_cast<std::vector<cv::Mat>&>(sc.frames);
  const std::uint64_t n = frames.size(), period = 2 * n - 2;
  std::uint64_t i = 0, tracked = 0;
  for (auto _ : state) {
    const std::uint64_t k = i % period, index = k < n ? k : period - k;
    pipeline.process(frame_of(frames[index], i), [&](const otrack::ToolPose& p) { tracked += p.tracked() ? 1 : 0; });
    ++i;
  }
  const auto& blobs = std::get<2>(pipeline.stages());
  state.counters["tracked_%"] = 100.0 * static_cast<double>(tracked) / static_cast<double>(std::max<std::uint64_t>(i, 1));
  state.counters["windowed_%"] = 100.0 * static_cast<double>(blobs.window_frames()) /
                                 static_cast<double>(std::max<std::uint64_t>(blobs.window_frames() + blobs.whole_frames(), 1));
  state.SetLabel(std::to_string(sc.camera.width()) + "x" + std::to_string(sc.camera.height()));
}

void resolutions(benchmark::internal::Benchmark* b) {
  for (auto [w, h] : {std::pair{640, 480}, {1280, 720}, {1920, 1080}, {3840, 2160}}) b->Args({w, h});
  b->Unit(benchmark::kMillisecond);
}

// Collects the rows to print the ratios of this run.
class RatioReporter : public RowTimes {
 public:
  void print_ratios() const {
    std::printf("\nRatios of CPU time per frame (same run, one thread; > 1 means the first is slower):\n");
    std::printf("%-11s %14s %14s %14s %14s %14s\n", "resolution", "baseline/fused", "fused/memcpy", "unfused/fused",
                "pipeline/hand", "yuv/hsv fused");
    for (auto [w, h] : {std::pair{640, 480}, {1280, 720}, {1920, 1080}, {3840, 2160}}) {
      const std::string res = "/" + std::to_string(w) + "/" + std::to_string(h);
      auto t = [&](const std::string& name) { return cpu(name + res); };
      const double fused = t("BM_Spheres<Otrack<Hsv, 0, true>>");
      auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
      if (const double after = t("BM_AfterDecode"); after > 0)
        std::printf("%-11s after a PNG decode / hot: %.2f (%.3f ms against %.3f ms: otrack-track's situation)\n",
                    (std::to_string(w) + "x" + std::to_string(h)).c_str(), ratio(after, t("BM_HandWritten<Hsv, 0>")),
                    after, t("BM_HandWritten<Hsv, 0>"));
      std::printf("%-11s %14.2f %14.2f %14.2f %14.3f %14.2f\n", (std::to_string(w) + "x" + std::to_string(h)).c_str(),
                  ratio(t("BM_MottBaseline"), fused), ratio(fused, t("BM_Memcpy")),
                  ratio(t("BM_Spheres<Otrack<Hsv, 1, false>>"), fused),
                  ratio(fused, t("BM_HandWritten<Hsv, 0>")), ratio(t("BM_Spheres<Otrack<Yuv, 0, true>>"), fused));
    }
    // Search windows while tracking.
    const auto method = [&](bool windows, int w, int h) {
      return cpu(std::string("BM_SphereMethod<") + (windows ? "true" : "false") + ">/" + std::to_string(w) + "/" +
                 std::to_string(h));
    };
    for (auto [w, h] : {std::pair{640, 480}, {1280, 720}, {1920, 1080}, {3840, 2160}}) {
      if (method(true, w, h) <= 0) continue;
      const std::string res = std::to_string(w) + "x" + std::to_string(h);
      std::printf("%-11s sphere method, whole frames / windows while tracking: %.1fx (%.3f ms against %.3f ms)\n",
                  res.c_str(), method(false, w, h) / method(true, w, h), method(false, w, h), method(true, w, h));
      // The same stages reading every pixel of the frame (no coarse grid, no max_rows).
      const double every = cpu("BM_Spheres<Otrack<Hsv, 1, true>>/" + std::to_string(w) + "/" + std::to_string(h));
      if (every > 0)
        std::printf("%-11s   every pixel of the whole frame / windows: %.1fx (%.3f ms)\n", res.c_str(),
                    every / method(true, w, h), every);
    }
    if (method(true, 1280, 720) > 0)
      std::printf("windows: 3840x2160 / 1280x720 per frame: %.2f (the issue asks <= 1.3; whole frames: %.2f)\n",
                  method(true, 3840, 2160) / method(true, 1280, 720), method(false, 3840, 2160) / method(false, 1280, 720));
    if (const double every = cpu("BM_SphereMethod<true, true>/3840/2160"); every > 0)
      std::printf("windows, every row of a sphere read (max_rows 0): 3840x2160 %.3f ms (%.2fx the bounded rows), "
                  "3840x2160 / 1280x720 %.2f\n",
                  every, every / method(true, 3840, 2160), every / cpu("BM_SphereMethod<true, true>/1280/720"));
    // Parallel branches: wall time per bundle (the rows use real time).
    auto wall = [&](const std::string& name) { return real(name); };
    const double one = wall("BM_TwoBranches<1>"), two = wall("BM_TwoBranches<2>");
    if (one > 0 && two > 0)
      std::printf("two branches over a 1280x720 bundle, wall time per bundle: 1 thread %.3f ms, 2 threads %.3f ms: "
                  "%.2fx (the issue asks >= 1.8 on 2 cores)\n",
                  one, two, one / two);
  }

};

}  // namespace

BENCHMARK(BM_Memcpy)->Apply(resolutions);
BENCHMARK(BM_MottBaseline)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Hsv, 1, false>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Hsv, 1, true>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Hsv, 4, true>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Hsv, 8, true>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Hsv, 16, true>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Hsv, 0, true>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Yuv, 1, false>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_Spheres, Otrack<Yuv, 0, true>)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_HandWritten, Hsv, 0)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_SphereMethod, true)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_SphereMethod, false)->Apply(resolutions);
BENCHMARK_TEMPLATE(BM_SphereMethod, true, true)->Args({1280, 720})->Args({3840, 2160})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AfterDecode)->Args({1920, 1080})->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_TwoBranches, 1)->Args({1280, 720})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_TwoBranches, 2)->Args({1280, 720})->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one thread, for every row
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  benchmark::Shutdown();
}
