// Box tracking with several experts (Product of Tracking Experts): the box truth of the
// scenes, the IoU metric, KLT and dense flow as followers, marker methods as detectors,
// their product against the detector + KLT baseline and each expert alone, on rendered
// sequences with fast motion, motion blur and partial occlusion.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/aruco.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>
#include <otrack/tracking.hpp>

#include "scene_score.hpp"

namespace {

// A preset's tool moving six times as fast, blurred (4 sub-frames, half the frame time
// open), over 150 frames.
otrack::SceneConfig fast_and_blurred(const char* preset) {
  otrack::SceneConfig s = otrack::scene_preset(preset);
  s.frame_count = 150;
  s.still.clear();
  s.motion.time_scale = 6.0;
  s.motion_blur = {true, 4, 0.5};
  return s;
}

// The aruco tool, its marker partly hidden by a disc in two stretches.
otrack::SceneConfig hard_aruco_scene() {
  otrack::SceneConfig s = fast_and_blurred("aruco");
  otrack::Occluder disc;
  disc.frames = {30, 55};
  disc.radius = 12.0;
  otrack::Occluder later = disc;
  later.frames = {95, 120};
  later.radius = 16.0;
  s.occluders = {disc, later};
  return s;
}

// The sphere pointer, a sphere hidden by a disc, then two by a bar.
otrack::SceneConfig hard_sphere_scene() {
  otrack::SceneConfig s = fast_and_blurred("spheres");
  otrack::Occluder disc;
  disc.frames = {30, 55};
  disc.covers = 0b0100;
  otrack::Occluder bar;
  bar.frames = {95, 120};
  bar.covers = 0b0011;
  bar.shape = otrack::OccluderShape::bar;
  s.occluders = {disc, bar};
  return s;
}

std::vector<cv::Mat> render(const otrack::SceneConfig& scene) {
  std::vector<cv::Mat> frames;
  otrack::SyntheticSource source{scene};
  while (auto f = source.next()) frames.push_back(f->image.mat().clone());
  return frames;
}

auto aruco_detector(const otrack::SceneConfig& scene) {
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  return otrack::MarkerBoxDetector{otrack::chain(otrack::ArucoExtract{tool, cam}, otrack::PlanarPose{tool, cam}), cam, tool};
}

auto sphere_detector(const otrack::SceneConfig& scene) {
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  return otrack::MarkerBoxDetector{otrack::chain(otrack::HsvThreshold{tool.spheres.color},
                                                 otrack::Blobs{otrack::sphere_blob_limits(tool, cam)},
                                                 otrack::SpherePose{tool, cam}),
                                   cam, tool};
}

struct Scored {
  otrack::BoxSummary summary;
  std::size_t reseeds = 0;
};

// Runs `tracker` over the frames; with `start_from_truth`, its track starts on the first
// frame's true box (for followers alone, which cannot start a track).
template <class Tracker>
Scored run(Tracker tracker, const std::vector<cv::Mat>& frames, const otrack::SceneConfig& scene, bool start_from_truth) {
  const std::vector<otrack::FrameTruth> truths = otrack::scene_truths(scene);
  if (start_from_truth) tracker.start(*truths.at(0).tools[0].box);
  auto p = otrack::MemorySource<otrack::Bgr8>{frames, scene.fps} | std::move(tracker) | otrack::BoxMetrics{truths};
  p.run();
  return {p.template stage<otrack::BoxMetrics>().summary(), p.template stage<1>().reseeds()};
}

void print(const char* name, const Scored& s) {
  std::printf("[box] %-28s IoU>0.5 %5.1f %%  mean IoU %.3f  TP %3llu FP %3llu FN %3llu TN %3llu  reseeds %zu\n", name,
              100.0 * s.summary.iou_rate, s.summary.mean_iou, static_cast<unsigned long long>(s.summary.true_positives),
              static_cast<unsigned long long>(s.summary.false_positives),
              static_cast<unsigned long long>(s.summary.false_negatives),
              static_cast<unsigned long long>(s.summary.true_negatives), s.reseeds);
}

// The comparison the tracking issue asks for, side by side: the detector alone, KLT and
// flow alone (started on the true box: they cannot start a track), detector + KLT (the
// baseline) and the product of all three. `detector` is copied into each tracker.
struct Comparison {
  Scored detector, klt, flow, baseline, product;
};

template <class Detector>
Comparison compare(const char* label, const Detector& detector, const std::vector<cv::Mat>& frames,
                   const otrack::SceneConfig& scene, otrack::BoxTrackerOptions product = {}) {
  otrack::BoxTrackerOptions baseline;
  baseline.fusion = otrack::BoxFusion::detector_first;
  otrack::BoxTrackerOptions alone;
  alone.max_frames_undetected = 0;
  Comparison c;
  c.detector = run(otrack::BoxTracker{product, detector}, frames, scene, false);
  c.klt = run(otrack::BoxTracker{alone, otrack::KltBox{}}, frames, scene, true);
  c.flow = run(otrack::BoxTracker{alone, otrack::FlowBox{}}, frames, scene, true);
  c.baseline = run(otrack::BoxTracker{baseline, detector, otrack::KltBox{}}, frames, scene, false);
  c.product = run(otrack::BoxTracker{product, detector, otrack::KltBox{}, otrack::FlowBox{}}, frames, scene, false);
  const std::string l = label;
  print((l + ": detector alone").c_str(), c.detector);
  print((l + ": KLT alone").c_str(), c.klt);
  print((l + ": flow alone").c_str(), c.flow);
  print((l + ": detector + KLT").c_str(), c.baseline);
  print((l + ": product").c_str(), c.product);
  return c;
}

}  // namespace

