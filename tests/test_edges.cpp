// The edge tracker for tools without markers (edges/): which edges show, where the moving
// edges find a step, the pose from them, its honest status, and whole sequences of the
// rendered instrument with motion, blur and occluders.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/edges.hpp>
#include <otrack/synth/instrument_source.hpp>
#include <otrack/synth/mesh_raster.hpp>

namespace {

// A 40 mm cube centred on the tool origin: corner i, and its faces (outward, the x pair,
// the y pair, the z pair).
Eigen::Vector3d cube_corner(int i) {
  return {(i & 1) ? 20.0 : -20.0, (i & 2) ? 20.0 : -20.0, (i & 4) ? 20.0 : -20.0};
}
constexpr int kCubeFaces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

// The cube as a mesh (12 triangles, outward normals).
otrack::EdgeModel cube() {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i) v.push_back(cube_corner(i));
  std::vector<std::array<int, 3>> t;
  for (const auto& f : kCubeFaces) {
    t.push_back({f[0], f[1], f[2]});
    t.push_back({f[0], f[2], f[3]});
  }
  return otrack::edge_model_from_mesh(v, t);
}

const otrack::CameraModel kCamera(1280, 720, 900.0, 900.0, 639.5, 359.5);

Eigen::Isometry3d facing_at(double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // tool +z toward the camera
  T.translation() = Eigen::Vector3d(0.0, 0.0, z);
  return T;
}

}  // namespace

TEST_CASE("a cube seen face-on shows its front square only: the back edges are hidden", "[edges]") {
  const otrack::EdgeModel m = cube();
  REQUIRE(m.edges.size() == 18);
  REQUIRE(std::count_if(m.edges.begin(), m.edges.end(), [](const auto& e) { return e.sharp; }) == 12);
  std::vector<otrack::ControlPoint> points;
  otrack::VisibleEdgeScratch scratch;
  otrack::sample_visible_edges(m, kCamera, facing_at(400.0), {}, points, scratch);
  REQUIRE(!points.empty());
  for (const otrack::ControlPoint& cp : points) CHECK(cp.p_tool.z() == Approx(20.0));  // the face toward the camera
  // Turned 30 deg about y, three faces show and the far edges still hide.
  Eigen::Isometry3d T = facing_at(400.0);
  T.linear() = T.linear() * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();
  otrack::sample_visible_edges(m, kCamera, T, {}, points, scratch);
  // The side face that turned toward the camera: x = +20 or x = -20.
  const double side = (T.linear() * Eigen::Vector3d::UnitX()).dot(T * Eigen::Vector3d(20.0, 0.0, 0.0)) < 0.0 ? 20.0 : -20.0;
  REQUIRE(!points.empty());
  for (const otrack::ControlPoint& cp : points) {
    // On the front face or the side face toward the camera; of the back face only the edge
    // it shares with that side (the outline), none of its others.
    const bool front = cp.p_tool.z() == Approx(20.0), on_side = cp.p_tool.x() == Approx(side);
    CHECK((front || on_side));
  }
}

TEST_CASE("a box behind another is hidden by it: hidden-line removal against the other faces", "[edges]") {
  // A 40 mm cube at the tool origin and a 20 mm cube 80 mm behind it (tool -z, away from
  // the camera), wholly inside the first one's outline as the camera sees them.
  std::vector<Eigen::Vector3d> v;
  std::vector<std::array<int, 3>> t;
  const int q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& [half, z] : {std::pair{20.0, 0.0}, std::pair{10.0, -80.0}}) {
    const int base = static_cast<int>(v.size());
    for (int i = 0; i < 8; ++i) v.emplace_back((i & 1) ? half : -half, (i & 2) ? half : -half, z + ((i & 4) ? half : -half));
    for (const auto& f : q) {
      t.push_back({base + f[0], base + f[1], base + f[2]});
      t.push_back({base + f[0], base + f[2], base + f[3]});
    }
  }
  const otrack::EdgeModel m = otrack::edge_model_from_mesh(v, t);
  std::vector<otrack::ControlPoint> points;
  otrack::VisibleEdgeScratch scratch;
  Eigen::Isometry3d T = facing_at(400.0);
  // Turned a little (0.05 rad: the small box moves 4 mm sideways, still inside the outline).
  T.linear() = T.linear() * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  otrack::sample_visible_edges(m, kCamera, T, {}, points, scratch);
  REQUIRE(!points.empty());
  for (const otrack::ControlPoint& cp : points) CHECK(cp.p_tool.z() > -60.0);  // none on the box behind
  // Alone, the small box's front edges show.
  otrack::EdgeModel alone = otrack::edge_model_from_mesh(std::vector<Eigen::Vector3d>(v.begin() + 8, v.end()), [&] {
    std::vector<std::array<int, 3>> u(t.begin() + 12, t.end());
    for (auto& tri : u)
      for (int& i : tri) i -= 8;
    return u;
  }());
  otrack::sample_visible_edges(alone, kCamera, T, {}, points, scratch);
  CHECK(!points.empty());
}

