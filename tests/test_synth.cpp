// The synthetic renderer must draw what its ground truth says: plain OpenCV, run on the
// rendered frames, recovers the truth within tight tolerances.
#include <catch2/catch.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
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

// The exact silhouette of a sphere in the image: its rim circle through the lens model, as
// a dense polygon; centroid and area by Green's theorem. Off the optical axis this centre
// is not the projected sphere centre (perspective makes the outline an ellipse, and the
// lens bends it), so it is what a blob centroid has to be compared with.
struct Silhouette {
  Eigen::Vector2d centroid;
  double area;
};
Silhouette sphere_silhouette(const otrack::CameraModel& cam, const Eigen::Vector3d& c, double R) {
  const double dist = c.norm();
  const Eigen::Vector3d axis = c / dist, e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  const Eigen::Vector3d lc = c * (1.0 - R * R / (dist * dist));
  const double rho = R * std::sqrt(dist * dist - R * R) / dist;
  constexpr int kN = 1440;
  std::vector<Eigen::Vector2d> poly;
  for (int i = 0; i < kN; ++i) {
    const double a = 2.0 * std::numbers::pi * i / kN;
    poly.push_back(cam.project(lc + rho * (std::cos(a) * e1 + std::sin(a) * e2)));
  }
  double A = 0.0, cx = 0.0, cy = 0.0;
  for (int i = 0; i < kN; ++i) {
    const Eigen::Vector2d& p = poly[static_cast<std::size_t>(i)];
    const Eigen::Vector2d& q = poly[static_cast<std::size_t>((i + 1) % kN)];
    const double cr = p.x() * q.y() - q.x() * p.y();
    A += cr;
    cx += (p.x() + q.x()) * cr;
    cy += (p.y() + q.y()) * cr;
  }
  A *= 0.5;
  return {Eigen::Vector2d(cx / (6.0 * A), cy / (6.0 * A)), std::abs(A)};
}

struct BlobStat {
  Eigen::Vector2d centroid;
  double area;
  double roundness;
};

// Threshold in HSV, outer contours, and the pixel moments of each filled contour.
std::vector<BlobStat> find_blobs(const cv::Mat& bgr, const otrack::HsvRange& r) {
  cv::Mat hsv, mask;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(r.low[0], r.low[1], r.low[2]), cv::Scalar(r.high[0], r.high[1], r.high[2]),
              mask);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<BlobStat> out;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    const cv::Rect box = cv::boundingRect(contours[i]);
    cv::Mat fill = cv::Mat::zeros(box.size(), CV_8U);
    cv::drawContours(fill, contours, static_cast<int>(i), cv::Scalar(255), cv::FILLED, cv::LINE_8,
                     cv::noArray(), INT_MAX, -box.tl());
    fill &= mask(box);
    const cv::Moments m = cv::moments(fill, true);
    if (m.m00 < 1.0) continue;
    const double perimeter = cv::arcLength(contours[i], true);
    out.push_back({Eigen::Vector2d(m.m10 / m.m00 + box.x, m.m01 / m.m00 + box.y), m.m00,
                   perimeter > 0 ? 4.0 * std::numbers::pi * m.m00 / (perimeter * perimeter) : 0.0});
  }
  return out;
}

const BlobStat* nearest(const std::vector<BlobStat>& blobs, const Eigen::Vector2d& p) {
  const BlobStat* best = nullptr;
  for (const auto& b : blobs)
    if (!best || (b.centroid - p).norm() < (best->centroid - p).norm()) best = &b;
  return best;
}

double rotation_error_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / std::numbers::pi;
}

Eigen::Vector3d sphere_centre(const otrack::ToolTruth& t, const otrack::Tool& tool, std::size_t i) {
  return t.T_camera_tool * tool.spheres.points[i];
}

}  // namespace

