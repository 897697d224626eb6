// The ArUco method's detection, against OpenCV 4.6's own detectMarkers modes, on the 1080p
// frames of scene_preset("aruco"), one thread.
//
// One fixture template over the detection methods; the ratios and the agreement of ids and
// corners printed at the end come from this run only (these machines are noisy: absolute
// times are not comparable across runs).
//
// Times: CPU time of the one thread. Rows (every one refines corners with cornerSubPix and the same settings, so that their
// corners can be compared; otrack's edge refinement is timed separately):
//   OpenCv<standard>   cv::aruco::detectMarkers on the whole frame, default mode
//   OpenCv<aruco3>     the same with useAruco3Detection (OpenCV's fast mode)
//   OtrackFull         otrack's full-frame search (a cold start): ArUco 3 mode with the
//                      smallest marker at 5 % of the frame, then the default mode when
//                      ArUco 3 misses one of the tool's markers (ArucoExtractOptions' default)
//   *Absent            the same frames with the marker painted over: ArUco 3 finds nothing,
//                      so otrack's cold start falls back (what a lost tool costs per frame)
//   OtrackWindow       otrack's steady-state tracking: the window predicted from the last
//                      poses (extract + pose), full frame only when the window fails
// and, where libapriltag is found, on the same motion with a tag36h11:
//   LibAprilTag        libapriltag's detector as a user calls it (its defaults)
//   OtrackAprilTag*    AprilTagExtract, full frame and with search windows (edge-fit corners)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/aruco.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/aruco.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/tracking/markers_with_klt.hpp>
#ifdef OTRACK_BENCH_APRILTAG
#include <otrack/apriltag.hpp>
#endif
#include <otrack/synth.hpp>

#include "row_times.hpp"

namespace {

struct Scene {
  otrack::Tool tool;
  otrack::CameraModel camera;
  std::vector<cv::Mat> frames;
  std::vector<std::array<cv::Point2d, 4>> truth;  // the marker's corners in each frame
};

Scene make_scene(const char* dictionary, int id) {
  otrack::SceneConfig cfg = otrack::scene_preset("aruco");
  cfg.frame_count = 40;
  cfg.tools.at(0).aruco.at(0).dictionary = dictionary;
  cfg.tools.at(0).aruco.at(0).id = id;
  Scene sc;
  sc.tool = cfg.tools.at(0);
  sc.camera = cfg.rig.at(0);
  otrack::SyntheticSource source(cfg);
  while (auto f = source.next()) sc.frames.push_back(f->image.mat().clone());
  const double h = 0.5 * sc.tool.aruco[0].size;
  const Eigen::Vector3d object[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  for (std::uint64_t i = 0; i < cfg.frame_count; ++i) {
    std::array<cv::Point2d, 4> c;
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d u = sc.camera.project(cfg.truth(i).tools[0].T_camera_tool * object[k]);
      c[k] = {u.x(), u.y()};
    }
    sc.truth.push_back(c);
  }
  return sc;
}

// DICT_4X4_50 id 7, as scene_preset("aruco") has it.
const Scene& scene() {
  static const Scene s = make_scene("DICT_4X4_50", 7);
  return s;
}
// The same motion with an AprilTag tag36h11, id 3.
const Scene& tag_scene() {
  static const Scene s = make_scene("DICT_APRILTAG_36h11", 3);
  return s;
}

// The same frames with the marker painted over (a grey quad a quarter larger than it).
const Scene& absent_scene() {
  static const Scene s = [] {
    Scene sc = scene();
    for (std::size_t i = 0; i < sc.frames.size(); ++i) {
      sc.frames[i] = sc.frames[i].clone();
      cv::Point2d centre(0, 0);
      for (const auto& c : sc.truth[i]) centre += c / 4.0;
      std::array<cv::Point, 4> quad;
      for (std::size_t k = 0; k < 4; ++k) quad[k] = centre + 1.25 * (sc.truth[i][k] - centre);
      cv::fillConvexPoly(sc.frames[i], quad.data(), 4, cv::Scalar(128, 128, 128));
    }
    return sc;
  }();
  return s;
}

// Frame i of an endless play, forward then backward, so the motion never jumps.
std::size_t ping_pong(std::size_t i, std::size_t n) {
  const std::size_t k = i % (2 * n - 2);
  return k < n ? k : 2 * n - 2 - k;
}

struct Detected {
  std::vector<int> ids;
  std::vector<std::array<cv::Point2d, 4>> corners;
};

cv::Ptr<cv::aruco::DetectorParameters> subpix(bool aruco3) {
  auto p = cv::aruco::DetectorParameters::create();
  p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  p->cornerRefinementMinAccuracy = 0.005;  // as otrack's (ArucoExtractOptions)
  p->cornerRefinementMaxIterations = 100;
  p->useAruco3Detection = aruco3;
  // ArUco 3's speed comes from thresholding a shrunk frame sized for the smallest marker
  // expected: here 5 % of the frame width (the marker is 8 % at 450 mm, the far end).
  if (aruco3) p->minMarkerLengthRatioOriginalImg = 0.05f;
  return p;
}

enum class Mode { standard, aruco3 };

template <Mode M, bool Absent = false>
struct OpenCv {
  static const Scene& data() { return Absent ? absent_scene() : scene(); }
  static constexpr const char* kName = M == Mode::standard ? "OpenCV default mode" : "OpenCV aruco3 mode";
  cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Ptr<cv::aruco::DetectorParameters> params = subpix(M == Mode::aruco3);
  std::vector<std::vector<cv::Point2f>> found;
  std::vector<int> ids;
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t, Detected& out) {
    cv::aruco::detectMarkers(frame, dict, found, ids, params);
    out.ids.clear();
    out.corners.clear();
    for (std::size_t j = 0; j < ids.size(); ++j) {
      if (ids[j] != 7) continue;  // the tool's id, as otrack keeps
      out.ids.push_back(ids[j]);
      std::array<cv::Point2d, 4> c;
      for (std::size_t k = 0; k < 4; ++k) c[k] = found[j][k];
      out.corners.push_back(c);
    }
  }
};