TEST_CASE("a box and a turn give back the pose whose image fills the box", "[edges][detector]") {
  const otrack::EdgeModel m = cube();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(2.6, Eigen::Vector3d::UnitX())).toRotationMatrix();
  T.translation() = Eigen::Vector3d(60.0, -35.0, 420.0);
  // The box of the model's image, as a detector that fits it exactly would report it.
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (const Eigen::Vector3d& v : m.vertices) {
    const Eigen::Vector2d px = kCamera.project(T * v);
    u0 = std::min(u0, px.x()), v0 = std::min(v0, px.y()), u1 = std::max(u1, px.x()), v1 = std::max(v1, px.y());
  }
  const otrack::Box box{u0, v0, u1 - u0, v1 - v0};
  for (const double start_depth : {150.0, 420.0, 1500.0}) {  // wherever the search begins
    const auto placed = otrack::pose_in_box(m, kCamera, T.linear(), box, start_depth);
    REQUIRE(placed);
    CHECK((placed->translation() - T.translation()).norm() < 0.05);
  }
  // Nearer by a tenth along the same ray: the centre's pixel stays.
  const Eigen::Isometry3d nearer = otrack::scale_depth(m, T, 0.9);
  CHECK((kCamera.project(nearer.translation()) - kCamera.project(T.translation())).norm() < 1e-6);
  CHECK(nearer.translation().z() == Approx(0.9 * 420.0));
  // No placement from an empty box or a depth that is none.
  CHECK_FALSE(otrack::pose_in_box(m, kCamera, T.linear(), otrack::Box{10, 10, 0, 20}, 400.0));
  CHECK_FALSE(otrack::pose_in_box(m, kCamera, T.linear(), box, 0.0));
}

TEST_CASE("moving edges place a straight step to a tenth of a pixel, with the expected polarity", "[edges]") {
  // A dark-to-bright vertical step at x = 300.3 (area-sampled), seen through control points
  // predicted at x = 297 whose normal points +x.
  cv::Mat gray(200, 600, CV_8UC1);
  for (int x = 0; x < gray.cols; ++x) {
    const double cover = std::clamp(x + 0.5 - 300.3, 0.0, 1.0);
    gray.col(x).setTo(cv::Scalar(60.0 + 120.0 * cover));
  }
  std::vector<otrack::ControlPoint> points(5);
  for (int i = 0; i < 5; ++i) {
    points[static_cast<std::size_t>(i)].pixel = {297.0, 60.0 + 20.0 * i};
    points[static_cast<std::size_t>(i)].normal = {1.0, 0.0};
  }
  otrack::EdgePolarity polarity(1);
  std::vector<otrack::EdgeMatch> matches;
  otrack::search_moving_edges(gray, {0.0, 0.0}, points, polarity, {}, matches);
  for (const otrack::EdgeMatch& m : matches) {
    REQUIRE(m.found);
    CHECK(m.offset == Approx(3.3).margin(0.1));
    CHECK(m.gradient > 0.0);
  }
  // Told that this edge goes bright-to-dark, the search finds no such step.
  polarity[0].fill(-1);
  otrack::search_moving_edges(gray, {0.0, 0.0}, points, polarity, {}, matches);
  for (const otrack::EdgeMatch& m : matches) CHECK_FALSE(m.found);
}