TEST_CASE("spheres: blob centroids and areas match the exact silhouettes, PnP recovers the pose") {
  const otrack::SceneConfig cfg = otrack::scene_preset("spheres");
  const otrack::Tool& tool = cfg.tools[0];
  otrack::SyntheticSource source(cfg);
  double worst_centroid = 0.0, worst_area = 0.0, worst_bias = 0.0, sum_centroid = 0.0;
  double worst_t = 0.0, worst_r = 0.0;
  int spheres_checked = 0, poses_checked = 0;
  for (std::uint64_t f = 0; f < cfg.frame_count; f += 12) {
    const otrack::BgrFrame frame = source.render(f);
    const otrack::ToolTruth& truth = source.truth().tools[0];
    REQUIRE(truth.fully_visible);
    const auto blobs = find_blobs(frame.image.mat(), tool.spheres.color);
    std::vector<cv::Point2d> image_points;
    std::vector<cv::Point3d> object_points;
    for (std::size_t i = 0; i < tool.spheres.points.size(); ++i) {
      const Eigen::Vector3d c = sphere_centre(truth, tool, i);
      const Silhouette sil = sphere_silhouette(source.camera(), c, tool.spheres.radius);
      const BlobStat* b = nearest(blobs, sil.centroid);
      REQUIRE(b != nullptr);
      const double err = (b->centroid - sil.centroid).norm();
      const double area_err = std::abs(b->area - sil.area) / sil.area;
      CAPTURE(f, i, err, area_err, b->area, sil.area);
      CHECK(err < 0.15);
      CHECK(area_err < 0.03);
      worst_centroid = std::max(worst_centroid, err);
      sum_centroid += err;
      worst_area = std::max(worst_area, area_err);
      worst_bias = std::max(worst_bias, (sil.centroid - source.camera().project(c)).norm());
      ++spheres_checked;
      image_points.emplace_back(b->centroid.x(), b->centroid.y());
      const Eigen::Vector3d& p = tool.spheres.points[i];
      object_points.emplace_back(p.x(), p.y(), p.z());
    }
    // PnP on the blob centroids, as a tracker would see them (perspective bias included).
    cv::Mat rvec, tvec;
    REQUIRE(cv::solvePnP(object_points, image_points, cv_K(source.camera()), cv_D(source.camera()), rvec,
                         tvec, false, cv::SOLVEPNP_SQPNP));
    cv::solvePnPRefineLM(object_points, image_points, cv_K(source.camera()), cv_D(source.camera()), rvec,
                         tvec);
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d Re;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) Re(r, k) = R.at<double>(r, k);
    const Eigen::Vector3d te(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    const double t_err = (te - truth.T_camera_tool.translation()).norm();
    const double r_err = rotation_error_deg(Re, truth.T_camera_tool.linear());
    CAPTURE(f, t_err, r_err);
    CHECK(t_err < 1.0);
    CHECK(r_err < 0.5);
    worst_t = std::max(worst_t, t_err);
    worst_r = std::max(worst_r, r_err);
    ++poses_checked;
  }
  std::printf(
      "[synth spheres] %d spheres: centroid error mean %.3f max %.3f px (silhouette centre vs projected "
      "centre up to "
      "%.3f px), area error max %.2f%%; %d PnP poses: max %.3f mm, %.3f deg\n",
      spheres_checked, sum_centroid / spheres_checked, worst_centroid, worst_bias, 100.0 * worst_area,
      poses_checked, worst_t, worst_r);
}

TEST_CASE("spheres: every shaded sphere pixel is inside the tool's HSV range") {
  otrack::SceneConfig cfg = otrack::scene_preset("spheres");
  cfg.noise_sigma = 0.0;
  // The default ring light, and a light from the side that leaves part of each sphere unlit.
  const Eigen::Vector3d side_light = GENERATE(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.0, -0.3, -0.5));
  cfg.lighting.to_light = side_light;
  const otrack::Tool& tool = cfg.tools[0];
  otrack::SyntheticSource source(cfg);
  for (std::uint64_t f : {5u, 50u, 95u}) {
    const cv::Mat img = source.render(f).image.mat();
    cv::Mat hsv;
    cv::cvtColor(img, hsv, cv::COLOR_BGR2HSV);
    for (std::size_t i = 0; i < tool.spheres.points.size(); ++i) {
      const Eigen::Vector3d c = sphere_centre(source.truth().tools[0], tool, i);
      const Silhouette sil = sphere_silhouette(source.camera(), c, tool.spheres.radius);
      const double r_inner = std::sqrt(sil.area / std::numbers::pi) - 1.5;  // off the anti-aliased rim
      int inside = 0, in_range = 0;
      for (int y = static_cast<int>(sil.centroid.y() - r_inner);
           y <= static_cast<int>(sil.centroid.y() + r_inner); ++y)
        for (int x = static_cast<int>(sil.centroid.x() - r_inner);
             x <= static_cast<int>(sil.centroid.x() + r_inner); ++x) {
          if ((Eigen::Vector2d(x, y) - sil.centroid).norm() > r_inner - 1.0) continue;
          ++inside;
          const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
          const auto& lo = tool.spheres.color.low;
          const auto& hi = tool.spheres.color.high;
          if (p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] &&
              p[2] <= hi[2])
            ++in_range;
        }
      CAPTURE(f, i, inside, in_range);
      CHECK(inside > 100);
      CHECK(in_range == inside);
    }
  }
}

