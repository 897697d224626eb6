#pragma once
// The 3D stages of a rig of cameras watching a sphere tool: from each camera's blobs to the
// tool's pose in the reference camera's frame, with the tip's expected error.
//
//   1. correspondence across views (multiview/correspondence.hpp);
//   2. each sphere triangulated from its views (Triangulate: SilhouetteTriangulation, or
//      the JHU tracker's PairwiseMidpoint for comparison; multiview/triangulation.hpp);
//      a view out of bounds is dropped, a sphere left with fewer than two views too;
//   3. the points registered to the tool (multiview/registration.hpp); then the fitted tool
//      is projected into every camera and each marker is triangulated again from every blob
//      found where it should be (consistency over all views), and fitted once more;
//   4. the pose's covariance from the points', and the tip's expected error from the marker
//      localisation error: the points' covariances per px^2 of blob noise times sigma_px^2,
//      with sigma_px estimated from the triangulation residuals of recent bundles (2 v - 3
//      degrees of freedom for a sphere seen v times). The tip's error is propagated from the
//      pose covariance: Fitzpatrick's TRE generalised to markers whose localisation error is
//      not the same in every direction (a rig sees depth worse than across); with isotropic
//      errors it is Fitzpatrick's formula (registration.hpp; the report keeps that figure).
//
// A marker seen by fewer than two cameras gives no point; a tool with fewer than
// min_markers points is lost (too_few_markers), never guessed. Spheres of distinct colours
// (Tool: spheres.colors) are matched, registered and reprojected within their colour.

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/observations.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/multiview/correspondence.hpp>
#include <otrack/multiview/registration.hpp>
#include <otrack/multiview/rig_geometry.hpp>
#include <otrack/multiview/triangulation.hpp>
#include <otrack/pose/levenberg_marquardt.hpp>

namespace otrack {

struct RigSpheresOptions {
  CorrespondenceOptions correspondence{};
  RegistrationOptions registration{};
  // Blob-centroid noise (px per axis) behind the covariances and the expected tip error.
  // 0: estimated from the triangulation residuals of the last `sigma_window` views (their
  // median, so that a few biased views, a sphere half behind a hand, do not inflate it),
  // starting from prior_sigma_px.
  double centroid_sigma_px = 0.0;
  double prior_sigma_px = 0.1;
  std::size_t sigma_window = 512;
  // A view further than outlier_sigmas times the noise from its sphere's fit is dropped
  // (a partly hidden sphere's centroid is biased), within [min_view_error_px, the
  // triangulation's own max_view_error_px].
  double outlier_sigmas = 6.0;
  double min_view_error_px = 0.25;
  // The registered pose refined against every view of every marker used (Levenberg-
  // Marquardt on the silhouette centroids): the tool's rigidity used in the images, where
  // the triangulated points each carry the depth error of their own few views. Off: the
  // pose is the registration's (Kabsch), as in a tracker that reports registered points.
  bool refine_pose = true;
};

// What one bundle gave, beside the pose (for logs, tests and benchmarks).
struct RigBundleReport {
  int cameras_with_frames = 0;  // cameras whose frame was read
  int spheres = 0;              // spheres triangulated from two or more views
  std::array<int, kMaxRigMarkers> marker_views{};  // views of each marker used (0: not used)
  double sigma_px = 0.0;        // the blob noise used for this bundle's errors
  double tip_error_isotropic_mm = 0.0;  // Fitzpatrick's formula with isotropic FLE (mean trace)
};

template <class Triangulate = SilhouetteTriangulation>
class RigSpheres {
 public:
  RigSpheres(RigGeometry rig, const Tool& tool, RigSpheresOptions options = {}, Triangulate triangulate = {})
      : rig_(std::move(rig)),
        options_(options),
        triangulate_(triangulate),
        radius_(tool.spheres.radius),
        tip_(tool.tip) {
    if (tool.kind != MarkerKind::spheres)
      throw std::invalid_argument("otrack::RigSpheres: tool '" + tool.name + "' carries no spheres");
    if (tool.spheres.points.size() < 3 || tool.spheres.points.size() > kMaxRigMarkers)
      throw std::invalid_argument("otrack::RigSpheres: tool '" + tool.name + "' has " +
                                  std::to_string(tool.spheres.points.size()) + " spheres; 3 to " +
                                  std::to_string(kMaxRigMarkers) + " are supported");
    if (!(radius_ > 0.0)) throw std::invalid_argument("otrack::RigSpheres: sphere radius must be positive");
    correspondence_ = SphereCorrespondence(rig_, radius_, options_.correspondence);
    registration_ = PointRegistration(tool.spheres.points, options_.registration, sphere_colors(tool.spheres).sphere);
    if (options_.sigma_window < 16 || options_.sigma_window > kMaxSigmaWindow)
      throw std::invalid_argument("otrack::RigSpheres: sigma_window must be 16 to " + std::to_string(kMaxSigmaWindow));
    sigma_px_ = options_.centroid_sigma_px > 0.0 ? options_.centroid_sigma_px : options_.prior_sigma_px;
    max_view_error_px_ = triangulate_.max_view_error_px;
  }