TEST_CASE("box truth: the tool's markers' outline, clipped to the image, empty out of view") {
  const otrack::SceneConfig scene = otrack::scene_preset("spheres");
  const auto& cam = scene.rig[0];
  const auto& tool = scene.tools[0];
  const otrack::FrameTruth t = scene.truth(10);
  REQUIRE(t.tools[0].box);
  const otrack::Box b = *t.tools[0].box;
  for (const Eigen::Vector3d& p : tool.spheres.points) {
    const Eigen::Vector2d px = cam.project(t.tools[0].T_camera_tool * p);
    CHECK(px.x() > b.x);
    CHECK(px.x() < b.x + b.w);
    CHECK(px.y() > b.y);
    CHECK(px.y() < b.y + b.h);
  }
  // Behind the camera: no box. Half out of the image: clipped to it.
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation() = Eigen::Vector3d(0, 0, -300);
  CHECK_FALSE(otrack::tool_box(cam, tool, behind));
  Eigen::Isometry3d at_edge = Eigen::Isometry3d::Identity();
  at_edge.translation() = cam.ray(Eigen::Vector2d(0.0, 540.0)) * 300.0;
  const auto clipped = otrack::tool_box(cam, tool, at_edge);
  REQUIRE(clipped);
  CHECK(clipped->x == 0.0);
  CHECK(clipped->w > 0.0);
}

TEST_CASE("IoU metric: true and false positives and negatives, the IoU > 0.5 rate") {
  std::vector<otrack::FrameTruth> truths(4);
  for (std::size_t i = 0; i < truths.size(); ++i) {
    truths[i].sequence = i;
    truths[i].tools.push_back({});
  }
  truths[0].tools[0].box = otrack::Box{100, 100, 50, 50};
  truths[1].tools[0].box = otrack::Box{100, 100, 50, 50};
  truths[2].tools[0].box = otrack::Box{100, 100, 50, 50};
  otrack::BoxMetrics m{truths};
  const auto at = [](std::uint64_t i, std::optional<otrack::Box> b) {
    otrack::TrackedBox t;
    t.stamp.sequence = i;
    t.box = b;
    return t;
  };
  m.consume(at(0, otrack::Box{105, 100, 50, 50}));  // IoU 0.82: true positive
  m.consume(at(1, otrack::Box{130, 100, 50, 50}));  // IoU 0.25: false positive
  m.consume(at(2, std::nullopt));                   // missed: false negative
  m.consume(at(3, std::nullopt));                   // out of view, nothing reported: true negative
  const otrack::BoxSummary s = m.summary();
  CHECK(s.frames == 4);
  CHECK(s.in_view == 3);
  CHECK(s.true_positives == 1);
  CHECK(s.false_positives == 1);
  CHECK(s.false_negatives == 1);
  CHECK(s.true_negatives == 1);
  CHECK(s.iou_rate == Approx(1.0 / 3.0));
  CHECK(s.accuracy == Approx(0.5));
  CHECK(s.mean_iou == Approx((45.0 * 50 / (55.0 * 50) + 20.0 / 80.0) / 3.0));
}