void copy(const otrack::MarkerObservations& obs, Detected& out) {
  out.ids.clear();
  out.corners.clear();
  for (const auto& m : obs.markers) {
    out.ids.push_back(m.id);
    std::array<cv::Point2d, 4> c;
    for (std::size_t k = 0; k < 4; ++k) c[k] = {m.corners[k].x(), m.corners[k].y()};
    out.corners.push_back(c);
  }
}

otrack::ArucoExtractOptions options(otrack::CornerRefinement r) {
  otrack::ArucoExtractOptions o;
  o.refinement = r;
  return o;
}

template <otrack::CornerRefinement R, bool Absent = false>
struct OtrackFull {
  static const Scene& data() { return Absent ? absent_scene() : scene(); }
  static constexpr const char* kName = R == otrack::CornerRefinement::subpix ? "otrack full frame" : "otrack full frame, edges";
  otrack::ArucoExtract extract{scene().tool, scene().camera, options(R)};
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t i, Detected& out) {
    otrack::Frame<otrack::Bgr8> f{otrack::ImageView<otrack::Bgr8>::from(frame), {}};
    f.stamp.sequence = i;
    copy(extract.process_full(f), out);
  }
};

template <otrack::CornerRefinement R>
struct OtrackWindow {
  static const Scene& data() { return scene(); }
  static constexpr const char* kName = R == otrack::CornerRefinement::subpix ? "otrack windows" : "otrack windows, edges";
  otrack::ArucoExtract extract{scene().tool, scene().camera, options(R)};
  otrack::PlanarPose pose{scene().tool, scene().camera};
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t i, Detected& out) {
    otrack::Frame<otrack::Bgr8> f{otrack::ImageView<otrack::Bgr8>::from(frame), {}};
    f.stamp.sequence = i;
    f.stamp.timestamp = static_cast<double>(i) / 30.0;
    const auto obs = extract.process(f, pose);  // feedback: the pose stage's last poses
    windowed = obs.windowed;
    benchmark::DoNotOptimize(pose.process(obs));
    copy(obs, out);
  }
};