  template <std::size_t N>
  ToolPose process(const std::array<BlobObservations, N>& cameras) {
    return solve(std::span<const BlobObservations>(cameras));
  }

  // obs[c]: camera c's blobs (a bad or missing frame: none, Stamp::bad_frame).
  ToolPose solve(std::span<const BlobObservations> obs) {
    if (obs.size() != rig_.size())
      throw std::invalid_argument("otrack::RigSpheres: " + std::to_string(obs.size()) + " cameras' blobs for a rig of " +
                                  std::to_string(rig_.size()));
    report_ = RigBundleReport{};
    report_.sigma_px = sigma_px_;
    if (options_.outlier_sigmas > 0.0)
      triangulate_.max_view_error_px =
          std::clamp(options_.outlier_sigmas * sigma_px_, options_.min_view_error_px, max_view_error_px_);
    // The reference camera's stamp, or the first camera's that was read.
    const Stamp* stamp = nullptr;
    bool any_blob = false;
    for (const BlobObservations& o : obs) {
      if (o.stamp.bad_frame) continue;
      ++report_.cameras_with_frames;
      if (stamp == nullptr) stamp = &o.stamp;
      any_blob = any_blob || !o.blobs.empty();
    }
    if (stamp == nullptr) {
      Stamp s = obs[0].stamp;
      s.bad_frame = true;
      return ToolPose::lost(s, LostReason::bad_frame);
    }
    if (!any_blob) return ToolPose::lost(*stamp, LostReason::no_markers);

    // 1-2: spheres from the blobs.
    correspondence_(rig_, obs, views_);
    // The linear solution is enough to tell which point is which marker (the registration's
    // tolerance is millimetres); each marker is solved in full once, below.
    points_.clear();
    for (std::size_t k = 0; k < views_.size(); ++k) {
      Eigen::Vector3d X;
      if (!detail::triangulate_linear(rig_, views_[k], X)) continue;
      point_views_[points_.size()] = k;
      const SphereView& v = views_[k][0];  // every view of a sphere has its colour
      point_colors_[points_.size()] = obs[v.camera].blobs[v.blob].color;
      points_.push_back(X);
    }
    report_.spheres = static_cast<int>(points_.size());
    if (static_cast<int>(points_.size()) < options_.registration.min_markers)
      return ToolPose::lost(*stamp, LostReason::too_few_markers, static_cast<int>(points_.size()));

    // 3: which point is which marker, then every marker again from every view.
    Registration reg = registration_(points_, &point_colors_);
    if (!reg.found) return ToolPose::lost(*stamp, LostReason::no_consistent_match, static_cast<int>(points_.size()));
    std::array<TriangulatedSphere, kMaxRigMarkers> marker_sphere;
    if (!reproject_markers(obs, reg, marker_sphere) && !solve_matched(reg, marker_sphere))
      return ToolPose::lost(*stamp, LostReason::no_consistent_match, static_cast<int>(points_.size()));

    // 4: the pose, its covariance and the tip's expected error.
    const double var = sigma_px_ * sigma_px_;
    std::array<Eigen::Vector3d, kMaxRigMarkers> used;
    std::array<Eigen::Matrix3d, kMaxRigMarkers> cov;
    std::size_t n = 0;
    double fle2 = 0.0, squared_px = 0.0;
    std::size_t view_count = 0;
    std::uint32_t cameras = 0;
    for (std::size_t i = 0; i < registration_.marker_count(); ++i) {
      if (reg.point[i] < 0) continue;
      const TriangulatedSphere& t = marker_sphere[i];
      used[n] = registration_.marker(i);
      cov[n] = var * t.covariance_per_px2;
      fle2 += cov[n].trace();
      ++n;
      squared_px += t.squared_error_px2;
      view_count += t.views.size();
      learn_sigma(t);
      for (const SphereView& v : t.views) cameras |= 1u << v.camera;
      report_.marker_views[i] = static_cast<int>(t.views.size());
    }
    fle2 /= static_cast<double>(n);
    update_sigma();

    const Eigen::Isometry3d& T_ref_rig = rig_.T_reference_rig();
    PoseCovariance covariance = registration_covariance(reg.T_rig_tool, used, cov, n);
    if (options_.refine_pose) refine(reg, marker_sphere, var, covariance, squared_px);
    Eigen::Matrix<double, 6, 6> Rr = Eigen::Matrix<double, 6, 6>::Zero();
    Rr.topLeftCorner<3, 3>() = T_ref_rig.linear();
    Rr.bottomRightCorner<3, 3>() = T_ref_rig.linear();
    covariance = Rr * covariance * Rr.transpose();
    ToolPose pose = ToolPose::tracked_pose(*stamp, T_ref_rig * reg.T_rig_tool, tip_, reg.markers,
                                           std::sqrt(squared_px / static_cast<double>(view_count)), covariance);
    pose.cameras = std::popcount(cameras);
    pose.fre_mm = reg.fre_mm;
    report_.tip_error_isotropic_mm = expected_tre_mm(std::span<const Eigen::Vector3d>(used.data(), n), tip_, fle2);
    {
      const Eigen::Vector3d q = pose.T_camera_tool.linear() * tip_;
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>().setIdentity();
      J.rightCols<3>() << 0.0, q.z(), -q.y(), -q.z(), 0.0, q.x(), q.y(), -q.x(), 0.0;
      pose.tip_error_expected_mm = std::sqrt((J * covariance * J.transpose()).trace());
    }
    return pose;
  }