TEST_CASE("the edge pose recovers the true pose from exact edges, through outliers", "[edges]") {
  const otrack::InstrumentShape shape;
  const otrack::Tool tool = otrack::instrument_tool(shape);
  const otrack::InstrumentScene scene;
  const Eigen::Isometry3d T = scene.trajectory().T_ref_tool(0.5);
  Eigen::Isometry3d start = T;
  start.translation() += Eigen::Vector3d(1.5, -1.0, 2.0);
  start.linear() = otrack::so3_exp(Eigen::Vector3d(0.01, -0.008, 0.01)) * start.linear();
  std::vector<otrack::ControlPoint> points;
  otrack::VisibleEdgeScratch scratch;
  otrack::VisibleEdgeOptions dense;
  dense.step_px = 5.0;  // the bound below is for this many points (the error goes as 1/sqrt of them)
  otrack::sample_visible_edges(tool.model, kCamera, start, dense, points, scratch);
  REQUIRE(points.size() > 100);
  // Where each control point's normal meets the true edge, plus 0.2 px noise; every fifth
  // point a wrong edge 4 to 8 px away.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::uniform_real_distribution<double> wrong(4.0, 8.0);
  std::vector<otrack::EdgeMatch> matches(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    double r0 = 0.0, r1 = 0.0;
    REQUIRE(otrack::detail::edge_residual(kCamera, T, points[i], points[i].pixel, r0));
    REQUIRE(otrack::detail::edge_residual(kCamera, T, points[i], points[i].pixel + points[i].normal, r1));
    matches[i].found = true;
    matches[i].offset = -r0 / (r1 - r0) + noise(rng) + (i % 5 == 0 ? wrong(rng) : 0.0);
    matches[i].gradient = 1.0;
  }
  std::vector<std::uint8_t> inlier;
  const otrack::EdgeFit fit = otrack::fit_edge_pose(kCamera, start, points, matches, tool.tip, {}, inlier);
  REQUIRE(fit.ok());
  CHECK((fit.T_camera_tool * tool.tip - T * tool.tip).norm() < 0.3);
  CHECK(otrack::rotation_angle(fit.T_camera_tool.linear(), T.linear()) < 0.002);
  CHECK(fit.inliers < static_cast<int>(static_cast<double>(points.size()) * 0.85));  // the wrong fifth was not counted as agreeing
  CHECK(fit.tip_sigma_mm > 0.0);
  CHECK(fit.tip_sigma_mm < 1.0);
}

TEST_CASE("the edge tracker gives no pose the image does not support", "[edges][reliability]") {
  const otrack::InstrumentScene scene;
  const otrack::Tool tool = scene.tool();
  SECTION("a start pose with no edge in view is refused at once") {
    otrack::EdgeTracker tracker(tool, kCamera);
    CHECK_THROWS_WITH(tracker.initialize(facing_at(-300.0)), Catch::Contains("no edge of tool 'grasper' is in view"));
    otrack::Tool bare = tool;
    bare.model = {};
    CHECK_THROWS_WITH(otrack::EdgeTracker(bare, kCamera), Catch::Contains("has no edge model"));
  }
  SECTION("an empty grey frame, a bad frame, or no initial pose: lost") {
    otrack::EdgeTracker tracker(tool, kCamera);
    cv::Mat grey(720, 1280, CV_8UC3, cv::Scalar::all(90));
    otrack::Frame<otrack::Bgr8> frame{otrack::ImageView<otrack::Bgr8>::from(grey), {}};
    CHECK(tracker.process(frame).lost_reason == otrack::LostReason::no_markers);  // never initialised
    tracker.initialize(scene.trajectory().T_ref_tool(0.0));
    for (int i = 0; i < 3; ++i) {
      frame.stamp.timestamp = i / 30.0;
      const otrack::ToolPose p = tracker.process(frame);
      CHECK_FALSE(p.tracked());
      CHECK(p.lost_reason == otrack::LostReason::too_few_markers);  // not `uncertain`: no start succeeded
    }
    CHECK(tracker.stats().tracked == 0);
    // A frame of another size than the camera's is refused, not measured with the wrong K.
    cv::Mat small(360, 640, CV_8UC3, cv::Scalar::all(90));
    otrack::Frame<otrack::Bgr8> other{otrack::ImageView<otrack::Bgr8>::from(small), {}};
    CHECK(tracker.process(other).lost_reason == otrack::LostReason::bad_frame);
    frame.stamp.bad_frame = true;
    CHECK(tracker.process(frame).lost_reason == otrack::LostReason::bad_frame);
  }
  SECTION("a start pose far off (60 mm) finds nothing that agrees") {
    otrack::InstrumentSource source(scene);
    otrack::EdgeTracker tracker(tool, source.camera());
    Eigen::Isometry3d far = source.truth(0).tools[0].T_camera_tool;
    far.translation() += Eigen::Vector3d(60.0, 40.0, 0.0);
    tracker.initialize(far);
    for (int i = 0; i < 3; ++i) CHECK_FALSE(tracker.process(*source.next()).tracked());
  }
}