// The whole method with feedback, extract | pose | Kalman, the filter's prediction fed to
// the extractor's windows and the pose stage's choice: as a pipeline (aruco_tracker), and
// the same three stages called by hand. The ratio is what the pipeline's feedback costs.
struct OtrackMethodPipeline {
  static const Scene& data() { return scene(); }
  static constexpr const char* kName = "otrack method, pipeline";
  decltype(otrack::aruco_tracker(otrack::MemorySource<otrack::Bgr8>{{}}, scene().camera, scene().tool)) tracker =
      otrack::aruco_tracker(otrack::MemorySource<otrack::Bgr8>{{}}, scene().camera, scene().tool);
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t i, Detected& out) {
    otrack::Frame<otrack::Bgr8> f{otrack::ImageView<otrack::Bgr8>::from(frame), {}};
    f.stamp.sequence = i;
    f.stamp.timestamp = static_cast<double>(i) / 30.0;
    tracker.process(f, [](const otrack::ToolPose& p) { benchmark::DoNotOptimize(p); });
    out.ids.assign(1, 7);
  }
};
// The method with KLT on the marker (otrack::MarkersWithKlt, otrack-track's aruco-klt): what
// tracking the marker's corners frame to frame costs beside the method above.
inline auto aruco_with_klt() {
  return otrack::MemorySource<otrack::Bgr8>{{}} |
         otrack::MarkersWithKlt{otrack::chain(otrack::ArucoExtract{scene().tool, scene().camera},
                                              otrack::PlanarPose{scene().tool, scene().camera}),
                                scene().tool, scene().camera} |
         otrack::Kalman{};
}
struct OtrackMethodWithKlt {
  static const Scene& data() { return scene(); }
  static constexpr const char* kName = "otrack method + KLT";
  decltype(aruco_with_klt()) tracker = aruco_with_klt();
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t i, Detected& out) {
    otrack::Frame<otrack::Bgr8> f{otrack::ImageView<otrack::Bgr8>::from(frame), {}};
    f.stamp.sequence = i;
    f.stamp.timestamp = static_cast<double>(i) / 30.0;
    const auto& extract = tracker.stage<1>().markers().stage<0>();
    const std::size_t before = extract.window_frames();
    tracker.process(f, [](const otrack::ToolPose& p) { benchmark::DoNotOptimize(p); });
    windowed = extract.window_frames() > before;
    out.ids.assign(1, 7);
  }
};
struct OtrackMethodByHand {
  static const Scene& data() { return scene(); }
  static constexpr const char* kName = "otrack method, by hand";
  otrack::ArucoExtract extract{scene().tool, scene().camera};
  otrack::PlanarPose pose{scene().tool, scene().camera};  // its default range is aruco_tracker's
  otrack::Kalman kalman;
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t i, Detected& out) {
    otrack::Frame<otrack::Bgr8> f{otrack::ImageView<otrack::Bgr8>::from(frame), {}};
    f.stamp.sequence = i;
    f.stamp.timestamp = static_cast<double>(i) / 30.0;
    const auto obs = extract.process(f, kalman);
    benchmark::DoNotOptimize(kalman.process(pose.process(obs, kalman)));
    out.ids.assign(1, 7);
  }
};

