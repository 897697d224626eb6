// The metric estimators on hand-made cases with known answers: statistics, pose errors,
// detection and false poses, jitter, TUM association and bounds, the evaluate program's exit
// codes, /proc readers, per-stage timing, and no heap allocation per frame.

#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#if defined(__unix__)
#include <sys/wait.h>
#endif

#include <otrack/core/pipeline.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/metrics.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/synth/synthetic_source.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

// Counts operator new calls, to check that the metric sinks do not allocate per frame. (GCC
// cannot see that our operator new is malloc underneath, and would warn about free.)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include "count_allocations.hpp"  // g_allocations: every operator new of the program

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using otrack::FrameTruth;
using otrack::ToolPose;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const Eigen::Vector3d kTip(0.0, -120.0, 0.0);

Eigen::Isometry3d pose_at(double x, double y, double z, double angle_deg = 0.0,
                          const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_deg * kDeg, axis.normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

enum class Seen { fully, partly, not_at_all };

FrameTruth truth_frame(std::uint64_t seq, const Eigen::Isometry3d& T, Seen seen) {
  FrameTruth f;
  f.sequence = seq;
  f.timestamp = static_cast<double>(seq) / 30.0;
  otrack::ToolTruth t;
  t.T_camera_tool = T;
  t.tip_camera = T * kTip;
  t.marker_count = 4;
  t.visible_mask = seen == Seen::fully ? 0xfu : seen == Seen::partly ? 0x3u : 0u;
  t.partly_visible_mask = seen == Seen::not_at_all ? 0u : 0xfu;
  t.fully_visible = seen == Seen::fully;
  f.tools.push_back(t);
  return f;
}

ToolPose tracked(std::uint64_t seq, const Eigen::Isometry3d& T, double reprojection_px = 0.5) {
  ToolPose p;
  p.stamp.sequence = seq;
  p.stamp.timestamp = static_cast<double>(seq) / 30.0;
  p.T_camera_tool = T;
  p.tip_camera = T * kTip;
  p.rms_reprojection_px = reprojection_px;
  p.markers_used = 4;
  p.lost_reason = otrack::LostReason::none;
  return p;
}

ToolPose lost(std::uint64_t seq) {
  otrack::Stamp s;
  s.sequence = seq;
  s.timestamp = static_cast<double>(seq) / 30.0;
  return ToolPose::lost(s, otrack::LostReason::too_few_markers);
}

struct TempDir {
  fs::path dir;
  TempDir() {
    std::random_device rd;
    const auto tick = std::chrono::steady_clock::now().time_since_epoch().count();
    dir = fs::temp_directory_path() /
          otrack::detail::concat("otrack_test_metrics_", std::to_string(rd()), "_", std::to_string(tick));
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir / name;
    std::ofstream(p) << text;
    return p;
  }
};

std::string tum_line(double t, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d p = T.translation();
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", t, p.x(), p.y(), p.z(), q.x(), q.y(),
                q.z(), q.w());
  return buf;
}

std::vector<otrack::TumPose> tum_poses(const std::vector<double>& times, double dx = 0.0) {
  std::vector<otrack::TumPose> out;
  for (const double t : times) out.push_back({t, pose_at(10.0 * t + dx, -5.0, 300.0 + t, 20.0 * t)});
  return out;
}

}  // namespace

// ----------------------------------------------------------------------------------------

TEST_CASE("statistics: known samples, type-7 percentiles, population stddev") {
  const std::vector<double> v{4.0, 1.0, 3.0, 2.0};
  const otrack::SampleStats s = otrack::summarize(v);
  CHECK(v[0] == 4.0);  // the input keeps its order
  CHECK(s.count == 4);
  CHECK(s.mean == Approx(2.5));
  CHECK(s.median == Approx(2.5));              // between the two middle values
  CHECK(s.p95 == Approx(3.0 + 0.85 * 1.0));    // rank 0.95 * 3 = 2.85
  CHECK(s.max == 4.0);
  CHECK(s.min == 1.0);
  CHECK(s.rms == Approx(std::sqrt(30.0 / 4.0)));
  CHECK(s.stddev == Approx(std::sqrt(1.25)));  // divides by n

  std::vector<double> twenty;
  for (int i = 1; i <= 20; ++i) twenty.push_back(i);
  CHECK(otrack::summarize(twenty).p95 == Approx(19.05));
  CHECK(otrack::summarize(twenty).median == Approx(10.5));

  const std::vector<double> odd{5.0, 1.0, 9.0};
  CHECK(otrack::summarize(odd).median == 5.0);

  const std::vector<double> one{0.7};
  const auto s1 = otrack::summarize(one);
  CHECK((s1.median == 0.7 && s1.p95 == 0.7 && s1.max == 0.7 && s1.stddev == 0.0));

  const auto empty = otrack::summarize(std::vector<double>{});
  CHECK(empty.count == 0);
  CHECK(std::isnan(empty.median));
  CHECK(std::isnan(empty.rms));

  // NaN means "no value": left out, not counted.
  const std::vector<double> gaps{1.0, std::nan(""), 3.0};
  const auto sg = otrack::summarize(gaps);
  CHECK(sg.count == 2);
  CHECK(sg.mean == Approx(2.0));
}

