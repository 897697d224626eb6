// The visualisation: the overlay draws where the pose projects and nothing of a lost pose
// but its status, draws blobs and planar markers from its feed, writes PNG frames headless,
// costs nothing when off; the charts come out
// at their size and non-empty; the progress output on a non-terminal; FPS over time.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <otrack/aruco/aruco_extract.hpp>
#include <otrack/planar/planar_pose.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/synth/synthetic_source.hpp>
#include <otrack/threshold/hsv_threshold.hpp>
#include <otrack/viz.hpp>

namespace {

namespace fs = std::filesystem;

otrack::CameraModel test_camera() { return otrack::CameraModel(640, 480, 600.0, 600.0, 320.0, 240.0); }

otrack::ToolPose tracked_pose(std::uint64_t sequence = 0) {
  otrack::ToolPose p;
  p.stamp.sequence = sequence;
  p.T_camera_tool = Eigen::Isometry3d::Identity();
  p.T_camera_tool.translation() = Eigen::Vector3d(0.0, 0.0, 300.0);
  p.tip_camera = Eigen::Vector3d(60.0, 40.0, 300.0);
  p.lost_reason = otrack::LostReason::none;
  p.markers_used = 4;
  p.rms_reprojection_px = 0.2;
  return p;
}

// Sum over a small window around pixel (x, y) of |a - b|.
double diff_near(const cv::Mat& a, const cv::Mat& b, cv::Point p, int r = 3) {
  const cv::Rect box = cv::Rect(p.x - r, p.y - r, 2 * r + 1, 2 * r + 1) & cv::Rect(0, 0, a.cols, a.rows);
  cv::Mat d;
  cv::absdiff(a(box), b(box), d);
  const cv::Scalar s = cv::sum(d);
  return s[0] + s[1] + s[2];
}

cv::Point px(const otrack::CameraModel& cam, const Eigen::Vector3d& p) {
  const Eigen::Vector2d q = cam.project(p);
  return {static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y()))};
}

// Forgets the display for the scope of a test, so the overlay must take the headless path.
struct Headless {
  std::string display, wayland;
  bool had_display, had_wayland;
  Headless() {
    const char* d = std::getenv("DISPLAY");
    const char* w = std::getenv("WAYLAND_DISPLAY");
    had_display = d != nullptr;
    had_wayland = w != nullptr;
    if (d) display = d;
    if (w) wayland = w;
    ::unsetenv("DISPLAY");
    ::unsetenv("WAYLAND_DISPLAY");
  }
  ~Headless() {
    if (had_display) ::setenv("DISPLAY", display.c_str(), 1);
    if (had_wayland) ::setenv("WAYLAND_DISPLAY", wayland.c_str(), 1);
  }
};

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("otrack_test_viz_" + name);
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST_CASE("overlay: axes and tip are drawn where the pose projects", "[viz][overlay]") {
  const otrack::CameraModel cam = test_camera();
  const otrack::CvCamera cv_cam(cam);
  const cv::Mat blank(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat img = blank.clone();
  const otrack::ToolPose pose = tracked_pose();
  otrack::draw_tool_pose(img, pose, cam, cv_cam, 30.0);

  const Eigen::Isometry3d& T = pose.T_camera_tool;
  CHECK(diff_near(img, blank, px(cam, T * Eigen::Vector3d(0, 0, 0))) > 0);    // origin
  CHECK(diff_near(img, blank, px(cam, T * Eigen::Vector3d(25, 0, 0))) > 0);   // along x
  CHECK(diff_near(img, blank, px(cam, T * Eigen::Vector3d(0, 25, 0))) > 0);   // along y
  CHECK(diff_near(img, blank, px(cam, pose.tip_camera)) > 0);                  // the tip
  // x axis red, y axis green (BGR), as cv::drawFrameAxes draws them.
  const cv::Vec3b on_x = img.at<cv::Vec3b>(px(cam, T * Eigen::Vector3d(20, 0, 0)));
  const cv::Vec3b on_y = img.at<cv::Vec3b>(px(cam, T * Eigen::Vector3d(0, 20, 0)));
  CHECK(on_x[2] > 200);
  CHECK(on_y[1] > 200);
  // Far from everything: untouched.
  CHECK(diff_near(img, blank, {40, 440}, 20) == 0);
}

TEST_CASE("overlay: a lost pose shows only its status", "[viz][overlay]") {
  const otrack::CameraModel cam = test_camera();
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(90, 120, 150));
  otrack::OverlayFeed feed;
  feed.frame = {otrack::ImageView<otrack::Bgr8>::from(image), {}};
  feed.frame.stamp.sequence = 7;
  feed.has_frame = true;
  otrack::Overlay overlay(cam, &feed, {.output = otrack::OverlayOutput::memory});
  // A trail first, then the tool is lost.
  for (std::uint64_t i = 0; i < 7; ++i) overlay.consume(tracked_pose(i));
  overlay.consume(otrack::ToolPose::lost(feed.frame.stamp, otrack::LostReason::too_few_markers, 2));

  const cv::Mat& out = overlay.image();
  REQUIRE(out.size() == image.size());
  cv::Mat diff;
  cv::absdiff(out, image, diff);
  cv::Mat grey;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  const cv::Rect band = otrack::status_band(out);
  CHECK(cv::countNonZero(grey(band)) > 100);  // the status is written
  grey(band).setTo(0);
  CHECK(cv::countNonZero(grey) == 0);  // and nothing else: no axes, no tip, no trail
  CHECK(overlay.trail().empty());
}