#ifdef OTRACK_BENCH_APRILTAG
// libapriltag as a user would call it: grey frame, the library's defaults (quad_decimate 2,
// refine_edges, 2 bits corrected), one thread; the tool's id kept.
struct LibAprilTag {
  static constexpr const char* kName = "libapriltag (defaults)";
  static const Scene& data() { return tag_scene(); }
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = [this] {
    apriltag_detector_t* d = apriltag_detector_create();
    apriltag_detector_add_family(d, family);
    d->nthreads = 1;
    return d;
  }();
  cv::Mat grey;
  bool windowed = false;
  LibAprilTag() = default;
  LibAprilTag(const LibAprilTag&) = delete;
  LibAprilTag& operator=(const LibAprilTag&) = delete;
  ~LibAprilTag() {
    apriltag_detector_destroy(detector);
    tag36h11_destroy(family);
  }
  void run(cv::Mat& frame, std::size_t, Detected& out) {
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    image_u8_t im{grey.cols, grey.rows, static_cast<std::int32_t>(grey.step[0]), grey.data};
    zarray_t* found = apriltag_detector_detect(detector, &im);
    out.ids.clear();
    out.corners.clear();
    for (int j = 0; j < zarray_size(found); ++j) {
      apriltag_detection_t* d = nullptr;
      zarray_get(found, j, &d);
      if (d->id != 3) continue;
      out.ids.push_back(d->id);
      // libapriltag's order and pixel-corner convention, mapped to ArUco's (as otrack does).
      constexpr int kOrder[4] = {1, 0, 3, 2};
      std::array<cv::Point2d, 4> c;
      for (std::size_t k = 0; k < 4; ++k) c[k] = {d->p[kOrder[k]][0] - 0.5, d->p[kOrder[k]][1] - 0.5};
      out.corners.push_back(c);
    }
    apriltag_detections_destroy(found);
  }
};

struct OtrackAprilTagFull {
  static constexpr const char* kName = "otrack AprilTag full frame";
  static const Scene& data() { return tag_scene(); }
  otrack::AprilTagExtract extract{tag_scene().tool, tag_scene().camera};
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t i, Detected& out) {
    otrack::Frame<otrack::Bgr8> f{otrack::ImageView<otrack::Bgr8>::from(frame), {}};
    f.stamp.sequence = i;
    copy(extract.process(f), out);
  }
};

struct OtrackAprilTagWindow {
  static constexpr const char* kName = "otrack AprilTag windows";
  static const Scene& data() { return tag_scene(); }
  otrack::AprilTagExtract extract{tag_scene().tool, tag_scene().camera};
  otrack::PlanarPose pose{tag_scene().tool, tag_scene().camera};
  bool windowed = false;
  void run(cv::Mat& frame, std::size_t i, Detected& out) {
    otrack::Frame<otrack::Bgr8> f{otrack::ImageView<otrack::Bgr8>::from(frame), {}};
    f.stamp.sequence = i;
    f.stamp.timestamp = static_cast<double>(i) / 30.0;
    const auto obs = extract.process(f, pose);  // feedback: the pose stage's last poses
    windowed = obs.windowed;
    benchmark::DoNotOptimize(pose.process(obs));
    copy(obs, out);
  }
};
#endif

template <class Method>
void BM_Aruco(benchmark::State& st) {
  const Scene& sc = Method::data();
  std::vector<cv::Mat> frames = sc.frames;
  Method m;
  Detected out;
  std::size_t i = 0, found = 0, windowed = 0;
  for (auto _ : st) {
    m.run(frames[ping_pong(i, frames.size())], i, out);
    found += out.ids.size();
    windowed += m.windowed;
    ++i;
    benchmark::DoNotOptimize(out);
  }
  st.counters["found_%"] = 100.0 * static_cast<double>(found) / static_cast<double>(std::max<std::size_t>(i, 1));
  st.counters["window_%"] = 100.0 * static_cast<double>(windowed) / static_cast<double>(std::max<std::size_t>(i, 1));
}