  [[nodiscard]] const RigGeometry& rig() const { return rig_; }
  [[nodiscard]] const RigSpheresOptions& options() const { return options_; }

  // Parameters by name (core/parameters.hpp): rig.outlier_sigmas, ...
  static constexpr std::string_view stage_name = "rig";
  static constexpr auto parameters() {
    using R = RigSpheres;
    return std::tuple{
        param<R>("prior_sigma_px", [](R& r) -> double& { return r.options_.prior_sigma_px; }, {1e-3, 100.0},
                 "centroid noise assumed before it is learned (px)"),
        param<R>("outlier_sigmas", [](R& r) -> double& { return r.options_.outlier_sigmas; }, {1.0, 100.0},
                 "a view this many sigmas off the triangulated sphere is dropped"),
        param<R>("min_view_error_px", [](R& r) -> double& { return r.options_.min_view_error_px; }, {0.0, 100.0},
                 "a view's error below this is never an outlier (px)")};
  }
  [[nodiscard]] const RigBundleReport& last_bundle() const { return report_; }
  // The blob noise (px per axis) the covariances use now: fixed, or as estimated so far.
  [[nodiscard]] double sigma_px() const { return sigma_px_; }
  static constexpr std::size_t kMaxSigmaWindow = 4096;

 private:
  // The fitted tool projected into every camera: each marker from the blobs where it should
  // be (each blob given to one marker only, the nearest), triangulated
  // and fitted again. False (reg untouched) if that fit has fewer markers or is out of bounds.
  bool reproject_markers(std::span<const BlobObservations> obs, Registration& reg,
                         std::array<TriangulatedSphere, kMaxRigMarkers>& marker_sphere) {
    const std::size_t M = registration_.marker_count();
    std::array<SphereViews, kMaxRigMarkers> views{};
    std::array<Eigen::Vector2d, kMaxRigMarkers> predicted;
    std::array<bool, kMaxRigMarkers> seen{};
    for (std::size_t c = 0; c < obs.size(); ++c) {
      if (obs[c].blobs.empty()) continue;
      // Where each marker's silhouette should be: its undistorted ellipse centre, through
      // the lens (detail::silhouette_centre_px), at a fraction of the full model's cost.
      const CameraModel& cam = rig_.camera(c);
      for (std::size_t i = 0; i < M; ++i) {
        const Eigen::Vector3d p = cam.T_camera_rig() * (reg.T_rig_tool * registration_.marker(i));
        seen[i] = p.z() > radius_;
        if (seen[i]) predicted[i] = detail::silhouette_centre_px(cam, p, radius_);
      }
      for (std::size_t k = 0; k < obs[c].blobs.size(); ++k) {
        // The marker (of the blob's colour) this blob is nearest to, if near enough.
        std::size_t best = M;
        double best_d = options_.correspondence.view_match_px;
        for (std::size_t i = 0; i < M; ++i) {
          if (!seen[i]) continue;
          if (registration_.marker_color(i) >= 0 && registration_.marker_color(i) != obs[c].blobs[k].color) continue;
          const double d = (obs[c].blobs[k].centroid - predicted[i]).norm();
          if (d <= best_d) { best_d = d; best = i; }
        }
        if (best == M) continue;
        // A marker takes one blob per camera: the nearest.
        SphereViews& v = views[best];
        if (!v.empty() && v.back().camera == c) {
          if ((v.back().centroid_px - predicted[best]).norm() <= best_d) continue;
          v.pop_back();
        }
        v.push_back({static_cast<std::uint8_t>(c), static_cast<std::uint8_t>(k), obs[c].blobs[k].centroid,
                     correspondence_.normalised(c, k).head<2>()});
      }
    }
    StaticVector<Eigen::Vector3d, kMaxRigPoints> points;
    std::array<TriangulatedSphere, kMaxRigMarkers> spheres;
    std::array<int, kMaxRigMarkers> point{};
    point.fill(-1);
    for (std::size_t i = 0; i < M; ++i) {
      if (views[i].size() < 2 || !triangulate_(rig_, views[i], radius_, spheres[i])) continue;
      point[i] = static_cast<int>(points.size());
      points.push_back(spheres[i].centre);
    }
    const Registration again = registration_.fit(points, point);
    if (!again.found || again.markers < reg.markers || again.fre_mm > options_.registration.max_fre_mm) return false;
    reg = again;
    for (std::size_t i = 0; i < M; ++i)
      if (point[i] >= 0) marker_sphere[i] = spheres[i];
    return true;
  }

