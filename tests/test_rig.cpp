// Multi-camera tracking: the rig source's bundles, triangulation, registration with the
// tip's expected error, and the sphere method on the JHU four-camera scene.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/multiview.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/synth/scene.hpp>
#include <otrack/synth/synthetic_source.hpp>

#include "scene_score.hpp"

namespace {

// A camera that hands out empty frames at given timestamps, then ends (or throws).
struct Clock {
  std::vector<double> times;
  bool throw_at_end = false;
  std::size_t i = 0;
  cv::Mat image = cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 0, 0));
  std::optional<otrack::BgrFrame> next() {
    if (i == times.size()) {
      if (throw_at_end) throw std::runtime_error("camera unplugged");
      return std::nullopt;
    }
    otrack::BgrFrame f{otrack::ImageView<otrack::Bgr8>::from(image), {}};
    f.stamp.timestamp = times[i];
    f.stamp.sequence = i++;
    return f;
  }
};

// Which cameras delivered a frame into a bundle.
template <std::size_t N>
std::array<bool, N> present(const std::array<otrack::BgrFrame, N>& b) {
  std::array<bool, N> p{};
  for (std::size_t c = 0; c < N; ++c) p[c] = !b[c].stamp.bad_frame;
  return p;
}

}  // namespace

TEST_CASE("rig source: frames of one instant are bundled, a camera that misses one is reported and the rest go on") {
  // Camera 1 drops the frame of t = 0.1 and runs 1 ms late; camera 2 ends after two frames.
  // The same whether the cameras are read one after another or at once.
  const int threads = GENERATE(1, 3);
  otrack::RigSource<Clock, 3> rig{{Clock{{0.0, 0.1, 0.2, 0.3}}, Clock{{0.001, 0.201, 0.301}}, Clock{{0.0, 0.1}}},
                                  {.tolerance_s = 0.004, .threads = threads}};
  auto b0 = rig.next();
  REQUIRE(b0);
  CHECK(present(*b0) == std::array{true, true, true});
  CHECK(rig.last_skew_s() == Approx(0.001));
  auto b1 = rig.next();
  REQUIRE(b1);
  CHECK(present(*b1) == std::array{true, false, true});
  CHECK((*b1)[1].stamp.camera_id == 1);
  CHECK((*b1)[1].image.empty());
  auto b2 = rig.next();
  REQUIRE(b2);
  CHECK(present(*b2) == std::array{true, true, false});
  CHECK((*b2)[1].stamp.timestamp == Approx(0.201));  // each camera keeps its own timestamp
  auto b3 = rig.next();
  REQUIRE(b3);
  CHECK(present(*b3) == std::array{true, true, false});
  CHECK_FALSE(rig.next());
  CHECK(rig.stats(0).frames == 4);
  CHECK(rig.stats(1).frames == 3);
  CHECK(rig.stats(1).missed == 1);
  CHECK(rig.stats(2).frames == 2);
  CHECK(rig.stats(2).missed == 0);  // ended, not missing
  CHECK(rig.stats(2).ended);
  CHECK(rig.stats(2).ended_at == 2);
  CHECK(rig.max_skew_s() == Approx(0.001));
  CHECK(rig.bundles() == 4);
}

TEST_CASE("rig source: a camera beyond the tolerance waits for its own instant, one that fails leaves the others") {
  const int threads = GENERATE(1, 2);
  otrack::RigSource<Clock, 2> rig{{Clock{{0.0, 0.1}}, Clock{{0.05, 0.1}, true}}, {.tolerance_s = 0.004, .threads = threads}};
  auto b = rig.next();
  REQUIRE(b);
  CHECK(present(*b) == std::array{true, false});  // 0.05 is its own instant
  b = rig.next();
  REQUIRE(b);
  CHECK(present(*b) == std::array{false, true});
  CHECK((*b)[1].stamp.timestamp == Approx(0.05));
  b = rig.next();
  REQUIRE(b);
  CHECK(present(*b) == std::array{true, true});
  CHECK_FALSE(rig.next());
  CHECK(rig.stats(1).ended);
  CHECK(rig.stats(1).error == "camera unplugged");
  CHECK_THROWS_AS((otrack::RigSource<Clock, 2>{{Clock{}, Clock{}}, {.tolerance_s = -1.0}}), std::invalid_argument);
  CHECK_THROWS_AS((otrack::RigSource<Clock, 2>{{Clock{}, Clock{}}, {.threads = -1}}), std::invalid_argument);
}