TEST_CASE("spheres: the colour distractors are there and none of them is sphere-like") {
  const otrack::SceneConfig cfg = otrack::scene_preset("spheres");
  otrack::SyntheticSource source(cfg);
  const auto blobs = find_blobs(source.background(), cfg.tools[0].spheres.color);
  CHECK(blobs.size() >= 3);
  for (const auto& b : blobs) {
    CAPTURE(b.area, b.roundness);
    CHECK(b.roundness < 0.85);  // bars and squares; a rendered sphere scores ~0.9 and more
  }
}

TEST_CASE("a background image is used as given (resized to the camera)") {
  const std::string path =
      (std::filesystem::temp_directory_path() / "otrack_test_synth_background.png").string();
  cv::Mat img(360, 640, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<std::uint8_t>(x / 3), 80, static_cast<std::uint8_t>(y / 2));
  REQUIRE(cv::imwrite(path, img));
  otrack::SceneConfig cfg = otrack::scene_preset("multi_camera");
  cfg.distractors = {};
  cfg.background.image_path = path;
  otrack::SyntheticSource source(cfg);
  cv::Mat expected;
  cv::resize(img, expected, cv::Size(1280, 720), 0.0, 0.0, cv::INTER_AREA);
  CHECK(cv::norm(source.background(), expected, cv::NORM_INF) == 0.0);
  std::filesystem::remove(path);
  cfg.background.image_path = path;  // gone now
  CHECK_THROWS_AS(otrack::SyntheticSource(cfg), std::invalid_argument);
}

TEST_CASE("occlusion: the truth's visible mask is what the detector sees") {
  const otrack::SceneConfig cfg = otrack::scene_preset("occluded");
  const otrack::Tool& tool = cfg.tools[0];
  otrack::SyntheticSource source(cfg);
  int hidden_checked = 0, visible_checked = 0;
  double worst = 0.0;
  struct Expect {
    std::uint64_t frame;
    std::uint32_t hidden;  // spheres the occluder is built to hide entirely
  };
  for (const Expect e : {Expect{10, 0u}, Expect{25, 0b0100u}, Expect{35, 0b0100u}, Expect{55, 0b0011u},
                         Expect{65, 0b0011u}, Expect{100, 0b1111u}, Expect{125, 0u}}) {
    const cv::Mat img = source.render(e.frame).image.mat();
    const otrack::ToolTruth& t = source.truth().tools[0];
    CAPTURE(e.frame, t.visible_mask, t.partly_visible_mask);
    CHECK((t.partly_visible_mask & e.hidden) == 0u);
    CHECK(t.visible_mask == (0b1111u & ~e.hidden));
    CHECK(t.fully_visible == (e.hidden == 0));
    cv::Mat hsv, mask;
    cv::cvtColor(img, hsv, cv::COLOR_BGR2HSV);
    const auto& lo = tool.spheres.color.low;
    const auto& hi = tool.spheres.color.high;
    cv::inRange(hsv, cv::Scalar(lo[0], lo[1], lo[2]), cv::Scalar(hi[0], hi[1], hi[2]), mask);
    const auto blobs = find_blobs(img, tool.spheres.color);
    for (std::size_t i = 0; i < 4; ++i) {
      const Eigen::Vector3d c = sphere_centre(t, tool, i);
      if (!((t.partly_visible_mask >> i) & 1u)) {
        // Hidden: not one marker-coloured pixel where the sphere would be.
        if (c.z() > 0 && source.camera().in_image(source.camera().project(c), -50.0)) {
          const Silhouette sil = sphere_silhouette(source.camera(), c, tool.spheres.radius);
          const double r = std::sqrt(sil.area / std::numbers::pi) + 2.0;
          cv::Mat disc = cv::Mat::zeros(mask.size(), CV_8U);
          cv::circle(disc, cv::Point(cvRound(sil.centroid.x()), cvRound(sil.centroid.y())), cvRound(r),
                     cv::Scalar(255), cv::FILLED);
          CHECK(cv::countNonZero(disc & mask) == 0);
        }
        ++hidden_checked;
      } else if ((t.visible_mask >> i) & 1u) {
        const Silhouette sil = sphere_silhouette(source.camera(), c, tool.spheres.radius);
        const BlobStat* b = nearest(blobs, sil.centroid);
        REQUIRE(b != nullptr);
        const double err = (b->centroid - sil.centroid).norm();
        CAPTURE(i, err);
        CHECK(err < 0.15);
        CHECK(std::abs(b->area - sil.area) / sil.area < 0.03);
        worst = std::max(worst, err);
        ++visible_checked;
      }
    }
  }
  std::printf("[synth occluded] %d hidden spheres with no marker pixel, %d visible spheres within %.3f px\n",
              hidden_checked, visible_checked, worst);
}