  // The registration's own matches, each solved in full from the views correspondence gave.
  bool solve_matched(Registration& reg, std::array<TriangulatedSphere, kMaxRigMarkers>& marker_sphere) {
    StaticVector<Eigen::Vector3d, kMaxRigPoints> points;
    std::array<int, kMaxRigMarkers> point{};
    point.fill(-1);
    for (std::size_t i = 0; i < registration_.marker_count(); ++i) {
      if (reg.point[i] < 0) continue;
      const SphereViews& v = views_[point_views_[static_cast<std::size_t>(reg.point[i])]];
      if (!triangulate_(rig_, v, radius_, marker_sphere[i])) continue;
      point[i] = static_cast<int>(points.size());
      points.push_back(marker_sphere[i].centre);
    }
    const Registration again = registration_.fit(points, point);
    if (!again.found || again.markers < options_.registration.min_markers ||
        again.fre_mm > options_.registration.max_fre_mm)
      return false;
    reg = again;
    return true;
  }

  // The pose against every view of the used markers, as a least-squares problem: exact
  // silhouette residuals, the Jacobian through each centre's projection (triangulation.hpp).
  class PoseProblem {
   public:
    using Hessian = Eigen::Matrix<double, 6, 6>;
    using Gradient = PoseIncrement;
    PoseProblem(const RigSpheres& s, const Registration& reg, const std::array<TriangulatedSphere, kMaxRigMarkers>& spheres)
        : s_(s), reg_(reg), spheres_(spheres) {}