TEST_CASE("overlay: blobs, trail and status over the frame from the feed", "[viz][overlay]") {
  const otrack::CameraModel cam = test_camera();
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  otrack::OverlayFeed feed;
  otrack::FrameTap frame_tap{&feed};
  otrack::BlobTap blob_tap{&feed};
  otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(image), {}};
  frame.stamp.sequence = 3;
  otrack::BlobObservations blobs;
  blobs.stamp = frame.stamp;
  otrack::Blob b;
  b.centroid = {500.0, 400.0};
  b.radius = 10.0;
  b.x_min = 490, b.y_min = 390, b.x_max = 510, b.y_max = 410;
  blobs.blobs.push_back(b);
  frame_tap.consume(frame);
  blob_tap.consume(blobs);
  REQUIRE(feed.frame_of(3) != nullptr);
  CHECK(feed.frame_of(4) == nullptr);  // another frame's view is never drawn on

  otrack::Overlay overlay(cam, &feed, {.output = otrack::OverlayOutput::memory, .trail = 10});
  for (std::uint64_t i = 0; i < 3; ++i) {
    otrack::ToolPose p = tracked_pose(i);
    p.tip_camera.x() -= 10.0 * static_cast<double>(3 - i);
    overlay.consume(p);
  }
  overlay.consume(tracked_pose(3));
  CHECK(overlay.frames_drawn() == 4);
  CHECK(overlay.trail().size() == 4);
  const cv::Mat& out = overlay.image();
  CHECK(diff_near(out, image, {500, 400}, 12) > 0);  // the blob
  CHECK(diff_near(out, image, px(cam, Eigen::Vector3d(45.0, 40.0, 300.0)), 2) > 0);  // the trail between tips
  CHECK(diff_near(out, image, {20, 10}, 8) > 0);  // the status
}