TEST_CASE("leaving the view: the frame is the bare background and the truth says so") {
  otrack::SceneConfig cfg = otrack::scene_preset("occluded");
  cfg.noise_sigma = 0.0;
  otrack::SyntheticSource source(cfg);
  for (std::uint64_t f = cfg.leave_view[0].begin; f < cfg.leave_view[0].end; f += 5) {
    const cv::Mat img = source.render(f).image.mat();
    CAPTURE(f);
    CHECK(source.truth().tools[0].visible_mask == 0u);
    CHECK(source.truth().tools[0].partly_visible_mask == 0u);
    CHECK(cv::norm(img, source.background(), cv::NORM_INF) == 0.0);
  }
}

TEST_CASE("the truth needs no rendering, and still segments hold the pose exactly") {
  const otrack::SceneConfig cfg = otrack::scene_preset("spheres");
  otrack::SyntheticSource source(cfg);
  for (std::uint64_t f : {0u, 33u, 77u}) {
    source.render(f);
    const otrack::FrameTruth a = cfg.truth(f);
    const otrack::FrameTruth& b = source.truth();
    CHECK(a.sequence == f);
    CHECK(a.timestamp == Approx(static_cast<double>(f) / cfg.fps));
    CHECK(a.tools[0].T_camera_tool.isApprox(b.tools[0].T_camera_tool, 1e-12));
    CHECK(a.tools[0].visible_mask == b.tools[0].visible_mask);
    CHECK(a.tools[0].tip_camera.isApprox(a.tools[0].T_camera_tool * cfg.tools[0].tip, 1e-12));
    CHECK(a.tools[0].marker_count == 4);
  }
  const auto& still = cfg.still[0];
  const Eigen::Isometry3d first = cfg.truth(still.begin).tools[0].T_camera_tool;
  for (std::uint64_t f = still.begin; f < still.end; ++f)
    CHECK((cfg.truth(f).tools[0].T_camera_tool.matrix() - first.matrix()).norm() < 1e-9);
  CHECK((cfg.truth(still.end).tools[0].T_camera_tool.matrix() - first.matrix()).norm() > 1e-3);
  CHECK((cfg.truth(still.begin - 1).tools[0].T_camera_tool.matrix() - first.matrix()).norm() > 1e-3);
}

TEST_CASE("the trajectory stays in the working range, within the angle limits, facing the camera") {
  const otrack::SceneConfig cfg = otrack::scene_preset("spheres");
  const otrack::Trajectory traj = cfg.trajectory(0);
  double z_min = 1e9, z_max = -1e9, tilt_max = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * 0.05;
    const Eigen::Isometry3d T = traj.T_ref_tool(t);
    const Eigen::Vector3d c = T * traj.centre_tool();
    z_min = std::min(z_min, c.z());
    z_max = std::max(z_max, c.z());
    // Tool +Z against camera -Z: the angle between them.
    tilt_max = std::max(tilt_max,
                        std::acos(std::clamp(-T.linear().col(2).z(), -1.0, 1.0)) * 180.0 / std::numbers::pi);
    // Smooth: no jumps between 1 ms steps.
    CHECK((traj.T_ref_tool(t + 1e-3).translation() - T.translation()).norm() < 0.5);
  }
  CHECK(z_min >= 250.0 - 1e-9);
  CHECK(z_max <= 450.0 + 1e-9);
  CHECK(z_max - z_min > 150.0);
  CHECK(tilt_max < 60.0);  // two axes of up to 35 deg each
  CHECK(tilt_max > 25.0);
}

