// otrack-track-box: follows a tool's image box through a recording with several experts
// fused as Product of Tracking Experts (docs/tracking.md): a detector (the learned one, or
// the tool's marker method), KLT and dense flow.
//
//   otrack-track-box --input frames/frame_%05d.png --detector detector.yaml --csv boxes_out.csv
//   otrack-track-box --input frames/frame_%05d.png --camera camera.yaml --tool tool.yaml --csv boxes_out.csv
//                    [--experts product|baseline|detector|klt|flow] [--truth boxes.csv]
//
// --experts baseline (or --baseline) runs detector + KLT (the detection when there is one,
// else KLT) instead of the product; detector, klt or flow runs one expert alone (the
// followers start on --truth's box for the first frame), for PoTE's comparison side by side. --truth scores the boxes against an annotated box file (formats.md; a frame is
// the last number in its image's name; frames up to the file's last one that it does not
// list count as out of view) and prints PoTE's measure, the IoU > 0.5 rate.
//
// The CSV: frame,timestamp,status,x,y,w,h,detected,experts (status tracked, lost, or
// bad_frame for a frame the source could not read; experts a bit per expert that took
// part: 1 the detector, 2 KLT, 4 flow).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <exception>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#pragma GCC diagnostic ignored "-Wnull-dereference"  // CLI11 under GCC 12 (see otrack_track.cpp)
#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <otrack/aruco.hpp>
#include <otrack/io/box_csv.hpp>
#include <otrack/otrack.hpp>
#include <otrack/tracking.hpp>

#include "common/stop_on_signal.hpp"

namespace {

struct Outputs {
  std::string csv;
  std::string truth;
};

// Every frame's box truth from an annotated box file, frames 0 to its last. The number in
// an image's name is the frame (0 the first: the source counts its frames from 0).
std::vector<otrack::FrameTruth> truths_from_boxes(const std::string& path) {
  constexpr std::uint64_t kMaxFrame = 10'000'000;  // beyond: names that are timestamps, not frame numbers
  std::vector<otrack::FrameTruth> truths;
  for (const otrack::AnnotatedBox& row : otrack::read_box_csv(path)) {
    const std::optional<std::uint64_t> frame = otrack::frame_number_of(row.image);
    if (!frame || *frame > kMaxFrame)
      throw otrack::FileError(path, "the image name '" + row.image.filename().string() +
                                        "' holds no frame number (0 to 10,000,000) to match the input's frames by");
    if (*frame >= truths.size()) truths.resize(*frame + 1);
    if (!truths[*frame].tools.empty())
      throw otrack::FileError(path, "frame " + std::to_string(*frame) + " has two boxes: --truth scores one tool");
    truths[*frame].tools.resize(1);
    truths[*frame].tools[0].box = row.box;
  }
  for (std::size_t i = 0; i < truths.size(); ++i) {
    truths[i].sequence = i;
    if (truths[i].tools.empty()) truths[i].tools.push_back({});
  }
  return truths;
}

// Writes each frame's box.
class BoxCsv {
 public:
  explicit BoxCsv(const std::string& path) : out_(path) {
    if (!out_) throw otrack::FileError(path, "cannot open for writing");
    out_ << "frame,timestamp,status,x,y,w,h,detected,experts\n";
  }
  void consume(const otrack::TrackedBox& t) {
    char row[200];
    if (t.box)
      std::snprintf(row, sizeof row, "%llu,%.6f,tracked,%.2f,%.2f,%.2f,%.2f,%d,%u\n",
                    static_cast<unsigned long long>(t.stamp.sequence), t.stamp.timestamp, t.box->x, t.box->y, t.box->w,
                    t.box->h, t.detected ? 1 : 0, t.answered);
    else
      std::snprintf(row, sizeof row, "%llu,%.6f,%s,,,,,0,0\n", static_cast<unsigned long long>(t.stamp.sequence),
                    t.stamp.timestamp, t.stamp.bad_frame ? "bad_frame" : "lost");
    out_ << row;
    tracked_ += t.box ? 1 : 0;
    ++frames_;
  }
  [[nodiscard]] std::uint64_t frames() const { return frames_; }
  [[nodiscard]] std::uint64_t tracked() const { return tracked_; }