TEST_CASE("overlay: planar markers from a MarkerTap, outline, corner 0 and id", "[viz][overlay][aruco]") {
  const otrack::CameraModel cam = test_camera();
  otrack::OverlayFeed feed;
  otrack::MarkerTap{nullptr}.consume(otrack::MarkerObservations{});  // a null feed: nothing
  otrack::MarkerObservations obs;
  obs.stamp.sequence = 5;
  otrack::MarkerCorners m;
  m.id = 7;
  m.corners = {Eigen::Vector2d(200.0, 100.0), Eigen::Vector2d(400.0, 100.0), Eigen::Vector2d(400.0, 300.0),
               Eigen::Vector2d(200.0, 300.0)};
  obs.markers.push_back(m);
  const otrack::MarkerTap tap{&feed};
  tap.consume(obs);
  REQUIRE(feed.markers_of(5) != nullptr);
  CHECK(feed.markers_of(6) == nullptr);  // another frame's markers are never drawn
  CHECK(feed.frame_of(5) == nullptr);    // no frame: the overlay draws on its grey canvas

  otrack::Overlay overlay(cam, &feed, {.output = otrack::OverlayOutput::memory});
  overlay.consume(otrack::ToolPose::lost(obs.stamp, otrack::LostReason::too_few_markers, 1));
  const cv::Mat& out = overlay.image();
  REQUIRE(out.size() == cv::Size(640, 480));
  const cv::Scalar mc = otrack::OverlayColors{}.marker;
  const cv::Vec3b marker_bgr(static_cast<uchar>(mc[0]), static_cast<uchar>(mc[1]), static_cast<uchar>(mc[2]));
  const cv::Vec3b grey(64, 64, 64);
  // Along the outline between corners 1 and 2 (x = 400), and between 3 and 0 (x = 200).
  for (int y = 130; y <= 270; y += 10) {
    CHECK(out.at<cv::Vec3b>(y, 400) == marker_bgr);
    CHECK(out.at<cv::Vec3b>(y, 200) == marker_bgr);
  }
  for (int x = 230; x <= 370; x += 35) CHECK(out.at<cv::Vec3b>(300, x) == marker_bgr);  // 2 to 3
  // Corner 0 is marked (a dot inside the corner), corner 2 is not.
  CHECK(out.at<cv::Vec3b>(103, 203) == marker_bgr);
  CHECK(out.at<cv::Vec3b>(297, 397) == grey);
  // The id just outside corner 0 (up and left of it); inside the outline and far from it: untouched.
  const cv::Mat canvas(480, 640, CV_8UC3, cv::Scalar(64, 64, 64));
  CHECK(diff_near(out, canvas, {180, 88}, 8) > 0);
  CHECK(diff_near(out, canvas, {300, 200}, 80) == 0);
  CHECK(diff_near(out, canvas, {560, 420}, 30) == 0);

  // The next frame without markers: none drawn.
  otrack::Stamp next = obs.stamp;
  next.sequence = 6;
  overlay.consume(otrack::ToolPose::lost(next, otrack::LostReason::too_few_markers, 0));
  CHECK(overlay.image().at<cv::Vec3b>(200, 400) == grey);
}

TEST_CASE("overlay: the ArUco method with FrameTap and MarkerTap draws the detected marker", "[viz][overlay][aruco]") {
  otrack::SceneConfig scene = otrack::scene_preset("aruco");
  scene.frame_count = 3;
  const otrack::Tool& tool = scene.tools.at(0);
  const otrack::CameraModel& cam = scene.rig.at(0);
  otrack::OverlayFeed feed;
  auto tracker = otrack::SyntheticSource{scene} | otrack::FrameTap{&feed} |
                 otrack::ArucoExtract{tool, cam} | otrack::MarkerTap{&feed} | otrack::PlanarPose{tool, cam} |
                 otrack::Overlay{cam, &feed, {.output = otrack::OverlayOutput::memory}};
  tracker.run();
  CHECK(tracker.stage<otrack::Overlay>().frames_drawn() == 3);
  const otrack::MarkerObservations* obs = feed.markers_of(2);
  REQUIRE(obs != nullptr);
  REQUIRE(obs->markers.size() == 1);
  CHECK(obs->markers[0].id == 7);
  const cv::Mat& out = tracker.stage<otrack::Overlay>().image();
  REQUIRE(out.size() == cv::Size(cam.width(), cam.height()));
  // The middle of each edge carries the marker colour (within a pixel of the rounded line).
  const cv::Scalar mc = otrack::OverlayColors{}.marker;
  const cv::Vec3b marker_bgr(static_cast<uchar>(mc[0]), static_cast<uchar>(mc[1]), static_cast<uchar>(mc[2]));
  const auto& c = obs->markers[0].corners;
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d mid = 0.5 * (c[i] + c[(i + 1) % 4]);
    const cv::Point q(static_cast<int>(std::lround(mid.x())), static_cast<int>(std::lround(mid.y())));
    bool found = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) found = found || out.at<cv::Vec3b>(q.y + dy, q.x + dx) == marker_bgr;
    CHECK(found);
  }
}