    // The offsets the triangulated spheres were solved with: where the registered pose puts
    // the markers, to within the FRE; the second pass works them out at the pose. False if a
    // sphere has none for its views (a Triangulate that does not fill offset_px).
    bool take_sphere_offsets() {
      std::size_t k = 0;
      for (std::size_t i = 0; i < s_.registration_.marker_count(); ++i) {
        if (reg_.point[i] < 0) continue;
        if (spheres_[i].offset_px.size() != spheres_[i].views.size()) return false;
        for (const Eigen::Vector2d& o : spheres_[i].offset_px) offset_[k++] = o;
      }
      return true;
    }
    // The silhouette offsets at T (triangulation.hpp: worked out where the solver starts and ends).
    bool set_offsets(const Eigen::Isometry3d& T) {
      std::size_t k = 0;
      for (std::size_t i = 0; i < s_.registration_.marker_count(); ++i) {
        if (reg_.point[i] < 0) continue;
        const Eigen::Vector3d X = T * s_.registration_.marker(i);
        for (const SphereView& v : spheres_[i].views)
          if (!detail::silhouette_offset(s_.rig_, v.camera, X, s_.radius_, offset_[k++])) return false;
      }
      return true;
    }
    double cost(const Eigen::Isometry3d& T) const {
      double c = 0.0;
      return each(T, [&](const Eigen::Vector2d& r, const CameraModel&, const Eigen::Vector3d&, const Eigen::Vector3d&) {
        c += r.squaredNorm();
      }) ? c : std::numeric_limits<double>::infinity();
    }
    bool linearize(const Eigen::Isometry3d& T, Hessian& H, Gradient& g) const {
      H.setZero();
      g.setZero();
      return each(T, [&](const Eigen::Vector2d& r, const CameraModel& cam, const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
        // dX / d(t, r) = [I, -[q]x] (core/se3.hpp's increment), into the camera, projected.
        Eigen::Matrix<double, 3, 6> dX;
        dX.leftCols<3>().setIdentity();
        dX.rightCols<3>() << 0.0, q.z(), -q.y(), -q.z(), 0.0, q.x(), q.y(), -q.x(), 0.0;
        const Eigen::Matrix<double, 2, 6> J = detail::projection_jacobian(cam, p) * cam.T_camera_rig().linear() * dX;
        H += J.transpose() * J;
        g += J.transpose() * r;
      });
    }
    static Eigen::Isometry3d moved(const Eigen::Isometry3d& T, const Gradient& d) { return apply_increment(d, T); }

   private:
    // f(residual, camera, the sphere in that camera, R m) for every view of every used marker.
    template <class F>
    bool each(const Eigen::Isometry3d& T, F&& f) const {
      std::size_t k = 0;
      for (std::size_t i = 0; i < s_.registration_.marker_count(); ++i) {
        if (reg_.point[i] < 0) continue;
        const Eigen::Vector3d q = T.linear() * s_.registration_.marker(i);
        const Eigen::Vector3d X = q + T.translation();
        for (const SphereView& v : spheres_[i].views) {
          const CameraModel& cam = s_.rig_.camera(v.camera);
          const Eigen::Vector3d p = cam.T_camera_rig() * X;
          if (p.z() <= 1e-6) return false;
          f(Eigen::Vector2d(cam.project(p) + offset_[k++] - v.centroid_px), cam, p, q);
        }
      }
      return true;
    }
    const RigSpheres& s_;
    const Registration& reg_;
    const std::array<TriangulatedSphere, kMaxRigMarkers>& spheres_;
    std::array<Eigen::Vector2d, kMaxRigMarkers * kMaxRigCameras> offset_{};
  };