TEST_CASE("pose errors of a known offset") {
  const Eigen::Isometry3d T_true = pose_at(10.0, 20.0, 300.0, 30.0, Eigen::Vector3d(1, 2, 3));

  // Shifted by (3, 4, 0) mm in the camera frame: 5 mm everywhere, no rotation.
  const Eigen::Isometry3d shifted = Eigen::Translation3d(3.0, 4.0, 0.0) * T_true;
  const otrack::PoseError e1 = otrack::pose_error(shifted, T_true, kTip);
  CHECK(e1.translation_mm == Approx(5.0));
  CHECK(e1.rotation_deg == Approx(0.0).margin(1e-6));
  CHECK(e1.tip_mm == Approx(5.0));

  // Turned 2 deg about the tool's x axis at its origin: the tip, 120 mm away in the y-z
  // plane, moves along a chord of 2 * 120 * sin(1 deg).
  const Eigen::Isometry3d turned = T_true * Eigen::AngleAxisd(2.0 * kDeg, Eigen::Vector3d::UnitX());
  const otrack::PoseError e2 = otrack::pose_error(turned, T_true, kTip);
  CHECK(e2.translation_mm == Approx(0.0).margin(1e-9));
  CHECK(e2.rotation_deg == Approx(2.0));
  CHECK(e2.tip_mm == Approx(240.0 * std::sin(1.0 * kDeg)));

  // Small angles keep their precision (acos of the trace would give 0 here).
  const Eigen::Isometry3d tiny = T_true * Eigen::AngleAxisd(1e-6 * kDeg, Eigen::Vector3d::UnitY());
  CHECK(otrack::rotation_error_deg(tiny, T_true) == Approx(1e-6).epsilon(1e-3));
  // Either direction gives the same angle.
  CHECK(otrack::rotation_error_deg(T_true, turned) == Approx(2.0));
}