TEST_CASE("box experts on a fast, blurred, partly occluded ArUco sequence: the product beats detector + KLT and each expert") {
  const otrack::SceneConfig scene = hard_aruco_scene();
  const std::vector<cv::Mat> frames = render(scene);
  REQUIRE(frames.size() == 150);
  const Comparison c = compare("aruco", aruco_detector(scene), frames, scene);
  CHECK(c.product.summary.iou_rate >= c.baseline.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.detector.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.klt.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.flow.summary.iou_rate);
  // The covariances the product weighs by: PoTE's eq. 4, and the experts' own (printed).
  for (const auto u : {otrack::BoxUncertainty::box_size, otrack::BoxUncertainty::expert}) {
    otrack::BoxTrackerOptions o;
    o.uncertainty = u;
    print(u == otrack::BoxUncertainty::box_size ? "aruco: product, PoTE eq. 4" : "aruco: product, experts' own spread",
          run(otrack::BoxTracker{o, aruco_detector(scene), otrack::KltBox{}, otrack::FlowBox{}}, frames, scene, false));
  }
}

// Tip errors of a pose run, apart for the frames where the tool is fully visible and those
// where it is partly hidden.
struct PoseParts {
  std::vector<double> visible, partial;
  std::uint64_t false_poses = 0;
  static double at(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  }
};

struct InspectNothing {
  template <class P>
  void operator()(P&) const {}
};

// The pipeline `make` builds over the frames, scored; `inspect(pipeline)` after the run.
template <class Make, class Inspect = InspectNothing>
PoseParts run_poses(const char* name, Make make, const std::vector<cv::Mat>& frames, const otrack::SceneConfig& scene,
                    Inspect inspect = {}) {
  otrack_test::SceneScore score = otrack_test::scene_score(scene);
  auto p = make(otrack::MemorySource<otrack::Bgr8>{frames, scene.fps});
  p.run([&](const otrack::ToolPose& pose) { score.consume(pose); });
  inspect(p);
  PoseParts parts;
  parts.false_poses = otrack_test::print_score(score, "pose experts", name).false_poses;
  for (const otrack::FrameScore& f : score.frames())
    if (f.tracked && f.has_truth && !f.unseen) (f.fully_visible ? parts.visible : parts.partial).push_back(f.tip_mm);
  std::printf("[pose experts] %-34s fully visible: %3zu poses, tip median %.3f p95 %.3f mm | partly hidden: %3zu poses, "
              "tip median %.3f max %.3f mm\n",
              name, parts.visible.size(), PoseParts::at(parts.visible, 0.5), PoseParts::at(parts.visible, 0.95),
              parts.partial.size(), PoseParts::at(parts.partial, 0.5), PoseParts::at(parts.partial, 1.0));
  return parts;
}