  // Levenberg-Marquardt on the pose over every view of the used markers; keeps the
  // registration if the model breaks down (a sphere behind a camera).
  void refine(Registration& reg, const std::array<TriangulatedSphere, kMaxRigMarkers>& marker_sphere, double var,
              PoseCovariance& covariance, double& squared_px) const {
    const std::size_t M = registration_.marker_count();
    PoseProblem problem(*this, reg, marker_sphere);
    Eigen::Isometry3d T = reg.T_rig_tool;
    Eigen::Matrix<double, 6, 6> JtJ;
    LevenbergMarquardtResult lm;
    for (int pass = 0; pass < 2; ++pass) {  // the silhouette offsets at the start, then at the end
      if (!(pass == 0 && problem.take_sphere_offsets()) && !problem.set_offsets(T)) return;
      lm = levenberg_marquardt(T, problem, JtJ, {.max_iterations = 10, .relative_tolerance = 1e-8, .hessian_at_solution = true});
      if (!std::isfinite(lm.cost)) return;
    }
    reg.T_rig_tool = T;
    covariance = var * (JtJ + 1e-12 * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    squared_px = lm.cost;
    double sum = 0.0;  // the FRE of the refined pose against the triangulated points
    for (std::size_t i = 0; i < M; ++i)
      if (reg.point[i] >= 0) sum += (T * registration_.marker(i) - marker_sphere[i].centre).squaredNorm();
    reg.fre_mm = std::sqrt(sum / reg.markers);
  }

  // A view's squared error, scaled to what it would be with 2 degrees of freedom: a sphere
  // seen v times keeps 2 v - 3 of its 2 v, in share alike over its views.
  void learn_sigma(const TriangulatedSphere& t) {
    if (options_.centroid_sigma_px > 0.0) return;
    const double v = static_cast<double>(t.views.size());
    const double scale = 2.0 / (2.0 - 3.0 / v);
    for (const double e : t.error_px) {
      window_[next_] = e * e * scale;
      next_ = (next_ + 1) % options_.sigma_window;
      filled_ = std::min(filled_ + 1, options_.sigma_window);
    }
  }
  // |e|^2 / sigma^2 is chi-square with 2 degrees of freedom, whose median is 2 ln 2.
  void update_sigma() {
    if (options_.centroid_sigma_px > 0.0 || filled_ < 16) return;
    std::copy_n(window_.begin(), filled_, scratch_.begin());
    const auto mid = scratch_.begin() + static_cast<std::ptrdiff_t>(filled_ / 2);
    std::nth_element(scratch_.begin(), mid, scratch_.begin() + static_cast<std::ptrdiff_t>(filled_));
    sigma_px_ = std::sqrt(*mid / (2.0 * std::numbers::ln2));
  }

  RigGeometry rig_;
  RigSpheresOptions options_;
  Triangulate triangulate_;
  double radius_;
  Eigen::Vector3d tip_;
  SphereCorrespondence correspondence_;
  PointRegistration registration_;
  StaticVector<SphereViews, kMaxRigPoints> views_;
  StaticVector<Eigen::Vector3d, kMaxRigPoints> points_;
  std::array<std::size_t, kMaxRigPoints> point_views_{};  // points_[k] is of views_[point_views_[k]]
  std::array<int, kMaxRigPoints> point_colors_{};         // points_[k]'s colour (Blob::color)
  RigBundleReport report_;
  double sigma_px_ = 0.1;
  double max_view_error_px_ = 2.0;
  std::array<double, kMaxSigmaWindow> window_{}, scratch_{};
  std::size_t next_ = 0, filled_ = 0;
};

}  // namespace otrack