TEST_CASE("accuracy: detection rate and false poses on a crafted sequence") {
  // Frames 0-5 and 8-9 fully visible, 6 partly (two markers hidden), 7 not at all. The tool
  // moves 1 mm a frame.
  std::vector<FrameTruth> truth;
  for (std::uint64_t i = 0; i < 10; ++i)
    truth.push_back(truth_frame(i, pose_at(static_cast<double>(i), 0.0, 300.0),
                                i == 6 ? Seen::partly : i == 7 ? Seen::not_at_all : Seen::fully));

  const auto off = [](std::uint64_t i, double dx, double deg = 0.0) {
    return pose_at(static_cast<double>(i) + dx, 0.0, 300.0, deg, Eigen::Vector3d::UnitX());
  };
  const auto feed = [&](auto& metric) {
    for (std::uint64_t i = 0; i < 5; ++i) metric.consume(tracked(i, off(i, 0.1)));  // good
    metric.consume(lost(5));                       // missed
    metric.consume(tracked(6, off(6, 0.2)));       // a right pose from a partial view: not false
    metric.consume(tracked(7, off(7, 0.1)));       // a pose with nothing in view: invented, false
    metric.consume(tracked(8, off(8, 10.0)));      // 10 mm off: false
    metric.consume(tracked(9, off(9, 0.0, 6.0)));  // 6 deg off: false
  };
  otrack::AccuracyMetrics acc{truth};
  feed(acc);

  const otrack::AccuracySummary a = acc.summary();
  CHECK(a.frames == 10);
  CHECK(a.frames_with_truth == 10);
  CHECK(a.tracked == 9);
  CHECK(a.visible_frames == 8);
  CHECK(a.detected == 7);  // 0-4, 8, 9
  CHECK(a.detection_rate == Approx(7.0 / 8.0));
  CHECK(a.correct == 5);
  CHECK(a.correct_rate == Approx(5.0 / 8.0));
  CHECK(a.false_poses == 3);
  CHECK(a.false_unseen == 1);
  CHECK(a.false_far == 2);
  CHECK(a.partial_frames == 1);
  CHECK(a.partial_poses == 1);
  CHECK(a.partial_worst_tip_mm == Approx(0.2));
  CHECK(a.unseen_frames == 1);
  CHECK(a.unseen_lost == 0);

  // Errors over the 9 tracked frames: translation {0.1 x6, 0.2, 10, 0}.
  CHECK(a.translation_mm.count == 9);
  CHECK(a.translation_mm.median == Approx(0.1));
  CHECK(a.translation_mm.max == Approx(10.0));
  CHECK(a.rotation_deg.max == Approx(6.0));
  CHECK(a.tip_mm.max == Approx(240.0 * std::sin(3.0 * kDeg)));  // frame 9's 6 deg turn
  CHECK(a.reprojection_px.median == Approx(0.5));

  const auto frames = acc.frames();
  REQUIRE(frames.size() == 10);
  CHECK_FALSE(frames[6].false_pose);
  CHECK(frames[7].false_pose);
  CHECK(frames[8].false_pose);
  CHECK(std::isnan(frames[5].translation_mm));

  // A looser bound makes the far poses honest ones; the invented one stays false.
  otrack::AccuracyMetrics loose{truth, {.false_translation_mm = 20.0, .false_rotation_deg = 10.0}};
  feed(loose);
  CHECK(loose.summary().false_far == 0);
  CHECK(loose.summary().false_unseen == 1);
}

TEST_CASE("accuracy: callable and optional providers, frames without truth") {
  const auto always = [](std::uint64_t seq) { return truth_frame(seq, pose_at(0, 0, 300), Seen::fully); };
  otrack::AccuracyMetrics a1{always};
  a1.consume(tracked(3, pose_at(0.3, 0.4, 300)));
  CHECK(a1.summary().translation_mm.median == Approx(0.5));

  const auto even_only = [](std::uint64_t seq) -> std::optional<FrameTruth> {
    if (seq % 2 == 1) return std::nullopt;
    return truth_frame(seq, pose_at(0, 0, 300), Seen::fully);
  };
  otrack::AccuracyMetrics a2{even_only};
  for (std::uint64_t i = 0; i < 4; ++i) a2.consume(tracked(i, pose_at(0, 0, 300)));
  const auto s2 = a2.summary();
  CHECK(s2.frames_with_truth == 2);
  CHECK(s2.tracked_without_truth == 2);
  CHECK(s2.translation_mm.count == 2);

  // A table that does not start at frame 0 is searched by sequence; a view costs no copy.
  std::vector<FrameTruth> table{truth_frame(10, pose_at(0, 0, 300), Seen::fully), truth_frame(12, pose_at(0, 0, 300), Seen::fully)};
  otrack::AccuracyMetrics a3{std::span<const FrameTruth>(table)};
  a3.consume(tracked(12, pose_at(1, 0, 300)));
  a3.consume(tracked(11, pose_at(1, 0, 300)));
  CHECK(a3.summary().frames_with_truth == 1);

  // A tool index the truth does not have: nothing scored.
  otrack::AccuracyMetrics a4{table, {.tool = 1}};
  a4.consume(tracked(10, pose_at(0, 0, 300)));
  CHECK(a4.summary().frames_with_truth == 0);
}