TEST_CASE("pose experts: the ArUco pose and a KLT pose on the marker carry the tool through partial occlusion") {
  // The ArUco tool twice as fast as the preset, blurred, its marker partly hidden in frames
  // 30-55 and 95-120: ArUco decodes no partly hidden marker.
  const otrack::SceneConfig scene = otrack::scene_preset("aruco_occluded");
  const std::vector<cv::Mat> frames = render(scene);
  const auto& tool = scene.tools[0];
  const auto& cam = scene.rig[0];
  const auto aruco = [&] { return otrack::chain(otrack::ArucoExtract{tool, cam}, otrack::PlanarPose{tool, cam}); };
  const PoseParts alone = run_poses("ArUco alone", [&](auto src) { return std::move(src) | aruco() | otrack::Kalman{}; },
                                    frames, scene);
  const PoseParts first = run_poses(
      "ArUco first, else KLT", [&](auto src) { return std::move(src) | otrack::MarkersWithKlt{aruco(), tool, cam} | otrack::Kalman{}; },
      frames, scene);
  otrack::MarkersWithKltOptions fused;
  fused.product = true;
  otrack::MarkersWithKltStats product_stats;
  const PoseParts product = run_poses(
      "product (ArUco, KLT)", [&](auto src) { return std::move(src) | otrack::MarkersWithKlt{aruco(), tool, cam, fused} | otrack::Kalman{}; },
      frames, scene, [&](auto& p) { product_stats = p.template stage<1>().stats(); });
  otrack::MarkersWithKltOptions capped;
  capped.max_klt_frames = 5;
  const PoseParts short_leash = run_poses(
      "ArUco first, KLT alone 5 frames at most", [&](auto src) { return std::move(src) | otrack::MarkersWithKlt{aruco(), tool, cam, capped} | otrack::Kalman{}; },
      frames, scene);
  CHECK(alone.partial.empty());
  CHECK(alone.false_poses == 0);
  // Both ways carry the tool through about half of the hidden frames, under 4 mm at the tip
  // (features on a 50 mm marker, 100 mm from the tip), with no false pose anywhere; where
  // the marker is seen, the default is ArUco's pose itself, and the product stays near it.
  for (const PoseParts* p : {&first, &product}) {
    CHECK(p->false_poses == 0);
    CHECK(p->partial.size() >= 18);
    CHECK(PoseParts::at(p->partial, 1.0) <= 4.0);
    CHECK(p->visible.size() >= alone.visible.size());
  }
  CHECK(PoseParts::at(first.visible, 0.5) == Approx(PoseParts::at(alone.visible, 0.5)).margin(0.02));
  // The product fused the two where both answered.
  CHECK(product_stats.fused > 50);
  CHECK(product_stats.klt_alone >= product.partial.size());  // KLT alone where ArUco saw nothing
  CHECK(PoseParts::at(product.visible, 0.5) <= PoseParts::at(alone.visible, 0.5) + 0.15);
  CHECK(PoseParts::at(product.visible, 0.95) <= PoseParts::at(alone.visible, 0.95) + 0.5);
  // KLT alone is held to max_klt_frames in each of the two hidden stretches.
  CHECK(short_leash.partial.size() > 0);
  CHECK(short_leash.partial.size() <= 2 * static_cast<std::size_t>(capped.max_klt_frames));
  // A frame of another size is lost as a bad frame, and the track goes on after it.
  {
    otrack::MarkersWithKlt stage{aruco(), tool, cam};
    const auto at = [&](cv::Mat image, std::uint64_t i) {
      otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(image), {}};
      f.stamp.sequence = i;
      f.stamp.timestamp = static_cast<double>(i) / scene.fps;
      return stage.process(f);
    };
    for (std::uint64_t i = 0; i < 6; ++i) REQUIRE(at(frames[i], i).tracked());
    const std::uint64_t klt_before = stage.stats().klt_poses, restarts_before = stage.stats().klt_restarts;
    REQUIRE(klt_before > 0);
    CHECK(at(cv::Mat(480, 640, CV_8UC3, cv::Scalar(128, 128, 128)), 6).lost_reason == otrack::LostReason::bad_frame);
    CHECK(stage.stats().klt_poses == klt_before);  // nothing measured on the bad frame
    CHECK(at(frames[7], 7).tracked());
    // KLT went on from frame 5 to frame 7: the bad frame did not reset its track.
    CHECK(stage.stats().klt_poses == klt_before + 1);
    CHECK(stage.stats().klt_restarts == restarts_before);
  }
  // A tool with neither a printed marker nor a mesh gives KLT nothing to follow.
  const otrack::Tool spheres = otrack::sphere_pointer_tool();
  CHECK_THROWS_WITH((otrack::MarkersWithKlt{otrack::chain(otrack::HsvThreshold{spheres.spheres.color},
                                                          otrack::Blobs{otrack::sphere_blob_limits(spheres, cam)},
                                                          otrack::SpherePose{spheres, cam}),
                                            spheres, cam}),
                    Catch::Contains("no surface to track features on"));
}

TEST_CASE("box experts on a fast, blurred, partly occluded sphere sequence: the product beats detector + KLT and each expert") {
  const otrack::SceneConfig scene = hard_sphere_scene();
  const std::vector<cv::Mat> frames = render(scene);
  const Comparison c = compare("spheres", sphere_detector(scene), frames, scene);
  CHECK(c.product.summary.iou_rate >= c.baseline.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.detector.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.klt.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.flow.summary.iou_rate);
}

namespace {

const char* const kData = "/usr/share/doc/opencv-doc/examples/data/";

// The planar tool at 720p over a photograph (opencv-doc's), as a tool without markers: the
// learned detector knows nothing of ArUco codes, it learns the tool's look from boxes. (The
// sphere pointer's look, four discs with the background between them, is no object for
// HOG: trained the same way it found 64 of its 120 training boxes and none over a new
// photograph.)
otrack::SceneConfig photo_scene(const char* photo, std::uint64_t seed, bool hard) {
  otrack::SceneConfig s = hard ? hard_aruco_scene() : otrack::scene_preset("aruco");
  s.rig = {otrack::detail::preset_camera_720p()};
  s.background.image_path = std::string(kData) + photo;
  s.distractors = {};
  s.seed = seed;
  s.still.clear();
  s.frame_count = hard ? 150 : 120;
  return s;
}

// The learned detector with its detections computed once per frame and shared by the
// trackers compared (detector alone, detector + KLT, the product): HOG's scan is a function of
// the frame alone, and it is most of this test's time.
struct SharedHogDetector {
  std::shared_ptr<otrack::HogDetector> hog;
  std::shared_ptr<std::map<std::uint64_t, std::vector<otrack::ScoredBox>>> seen =
      std::make_shared<std::map<std::uint64_t, std::vector<otrack::ScoredBox>>>();
  std::optional<otrack::BoxAnswer> detect(const otrack::BoxFrame& f) {
    auto it = seen->find(f.frame.stamp.sequence);
    if (it == seen->end()) it = seen->emplace(f.frame.stamp.sequence, hog->detect(f.grey)).first;
    return otrack::HogBoxDetector::answer(it->second, f);
  }
};

std::vector<otrack::HogTrainingImage> training_images(const otrack::SceneConfig& scene, int every) {
  std::vector<otrack::HogTrainingImage> images;
  otrack::SyntheticSource source{scene};
  while (auto f = source.next()) {
    if (f->stamp.sequence % static_cast<std::uint64_t>(every) != 0) continue;
    otrack::HogTrainingImage im;
    im.image = f->image.mat().clone();
    if (source.truth().tools[0].box) im.boxes.push_back(*source.truth().tools[0].box);
    images.push_back(std::move(im));
  }
  return images;
}

}  // namespace