TEST_CASE("overlay: headless, it writes PNG frames every Nth frame", "[viz][overlay][png]") {
  const Headless headless;
  REQUIRE_FALSE(otrack::has_display());
  const fs::path dir = fresh_dir("png");
  otrack::OverlayOptions options{.every = 2, .png_dir = dir};
  CHECK(otrack::Overlay::resolve(options) == otrack::OverlayOutput::png);
  options.output = otrack::OverlayOutput::window;  // asked for, but no display: PNG
  CHECK(otrack::Overlay::resolve(options) == otrack::OverlayOutput::png);
  options.output = otrack::OverlayOutput::automatic;

  otrack::Overlay overlay(test_camera(), nullptr, options);
  overlay.initialize();
  for (std::uint64_t i = 0; i < 5; ++i) overlay.consume(tracked_pose(i));
  overlay.finalize();
  CHECK(overlay.files_written() == 3);
  for (std::uint64_t i : {0, 2, 4}) {
    const cv::Mat png = cv::imread(overlay.png_path(i).string());
    REQUIRE_FALSE(png.empty());
    CHECK(png.cols == 640);
    CHECK(png.rows == 480);
  }
  CHECK_FALSE(fs::exists(overlay.png_path(1)));
  fs::remove_all(dir);
}

TEST_CASE("overlay: headless video output", "[viz][overlay][video]") {
  const Headless headless;
  const fs::path dir = fresh_dir("video");
  otrack::Overlay overlay(test_camera(), nullptr, {.output = otrack::OverlayOutput::video, .video = dir / "o.avi"});
  for (std::uint64_t i = 0; i < 4; ++i) overlay.consume(tracked_pose(i));
  overlay.finalize();
  CHECK(overlay.files_written() == 4);
  CHECK(fs::file_size(dir / "o.avi") > 1000);
  fs::remove_all(dir);
}

TEST_CASE("overlay: off, it does nothing and changes no pose", "[viz][overlay][cost]") {
  otrack::Overlay off(test_camera(), nullptr, {.enabled = false, .output = otrack::OverlayOutput::memory});
  for (std::uint64_t i = 0; i < 10; ++i) off.consume(tracked_pose(i));
  CHECK(off.frames_drawn() == 0);
  CHECK(off.image().empty());
  CHECK(off.trail().empty());

  // The sphere method over the same frames, without an overlay and with the taps and a
  // disabled overlay: the same poses. (What they cost: build/bench/bench_overlay.)
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 8;
  std::vector<cv::Mat> frames;
  otrack::SyntheticSource source(scene);
  while (auto f = source.next()) frames.push_back(f->image.mat().clone());
  const otrack::Tool& tool = scene.tools[0];
  const otrack::CameraModel& cam = scene.rig[0];
  const otrack::HsvThreshold threshold{tool.spheres.color};
  otrack::OverlayFeed feed;
  auto plain = otrack::MemorySource<otrack::Bgr8>(frames) | otrack::HsvThreshold{threshold} |
               otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} | otrack::SpherePose{tool, cam} | otrack::Kalman{};
  auto with_off = otrack::MemorySource<otrack::Bgr8>(frames) | otrack::FrameTap{&feed} | otrack::HsvThreshold{threshold} |
                  otrack::Blobs{otrack::sphere_blob_limits(tool, cam)} | otrack::BlobTap{&feed} |
                  otrack::SpherePose{tool, cam} | otrack::Kalman{} |
                  otrack::Overlay{cam, &feed, {.enabled = false, .output = otrack::OverlayOutput::memory}};
  std::vector<otrack::ToolPose> poses_plain, poses_off;
  plain.run([&](const otrack::ToolPose& p) { poses_plain.push_back(p); });
  with_off.run([&](const otrack::ToolPose& p) { poses_off.push_back(p); });
  REQUIRE(poses_plain.size() == frames.size());
  REQUIRE(poses_off.size() == frames.size());
  int tracked = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    REQUIRE(poses_plain[i].tracked() == poses_off[i].tracked());
    tracked += poses_plain[i].tracked() ? 1 : 0;
    CHECK(poses_plain[i].T_camera_tool.isApprox(poses_off[i].T_camera_tool));
  }
  CHECK(tracked > 0);
  CHECK(with_off.stage<otrack::Overlay>().frames_drawn() == 0);
}