 private:
  std::ofstream out_;
  std::uint64_t frames_ = 0, tracked_ = 0;
};

template <class Tracker>
int run(otrack::VideoSource source, Tracker tracker, const Outputs& o, std::vector<otrack::FrameTruth> truths,
        const char* what) {
  auto p = std::move(source) | std::move(tracker) | BoxCsv{o.csv} | otrack::BoxMetrics{truths};
  p.run();
  const BoxCsv& csv = p.template stage<BoxCsv>();
  std::printf("%s: %llu frames, a box in %llu; wrote %s\n", what, static_cast<unsigned long long>(csv.frames()),
              static_cast<unsigned long long>(csv.tracked()), o.csv.c_str());
  if (!o.truth.empty()) {
    const otrack::BoxSummary s = p.template stage<otrack::BoxMetrics>().summary();
    if (s.in_view == 0) {
      std::fprintf(stderr, "otrack-track-box: %s: no frame of the input has a box in it to score against\n", o.truth.c_str());
      return 1;
    }
    std::printf("against %s: IoU > 0.5 in %.1f %% of the %llu frames in view (mean IoU %.3f); TP %llu FP %llu FN %llu TN %llu\n",
                o.truth.c_str(), 100.0 * s.iou_rate, static_cast<unsigned long long>(s.in_view), s.mean_iou,
                static_cast<unsigned long long>(s.true_positives), static_cast<unsigned long long>(s.false_positives),
                static_cast<unsigned long long>(s.false_negatives), static_cast<unsigned long long>(s.true_negatives));
  }
  return 0;
}

// An expert that --experts may leave out: one that is off abstains on every frame. So one
// tracker type per detector serves every combination (one instantiation: build time).
template <class E>
struct Switchable {
  E expert;
  bool on = true;
  std::optional<otrack::BoxAnswer> detect(const otrack::BoxFrame& f)
    requires otrack::BoxDetector<E>
  {
    return on ? expert.detect(f) : std::nullopt;
  }
  std::optional<otrack::BoxAnswer> follow(const otrack::BoxFrame& f)
    requires otrack::BoxFollower<E>
  {
    return on ? expert.follow(f) : std::nullopt;
  }
  void reseed(const otrack::BoxFrame& f, const otrack::Box& b)
    requires otrack::BoxFollower<E>
  {
    if (on) expert.reseed(f, b);
  }
  [[nodiscard]] bool drifting() const
    requires otrack::BoxFollower<E>
  {
    return on && expert.drifting();
  }
  void relocate(const otrack::Box& b)
    requires requires(E& e) { e.relocate(b); }
  {
    if (on) expert.relocate(b);
  }
};

// The combinations --experts names, as PoTE's Table I sets them side by side.
struct Experts {
  const char* name;
  const char* what;
  bool detector, klt, flow;
  otrack::BoxFusion fusion;
};
constexpr Experts kExperts[] = {
    {"product", "product of detector, KLT and flow", true, true, true, otrack::BoxFusion::product},
    {"baseline", "detector + KLT", true, true, false, otrack::BoxFusion::detector_first},
    {"detector", "detector alone", true, false, false, otrack::BoxFusion::product},
    {"klt", "KLT alone", false, true, false, otrack::BoxFusion::product},
    {"flow", "flow alone", false, false, true, otrack::BoxFusion::product},
};

template <class Detector>
int track(otrack::VideoSource source, Detector detector, const Experts& e, otrack::BoxUncertainty uncertainty,
          const Outputs& o) {
  otrack::BoxTrackerOptions options;
  options.fusion = e.fusion;
  options.uncertainty = uncertainty;
  if (!e.detector) options.max_frames_undetected = 0;  // followers alone: nothing would ever confirm them
  otrack::BoxTracker tracker{options, Switchable<Detector>{std::move(detector), e.detector},
                             Switchable<otrack::KltBox>{otrack::KltBox{}, e.klt}, Switchable<otrack::FlowBox>{otrack::FlowBox{}, e.flow}};
  std::vector<otrack::FrameTruth> truths;
  if (!o.truth.empty()) truths = truths_from_boxes(o.truth);
  if (!e.detector) {  // followers cannot start a track: they start on the truth's box of frame 0
    if (truths.empty() || !truths[0].tools[0].box) {
      std::fprintf(stderr, "otrack-track-box: --experts %s cannot start a track: give --truth with a box for the first frame\n", e.name);
      return 2;
    }
    tracker.start(*truths[0].tools[0].box);
  }
  return run(std::move(source), std::move(tracker), o, std::move(truths), e.what);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"otrack-track-box: a tool's image box through a recording, experts fused (PoTE)"};
  std::string input, model, camera_path, tool_path;
  Outputs o;
  bool baseline = false;
  std::string experts = "product";
  double fps = 0.0;
  app.add_option("--input", input, "video file, image pattern (frames/frame_%05d.png) or folder")->required();
  app.add_option("--detector", model, "a learned detector (otrack-train-detector's model file)")->check(CLI::ExistingFile);
  app.add_option("--camera", camera_path, "with --tool: the tool's marker method as the detector")->check(CLI::ExistingFile);
  app.add_option("--tool", tool_path, "the tool file (spheres or ArUco markers)")->check(CLI::ExistingFile);
  app.add_option("--csv", o.csv, "the boxes, one row per frame")->required();
  app.add_option("--truth", o.truth, "score against this annotated box file (image,x,y,w,h)")->check(CLI::ExistingFile);
  auto* baseline_flag = app.add_flag("--baseline", baseline, "detector + KLT instead of the product (--experts baseline)");
  app.add_option("--experts", experts,
                 "product (default), baseline (detector + KLT), or one expert alone: detector, klt or flow "
                 "(klt and flow start on --truth's box for the first frame)")
      ->check(CLI::IsMember({"product", "baseline", "detector", "klt", "flow"}))
      ->excludes(baseline_flag);
  app.add_option("--fps", fps, "frame rate of an image sequence (default 30)");
  const std::map<std::string, otrack::BoxUncertainty> uncertainties{{"learned", otrack::BoxUncertainty::learned},
                                                                     {"expert", otrack::BoxUncertainty::expert},
                                                                     {"box_size", otrack::BoxUncertainty::box_size}};
  otrack::BoxUncertainty uncertainty = otrack::BoxUncertainty::learned;
  app.add_option("--uncertainty", uncertainty,
                 "the experts' covariances: learned (default: each follower's own plus its record against the "
                 "detections), expert (their own), box_size (PoTE's eq. 4 for all)")
      ->transform(CLI::CheckedTransformer(uncertainties, CLI::ignore_case));
  CLI11_PARSE(app, argc, argv);
  if (model.empty() == (camera_path.empty() || tool_path.empty())) {
    std::fprintf(stderr, "otrack-track-box: give a detector: --detector model.yaml, or --camera and --tool (not both)\n");
    return 2;
  }
  if (baseline) experts = "baseline";
  const Experts& chosen = *std::find_if(std::begin(kExperts), std::end(kExperts), [&](const Experts& x) { return experts == x.name; });
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  try {
    otrack::VideoSource source(input, fps);
    otrack_examples::install_stop_on_signal();
    if (!model.empty()) return track(std::move(source), otrack::HogBoxDetector{otrack::load_hog_model(model)}, chosen, uncertainty, o);
    const otrack::CameraModel camera = otrack::load_camera(camera_path);
    const otrack::Tool tool = otrack::load_tool(tool_path);
    source.expect_size(camera.width(), camera.height());
    if (tool.kind == otrack::MarkerKind::spheres) {
      if (!tool.spheres.colors.empty()) {
        std::fprintf(stderr, "otrack-track-box: %s gives each sphere a colour: the one-camera sphere method does not take those\n",
                     tool_path.c_str());
        return 2;
      }
      return track(std::move(source),
                   otrack::MarkerBoxDetector{otrack::chain(otrack::HsvThreshold{tool.spheres.color},
                                                           otrack::Blobs{otrack::sphere_blob_limits(tool, camera)},
                                                           otrack::SpherePose{tool, camera}),
                                             camera, tool},
                   chosen, uncertainty, o);
    }
    return track(std::move(source),
                 otrack::MarkerBoxDetector{otrack::chain(otrack::ArucoExtract{tool, camera}, otrack::PlanarPose{tool, camera}),
                                           camera, tool},
                 chosen, uncertainty, o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-track-box: %s\n", e.what());
    return 2;
  }
}