namespace {

struct SequenceScore {
  int frames = 0, tracked = 0, false_poses = 0;
  std::vector<double> tip_errors;
  std::vector<bool> tracked_at;
  [[nodiscard]] double median() const {
    if (tip_errors.empty()) return std::numeric_limits<double>::infinity();
    std::vector<double> e = tip_errors;
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
    return e[e.size() / 2];
  }
};

// Tracks a scene from its first frame's true pose: the share tracked, the tip errors, and
// the poses more than 5 mm off (false poses).
SequenceScore track_scene(const otrack::InstrumentScene& scene, bool klt) {
  otrack::InstrumentSource source(scene);
  otrack::EdgeMethodOptions options;
  options.tracker.klt = klt;
  const Eigen::Isometry3d start = source.truth(0).tools[0].T_camera_tool;
  auto tracker = otrack::edge_tracker(std::move(source), scene.camera, scene.tool(), start, options);
  SequenceScore score;
  otrack::InstrumentSource truth(scene);
  tracker.run([&](const otrack::ToolPose& p) {
    ++score.frames;
    const otrack::ToolTruth t = truth.truth(p.stamp.sequence).tools[0];
    score.tracked_at.push_back(p.tracked());
    if (!p.tracked()) return;
    ++score.tracked;
    const double e = (p.tip_camera - t.tip_camera).norm();
    score.tip_errors.push_back(e);
    if (e > 5.0) ++score.false_poses;
  });
  return score;
}

}  // namespace

TEST_CASE("the instrument is tracked through brisk motion and blur from one initialisation", "[edges][sequence]") {
  otrack::InstrumentScene scene = otrack::instrument_preset("instrument");
  scene.frame_count = 45;
  const SequenceScore s = track_scene(scene, true);
  INFO("tracked " << s.tracked << " of " << s.frames << ", tip median " << s.median() << " mm");
  CHECK(s.tracked >= 0.95 * s.frames);
  CHECK(s.median() <= 0.5);
  CHECK(s.false_poses == 0);
}

// Hidden for a sixth of a second (5 frames), it is found again from its last pose moved on
// (hidden for 8 frames at this speed, in one trial, it was not: docs/edges.md).
TEST_CASE("hidden whole, the instrument is lost, then found again", "[edges][sequence][reliability]") {
  otrack::InstrumentScene scene = otrack::instrument_preset("instrument");
  scene.frame_count = 45;
  scene.occluders.push_back({{25, 30}, {-70.0, 0.0, 0.0}, 170.0, 50.0});
  const SequenceScore s = track_scene(scene, true);
  INFO("tracked " << s.tracked << " of " << s.frames);
  REQUIRE(s.tracked_at.size() == 45);
  for (int f = 25; f < 30; ++f) CHECK_FALSE(s.tracked_at[static_cast<std::size_t>(f)]);
  int back = 0;
  for (int f = 30; f < 45; ++f) back += s.tracked_at[static_cast<std::size_t>(f)] ? 1 : 0;
  CHECK(back >= 12);  // found again within a few frames of the occluder's leaving
  CHECK(s.false_poses == 0);
  CHECK(s.median() <= 0.5);
}