TEST_CASE("learned detector (HOG + linear SVM): trained over two photographs, over a third the product beats each expert alone and matches detector + KLT") {
  std::vector<otrack::HogTrainingImage> train = training_images(photo_scene("building.jpg", 21, false), 2);
  for (auto& im : training_images(photo_scene("home.jpg", 22, false), 2)) train.push_back(std::move(im));
  otrack::HogTrainReport report;
  const otrack::HogModel model = otrack::train_hog_detector(train, {}, &report);
  std::printf("[box] HOG model: %zu components; %zu positives, %zu negatives, %zu hard negatives\n", model.components.size(),
              report.positives, report.negatives, report.hard_negatives);
  for (const otrack::HogComponent& k : model.components)
    std::printf("[box]   window %dx%d, image scale %.3f, min score %.3f\n", k.window.width, k.window.height, k.image_scale,
                k.min_score);
  CHECK(report.positives >= 80);

  const otrack::SceneConfig scene = photo_scene("aero1.jpg", 23, true);
  const std::vector<cv::Mat> frames = render(scene);
  const Comparison c = compare("HOG", SharedHogDetector{std::make_shared<otrack::HogDetector>(model)}, frames, scene);
  CHECK(c.detector.summary.iou_rate > 0.8);
  // Detector + KLT is perfect on this sequence, so the product can only match it (the tool
  // without markers, where it beats it, is in docs/results.md).
  CHECK(c.product.summary.iou_rate >= c.baseline.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.detector.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.klt.summary.iou_rate);
  CHECK(c.product.summary.iou_rate > c.flow.summary.iou_rate);
}

namespace {

// A flat white plate with a black rim on a noisy background, 3:1 or 1:1, at a random place
// and size: two box shapes, as a tool seen side on and end on.
otrack::HogTrainingImage plate_image(std::mt19937& rng, bool wide) {
  otrack::HogTrainingImage im;
  im.image = cv::Mat(360, 480, CV_8UC1);
  cv::RNG noise(rng());  // not OpenCV's global generator: the images do not depend on who drew from it before
  noise.fill(im.image, cv::RNG::NORMAL, 110, 25);
  cv::GaussianBlur(im.image, im.image, cv::Size(5, 5), 1.5);
  // (larger than the windows, so that frames are shrunk: a test of the shapes, not of the
  // scales, kept quick)
  const double h = std::uniform_real_distribution<double>(80, 100)(rng), w = wide ? 3.0 * h : h;
  const otrack::Box b{std::uniform_real_distribution<double>(10, 470 - w)(rng),
                      std::uniform_real_distribution<double>(10, 350 - h)(rng), w, h};
  const cv::Rect r = otrack::box_pixels(b, im.image.size());
  cv::rectangle(im.image, r, cv::Scalar(20), cv::FILLED);
  cv::rectangle(im.image, cv::Rect(r.x + 6, r.y + 6, r.width - 12, r.height - 12), cv::Scalar(235), cv::FILLED);
  im.boxes.push_back(b);
  return im;
}

// The share of images whose best detection overlaps the box by IoU > 0.5.
double found_share(otrack::HogDetector& detector, const std::vector<otrack::HogTrainingImage>& images) {
  int hits = 0;
  for (const auto& im : images) {
    const auto found = detector.detect(im.image);
    hits += !found.empty() && otrack::iou(found.front().box, im.boxes.front()) > 0.5;
  }
  return static_cast<double>(hits) / static_cast<double>(images.size());
}

}  // namespace