namespace {

const otrack::SceneConfig& jhu_scene() {
  static const otrack::SceneConfig scene = otrack::scene_preset("jhu_rig");
  return scene;
}

// Where the sphere model puts marker i of the scene's tool in camera c at frame f.
std::optional<Eigen::Vector2d> model_centroid(const otrack::RigGeometry& rig, const otrack::SceneConfig& s, std::size_t c,
                                              const Eigen::Vector3d& centre_rig) {
  Eigen::Vector2d px;
  if (!otrack::detail::silhouette_centroid(rig, c, centre_rig, s.tools[0].spheres.radius, px)) return std::nullopt;
  return px;
}

}  // namespace

TEST_CASE("triangulation: the silhouette model gives the centre back exactly, a wrong view is dropped") {
  const otrack::SceneConfig& s = jhu_scene();
  const otrack::RigGeometry rig(s.rig);
  const double r = s.tools[0].spheres.radius;
  const Eigen::Vector3d centre(22.0, -15.0, 360.0);
  otrack::SphereViews views;
  for (std::size_t c = 0; c < 4; ++c) {
    const auto px = model_centroid(rig, s, c, centre);
    REQUIRE(px);
    views.push_back({static_cast<std::uint8_t>(c), 0, *px, rig.camera(c).undistort(*px)});
  }
  otrack::TriangulatedSphere t;
  REQUIRE(otrack::SilhouetteTriangulation{}(rig, views, r, t));
  CHECK((t.centre - centre).norm() < 1e-6);
  CHECK(t.views.size() == 4);
  CHECK(t.rejected == 0);
  // The covariance per px^2 is that of a point seen from ~350 mm by 800 px lenses: a few
  // hundredths of a mm per pixel.
  CHECK(std::sqrt(t.covariance_per_px2.trace()) > 0.1);
  CHECK(std::sqrt(t.covariance_per_px2.trace()) < 1.0);

  // The linear solution ignores the silhouette's offset from the projected centre.
  Eigen::Vector3d linear;
  REQUIRE(otrack::detail::triangulate_linear(rig, views, linear));
  CHECK((linear - centre).norm() > 1e-4);

  // The JHU midpoint averaging, for comparison: close, not exact.
  otrack::TriangulatedSphere m;
  REQUIRE(otrack::PairwiseMidpoint{}(rig, views, r, m));
  CHECK((m.centre - centre).norm() < 0.5);

  // One view 6 px off is dropped, and the rest give the centre back.
  otrack::SphereViews bad = views;
  bad[2].centroid_px += Eigen::Vector2d(6.0, 0.0);
  bad[2].normalised = rig.camera(bad[2].camera).undistort(bad[2].centroid_px);
  REQUIRE(otrack::SilhouetteTriangulation{}(rig, bad, r, t));
  CHECK(t.views.size() == 3);
  CHECK(t.rejected == 1);
  CHECK((t.centre - centre).norm() < 1e-6);
  // Two views that disagree: neither can be told from the other, so no point.
  otrack::SphereViews two;
  two.push_back(bad[1]);
  two.push_back(bad[2]);
  CHECK_FALSE(otrack::SilhouetteTriangulation{}(rig, two, r, t));
}