TEST_CASE("accuracy: jitter on still segments has the known spread") {
  // Frames 0-9 still at A, 10-14 moving, 15-24 still at B, 25-29 moving.
  std::vector<FrameTruth> truth;
  for (std::uint64_t i = 0; i < 30; ++i) {
    double x = 0.0;
    if (i >= 10 && i < 15) x = static_cast<double>(i - 9);
    if (i >= 15 && i < 25) x = 50.0;
    if (i >= 25) x = 50.0 + static_cast<double>(i - 24);
    truth.push_back(truth_frame(i, pose_at(x, 0.0, 300.0), Seen::fully));
  }
  otrack::AccuracyMetrics acc{truth};
  for (std::uint64_t i = 0; i < 30; ++i) {
    Eigen::Isometry3d T = truth[i].tools[0].T_camera_tool;
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    double shake = 0.0;
    if (i < 10) shake = 0.1;                 // +-0.1 mm: spread 0.1
    else if (i >= 15 && i < 25) shake = 0.2; // +-0.2 mm: spread 0.2
    else shake = 3.0;                        // moving: must not count
    T.translation().y() += sign * shake;
    acc.consume(tracked(i, T));
  }
  const otrack::JitterSummary j = acc.summary().jitter;
  CHECK(j.segments == 2);
  CHECK(j.frames == 20);
  CHECK(j.worst_segment_mm == Approx(0.2));
  CHECK(j.tip_std_mm == Approx(std::sqrt((10 * 0.01 + 10 * 0.04) / 20.0)));

  // One segment alone: exactly its spread. Lost frames in it are skipped.
  otrack::AccuracyMetrics one{truth};
  for (std::uint64_t i = 0; i < 10; ++i) {
    if (i == 4 || i == 5) {
      one.consume(lost(i));
      continue;
    }
    Eigen::Isometry3d T = truth[i].tools[0].T_camera_tool;
    T.translation().x() += i % 2 == 0 ? 0.1 : -0.1;
    one.consume(tracked(i, T));
  }
  CHECK(one.summary().jitter.tip_std_mm == Approx(0.1));
  CHECK(one.summary().jitter.frames == 8);
}

TEST_CASE("accuracy: the truths of a synthetic scene score themselves perfectly") {
  const otrack::SceneConfig scene = otrack::scene_preset("spheres");
  const std::vector<FrameTruth> truths = otrack::scene_truths(scene);
  REQUIRE(truths.size() == scene.frame_count);
  otrack::AccuracyMetrics acc{truths};
  for (const FrameTruth& f : truths) {
    ToolPose p = tracked(f.sequence, f.tools[0].T_camera_tool);
    p.tip_camera = f.tools[0].tip_camera;
    acc.consume(p);
  }
  const auto a = acc.summary();
  CHECK(a.tip_mm.max == Approx(0.0).margin(1e-9));
  CHECK(a.false_far == 0);
  CHECK(a.false_unseen == a.unseen_frames);    // every pose with nothing in view is a false one
  CHECK(a.partial_poses == a.partial_frames);  // right poses from partial views are not
  CHECK(a.false_poses == a.unseen_frames);
  CHECK(a.detection_rate == Approx(1.0));
  CHECK(a.jitter.segments >= 1);   // the preset holds still over frames 60-74
  CHECK(a.jitter.frames >= 10);
  CHECK(a.jitter.tip_std_mm == Approx(0.0).margin(1e-9));
}

TEST_CASE("TUM association: offset timestamps, a missing frame, duplicates") {
  std::vector<double> t_truth;
  for (int i = 0; i < 10; ++i) t_truth.push_back(0.1 * i);
  const auto truth = tum_poses(t_truth);

  std::vector<double> t_est;
  for (int i = 0; i < 10; ++i)
    if (i != 4) t_est.push_back(0.1 * i + 0.003);  // 3 ms late, frame 4 missing
  t_est.push_back(1.5);                           // nowhere near a truth pose
  const auto est = tum_poses(t_est);

  const auto pairs = otrack::associate(est, truth, {.max_dt = 0.01});
  REQUIRE(pairs.size() == 9);
  for (const auto& p : pairs) {
    CHECK(p.dt == Approx(0.003).margin(1e-9));
    CHECK(truth[p.truth].timestamp == Approx(est[p.estimate].timestamp - 0.003));
  }
  CHECK(pairs[4].truth == 5);  // after the gap, the pairing carries on right

  CHECK(otrack::associate(est, truth, {.max_dt = 0.002}).empty());
  const auto shifted = otrack::associate(est, truth, {.max_dt = 0.0005, .offset = -0.003});
  CHECK(shifted.size() == 9);

  // Two estimates near one truth pose: only the nearer pairs.
  const auto dup = tum_poses({0.198, 0.201});
  const auto dup_pairs = otrack::associate(dup, truth);
  REQUIRE(dup_pairs.size() == 1);
  CHECK(dup_pairs[0].estimate == 1);
  CHECK(dup_pairs[0].truth == 2);
}