TEST_CASE("charts: line and bar charts at their size, with ink where the data is", "[viz][chart]") {
  otrack::LineChart chart{.title = "fps", .x_label = "time [s]", .y_label = "fps"};
  otrack::Series s{"a", {}, {}};
  for (int i = 0; i < 50; ++i) {
    s.x.push_back(0.1 * i);
    s.y.push_back(i == 20 ? std::nan("") : 30.0 + (i % 7));
  }
  chart.series.push_back(s);
  chart.series.push_back({"b", {0.0, 5.0}, {10.0, 12.0}});
  const cv::Mat img = otrack::render_line_chart(chart, {800, 300});
  REQUIRE(img.cols == 800);
  REQUIRE(img.rows == 300);
  REQUIRE(img.type() == CV_8UC3);
  // Series a's colour appears inside the plot area.
  const cv::Scalar c0 = otrack::detail::series_color(0);
  cv::Mat match;
  cv::inRange(img, c0 - cv::Scalar(1, 1, 1), c0 + cv::Scalar(1, 1, 1), match);
  CHECK(cv::countNonZero(match) > 200);

  const cv::Mat empty = otrack::render_line_chart({.title = "nothing"}, {400, 200});
  CHECK(empty.size() == cv::Size(400, 200));

  otrack::BarChart bars{.title = "stages", .value_label = "ms", .groups = {"x", "y"}};
  bars.bars.push_back({"x / pose", 1.5, 2.0, 0});
  bars.bars.push_back({"y / pose", 3.0, std::nan(""), 1});
  const cv::Mat bimg = otrack::render_bar_chart(bars, 700);
  CHECK(bimg.cols == 700);
  CHECK(bimg.rows == 56 + 2 * otrack::kBarRowHeight + 48);
  cv::inRange(bimg, otrack::detail::series_color(1) - cv::Scalar(1, 1, 1), otrack::detail::series_color(1) + cv::Scalar(1, 1, 1),
              match);
  CHECK(cv::countNonZero(match) > 500);
}

TEST_CASE("charts: nice ticks cover the range on a 1-2-5 step", "[viz][chart]") {
  const auto t = otrack::detail::nice_ticks(0.0, 87.0, 4);
  CHECK(t.step == Approx(20.0));
  CHECK(t.lo == Approx(0.0));
  CHECK(t.hi == Approx(100.0));
  const auto flat = otrack::detail::nice_ticks(5.0, 5.0);
  CHECK(flat.lo < 5.0);
  CHECK(flat.hi > 5.0);
}

