// The rendered ArUco marker is what OpenCV's detector finds: id 7 at the true corners, and
// IPPE_SQUARE on those corners gives back the true pose.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/synth.hpp>

namespace {

cv::Mat cv_K(const otrack::CameraModel& c) {
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) K.at<double>(r, k) = c.K()(r, k);
  return K;
}
cv::Mat cv_D(const otrack::CameraModel& c) {
  cv::Mat d(1, 14, CV_64F);
  for (int i = 0; i < 14; ++i) d.at<double>(i) = c.distortion()[static_cast<std::size_t>(i)];
  return d;
}

cv::Ptr<cv::aruco::DetectorParameters> subpixel_parameters() {
  auto p = cv::aruco::DetectorParameters::create();
  p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  // The default stops once a step is under 0.1 px, which would hide the renderer's precision.
  p->cornerRefinementMinAccuracy = 0.005;
  p->cornerRefinementMaxIterations = 100;
  return p;
}

// formats.md: the corners in detection order, marker frame.
std::vector<cv::Point3d> marker_corners(double s) {
  return {{-s / 2, s / 2, 0}, {s / 2, s / 2, 0}, {s / 2, -s / 2, 0}, {-s / 2, -s / 2, 0}};
}

}  // namespace

TEST_CASE("aruco: detectMarkers finds id 7 at the projected corners, IPPE_SQUARE recovers the pose") {
  const otrack::SceneConfig cfg = otrack::scene_preset("aruco");
  const otrack::ArucoMarker& marker = cfg.tools[0].aruco[0];
  otrack::SyntheticSource source(cfg);
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto params = subpixel_parameters();
  const cv::Mat K = cv_K(source.camera()), D = cv_D(source.camera());
  const auto object = marker_corners(marker.size);
  double worst_corner = 0.0, sum_corner = 0.0, worst_t = 0.0, worst_r = 0.0, worst_tip = 0.0;
  int corners = 0, poses = 0;
  for (std::uint64_t f = 0; f < cfg.frame_count; f += 10) {
    const cv::Mat img = source.render(f).image.mat();
    const otrack::ToolTruth& truth = source.truth().tools[0];
    REQUIRE(truth.visible_mask == 1u);
    std::vector<std::vector<cv::Point2f>> found;
    std::vector<int> ids;
    cv::aruco::detectMarkers(img, dict, found, ids, params);
    const auto it = std::find(ids.begin(), ids.end(), marker.id);
    CAPTURE(f, ids.size());
    REQUIRE(it != ids.end());
    CHECK(ids.size() == 1);  // no distractor decodes as a marker
    const auto& c = found[static_cast<std::size_t>(it - ids.begin())];
    std::vector<cv::Point2d> image;
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector3d p = truth.T_camera_tool * Eigen::Vector3d(object[k].x, object[k].y, object[k].z);
      const Eigen::Vector2d expected = source.camera().project(p);
      const double err = std::hypot(c[k].x - expected.x(), c[k].y - expected.y());
      CAPTURE(k, err);
      // cornerSubPix pulls a convex (L-shaped) corner ~0.1-0.2 px toward the inside of the
      // square; the edges themselves are exact (next test), so this is the detector's bias.
      CHECK(err < 0.4);
      worst_corner = std::max(worst_corner, err);
      sum_corner += err;
      ++corners;
      image.emplace_back(c[k].x, c[k].y);
    }
    cv::Mat rvec, tvec, R;
    REQUIRE(cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE));
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d Re;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) Re(r, k) = R.at<double>(r, k);
    const Eigen::Vector3d te(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    const double t_err = (te - truth.T_camera_tool.translation()).norm();
    const double r_err =
        Eigen::AngleAxisd(Re.transpose() * truth.T_camera_tool.linear()).angle() * 180.0 / std::numbers::pi;
    const double tip_err = (Re * cfg.tools[0].tip + te - truth.tip_camera).norm();
    CAPTURE(t_err, r_err, tip_err);
    CHECK(t_err < 1.0);
    CHECK(r_err < 0.75);  // the corner bias above, seen through IPPE (0.5 deg measured)
    worst_t = std::max(worst_t, t_err);
    worst_r = std::max(worst_r, r_err);
    worst_tip = std::max(worst_tip, tip_err);
    ++poses;
  }
  CHECK(sum_corner / corners < 0.25);
  std::printf(
      "[synth aruco] %d corners: error mean %.3f max %.3f px; %d IPPE_SQUARE poses: max %.3f mm, %.3f deg, "
      "tip %.3f "
      "mm\n",
      corners, sum_corner / corners, worst_corner, poses, worst_t, worst_r, worst_tip);
}