namespace {

// The wrong start of docs/results.md "Started by the learned detector" (prior x -10 deg,
// frame 8), as an offset from the true pose in the tool's frame: 51 mm along the tool's z
// (away from the camera, there) and turned 20 degrees. The instrument's edges fit it at
// 1.0 px (the true pose: 0.3 px), and a fit from it comes to rest there.
Eigen::Isometry3d wrong_start(const Eigen::Isometry3d& T_true) {
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  D.linear() = Eigen::Quaterniond(0.984208, -0.067791, 0.16292, -0.013985).normalized().toRotationMatrix();
  D.translation() = Eigen::Vector3d(-6.267, -7.274, -50.49);
  return T_true * D;
}

}  // namespace

TEST_CASE("a start from guesses that a better-fitting guess contradicts on the next frame is not given out",
          "[edges][detector][reliability]") {
  otrack::InstrumentScene scene = otrack::instrument_preset("instrument_occluded");
  scene.frame_count = 16;
  otrack::InstrumentSource source(scene);
  otrack::InstrumentSource truth(scene);
  const otrack::Tool tool = scene.tool();
  otrack::EdgeTracker tracker(tool, source.camera());
  for (int f = 0; f < 8; ++f) source.next();
  int given = 0;
  for (std::uint64_t f = 8; f < scene.frame_count; ++f) {
    const Eigen::Isometry3d T = truth.truth(f).tools[0].T_camera_tool;
    // The guesses, as a detector's would be: the wrong pose first, then one near the truth.
    Eigen::Isometry3d near = T;
    near.translation() += Eigen::Vector3d(3.0, -2.0, 6.0);
    const std::array<Eigen::Isometry3d, 2> guesses{wrong_start(T), near};
    if (!tracker.tracking() || tracker.confirming()) tracker.set_starts(guesses);
    const otrack::ToolPose p = tracker.process(*source.next());
    if (f == 8) {
      // The wrong guess passes every check of a start on its own: the case this is about.
      REQUIRE(tracker.tracking());
      CHECK((*tracker.last_known_pose() * tool.tip - T * tool.tip).norm() > 20.0);
    }
    if (!p.tracked()) continue;
    ++given;
    CHECK((p.tip_camera - truth.truth(f).tools[0].tip_camera).norm() < 2.0);
  }
  CHECK(tracker.stats().start_replaced == 1);
  CHECK(given >= 5);  // from frame 10 on: frame 9 holds the replacing start back
}

namespace {

// The cube() at T as a camera would see it (synth/mesh_raster.hpp, 3x3 rays a pixel): each
// axis' pair of faces a grey of its own, over a dark background.
cv::Mat draw_cube(const Eigen::Isometry3d& T) {
  const auto corner = [&](int i) { return T * cube_corner(i); };
  std::vector<otrack::RasterTriangle> triangles;
  for (int f = 0; f < 6; ++f) {
    const int* q = kCubeFaces[f];
    triangles.push_back({corner(q[0]), corner(q[1]), corner(q[2]), f / 2});
    triangles.push_back({corner(q[0]), corner(q[2]), corner(q[3]), f / 2});
  }
  const cv::Mat background(kCamera.height(), kCamera.width(), CV_32FC3, cv::Scalar::all(30.0));
  cv::Mat accum(background.size(), CV_32FC3, cv::Scalar::all(0.0)), image;
  otrack::RasterScratch scratch;
  otrack::raster_triangles(accum, background, kCamera, triangles, 3, 1.0f, scratch, [&](const otrack::RasterHit& h) {
    return Eigen::Vector3f::Constant(std::array{200.0f, 140.0f, 90.0f}[static_cast<std::size_t>(triangles[static_cast<std::size_t>(h.triangle)].id)]);
  });
  accum.convertTo(image, CV_8UC3);
  return image;
}

}  // namespace