TEST_CASE("comparison plots: written, non-empty, at their size", "[viz][plots]") {
  otrack::ComparisonReport report;
  report.input = "made up";
  for (int k = 0; k < 2; ++k) {
    otrack::MethodRun m;
    m.name = k == 0 ? "fast" : "slow";
    for (int i = 0; i < 20; ++i) {
      m.fps.push_back({0.25 * (i + 1), k == 0 ? 200.0 : 40.0});
      m.performance.samples.push_back({0.1 * i, 90.0 + k, 100.0 + 10.0 * k});
      otrack::FrameScore s;
      s.sequence = static_cast<std::uint64_t>(i);
      s.has_truth = true;
      s.tracked = i != 5;
      s.tip_mm = s.tracked ? 0.1 * (k + 1) : otrack::FrameScore::kNaN;
      s.rotation_deg = s.tracked ? 0.05 : otrack::FrameScore::kNaN;
      m.scores.push_back(s);
    }
    m.accuracy = otrack::AccuracySummary{};
    m.performance.stages.push_back({"pose", otrack::summarize(std::vector<double>{1.0, 2.0, 3.0})});
    m.performance.latency_ms = otrack::summarize(std::vector<double>{2.0, 3.0, 4.0});
    report.methods.push_back(m);
  }
  const fs::path dir = fresh_dir("plots");
  const auto files = otrack::write_comparison_plots(report, dir);
  REQUIRE(files.size() == 3);
  CHECK(report.plots == files);
  const cv::Mat usage = cv::imread((dir / "process_usage.png").string());
  REQUIRE_FALSE(usage.empty());
  CHECK(usage.cols == otrack::kChartWidth);
  CHECK(usage.rows == 3 * otrack::kChartHeight);
  const cv::Mat error = cv::imread((dir / "tracking_error.png").string());
  REQUIRE_FALSE(error.empty());
  CHECK(error.rows == 2 * otrack::kErrorPanelHeight);  // a panel per method
  const cv::Mat stages = cv::imread((dir / "stage_latency.png").string());
  REQUIRE_FALSE(stages.empty());
  CHECK(stages.rows == 56 + 4 * otrack::kBarRowHeight + 48);  // 2 methods x (1 stage + frame)
  for (const cv::Mat* m : {&usage, &error, &stages}) {
    cv::Mat grey;
    cv::cvtColor(*m, grey, cv::COLOR_BGR2GRAY);
    CHECK(cv::countNonZero(grey < 250) > 1000);  // not a blank page
  }
  // Without truth there is no error plot.
  for (auto& m : report.methods) m.accuracy.reset();
  CHECK(otrack::write_comparison_plots(report, dir).size() == 2);
  fs::remove_all(dir);
}

TEST_CASE("progress: plain lines on a non-terminal, a bar on a terminal", "[viz][progress]") {
  std::ostringstream plain;
  {
    otrack::Progress p(plain, "fused", 50, false);
    for (std::uint64_t i = 1; i <= 50; ++i) p.update(i);
    p.finish();
  }
  const std::string s = plain.str();
  CHECK(s.find('\r') == std::string::npos);
  CHECK(std::count(s.begin(), s.end(), '\n') == 10);  // one line per tenth
  CHECK(s.find("fused: 5/50 frames (10 %)\n") != std::string::npos);
  CHECK(s.find("fused: 50/50 frames (100 %)\n") != std::string::npos);

  std::ostringstream stopped;
  {
    otrack::Progress p(stopped, "m", 100, false);
    for (std::uint64_t i = 1; i <= 33; ++i) p.update(i);
    p.finish();
  }
  CHECK(stopped.str().find("m: 33/100 frames (33 %)\n") != std::string::npos);

  std::ostringstream unknown;
  {
    otrack::Progress p(unknown, "rec", 0, false);
    for (std::uint64_t i = 1; i <= 250; ++i) p.update(i);
    p.finish();
  }
  CHECK(unknown.str() == "rec: 100 frames\nrec: 200 frames\nrec: 250 frames, done\n");

  std::ostringstream bar;
  {
    otrack::Progress p(bar, "fused", 40, true);
    for (std::uint64_t i = 1; i <= 40; ++i) p.update(i);
    p.finish();
  }
  const std::string b = bar.str();
  CHECK(b.find('\r') != std::string::npos);
  CHECK(b.find("[##############################] 100 % 40/40 frames") != std::string::npos);
  CHECK(b.back() == '\n');
}

TEST_CASE("fps over time from result times", "[viz][fps]") {
  std::vector<double> t;
  for (int i = 0; i <= 100; ++i) t.push_back(0.01 * i);  // 100 results per second for 1 s
  const auto series = otrack::fps_series(t, 0.25);
  REQUIRE(series.size() == 4);
  for (const auto& p : series) CHECK(p.fps == Approx(100.0).margin(4.5));
  CHECK(series.back().time_s == Approx(1.0));
  CHECK(otrack::fps_series(std::vector<double>{0.0}).empty());

  otrack::FrameRateTrace trace(8);
  trace.initialize();
  trace.consume(tracked_pose());
  trace.consume(tracked_pose(1));
  REQUIRE(trace.times_s().size() == 2);
  CHECK(trace.times_s()[0] == 0.0);
  CHECK(trace.times_s()[1] >= 0.0);
}