// Each pixel holds the area coverage, so summing the black share of the pixels along a
// row (or column) that crosses an edge gives where the edge crosses that row, exactly for
// a straight edge (area is conserved). Lines fitted to those points (in undistorted
// coordinates, where edges are straight) meet at the rendered corners.
TEST_CASE("aruco: the rendered square's edges and corners are where the truth puts them") {
  otrack::SceneConfig cfg = otrack::scene_preset("aruco");
  cfg.noise_sigma = 0.0;
  const double h = 0.5 * cfg.tools[0].aruco[0].size;
  otrack::SyntheticSource source(cfg);
  const otrack::CameraModel& cam = source.camera();
  double worst_edge = 0.0, sum_edge = 0.0, worst_corner = 0.0, worst_t = 0.0, worst_r = 0.0;
  int edge_points = 0;
  const cv::Mat K = cv_K(cam), D = cv_D(cam);
  for (std::uint64_t f = 0; f < cfg.frame_count; f += 20) {
    cv::Mat grey;
    cv::cvtColor(source.render(f).image.mat(), grey, cv::COLOR_BGR2GRAY);
    const auto at = [&](int x, int y) { return static_cast<double>(grey.at<std::uint8_t>(y, x)); };
    const Eigen::Isometry3d& T = source.truth().tools[0].T_camera_tool;
    // Edge k runs from corner k to corner k+1 (detection order).
    const std::array<Eigen::Vector3d, 4> corner{Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0),
                                                Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)};
    const Eigen::Vector2d centre = cam.project(T.translation());
    std::array<Eigen::Vector3d, 4> lines;  // homogeneous lines, normalised coordinates
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d a = cam.project(T * corner[k]), b = cam.project(T * corner[(k + 1) % 4]);
      const Eigen::Vector2d ua = cam.undistort(a), ub = cam.undistort(b);
      const Eigen::Vector3d truth_line =
          Eigen::Vector3d(ua.x(), ua.y(), 1).cross(Eigen::Vector3d(ub.x(), ub.y(), 1));
      const bool steep = std::abs(b.y() - a.y()) > std::abs(b.x() - a.x());  // scan rows across it
      std::vector<cv::Point2d> pts;
      const double from = steep ? std::min(a.y(), b.y()) : std::min(a.x(), b.x());
      const double to = steep ? std::max(a.y(), b.y()) : std::max(a.x(), b.x());
      for (int line = static_cast<int>(std::ceil(from + 0.15 * (to - from)));
           line <= static_cast<int>(std::floor(to - 0.15 * (to - from))); ++line) {
        // Where the true edge crosses this row/column (for the window only).
        const double t = (line - (steep ? a.y() : a.x())) / (steep ? b.y() - a.y() : b.x() - a.x());
        const Eigen::Vector2d q = a + t * (b - a);
        const int c0 = static_cast<int>(std::lround(steep ? q.x() : q.y())) - 6, c1 = c0 + 12;
        const auto px = [&](int c) { return steep ? at(c, line) : at(line, c); };
        // Black on the side of the marker centre.
        const bool black_low = (steep ? centre.x() : centre.y()) < (steep ? q.x() : q.y());
        const double black = black_low ? 0.5 * (px(c0) + px(c0 + 1)) : 0.5 * (px(c1) + px(c1 - 1));
        const double white = black_low ? 0.5 * (px(c1) + px(c1 - 1)) : 0.5 * (px(c0) + px(c0 + 1));
        double share = 0.0;  // pixels' worth of black in the window
        for (int c = c0; c <= c1; ++c) share += std::clamp((white - px(c)) / (white - black), 0.0, 1.0);
        const double edge = black_low ? c0 - 0.5 + share : c1 + 0.5 - share;
        const Eigen::Vector2d p = steep ? Eigen::Vector2d(edge, line) : Eigen::Vector2d(line, edge);
        const Eigen::Vector2d u = cam.undistort(p);
        const double off = std::abs(truth_line.dot(Eigen::Vector3d(u.x(), u.y(), 1))) /
                           truth_line.head<2>().norm() * cam.fx();
        worst_edge = std::max(worst_edge, off);
        sum_edge += off;
        ++edge_points;
        pts.emplace_back(u.x(), u.y());
      }
      REQUIRE(pts.size() > 50);
      cv::Vec4d l;
      cv::fitLine(pts, l, cv::DIST_L2, 0, 1e-9, 1e-9);
      lines[k] = Eigen::Vector3d(l[2], l[3], 1.0).cross(Eigen::Vector3d(l[2] + l[0], l[3] + l[1], 1.0));
    }
    std::vector<cv::Point2d> image;
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector3d x = lines[(k + 3) % 4].cross(lines[k]);  // edges k-1 and k meet at corner k
      const Eigen::Vector2d found = cam.to_pixel(cam.distort(Eigen::Vector2d(x.x() / x.z(), x.y() / x.z())));
      const double err = (found - cam.project(T * corner[k])).norm();
      CAPTURE(f, k, err);
      CHECK(err < 0.05);
      worst_corner = std::max(worst_corner, err);
      image.emplace_back(found.x(), found.y());
    }
    // The same pose problem as above, from corners free of the detector's bias.
    cv::Mat rvec, tvec, R;
    REQUIRE(cv::solvePnP(marker_corners(2.0 * h), image, K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE));
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d Re;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) Re(r, k) = R.at<double>(r, k);
    const double t_err =
        (Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)) - T.translation())
            .norm();
    const double r_err = Eigen::AngleAxisd(Re.transpose() * T.linear()).angle() * 180.0 / std::numbers::pi;
    CAPTURE(f, t_err, r_err);
    CHECK(t_err < 0.2);
    CHECK(r_err < 0.1);
    worst_t = std::max(worst_t, t_err);
    worst_r = std::max(worst_r, r_err);
  }
  // Single rows carry the 16-sample coverage quantisation (up to ~0.1 px); the fitted lines average it out.
  CHECK(sum_edge / edge_points < 0.05);
  std::printf(
      "[synth aruco] rendered edges: %d points, mean %.4f max %.4f px off; fitted corners max %.4f px off; "
      "IPPE_SQUARE on them: max %.3f mm, %.3f deg\n",
      edge_points, sum_edge / edge_points, worst_edge, worst_corner, worst_t, worst_r);
}