TEST_CASE("learned detector: a mixture of windows finds boxes of two shapes that one window cannot") {
  std::mt19937 rng(7);
  std::vector<otrack::HogTrainingImage> train, wide, square;
  for (int i = 0; i < 30; ++i) train.push_back(plate_image(rng, i % 2 == 0));
  for (int i = 0; i < 20; ++i) {
    wide.push_back(plate_image(rng, true));
    square.push_back(plate_image(rng, false));
  }
  otrack::HogTrainReport report;
  otrack::HogTrainOptions two;
  two.components = 2;
  otrack::HogDetector mixture{otrack::train_hog_detector(train, two, &report)};
  REQUIRE(mixture.model().components.size() == 2);
  CHECK(mixture.model().components[0].window == cv::Size(64, 64));
  CHECK(mixture.model().components[1].window == cv::Size(192, 64));
  REQUIRE(report.components.size() == 2);
  CHECK(report.components[0].aspect_max < 1.01);
  CHECK(report.components[1].aspect_min > 2.99);
  const double mixture_wide = found_share(mixture, wide), mixture_square = found_share(mixture, square);
  otrack::HogTrainOptions one;
  one.components = 1;
  otrack::HogDetector single{otrack::train_hog_detector(train, one)};
  REQUIRE(single.model().components.size() == 1);
  const double single_wide = found_share(single, wide), single_square = found_share(single, square);
  std::printf("[box] plates found, 3:1 and 1:1: mixture %.0f %% and %.0f %%, one window (%dx%d) %.0f %% and %.0f %%\n",
              100 * mixture_wide, 100 * mixture_square, single.model().components[0].window.width,
              single.model().components[0].window.height, 100 * single_wide, 100 * single_square);
  CHECK(mixture_wide >= 0.85);
  CHECK(mixture_square >= 0.85);
  CHECK(std::min(single_wide, single_square) < 0.5);  // one window has one shape
  // A fixed window is one component (the default); asked for two, training says so.
  otrack::HogTrainOptions fixed;
  fixed.window = {64, 64};
  fixed.hard_negative_rounds = 0;
  CHECK(otrack::train_hog_detector(train, fixed).components.size() == 1);
  fixed.components = 2;
  CHECK_THROWS_AS(otrack::train_hog_detector(train, fixed), std::invalid_argument);
  otrack::HogTrainOptions no_cell;  // (windows from the boxes: a cell of 0 would divide by 0)
  no_cell.cell = 0;
  CHECK_THROWS_AS(otrack::train_hog_detector(train, no_cell), std::invalid_argument);
}