// Over two passes of the sequence (ping-pong, as timed): ids equal to OpenCV's default
// mode, and the largest corner difference.
template <class Method>
void agreement(std::vector<std::string>& lines) {
  const Scene& sc = scene();
  std::vector<cv::Mat> frames = sc.frames;
  OpenCv<Mode::standard> reference;
  Method m;
  Detected a, b;
  int mismatched = 0, compared = 0;
  double worst = 0.0, sum = 0.0;
  const std::size_t n = 2 * (2 * frames.size() - 2);
  for (std::size_t i = 0; i < n; ++i) {
    cv::Mat& f = frames[ping_pong(i, frames.size())];
    reference.run(f, i, a);
    m.run(f, i, b);
    if (a.ids != b.ids) { ++mismatched; continue; }
    for (std::size_t j = 0; j < a.ids.size(); ++j)
      for (std::size_t k = 0; k < 4; ++k) {
        const double d = std::hypot(a.corners[j][k].x - b.corners[j][k].x, a.corners[j][k].y - b.corners[j][k].y);
        worst = std::max(worst, d);
        sum += d;
        ++compared;
      }
  }
  char line[256];
  std::snprintf(line, sizeof line, "%-26s %5zu frames  ids differ in %d  corner difference mean %.4f max %.4f px",
                Method::kName, n, mismatched, compared ? sum / compared : 0.0, worst);
  lines.emplace_back(line);
}

// Corners against the scene's ground truth over two passes of the sequence.
template <class Method>
void against_truth(std::vector<std::string>& lines) {
  const Scene& sc = Method::data();
  std::vector<cv::Mat> frames = sc.frames;
  Method m;
  Detected b;
  int missed = 0, compared = 0;
  double worst = 0.0, sum = 0.0;
  const std::size_t n = 2 * (2 * frames.size() - 2);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t f = ping_pong(i, frames.size());
    m.run(frames[f], i, b);
    if (b.ids.size() != 1) { ++missed; continue; }
    for (std::size_t k = 0; k < 4; ++k) {
      const double d = std::hypot(b.corners[0][k].x - sc.truth[f][k].x, b.corners[0][k].y - sc.truth[f][k].y);
      worst = std::max(worst, d);
      sum += d;
      ++compared;
    }
  }
  char line[256];
  std::snprintf(line, sizeof line, "%-26s %5zu frames  missed %d  corner error mean %.4f max %.4f px", Method::kName, n,
                missed, compared ? sum / compared : 0.0, worst);
  lines.emplace_back(line);
}

class RatioReporter : public RowTimes {
 public:
  void print_ratios() const {
    auto t = [&](const std::string& name) { return cpu(name); };
    auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
    const double standard = t("BM_Aruco<OpenCv<Mode::standard>>"), aruco3 = t("BM_Aruco<OpenCv<Mode::aruco3>>");
    const double full = t("BM_Aruco<OtrackFull<otrack::CornerRefinement::subpix>>");
    const double window = t("BM_Aruco<OtrackWindow<otrack::CornerRefinement::subpix>>");
    const double window_edges = t("BM_Aruco<OtrackWindow<otrack::CornerRefinement::edges>>");
    // CPU time of the one thread: the machine is shared, so wall time carries other jobs' load.
    std::printf("\nRatios of CPU time (same run; > 1 means the first is slower):\n");
    std::printf("  OpenCV default / OpenCV aruco3            %7.2f\n", ratio(standard, aruco3));
    std::printf("  OpenCV aruco3  / otrack full frame         %7.2f   (cold start: >= 1 is no slower than aruco3)\n",
                ratio(aruco3, full));
    std::printf("  OpenCV default / otrack full frame         %7.2f\n", ratio(standard, full));
    // The marker painted over: ArUco 3 misses, the cold start runs the default mode too.
    const double absent_standard = t("BM_Aruco<OpenCv<Mode::standard, true>>"),
                 absent_aruco3 = t("BM_Aruco<OpenCv<Mode::aruco3, true>>"),
                 absent_full = t("BM_Aruco<OtrackFull<otrack::CornerRefinement::subpix, true>>");
    std::printf("  tool absent: otrack full frame %.2f ms = OpenCV aruco3 %.2f + default %.2f ms (x %.2f of their sum);\n"
                "               the fallback costs %.2f ms over ArUco 3 alone, %.2f ms over the default mode alone\n",
                absent_full, absent_aruco3, absent_standard, ratio(absent_full, absent_aruco3 + absent_standard),
                absent_full - absent_aruco3, absent_full - absent_standard);
    std::printf("  OpenCV default / otrack windows            %7.2f   (steady state: the issue asks >= 20)\n",
                ratio(standard, window));
    std::printf("  OpenCV default / otrack windows, edges     %7.2f\n", ratio(standard, window_edges));
    const double by_pipeline = t("BM_Aruco<OtrackMethodPipeline>"), by_hand = t("BM_Aruco<OtrackMethodByHand>");
    std::printf("  method with feedback: pipeline / by hand  %7.3f   (what the pipeline's feedback costs: the issue asks within 2 %%)\n",
                ratio(by_pipeline, by_hand));
    std::printf("  method + KLT on the marker / method        %7.2f   (otrack-track's aruco-klt against aruco)\n",
                ratio(t("BM_Aruco<OtrackMethodWithKlt>"), by_pipeline));
    const double lib = t("BM_Aruco<LibAprilTag>"), tag_full = t("BM_Aruco<OtrackAprilTagFull>"),
                 tag_window = t("BM_Aruco<OtrackAprilTagWindow>");
    if (lib > 0) {
      std::printf("  libapriltag    / otrack AprilTag full      %7.2f\n", ratio(lib, tag_full));
      std::printf("  libapriltag    / otrack AprilTag windows   %7.2f\n", ratio(lib, tag_window));
    }
  }

};