TEST_CASE("trajectory errors and bounds") {
  std::vector<double> t;
  for (int i = 0; i < 20; ++i) t.push_back(0.05 * i);
  const auto truth = tum_poses(t);
  auto est = tum_poses(t, 0.2);               // 0.2 mm off in x everywhere...
  est[7].T.translation().x() += 0.8;          // ...one frame 1.0 mm off
  otrack::TrajectoryOptions opt;
  opt.tip_tool = kTip;
  const otrack::TrajectoryErrors e = otrack::compare_trajectories(est, truth, opt);
  CHECK(e.matched == 20);
  CHECK(e.translation_mm.median == Approx(0.2));
  CHECK(e.translation_mm.max == Approx(1.0));
  CHECK(e.tip_mm.median == Approx(0.2));  // a pure shift moves the tip alike
  CHECK(e.rotation_deg.max == Approx(0.0).margin(1e-5));

  const std::vector<otrack::ErrorBound> bounds{
      {otrack::ErrorKind::tip, otrack::StatisticKind::median, 0.25},
      {otrack::ErrorKind::tip, otrack::StatisticKind::max, 0.6},
  };
  const auto checks = otrack::check_bounds(e, bounds);
  REQUIRE(checks.size() == 2);
  CHECK_FALSE(checks[0].broken);
  CHECK(checks[1].broken);
  CHECK_THAT(checks[1].message, Contains("--max-tip-max") && Contains("tip max") && Contains("0.6"));

  // Without a tip there is no tip error, and a bound on it cannot hold.
  const auto no_tip = otrack::compare_trajectories(est, truth);
  CHECK(no_tip.tip_mm.count == 0);
  CHECK(otrack::check_bounds(no_tip, bounds)[0].broken);

  // Nothing matched: every bound is broken.
  const auto none = otrack::compare_trajectories(tum_poses({5.0}), truth, opt);
  CHECK(none.matched == 0);
  const auto c = otrack::check_bounds(none, bounds);
  CHECK(c[0].broken);
  CHECK_THAT(c[0].message, Contains("no pose matched"));

  const std::string table = otrack::format_table(e);
  CHECK_THAT(table, Contains("translation [mm]") && Contains("tip [mm]") && Contains("matched"));
  const nlohmann::json j = e;
  CHECK(j["matched"] == 20);
  CHECK(j["tip_mm"]["median"].get<double>() == Approx(0.2));
}