TEST_CASE("box files and detector models: read back, and refused with the file, line or key") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "otrack_test_box_files";
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "boxes.csv");
    f << "image,x,y,w,h\n# a comment\nframes/frame_00012.png,1.5,2,30,40\n/abs/video.avi#7,0,0,10,10\n";
  }
  const auto rows = otrack::read_box_csv(dir / "boxes.csv");
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].image == dir / "frames/frame_00012.png");
  CHECK(rows[0].box.x == 1.5);
  CHECK(rows[0].box.h == 40.0);
  CHECK(rows[1].image == "/abs/video.avi#7");
  CHECK(otrack::frame_number_of(rows[0].image) == 12u);
  CHECK(otrack::frame_number_of(rows[1].image) == 7u);
  CHECK_FALSE(otrack::frame_number_of("still.png"));
  for (const char* bad : {"a.png,1,2,3\n", "a.png,1,2,3,x\n", "a.png,1,2,0,5\n", ",1,2,3,4\n"}) {
    { std::ofstream f(dir / "bad.csv"); f << "image,x,y,w,h\n" << bad; }
    try {
      (void)otrack::read_box_csv(dir / "bad.csv");
      FAIL("accepted " << bad);
    } catch (const otrack::FileError& e) {
      CHECK(e.line() == 2);
    }
  }
  otrack::HogModel m;
  m.components.resize(2);
  m.components[1].window = {128, 64};
  m.components[1].image_scale = 0.5;
  m.components[1].min_score = 0.25;
  for (otrack::HogComponent& k : m.components) k.detector.assign(m.feature_count(k) + 1, 0.25f);
  otrack::save_hog_model(dir / "model.yaml", m);
  const otrack::HogModel back = otrack::load_hog_model(dir / "model.yaml");
  REQUIRE(back.components.size() == 2);
  CHECK(back.components[0].window == cv::Size(64, 64));
  CHECK(back.components[1].window == cv::Size(128, 64));
  CHECK(back.components[1].image_scale == 0.5);
  CHECK(back.components[1].min_score == 0.25);
  CHECK(back.components[1].detector == m.components[1].detector);
  // The key a refused model file names ("(accepted)" if it was not refused).
  const auto refused_key = [](const std::filesystem::path& path) -> std::string {
    try {
      (void)otrack::load_hog_model(path);
    } catch (const otrack::FileError& e) {
      return std::string(e.key());
    }
    return "(accepted)";
  };
  m.components[1].detector.pop_back();
  otrack::save_hog_model(dir / "short.yaml", m);
  CHECK(refused_key(dir / "short.yaml") == "components[1].detector");
  {  // a version 2 file of one component names its keys in the list all the same
    otrack::HogModel one;
    one.components.resize(1);
    one.components[0].detector.assign(one.feature_count(one.components[0]), 0.25f);  // one short
    otrack::save_hog_model(dir / "one.yaml", one);
  }
  CHECK(refused_key(dir / "one.yaml") == "components[0].detector");
  // A version 1 file (one window, at the top level) is a one-component model.
  const auto write_v1 = [&](cv::Size window) {
    cv::FileStorage fs((dir / "v1.yaml").string(), cv::FileStorage::WRITE);
    fs << "otrack_hog_model" << 1 << "window" << std::vector<int>{window.width, window.height} << "cell" << 8 << "bins" << 9;
    fs << "image_scale" << 0.5 << "min_score" << 0.25 << "detector" << m.components[0].detector;
  };
  write_v1({128, 64});  // 64x64's weights for a 128x64 window: the version 1 key is named
  CHECK(refused_key(dir / "v1.yaml") == "detector");
  write_v1({64, 64});
  const otrack::HogModel v1 = otrack::load_hog_model(dir / "v1.yaml");
  REQUIRE(v1.components.size() == 1);
  CHECK(v1.components[0].image_scale == 0.5);
  CHECK(v1.components[0].detector == m.components[0].detector);
  {
    std::ofstream f(dir / "list.yaml");
    f << "%YAML:1.0\n---\notrack_hog_model: 2\ncell: 8\nbins: 9\ncomponents: [ 1, 2 ]\n";
  }
  CHECK(refused_key(dir / "list.yaml") == "components[0]");
  {
    cv::FileStorage fs((dir / "v3.yaml").string(), cv::FileStorage::WRITE);
    fs << "otrack_hog_model" << 3;
  }
  CHECK(refused_key(dir / "v3.yaml") == "otrack_hog_model");
  CHECK_THROWS_AS(otrack::load_hog_model(dir / "missing.yaml"), otrack::FileError);
  std::filesystem::remove_all(dir);
}

namespace {

// Experts that say what they are told, frame by frame (index = frame sequence).
struct ScriptedDetector {
  std::vector<std::optional<otrack::BoxAnswer>> script;
  std::optional<otrack::BoxAnswer> detect(const otrack::BoxFrame& f) {
    const auto i = f.frame.stamp.sequence;
    return i < script.size() ? script[i] : std::nullopt;
  }
};
struct ScriptedFollower {
  std::vector<std::optional<otrack::BoxAnswer>> script;
  int* reseeds = nullptr;
  std::optional<otrack::BoxAnswer> follow(const otrack::BoxFrame& f) {
    const auto i = f.frame.stamp.sequence;
    return i < script.size() ? script[i] : std::nullopt;
  }
  void reseed(const otrack::BoxFrame&, const otrack::Box&) { ++*reseeds; }
  [[nodiscard]] bool drifting() const { return false; }
};

otrack::BoxAnswer at(double cx, double cy, double sd = 1.0, double score = 1.0) {
  return {otrack::Box{cx - 20, cy - 20, 40, 40}, Eigen::Matrix2d::Identity() * sd * sd, score};
}

template <class Tracker>
std::vector<otrack::TrackedBox> play(Tracker& t, std::size_t frames) {
  cv::Mat image(120, 400, CV_8UC3, cv::Scalar(90, 90, 90));
  std::vector<otrack::TrackedBox> out;
  for (std::size_t i = 0; i < frames; ++i) {
    otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(image), {}};
    f.stamp.sequence = i;
    out.push_back(t.process(f));
  }
  return out;
}

}  // namespace