TEST_CASE("determinism: the same scene and seed give the same frames, another seed other noise") {
  otrack::SceneConfig cfg = otrack::scene_preset("multi_camera");
  cfg.frame_count = 4;
  otrack::SyntheticSource a(cfg, 1), b(cfg, 1);
  cfg.seed += 1;
  otrack::SyntheticSource c(cfg, 1);
  for (int i = 0; i < 4; ++i) {
    const auto fa = a.next(), fb = b.next(), fc = c.next();
    REQUIRE(fa);
    REQUIRE(fb);
    REQUIRE(fc);
    const std::size_t bytes = static_cast<std::size_t>(fa->image.width()) * fa->image.height() * 3;
    CHECK(std::memcmp(fa->image.data(), fb->image.data(), bytes) == 0);
    CHECK(std::memcmp(fa->image.data(), fc->image.data(), bytes) != 0);
  }
  CHECK_FALSE(a.next());
}

TEST_CASE("frames view one buffer reused across frames, and carry their stamps") {
  otrack::SceneConfig cfg = otrack::scene_preset("multi_camera");
  cfg.frame_count = 5;
  otrack::SyntheticSource source(cfg, 2);
  const std::uint8_t* data = nullptr;
  std::uint64_t n = 0;
  while (auto frame = source.next()) {
    if (!data) data = frame->image.data();
    CHECK(frame->image.data() == data);
    CHECK(frame->image.width() == 1280);
    CHECK(frame->image.height() == 720);
    CHECK(frame->stamp.sequence == n);
    CHECK(frame->stamp.camera_id == 2);
    CHECK(frame->stamp.timestamp == Approx(static_cast<double>(n) / cfg.fps));
    CHECK(source.truth().sequence == n);
    CHECK(source.truth().camera_id == 2);
    ++n;
  }
  CHECK(n == 5);
}

TEST_CASE(
    "multi-camera: every camera sees T_camera_rig * T_rig_tool, and the blobs triangulate to the truth") {
  const otrack::SceneConfig cfg = otrack::scene_preset("multi_camera");
  REQUIRE(cfg.rig.size() == 4);
  const otrack::Tool& tool = cfg.tools[0];
  const otrack::Trajectory traj = cfg.trajectory(0);
  // Cameras ~30-40 deg apart.
  for (std::size_t a = 0; a < 4; ++a)
    for (std::size_t b = a + 1; b < 4; ++b) {
      const Eigen::Vector3d za = cfg.rig[a].T_camera_rig().linear().row(2).transpose();
      const Eigen::Vector3d zb = cfg.rig[b].T_camera_rig().linear().row(2).transpose();
      const double angle = std::acos(za.dot(zb)) * 180.0 / std::numbers::pi;
      CHECK(angle > 25.0);
      CHECK(angle < 45.0);
    }
  std::vector<otrack::SyntheticSource> sources;
  for (int c = 0; c < 4; ++c) sources.emplace_back(cfg, c);
  double worst = 0.0;
  int points = 0;
  for (std::uint64_t f = 0; f < cfg.frame_count; f += 15) {
    const Eigen::Isometry3d T_rig_tool = traj.T_ref_tool(cfg.timestamp(f));
    for (std::size_t i = 0; i < tool.spheres.points.size(); ++i) {
      // Least-squares point nearest to all rays through the blob centroids.
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
      int rays = 0;
      for (int c = 0; c < 4; ++c) {
        otrack::SyntheticSource& s = sources[static_cast<std::size_t>(c)];
        const cv::Mat img = s.render(f).image.mat();
        const otrack::ToolTruth& t = s.truth().tools[0];
        const Eigen::Isometry3d expected = cfg.rig[static_cast<std::size_t>(c)].T_camera_rig() * T_rig_tool;
        CHECK(t.T_camera_tool.isApprox(expected, 1e-12));
        if (!((t.visible_mask >> i) & 1u)) continue;
        const Eigen::Vector3d centre = t.T_camera_tool * tool.spheres.points[i];
        const Silhouette sil = sphere_silhouette(s.camera(), centre, tool.spheres.radius);
        const auto blobs = find_blobs(img, tool.spheres.color);
        const BlobStat* b = nearest(blobs, sil.centroid);
        REQUIRE(b != nullptr);
        CHECK((b->centroid - sil.centroid).norm() < 0.15);
        const Eigen::Isometry3d T_rig_camera = s.camera().T_camera_rig().inverse();
        const Eigen::Vector3d dir = (T_rig_camera.linear() * s.camera().ray(b->centroid)).normalized();
        const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - dir * dir.transpose();
        A += P;
        rhs += P * T_rig_camera.translation();
        ++rays;
      }
      if (rays < 2) continue;
      const Eigen::Vector3d p = A.ldlt().solve(rhs);
      const double err = (p - T_rig_tool * tool.spheres.points[i]).norm();
      CAPTURE(f, i, rays, err);
      CHECK(err < 0.5);  // blob centres carry the silhouette's perspective offset (~0.1-0.3 px)
      worst = std::max(worst, err);
      ++points;
    }
  }
  CHECK(points > 10);
  std::printf("[synth multi_camera] %d sphere centres triangulated from blob centroids, max error %.3f mm\n",
              points, worst);
}