TEST_CASE("evaluate: exit codes and messages") {
  TempDir tmp;
  std::string truth_text = "# timestamp tx ty tz qx qy qz qw\n", est_text = truth_text, far_text = truth_text;
  for (int i = 0; i < 30; ++i) {
    const double t = i / 30.0;
    const Eigen::Isometry3d T = pose_at(5.0 * t, 1.0, 320.0, 10.0 * t);
    truth_text += tum_line(t, T);
    if (i == 12) continue;  // a frame the tracker lost
    est_text += tum_line(t + 0.002, Eigen::Translation3d(0.1, 0.0, 0.0) * T);
    far_text += tum_line(t, Eigen::Translation3d(1.0, 0.0, 0.0) * T);
  }
  const fs::path truth = tmp.write("groundtruth.tum", truth_text);
  const fs::path est = tmp.write("est.tum", est_text);
  const fs::path far = tmp.write("far.tum", far_text);
  const fs::path bad = tmp.write("bad.tum", "# header\n0.0 1 2 3 0 0 0 1\n0.1 1 2 x 0 0 0 1\n");

  otrack::EvaluateConfig cfg;
  cfg.estimate = est;
  cfg.truth = truth;
  cfg.options.tip_tool = kTip;
  cfg.bounds = {{otrack::ErrorKind::tip, otrack::StatisticKind::median, 0.25},
                {otrack::ErrorKind::tip, otrack::StatisticKind::p95, 0.6}};
  cfg.json = tmp.dir / "out.json";

  std::ostringstream out, err;
  CHECK(otrack::run_evaluation(cfg, out, err) == otrack::kEvaluatePassed);
  CHECK_THAT(out.str(), Contains("matched") && Contains("29") && Contains("tip [mm]"));
  CHECK(err.str().empty());
  {
    std::ifstream f(cfg.json);
    const nlohmann::json j = nlohmann::json::parse(f);
    CHECK(j["passed"] == true);
    CHECK(j["matched"] == 29);
    CHECK(j["bounds"].size() == 2);
  }

  SECTION("a broken bound: code 1, the bound named") {
    cfg.estimate = far;
    std::ostringstream o, e;
    CHECK(otrack::run_evaluation(cfg, o, e) == otrack::kEvaluateBoundsBroken);
    CHECK_THAT(e.str(), Contains("--max-tip-median") && Contains("--max-tip-p95") && Contains("broken"));
    std::ifstream f(cfg.json);
    CHECK(nlohmann::json::parse(f)["passed"] == false);
  }
  SECTION("too few matched: code 1") {
    cfg.min_matched = 30;
    std::ostringstream o, e;
    CHECK(otrack::run_evaluation(cfg, o, e) == otrack::kEvaluateBoundsBroken);
    CHECK_THAT(e.str(), Contains("--min-matched"));
  }
  SECTION("a missing file: code 2, the file named") {
    cfg.truth = tmp.dir / "nope.tum";
    std::ostringstream o, e;
    CHECK(otrack::run_evaluation(cfg, o, e) == otrack::kEvaluateBadInput);
    CHECK_THAT(e.str(), Contains("nope.tum") && Contains("no such file"));
  }
  SECTION("a malformed file: code 2, file and line named") {
    cfg.estimate = bad;
    std::ostringstream o, e;
    CHECK(otrack::run_evaluation(cfg, o, e) == otrack::kEvaluateBadInput);
    CHECK_THAT(e.str(), Contains("bad.tum:3:"));
  }
  SECTION("a tip bound without a tip: code 2") {
    cfg.options.tip_tool.reset();
    std::ostringstream o, e;
    CHECK(otrack::run_evaluation(cfg, o, e) == otrack::kEvaluateBadInput);
    CHECK_THAT(e.str(), Contains("--tip"));
  }

#if defined(OTRACK_EVALUATE_EXE) && defined(__unix__)
  SECTION("the program") {
    const auto run = [&](const std::string& args) {
      const std::string cmd = otrack::detail::concat("\"", OTRACK_EVALUATE_EXE, "\" ", args, " >\"",
                                                     (tmp.dir / "stdout.txt").string(), "\" 2>\"",
                                                     (tmp.dir / "stderr.txt").string(), "\"");
      const int status = std::system(cmd.c_str());
      REQUIRE(WIFEXITED(status));
      return WEXITSTATUS(status);
    };
    const auto stderr_text = [&] {
      std::ifstream f(tmp.dir / "stderr.txt");
      std::string text;
      for (std::string l; std::getline(f, l);) text += l + '\n';
      return text;
    };
    const std::string files = otrack::detail::concat("--estimate \"", est.string(), "\" --truth \"", truth.string(), "\"");
    const std::string far_files = otrack::detail::concat("--estimate \"", far.string(), "\" --truth \"", truth.string(), "\"");
    CHECK(run(files) == 0);
    CHECK(run(files + " --tip \"0 -120 0\" --max-tip-median 0.25 --max-tip-p95 0.6") == 0);
    CHECK(run(far_files + " --tip \"0 -120 0\" --max-tip-median 0.25") == 1);
    CHECK_THAT(stderr_text(), Contains("--max-tip-median"));
    CHECK(run(far_files + " --max-translation-max 0.5") == 1);
    CHECK(run(files + " --max-dt 0.001") == 0);  // nothing matched, no bound: a report
    CHECK(run(files + " --max-dt 0.001 --max-rotation-p95 1") == 1);
    CHECK(run(otrack::detail::concat("--estimate \"", bad.string(), "\" --truth \"", truth.string(), "\"")) == 2);
    CHECK_THAT(stderr_text(), Contains("bad.tum:3:"));
    CHECK(run(files + " --max-tip-p95 0.6") == 2);  // no --tip
    CHECK(run(files + " --tip \"0 -120\"") == 2);
    CHECK(run("--estimate x.tum") == 2);           // --truth missing
    CHECK(run(files + " --no-such-flag") == 2);
    CHECK(run("--help") == 0);
  }
#endif
}