TEST_CASE("registration: the assignment among extra points, the mirror image refused, Fitzpatrick's TRE") {
  const otrack::Tool tool = otrack::sphere_pointer_tool();
  otrack::PointRegistration reg(tool.spheres.points);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(10, -20, 400);
  otrack::StaticVector<Eigen::Vector3d, otrack::kMaxRigPoints> points;
  points.push_back(Eigen::Vector3d(30, 30, 420));        // a stray point
  points.push_back(T * tool.spheres.points[2]);
  points.push_back(T * tool.spheres.points[0]);
  points.push_back(Eigen::Vector3d(-50, 10, 380));       // another
  points.push_back(T * tool.spheres.points[3]);
  points.push_back(T * tool.spheres.points[1]);
  const otrack::Registration r = reg(points);
  REQUIRE(r.found);
  CHECK(r.markers == 4);
  CHECK(r.point == std::array<int, otrack::kMaxRigMarkers>{2, 5, 1, 4, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1});
  CHECK(r.fre_mm < 1e-9);
  CHECK(r.T_rig_tool.isApprox(T, 1e-9));

  // A mirror image of the tool has its distances, not its shape.
  otrack::StaticVector<Eigen::Vector3d, otrack::kMaxRigPoints> mirrored;
  for (const Eigen::Vector3d& m : tool.spheres.points) mirrored.push_back(T * Eigen::Vector3d(m.x(), m.y(), -m.z()));
  const otrack::Registration mr = reg(mirrored);
  CHECK((!mr.found || mr.markers < 4));

  // Fitzpatrick's formula against a Monte Carlo of the same fit: isotropic marker noise of
  // 0.1 mm RMS (3D), the tip's RMS error over many fits.
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1 / std::sqrt(3.0));
  double sum = 0.0;
  constexpr int kTrials = 4000;
  for (int k = 0; k < kTrials; ++k) {
    std::array<int, otrack::kMaxRigMarkers> assign{};
    assign.fill(-1);
    otrack::StaticVector<Eigen::Vector3d, otrack::kMaxRigPoints> noisy;
    for (std::size_t i = 0; i < 4; ++i) {
      noisy.push_back(T * tool.spheres.points[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      assign[i] = static_cast<int>(i);
    }
    const otrack::Registration f = reg.fit(noisy, assign);
    sum += ((f.T_rig_tool * tool.tip) - (T * tool.tip)).squaredNorm();
  }
  const double simulated = std::sqrt(sum / kTrials);
  const double predicted = otrack::expected_tre_mm(tool.spheres.points, tool.tip, 0.01);
  std::printf("[rig registration] tip TRE: Fitzpatrick %.4f mm, simulated %.4f mm\n", predicted, simulated);
  CHECK(predicted == Approx(simulated).epsilon(0.08));
}

namespace {

struct RigRun {
  std::vector<otrack::ToolPose> poses;
  std::vector<otrack::RigBundleReport> bundles;
};

template <class Triangulate = otrack::SilhouetteTriangulation>
RigRun track(const otrack::SceneConfig& scene, std::vector<otrack::CameraModel> cameras, int threads,
             Triangulate triangulate = {}, bool refine_pose = true) {
  std::array<otrack::SyntheticSource, 4> sources{otrack::SyntheticSource{scene, 0}, otrack::SyntheticSource{scene, 1},
                                                 otrack::SyntheticSource{scene, 2}, otrack::SyntheticSource{scene, 3}};
  otrack::RigSphereMethodOptions options;
  options.range = {200, 600};
  options.threads.threads = threads;
  options.spheres.refine_pose = refine_pose;
  auto tracker = otrack::rig_sphere_tracker(otrack::RigSource{std::move(sources), {.threads = threads}}, cameras,
                                            scene.tools[0], options, triangulate);
  RigRun run;
  tracker.run([&](const otrack::ToolPose& p) {
    run.poses.push_back(p);
    run.bundles.push_back(tracker.template stage<2>().last_bundle());
  });
  return run;
}

const RigRun& jhu_run() {
  static const RigRun run = track(jhu_scene(), jhu_scene().rig, 2);
  return run;
}


}  // namespace

namespace {

// The expected tip error is honest: the actual RMS within 30 % of the expected RMS.
void check_expected_error_is_honest() {
  const otrack::SceneConfig& scene = jhu_scene();
  const RigRun& run = jhu_run();
  const auto truths = otrack::rig_truths(scene);
  double actual = 0.0, expected = 0.0, iso = 0.0;
  int n = 0;
  std::array<double, 5> a_by{}, e_by{}, i_by{};
  std::array<int, 5> n_by{};
  for (std::size_t f = 10; f < run.poses.size(); ++f) {  // after the noise estimate settles
    const otrack::ToolPose& p = run.poses[f];
    if (!p.tracked()) continue;
    const double a2 = (p.tip_camera - truths[f].tools[0].tip_camera).squaredNorm();
    actual += a2;
    expected += p.tip_error_expected_mm * p.tip_error_expected_mm;
    iso += std::pow(run.bundles[f].tip_error_isotropic_mm, 2);
    const auto k = static_cast<std::size_t>(p.cameras);
    a_by[k] += a2;
    e_by[k] += p.tip_error_expected_mm * p.tip_error_expected_mm;
    i_by[k] += std::pow(run.bundles[f].tip_error_isotropic_mm, 2);
    ++n_by[k];
    ++n;
  }
  for (std::size_t k = 2; k < 5; ++k)
    if (n_by[k] > 0)
      std::printf("[rig spheres] %zu cameras: %d bundles, tip RMS %.4f, expected %.4f, isotropic %.4f\n", k, n_by[k],
                  std::sqrt(a_by[k] / n_by[k]), std::sqrt(e_by[k] / n_by[k]), std::sqrt(i_by[k] / n_by[k]));
  std::printf("[rig spheres] isotropic Fitzpatrick: expected RMS %.4f\n", std::sqrt(iso / n));
  REQUIRE(n > 100);
  const double ratio = std::sqrt(actual / n) / std::sqrt(expected / n);
  std::printf("[rig spheres] tip error RMS %.4f mm, expected RMS %.4f mm (ratio %.2f) over %d bundles; sigma %.3f px\n",
              std::sqrt(actual / n), std::sqrt(expected / n), ratio, n, run.bundles.back().sigma_px);
  CHECK(ratio > 0.7);
  CHECK(ratio < 1.3);
}

// The blob noise it estimates from its residuals is the blobs' true centroid noise.
void check_noise_estimate() {
  // The true noise: each whole sphere's blob centroid against the silhouette model at the
  // true centre, over every camera.
  const otrack::SceneConfig& s = jhu_scene();
  const otrack::RigGeometry rig(s.rig);
  const otrack::Tool& tool = s.tools[0];
  const auto traj = s.trajectory(0);
  double sum = 0.0;
  int n = 0, missing = 0;
  for (int c = 0; c < 4; ++c) {
    otrack::SyntheticSource src(s, c);
    otrack::RigCameraBranch branch{tool.spheres, otrack::sphere_blob_limits(tool, s.rig[static_cast<std::size_t>(c)])};
    for (std::uint64_t f = 0; f < s.frame_count; f += 5) {
      const auto obs = branch.process(src.render(f));
      const otrack::ToolTruth& truth = src.truth().tools[0];
      const Eigen::Isometry3d T_rig_tool = traj.T_ref_tool(s.timestamp(f));
      for (std::size_t i = 0; i < 4; ++i) {
        if (!((truth.visible_mask >> i) & 1u)) continue;
        const auto px = model_centroid(rig, s, static_cast<std::size_t>(c), T_rig_tool * tool.spheres.points[i]);
        REQUIRE(px);
        double best = 3.0;
        for (const otrack::Blob& b : obs.blobs) best = std::min(best, (b.centroid - *px).norm());
        if (best >= 3.0) {  // merged with a neighbour in this view, or cut by the image border
          ++missing;
          continue;
        }
        sum += best * best;
        ++n;
      }
    }
  }
  CHECK(missing * 20 < n);
  const double truth_sigma = std::sqrt(sum / (2.0 * n));  // per axis
  const double estimated = jhu_run().bundles.back().sigma_px;
  std::printf("[rig spheres] blob centroid noise: %.4f px per axis over %d blobs; estimated from residuals %.4f px\n",
              truth_sigma, n, estimated);
  CHECK(estimated == Approx(truth_sigma).epsilon(0.25));
}

}  // namespace

TEST_CASE("rig method: the JHU scene, hands in the way: tip within 0.05 mm, no false pose, an honest expected error") {
  const otrack::SceneConfig& scene = jhu_scene();
  const RigRun& run = jhu_run();
  REQUIRE(run.poses.size() == scene.frame_count);
  otrack_test::SceneScore score{otrack::rig_truths(scene)};
  for (const otrack::ToolPose& p : run.poses) score.consume(p);
  const otrack::AccuracySummary a = otrack_test::print_score(score, "rig spheres", "jhu_rig, true cameras");
  // Scored where every marker is seen whole by two cameras or more.
  CHECK(a.visible_frames > scene.frame_count * 8 / 10);
  CHECK(static_cast<double>(a.detected) >= 0.99 * static_cast<double>(a.visible_frames));
  CHECK(a.false_poses == 0);
  CHECK(a.tip_mm.median <= 0.05);
  CHECK(a.tip_mm.p95 <= 0.15);

  // Hands hid every marker from one or two cameras at a time: the tool stayed tracked
  // with the others, and the frames say how many cameras contributed.
  int with_three = 0, with_two = 0;
  for (std::size_t f = 0; f < run.poses.size(); ++f) {
    const otrack::ToolPose& p = run.poses[f];
    if (!p.tracked()) continue;
    CHECK(p.cameras >= 2);
    with_three += p.cameras == 3;
    with_two += p.cameras == 2;
    CHECK(p.fre_mm < 0.2);
    CHECK(p.tip_error_expected_mm > 0.0);
    CHECK(p.rms_reprojection_px < 1.0);
  }
  CHECK(with_three > 20);  // frames 20-50, 85-105, ...
  CHECK(with_two > 3);     // frames 40-50 and 125-135: two cameras hidden
  std::printf("[rig spheres] %d bundles with three cameras, %d with two\n", with_three, with_two);
  check_expected_error_is_honest();
  check_noise_estimate();
}


TEST_CASE("rig method: one thread or two (cameras read and processed at once), the same poses") {
  otrack::SceneConfig scene = jhu_scene();
  scene.frame_count = 12;
  const RigRun one = track(scene, scene.rig, 1);
  const RigRun two = track(scene, scene.rig, 2);
  REQUIRE(one.poses.size() == two.poses.size());
  for (std::size_t f = 0; f < one.poses.size(); ++f) {
    CHECK(one.poses[f].tracked() == two.poses[f].tracked());
    CHECK(one.poses[f].T_camera_tool.isApprox(two.poses[f].T_camera_tool, 1e-12));
  }
}

TEST_CASE("rig method: against the JHU pairwise midpoints, the silhouette model and the pose refinement each gain") {
  otrack::SceneConfig scene = jhu_scene();
  scene.frame_count = 60;
  const auto score = [&](const RigRun& run, const char* what) {
    otrack_test::SceneScore s{otrack::rig_truths(scene)};
    for (const otrack::ToolPose& p : run.poses) s.consume(p);
    return otrack_test::print_score(s, "rig compare", what);
  };
  const auto midpoint = score(track(scene, scene.rig, 2, otrack::PairwiseMidpoint{}, false), "JHU pairwise midpoints");
  const auto silhouette = score(track(scene, scene.rig, 2, otrack::SilhouetteTriangulation{}, false), "silhouette DLT + LM");
  const auto refined = score(track(scene, scene.rig, 2), "silhouette + pose refinement");
  for (const auto* a : {&midpoint, &silhouette, &refined}) {
    CHECK(a->false_poses == 0);
    CHECK(a->detected == a->visible_frames);
  }
  CHECK(silhouette.tip_mm.median < midpoint.tip_mm.median);
  CHECK(refined.tip_mm.median < silhouette.tip_mm.median);
}

TEST_CASE("colours: blobs of two colours on one epipolar line are no sphere, a colour's clutter leaves the others room") {
  const otrack::SceneConfig& s = jhu_scene();
  const otrack::RigGeometry rig(std::vector<otrack::CameraModel>{s.rig[0], s.rig[1]});
  const Eigen::Vector3d X = s.trajectory(0).T_ref_tool(0.0).translation();  // in both views
  const double radius = 10.0;
  std::array<otrack::BlobObservations, 2> obs;
  for (std::size_t c = 0; c < 2; ++c) {
    otrack::Blob b;
    b.centroid = *model_centroid(rig, s, c, X);
    obs[c].blobs.push_back(b);
  }
  otrack::SphereCorrespondence correspondence(rig, radius);
  otrack::StaticVector<otrack::SphereViews, otrack::kMaxRigPoints> spheres;
  correspondence(rig, obs, spheres);
  CHECK(spheres.size() == 1);  // alike: one sphere
  obs[0].blobs[0].color = 0;
  obs[1].blobs[0].color = 1;
  correspondence(rig, obs, spheres);
  CHECK(spheres.empty());      // the same place in two colours: two different spheres, each seen once
  obs[1].blobs[0].color = 0;
  correspondence(rig, obs, spheres);
  CHECK(spheres.size() == 1);

  // Two views of one camera are one ray twice: no point.
  otrack::SphereViews twice;
  const otrack::SphereView v{0, 0, obs[0].blobs[0].centroid, rig.camera(0).undistort(obs[0].blobs[0].centroid)};
  twice.push_back(v);
  twice.push_back(v);
  Eigen::Vector3d out;
  CHECK_FALSE(otrack::detail::triangulate_linear(rig, twice, out));

  // Registration with coloured markers wants the points' colours.
  otrack::PointRegistration reg(otrack::color_square_tool().spheres.points, {}, std::vector<int>{0, 1, 2, 3});
  otrack::StaticVector<Eigen::Vector3d, otrack::kMaxRigPoints> points;
  CHECK_THROWS_AS(reg(points), std::invalid_argument);
  otrack::Tool short_of_colours = otrack::color_square_tool();
  short_of_colours.spheres.colors.pop_back();
  CHECK_THROWS_WITH(otrack::sphere_colors(short_of_colours.spheres), Catch::Matchers::Contains("3 sphere colours for 4"));

  // A frame full of yellow clutter: the other colours keep their share of the blob slots.
  otrack::SceneConfig cluttered = otrack::scene_preset("jhu_colors");
  cluttered.frame_count = 1;
  otrack::SyntheticSource src(cluttered, 0);
  auto frame = src.next();
  REQUIRE(frame);
  cv::Mat img = frame->image.mat().clone();
  for (int k = 0; k < 90; ++k)  // small yellow discs in a grid along the top
    cv::circle(img, cv::Point(20 + (k % 30) * 40, 20 + (k / 30) * 40), 8, cv::Scalar(0, 230, 230), cv::FILLED);
  otrack::ColorBlobs blobs(cluttered.tools[0].spheres, otrack::BlobLimits{});
  const otrack::BlobObservations found = blobs.process({otrack::ImageView<otrack::Bgr8>::from(img), frame->stamp});
  std::array<int, 4> per_color{};
  for (const otrack::Blob& b : found.blobs) ++per_color[static_cast<std::size_t>(b.color)];
  CHECK(per_color[0] == 16);  // yellow: its share, the rest dropped
  CHECK(found.dropped >= 60);  // of ~90 yellow blobs
  for (std::size_t k = 1; k < 4; ++k) CHECK(per_color[k] >= 1);  // the green, blue and magenta spheres
}

TEST_CASE("rig method: four colours on a square (the JHU markers) are told apart by colour, where the geometry cannot") {
  otrack::SceneConfig scene = otrack::scene_preset("jhu_colors");
  scene.frame_count = 80;  // two hands, one of them with another
  const auto score = [&](const RigRun& run, const char* what) {
    otrack_test::SceneScore s{otrack::rig_truths(scene)};
    for (const otrack::ToolPose& p : run.poses) s.consume(p);
    return otrack_test::print_score(s, "rig colours", what);
  };
  const RigRun run = track(scene, scene.rig, 2);
  const otrack::AccuracySummary colored = score(run, "jhu_colors, true cameras");
  CHECK(colored.visible_frames > scene.frame_count * 8 / 10);
  CHECK(static_cast<double>(colored.detected) >= 0.99 * static_cast<double>(colored.visible_frames));
  CHECK(colored.false_poses == 0);
  CHECK(colored.tip_mm.median <= 0.05);
  CHECK(colored.tip_mm.p95 <= 0.15);
  int with_three = 0;  // hands hid the square from camera 0 (frames 20-50) and 2 (40-70)
  for (const otrack::ToolPose& p : run.poses) with_three += p.tracked() && p.cameras == 3;
  CHECK(with_three > 20);

  // The same square in one colour: its four turns fit the points alike, and the tracker,
  // with nothing else to go by, reports wrong ones. The colours are what tells them apart.
  otrack::SceneConfig alike = scene;
  alike.tools[0].spheres.colors.clear();
  const otrack::AccuracySummary geometry = score(track(alike, alike.rig, 2), "the square in one colour");
  CHECK(geometry.false_poses > geometry.visible_frames / 4);

  // The one-camera method cannot tell colours apart yet, and says so.
  CHECK_THROWS_WITH(otrack::SpherePose(scene.tools[0], scene.rig[0]),
                    Catch::Matchers::Contains("by colour") && Catch::Matchers::Contains("rig_sphere_tracker"));
}

TEST_CASE("rig method: a marker seen by one camera is dropped, too few markers left is lost, never guessed") {
  otrack::SceneConfig scene = jhu_scene();
  scene.frame_count = 30;
  // Cameras 1, 2 and 3 cannot see spheres 0 and 1 from frame 10 on: one camera sees them.
  scene.occluders.clear();
  for (int c = 1; c < 4; ++c)
    for (std::uint32_t marker : {0b01u, 0b10u}) {
      otrack::Occluder o;
      o.frames = {10, 30};
      o.covers = marker;
      o.radius = 16.0;
      o.standoff = 40.0;
      o.camera = c;
      scene.occluders.push_back(o);
    }
  const RigRun run = track(scene, scene.rig, 2);
  const auto truths = otrack::rig_truths(scene);
  int lost = 0;
  for (std::size_t f = 10; f < 30; ++f) {
    const otrack::ToolPose& p = run.poses[f];
    const otrack::ToolTruth& t = truths[f].tools[0];
    const int triangulable = std::popcount(t.visible_mask);
    CAPTURE(f, triangulable, p.markers_used);
    if (triangulable < 3) {
      CHECK_FALSE(p.tracked());
      lost += !p.tracked();
    } else if (p.tracked()) {
      CHECK((p.tip_camera - t.tip_camera).norm() < 0.5);
    }
  }
  CHECK(lost > 0);
}