TEST_CASE("motion blur smears along the motion, and the blurred blob stays centred on the truth") {
  otrack::SceneConfig cfg = otrack::scene_preset("spheres");
  cfg.motion_blur.enabled = true;
  cfg.motion_blur.samples = 4;
  cfg.motion.time_scale = 3.0;  // fast, so the blur is several pixels long
  otrack::SyntheticSource blurred(cfg);
  cfg.motion_blur.enabled = false;
  otrack::SyntheticSource sharp(cfg);
  const otrack::Tool& tool = cfg.tools[0];
  double worst = 0.0;
  for (std::uint64_t f : {10u, 40u, 90u}) {
    const cv::Mat a = blurred.render(f).image.mat().clone();
    const cv::Mat b = sharp.render(f).image.mat();
    CHECK(cv::norm(a, b, cv::NORM_INF) > 20.0);
    const auto blobs = find_blobs(a, tool.spheres.color);
    for (std::size_t i = 0; i < 4; ++i) {
      const Eigen::Vector3d c = sphere_centre(blurred.truth().tools[0], tool, i);
      const Silhouette sil = sphere_silhouette(blurred.camera(), c, tool.spheres.radius);
      const BlobStat* blob = nearest(blobs, sil.centroid);
      REQUIRE(blob != nullptr);
      const double err = (blob->centroid - sil.centroid).norm();
      CAPTURE(f, i, err);
      CHECK(err < 1.0);  // the average of the exposure, not exactly the mid-exposure pose
      worst = std::max(worst, err);
    }
  }
  std::printf("[synth blur] blurred blob centroids within %.3f px of the mid-exposure silhouette\n", worst);
}

TEST_CASE("the brightness ramp scales the whole image") {
  otrack::SceneConfig cfg = otrack::scene_preset("multi_camera");
  cfg.noise_sigma = 0.0;
  cfg.frame_count = 11;
  cfg.brightness = {1.0, 0.5};
  otrack::SyntheticSource source(cfg);
  const double first = cv::mean(source.render(0).image.mat())[1];
  const double last = cv::mean(source.render(10).image.mat())[1];
  CHECK(last / first == Approx(0.5).margin(0.02));
}

TEST_CASE("the ray map agrees with CameraModel::undistort") {
  const otrack::CameraModel cam = otrack::scene_preset("spheres").rig[0];
  const otrack::detail::RayMap map(cam);
  double worst = 0.0;
  for (int y = 0; y < cam.height(); y += 17)
    for (int x = 0; x < cam.width(); x += 13) {
      const Eigen::Vector3d r = map.ray(x, y);
      const Eigen::Vector2d e = cam.undistort(Eigen::Vector2d(x, y));
      worst = std::max(worst, (Eigen::Vector2d(r.x(), r.y()) - e).norm() * cam.fx());
    }
  CHECK(worst < 2e-4);  // px; float storage
}

TEST_CASE("presets: every name builds, an unknown one names the valid ones") {
  for (const std::string_view name : otrack::scene_preset_names()) {
    const otrack::SceneConfig cfg = otrack::scene_preset(name);
    CHECK_NOTHROW(cfg.validate());
    CHECK_FALSE(cfg.rig.empty());
    CHECK(cfg.tools.size() == 1);
  }
  CHECK(otrack::sphere_pointer_tool().spheres.points.size() == 4);
  CHECK(otrack::aruco_pointer_tool().aruco.at(0).id == 7);
  try {
    (void)otrack::scene_preset("nope");
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    CHECK(what.find("nope") != std::string::npos);
    CHECK(what.find("multi_camera") != std::string::npos);
  }
}