TEST_CASE("BoxTracker's rules: start, gate, re-gate, outlier followers, split followers, re-seeding, lost") {
  using std::nullopt;
  int reseeds = 0;
  SECTION("a track starts only from a detection; the product weighs by covariance") {
    ScriptedDetector d{{nullopt, at(100, 60, 1.0), at(104, 60, 1.0)}};
    ScriptedFollower k{{nullopt, nullopt, at(101, 60, 1.0)}, &reseeds};
    otrack::BoxTrackerOptions o;
    o.uncertainty = otrack::BoxUncertainty::expert;
    otrack::BoxTracker t{o, d, k};
    const auto r = play(t, 3);
    CHECK_FALSE(r[0].tracked());                  // the follower alone cannot start a track
    REQUIRE(r[1].tracked());
    CHECK(r[1].box->cx() == Approx(100.0));       // the detection's box
    CHECK(reseeds == 1);                          // the follower was seeded on it
    REQUIRE(r[2].tracked());
    CHECK(r[2].box->cx() == Approx(102.5));       // equal covariances: the mean of 104 and 101
    CHECK(r[2].answered == 0b11u);
  }
  SECTION("a detection that does not overlap the last box is refused, until the track has gone 5 frames unconfirmed") {
    std::vector<std::optional<otrack::BoxAnswer>> det(10), fol(10);
    det[0] = at(100, 60);
    for (std::size_t i = 1; i < 10; ++i) {
      det[i] = at(300, 60);  // far away: no overlap with the followed box
      fol[i] = at(100, 60);
    }
    otrack::BoxTracker t{ScriptedDetector{det}, ScriptedFollower{fol, &reseeds}};
    const auto r = play(t, 10);
    for (std::size_t i = 1; i <= 5; ++i) {
      CHECK_FALSE(r[i].detected);
      CHECK(r[i].box->cx() == Approx(100.0));
    }
    CHECK(r[6].detected);  // regate_frames = 5: the detection restarts the track there
    CHECK(r[6].box->cx() == Approx(300.0));
  }
  SECTION("a follower the detection contradicts sits the frame out, and is re-seeded") {
    ScriptedDetector d{{at(100, 60), at(110, 60, 0.5)}};
    ScriptedFollower k{{nullopt, at(140, 60, 0.5)}, &reseeds};
    otrack::BoxTracker t{d, k};
    const auto r = play(t, 2);
    REQUIRE(r[1].tracked());
    CHECK(r[1].box->cx() == Approx(110.0));
    CHECK(r[1].answered == 0b01u);
    CHECK(reseeds == 2);
  }
  SECTION("without a detection, followers that part ways are not averaged: the more certain one carries the box") {
    std::vector<std::optional<otrack::BoxAnswer>> det(3), sure(3), unsure(3);
    det[0] = at(100, 60);
    sure[1] = at(103, 60, 0.5);
    unsure[1] = at(140, 60, 1.0);  // 37 px away: far beyond both spreads
    sure[2] = at(106, 60, 0.5);
    unsure[2] = at(106.5, 60, 0.5);  // back in agreement: both in the product
    otrack::BoxTrackerOptions o;
    o.uncertainty = otrack::BoxUncertainty::expert;
    otrack::BoxTracker t{o, ScriptedDetector{det}, ScriptedFollower{unsure, &reseeds}, ScriptedFollower{sure, &reseeds}};
    const auto r = play(t, 3);
    REQUIRE(r[1].tracked());
    CHECK(r[1].box->cx() == Approx(103.0));
    CHECK(r[1].answered == 0b100u);
    CHECK(r[2].box->cx() == Approx(106.25));
    CHECK(r[2].answered == 0b110u);
    o.split_followers = false;  // the plain product: the mean weighted by their covariances
    otrack::BoxTracker plain{o, ScriptedDetector{det}, ScriptedFollower{unsure, &reseeds}, ScriptedFollower{sure, &reseeds}};
    CHECK(play(plain, 2)[1].box->cx() == Approx((103.0 * 4 + 140.0) / 5));
  }
  SECTION("lost: no expert answers, or no detection for max_frames_undetected frames; NaN answers are dropped") {
    std::vector<std::optional<otrack::BoxAnswer>> det(8), fol(8);
    det[0] = at(100, 60);
    for (std::size_t i = 1; i < 8; ++i) fol[i] = at(100, 60);
    det[7] = at(100, 60, 1.0, std::numeric_limits<double>::quiet_NaN());
    otrack::BoxTrackerOptions o;
    o.max_frames_undetected = 3;
    otrack::BoxTracker t{o, ScriptedDetector{det}, ScriptedFollower{fol, &reseeds}};
    const auto r = play(t, 8);
    CHECK(r[3].tracked());
    CHECK_FALSE(r[4].tracked());  // a 4th frame without a detection
    CHECK_FALSE(r[5].tracked());  // and no new start from the follower
    CHECK_FALSE(r[7].tracked());  // a NaN-scored detection starts nothing
    ScriptedDetector once{{at(100, 60)}};
    otrack::BoxTracker silent{once};
    const auto s = play(silent, 2);
    CHECK(s[0].tracked());
    CHECK_FALSE(s[1].tracked());  // nothing answered
  }
}