// Seen along its diagonal, a cube looks the same turned by 120 degrees about it: two poses
// fit its image equally well, with the tip 42 mm apart. Nothing in the image tells them
// apart, so no pose is the honest answer.
TEST_CASE("a start from guesses that an equally good guess contradicts gives no pose", "[edges][detector][reliability]") {
  otrack::Tool tool;
  tool.name = "cube";
  tool.model = cube();
  tool.tip = Eigen::Vector3d(30.0, 0.0, 0.0);
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  A.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(1.0, 1.0, 1.0).normalized(), -Eigen::Vector3d::UnitZ())
                   .toRotationMatrix();
  A.translation() = Eigen::Vector3d(10.0, -5.0, 200.0);
  Eigen::Isometry3d B = A;
  B.linear() = A.linear() * Eigen::AngleAxisd(2.0 * M_PI / 3.0, Eigen::Vector3d(1.0, 1.0, 1.0).normalized()).toRotationMatrix();
  REQUIRE((A * tool.tip - B * tool.tip).norm() > 40.0);
  // The same corners in the camera (so the same edges; only which face is which grey differs).
  for (int i = 0; i < 8; ++i) {
    double nearest = 1e9;
    for (int j = 0; j < 8; ++j) nearest = std::min(nearest, (A * cube_corner(i) - B * cube_corner(j)).norm());
    REQUIRE(nearest < 1e-9);
  }
  cv::Mat image = draw_cube(A);
  const auto run = [&](std::span<const Eigen::Isometry3d> guesses, otrack::EdgeTracker& tracker) {
    int given = 0;
    for (int i = 0; i < 6; ++i) {
      if (!tracker.tracking() || tracker.confirming()) tracker.set_starts(guesses);
      otrack::Frame<otrack::Bgr8> frame{otrack::ImageView<otrack::Bgr8>::from(image), {}};
      frame.stamp.timestamp = i / 30.0;
      frame.stamp.sequence = static_cast<std::uint64_t>(i);
      const otrack::ToolPose p = tracker.process(frame);
      if (!p.tracked()) continue;
      ++given;
      CHECK((p.tip_camera - A * tool.tip).norm() < 1.0);
    }
    return given;
  };
  SECTION("one guess: the start is confirmed and tracked") {
    otrack::EdgeTracker tracker(tool, kCamera);
    const std::array<Eigen::Isometry3d, 1> guesses{A};
    CHECK(run(guesses, tracker) == 5);  // from frame 1 on
  }
  SECTION("two guesses that fit alike: refused on every frame that would confirm") {
    otrack::EdgeTracker tracker(tool, kCamera);
    const std::array<Eigen::Isometry3d, 2> guesses{A, B};
    CHECK(run(guesses, tracker) == 0);
    CHECK(tracker.stats().start_refused == 3);
    CHECK(tracker.stats().start_replaced == 0);
  }
}

namespace {

// A stand-in marker method: the true pose on the frames it "sees" the markers (every
// frame from `from` on), lost before.
struct TruthMarkers {
  otrack::InstrumentScene scene;
  std::uint64_t from = 0;
  otrack::ToolPose process(const otrack::Frame<otrack::Bgr8>& frame) const {
    if (frame.stamp.sequence < from) return otrack::ToolPose::lost(frame.stamp, otrack::LostReason::no_markers);
    const otrack::Trajectory trajectory = scene.trajectory();
    return otrack::ToolPose::tracked_pose(frame.stamp, trajectory.T_ref_tool(frame.stamp.timestamp), scene.tool().tip, 4);
  }
};

}  // namespace

TEST_CASE("a marker method's pose starts the edge tracker, and starts it again after a loss", "[edges][sequence]") {
  otrack::InstrumentScene scene = otrack::instrument_preset("instrument");
  scene.frame_count = 20;
  otrack::InstrumentSource source(scene);
  otrack::EdgesWithMarkers stage{TruthMarkers{scene, 5}, otrack::EdgeTracker{scene.tool(), scene.camera}};
  int tracked = 0;
  for (std::uint64_t f = 0; f < scene.frame_count; ++f) {
    const auto frame = source.next();
    const otrack::ToolPose p = stage.process(*frame);
    if (f < 5) CHECK_FALSE(p.tracked());  // no markers yet, no initial pose: nothing to start from
    if (!p.tracked()) continue;
    ++tracked;
    CHECK((p.tip_camera - source.truth().tools[0].tip_camera).norm() < 2.0);
  }
  CHECK(tracked >= 13);  // from frame 6 on (frame 5's start is held back)
  CHECK(stage.edges().stats().initialisations >= 1);
}