TEST_CASE("aruco: the black-square distractors are there and decode as no marker") {
  const otrack::SceneConfig cfg = otrack::scene_preset("aruco");
  otrack::SyntheticSource source(cfg);
  const cv::Mat& bg = source.background();
  cv::Mat grey, dark;
  cv::cvtColor(bg, grey, cv::COLOR_BGR2GRAY);
  cv::threshold(grey, dark, 40, 255, cv::THRESH_BINARY_INV);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(dark, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  int squares = 0;
  for (const auto& c : contours)
    if (cv::contourArea(c) > 500.0) ++squares;
  CHECK(squares >= 3);
  std::vector<std::vector<cv::Point2f>> found;
  std::vector<int> ids;
  cv::aruco::detectMarkers(bg, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), found, ids,
                           subpixel_parameters());
  CHECK(ids.empty());
}

TEST_CASE("aruco: the truth of a marker turned away from the camera is not visible") {
  otrack::SceneConfig cfg = otrack::scene_preset("aruco");
  // Mount the marker facing backwards on the tool: the trajectory turns the tool's +Z
  // toward the camera, so the printed face now points away.
  cfg.tools[0].aruco[0].T_tool_marker =
      Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()));
  const otrack::FrameTruth t = cfg.truth(10);
  CHECK(t.tools[0].visible_mask == 0u);
  CHECK(t.tools[0].partly_visible_mask == 0u);
  CHECK_FALSE(t.tools[0].fully_visible);
  otrack::SyntheticSource source(cfg);
  std::vector<std::vector<cv::Point2f>> found;
  std::vector<int> ids;
  cv::aruco::detectMarkers(source.render(10).image.mat(),
                           cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), found, ids);
  CHECK(std::find(ids.begin(), ids.end(), 7) == ids.end());
}