TEST_CASE("/proc readers and the process sampler give plausible values") {
  const double rss = otrack::process_rss_mib();
  CHECK(rss > 0.0);
  CHECK(rss < 1024.0 * 1024.0);
  const double cpu0 = otrack::process_cpu_seconds();
  REQUIRE(cpu0 >= 0.0);

  otrack::ProcessSampler sampler(0.0);
  sampler.start();
  // Busy until the kernel has counted some CPU time (ticks are ~10 ms), at most 2 s.
  const auto t0 = std::chrono::steady_clock::now();
  volatile double sink = 0.0;
  while (otrack::process_cpu_seconds() < cpu0 + 0.05 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2))
    for (int i = 0; i < 10000; ++i) sink = sink + std::sqrt(static_cast<double>(i));
  sampler.sample();
  CHECK(otrack::process_cpu_seconds() > cpu0);
  REQUIRE(sampler.samples().size() == 2);
  const double pct = sampler.samples()[1].cpu_percent;
  CHECK(pct >= 0.0);
  CHECK(pct <= 100.0 * otrack::cpu_cores());
  CHECK(sampler.average_cpu_percent() > 0.0);
  CHECK(sampler.peak_rss_mib() > 0.0);
  CHECK(std::isnan(sampler.samples()[0].cpu_percent));  // no interval before the first
}

namespace {
// A stage that takes ~2 ms a frame.
struct Sleep2ms {
  ToolPose process(const otrack::GrayFrame& frame) const {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ToolPose p = ToolPose::lost(frame.stamp, otrack::LostReason::no_markers);
    return p;
  }
};
}  // namespace

TEST_CASE("Timed<> reports the durations of a stage, the performance sink its latency") {
  std::vector<cv::Mat> images(5, cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)));
  auto tracker = otrack::make_pipeline(otrack::timed("source", otrack::MemorySource<otrack::Gray8>(images)),
                                       otrack::timed("sleep", Sleep2ms{}), otrack::PerformanceMetrics{});
  static_assert(!std::is_polymorphic_v<otrack::Timed<Sleep2ms>>);
  int results = 0;
  const auto report = tracker.run([&](const ToolPose&) { ++results; });
  CHECK(report.frames == 5);
  CHECK(results == 5);

  const auto& sleep = tracker.stage<1>();
  REQUIRE(sleep.durations_ms().size() == 5);
  for (const double d : sleep.durations_ms()) {
    CHECK(d >= 2.0);
    CHECK(d < 200.0);
  }
  const auto timings = otrack::stage_timings(tracker);
  REQUIRE(timings.size() == 2);
  CHECK(timings[0].name == "source");
  CHECK(timings[0].duration_ms.count == 5);  // the exhausted call is not counted
  CHECK(timings[1].name == "sleep");
  CHECK(timings[1].duration_ms.median >= 2.0);

  const otrack::PerformanceSummary perf = tracker.stage<2>().summary(timings);
  CHECK(perf.frames == 5);
  CHECK(perf.latency_ms.count == 5);
  CHECK(perf.latency_ms.min >= 2.0);  // the sleep is between arrival and the sink
  CHECK(perf.fps > 0.0);
  CHECK(perf.fps < 500.0);  // 5 frames of >= 2 ms
  CHECK(perf.samples.size() >= 2);  // at initialize and at finalize
  CHECK(perf.peak_rss_mib > 0.0);

  const std::string table = otrack::format_table(perf);
  CHECK_THAT(table, Contains("fps") && Contains("  sleep") && Contains("peak rss"));
  const nlohmann::json j = perf;
  CHECK(j["stages"][1]["name"] == "sleep");
  CHECK(j["latency_ms"]["count"] == 5);
}