void rows(benchmark::internal::Benchmark* b) { b->Unit(benchmark::kMillisecond)->MinTime(1.0); }

}  // namespace

BENCHMARK_TEMPLATE(BM_Aruco, OpenCv<Mode::standard>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OpenCv<Mode::aruco3>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackFull<otrack::CornerRefinement::subpix>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackFull<otrack::CornerRefinement::edges>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OpenCv<Mode::standard, true>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OpenCv<Mode::aruco3, true>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackFull<otrack::CornerRefinement::subpix, true>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackWindow<otrack::CornerRefinement::subpix>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackWindow<otrack::CornerRefinement::edges>)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackMethodByHand)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackMethodPipeline)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackMethodWithKlt)->Apply(rows);
#ifdef OTRACK_BENCH_APRILTAG
BENCHMARK_TEMPLATE(BM_Aruco, LibAprilTag)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackAprilTagFull)->Apply(rows);
BENCHMARK_TEMPLATE(BM_Aruco, OtrackAprilTagWindow)->Apply(rows);
#endif

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one thread, for every row
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  std::vector<std::string> lines;
  agreement<OpenCv<Mode::aruco3>>(lines);
  agreement<OtrackFull<otrack::CornerRefinement::subpix>>(lines);
  agreement<OtrackWindow<otrack::CornerRefinement::subpix>>(lines);
  agreement<OtrackWindow<otrack::CornerRefinement::edges>>(lines);
  std::printf("\nAgreement with OpenCV's default mode (cornerSubPix) on the same frames:\n");
  for (const auto& l : lines) std::printf("  %s\n", l.c_str());
  std::printf("  (edges moves the corners off cornerSubPix's inward bias on purpose: see docs/aruco.md)\n");
  lines.clear();
  against_truth<OpenCv<Mode::standard>>(lines);
  against_truth<OtrackWindow<otrack::CornerRefinement::edges>>(lines);
#ifdef OTRACK_BENCH_APRILTAG
  against_truth<LibAprilTag>(lines);
  against_truth<OtrackAprilTagFull>(lines);
  against_truth<OtrackAprilTagWindow>(lines);
#endif
  std::printf("\nCorners against ground truth (the rendered marker's projected corners):\n");
  for (const auto& l : lines) std::printf("  %s\n", l.c_str());
  benchmark::Shutdown();
}