TEST_CASE("Timed<> keeps fusion: a timed thresholder still classifies for a timed extractor") {
  using Threshold = otrack::Timed<otrack::HsvThreshold>;
  using Extract = otrack::Timed<otrack::Blobs>;
  static_assert(otrack::FusesWith<Extract, Threshold, otrack::BgrFrame>);
  static_assert(otrack::PixelClassifier<Threshold, otrack::Bgr8>);

  cv::Mat bgr(120, 160, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::circle(bgr, {80, 60}, 12, cv::Scalar(0, 200, 230), cv::FILLED);
  auto tracker = otrack::make_pipeline(otrack::MemorySource<otrack::Bgr8>({bgr}, 30.0, 3),
                                       otrack::timed("threshold", otrack::HsvThreshold{{{20, 100, 100}, {35, 255, 255}}}),
                                       otrack::timed("blobs", otrack::Blobs{{.min_area = 20}}));
  std::size_t blobs = 0;
  tracker.run([&](const otrack::BlobObservations& o) { blobs += o.blobs.size(); });
  CHECK(blobs == 3);
  CHECK(tracker.stage<1>().durations_ms().empty());  // fused: classified inside the blobs pass
  CHECK(tracker.stage<2>().durations_ms().size() == 3);
}

TEST_CASE("metric sinks do not allocate per frame") {
  std::vector<FrameTruth> truth;
  for (std::uint64_t i = 0; i < 200; ++i)
    truth.push_back(truth_frame(i, pose_at(static_cast<double>(i % 7), 0, 300), i % 5 != 0 ? Seen::fully : Seen::partly));
  otrack::AccuracyMetrics acc{truth};
  otrack::PerformanceMetrics perf({.expected_frames = 200, .sample_period_s = 0.0});  // sample every frame
  perf.initialize();
  auto stage = otrack::timed("identity", otrack::PerformanceMetrics{}, 200);
  std::vector<ToolPose> poses;
  for (std::uint64_t i = 0; i < 200; ++i) {
    ToolPose p = i % 3 == 0 ? lost(i) : tracked(i, pose_at(static_cast<double>(i % 7) + 0.1, 0, 300));
    p.stamp.arrival = std::chrono::steady_clock::now();
    poses.push_back(p);
  }
  const long before = g_allocations.load();
  for (const ToolPose& p : poses) {
    acc.consume(p);
    perf.consume(p);
    stage.consume(p);
  }
  const long allocations = g_allocations.load() - before;
  CHECK(allocations == 0);
  perf.finalize();
  CHECK(acc.summary().frames == 200);
  CHECK(perf.summary().latency_ms.count == 200);
  CHECK(stage.durations_ms().size() == 200);
}

TEST_CASE("summaries: table and JSON of the accuracy") {
  std::vector<FrameTruth> truth;
  for (std::uint64_t i = 0; i < 4; ++i)
    truth.push_back(truth_frame(i, pose_at(0, 0, 300), i != 3 ? Seen::fully : Seen::partly));
  otrack::AccuracyMetrics acc{truth};
  acc.consume(tracked(0, pose_at(0.1, 0, 300)));
  acc.consume(tracked(1, pose_at(0.2, 0, 300)));
  acc.consume(lost(2));
  acc.consume(lost(3));
  const auto a = acc.summary();
  const std::string table = otrack::format_table(a);
  CHECK_THAT(table, Contains("translation [mm]") && Contains("detection rate") && Contains("66.7 %") &&
                        Contains("false poses") && Contains("jitter"));
  const nlohmann::json j = a;
  CHECK(j["detected"] == 2);
  CHECK(j["visible_frames"] == 3);
  CHECK(j["translation_mm"]["max"].get<double>() == Approx(0.2));
  CHECK(j["jitter"]["tip_std_mm"].get<double>() == Approx(0.05));  // frames 0-3 are still
  CHECK(j["bounds"]["false_translation_mm"] == 5.0);
  CHECK(j["partial_frames"] == 1);
  CHECK(j["partial_poses"] == 0);
  CHECK(j["partial_worst_tip_mm"].is_null());  // no pose there to measure
  // A statistic with no value is null, not a number.
  otrack::AccuracyMetrics nothing{truth};
  const nlohmann::json n = nothing.summary();
  CHECK(n["tip_mm"]["median"].is_null());
  CHECK(n.dump().find("NaN") == std::string::npos);
}

TEST_CASE("the docs' sketch: a sphere pipeline scored on a synthetic scene") {
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 24;
  const otrack::Tool tool = scene.tools[0];
  const otrack::CameraModel camera = scene.rig[0];

  auto tracker = otrack::make_pipeline(
      otrack::SyntheticSource{scene},
      otrack::timed("threshold", otrack::HsvThreshold{tool.spheres.color}),
      otrack::timed("blobs", otrack::Blobs{{.min_area = 20}}),
      otrack::timed("pose", otrack::SpherePose{tool, camera}),
      otrack::AccuracyMetrics{otrack::scene_truths(scene)},
      otrack::PerformanceMetrics{});
  tracker.run();

  const otrack::AccuracySummary accuracy = tracker.stage<4>().summary();
  const otrack::PerformanceSummary performance = tracker.stage<5>().summary(otrack::stage_timings(tracker));
  INFO(otrack::format_table(accuracy) << '\n' << otrack::format_table(performance));
  CHECK(accuracy.frames == 24);
  CHECK(accuracy.frames_with_truth == 24);
  CHECK(performance.frames == 24);
  REQUIRE(performance.stages.size() == 3);
  CHECK(performance.stages[2].duration_ms.count == 24);
  CHECK(accuracy.detection_rate > 0.5);
  CHECK(accuracy.tip_mm.median < 1.0);
}
