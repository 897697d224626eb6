#pragma once
// A sphere's centre from its silhouettes in two or more calibrated views.
//
//   SilhouetteTriangulation  the linear (DLT) solution from the undistorted blob centres,
//                            then Levenberg-Marquardt on the reprojection error of all
//                            views with the sphere silhouette model (pose/sphere_image.hpp:
//                            a sphere's blob centroid is not the image of its centre);
//                            views whose error stays out of bounds are dropped.
//   PairwiseMidpoint         the JHU tracker's way, for comparison: for every pair of views,
//                            the midpoint of the shortest segment between the two rays;
//                            the centre is the mean of those midpoints.
//
// Both report the centre, its covariance per unit pixel noise ((J^T J)^-1 of the silhouette
// model at the centre: times sigma_px^2 it is the centre's covariance in mm^2), and the
// residual of every view they kept.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <otrack/core/static_vector.hpp>
#include <otrack/multiview/rig_geometry.hpp>
#include <otrack/pose/levenberg_marquardt.hpp>
#include <otrack/pose/sphere_image.hpp>

namespace otrack {

// One camera's blob of one sphere.
struct SphereView {
  std::uint8_t camera = 0;
  std::uint8_t blob = 0;                              // index in that camera's BlobObservations
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d normalised = Eigen::Vector2d::Zero();  // the centroid undistorted (x/z, y/z)
};
using SphereViews = StaticVector<SphereView, kMaxRigCameras>;

struct TriangulatedSphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // rig frame, mm
  // (J^T J)^-1 of the views' silhouette centroids: the centre's covariance per px^2 of noise.
  Eigen::Matrix3d covariance_per_px2 = Eigen::Matrix3d::Identity();
  SphereViews views;                                  // the views it kept
  StaticVector<double, kMaxRigCameras> error_px;      // |model - measured| of each kept view
  // Each kept view's silhouette offset (silhouette_offset) as the solver last set it, at the
  // start of its last pass: where a solver over the same views starting next to the centre
  // can begin (multiview/rig_spheres.hpp).
  StaticVector<Eigen::Vector2d, kMaxRigCameras> offset_px;
  double squared_error_px2 = 0.0;                     // sum of error_px^2
  int rejected = 0;                                   // views dropped as out of bounds
};

namespace detail {

// Where camera c sees the silhouette centroid of a sphere at `centre` (rig frame).
inline bool silhouette_centroid(const RigGeometry& rig, std::size_t c, const Eigen::Vector3d& centre, double radius,
                                Eigen::Vector2d& px) {
  const CameraModel& cam = rig.camera(c);
  SphereImage s;
  if (!sphere_image(cam, cam.T_camera_rig() * centre, radius, s)) return false;
  px = distorted_centroid(cam, s);
  return true;
}

// Where the silhouette of a sphere at camera-frame point p lies, near enough to match
// blobs by: its undistorted ellipse's centre (that of the projection of (x, y, z - r^2/z)),
// through the lens. Off the true centroid by the lens's bend of the ellipse only; the
// centre's own projection is off by ~f |n| (r/z)^2 besides (derived: ~1.8 px in the corners
// of the 720p presets at 200 mm).
inline Eigen::Vector2d silhouette_centre_px(const CameraModel& cam, const Eigen::Vector3d& p, double radius) {
  return cam.project(Eigen::Vector3d(p.x(), p.y(), p.z() - radius * radius / p.z()));
}

// d(pixel)/d(point) of a camera-frame point's projection: the pinhole's, through the lens
// (its 2x2 derivative) and K. The Jacobian the solvers step with:
// the silhouette centroid moves with the sphere's centre as its projection does, to within
// the silhouette's offset's own change (a fraction of a percent), while the residuals they
// minimise are the silhouette model's own.
inline Eigen::Matrix<double, 2, 3> projection_jacobian(const CameraModel& cam, const Eigen::Vector3d& p) {
  const double iz = 1.0 / p.z();
  const Eigen::Vector2d xy(p.x() * iz, p.y() * iz);
  Eigen::Matrix<double, 2, 3> J_xy;
  J_xy << iz, 0.0, -xy.x() * iz, 0.0, iz, -xy.y() * iz;
  Eigen::Matrix2d D;
  (void)cam.distort(xy, D);
  Eigen::Matrix2d K;
  K << cam.K()(0, 0), cam.K()(0, 1), 0.0, cam.K()(1, 1);
  return K * D * J_xy;
}

// The linear least-squares point whose projections best fit the undistorted blob centres
// (x P3 - P1, y P3 - P2 per view, P = [R | t] = T_camera_rig), in the normal equations.
inline bool triangulate_linear(const RigGeometry& rig, const SphereViews& views, Eigen::Vector3d& X) {
  if (views.size() < 2) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const SphereView& v : views) {
    const CameraModel& cam = rig.camera(v.camera);
    const Eigen::Vector2d& n = v.normalised;
    const Eigen::Matrix3d& R = cam.T_camera_rig().linear();
    const Eigen::Vector3d& t = cam.T_camera_rig().translation();
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d row = n[k] * R.row(2).transpose() - R.row(k).transpose();
      const double rhs = t[k] - n[k] * t.z();
      A += row * row.transpose();
      b += row * rhs;
    }
  }
  // A 3x3 inverse by cofactors: a fraction of LDLT's cost with its condition estimate,
  // which was a tenth of the 3D stages' time. A (symmetric, positive semi-definite) is
  // near-singular when the rays are near-parallel: det A against trace(A)^3 tells it, as
  // the product of its eigenvalues against the cube of their sum.
  Eigen::Matrix3d inverse;
  double det = 0.0;
  bool invertible = false;  // false leaves `inverse` unwritten
  A.computeInverseAndDetWithCheck(inverse, det, invertible, 0.0);
  const double trace = A.trace();
  if (!invertible || !(trace > 0.0) || !(det > 1e-12 * trace * trace * trace)) return false;
  X = inverse * b;
  return X.allFinite();
}

// The offset of a sphere's silhouette centroid from its centre's projection, in camera c.
// It changes by ~1e-4 px over the last 0.1 mm a solver moves a sphere, so the solvers work
// it out where they start and again where they end, and step with the projection between.
inline bool silhouette_offset(const RigGeometry& rig, std::size_t c, const Eigen::Vector3d& centre, double radius,
                              Eigen::Vector2d& offset) {
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
  if (!silhouette_centroid(rig, c, centre, radius, px)) return false;
  offset = px - rig.camera(c).project(rig.camera(c).T_camera_rig() * centre);
  return true;
}

// The views' silhouette centroids as a least-squares problem over the centre: the centre's
// projection plus each view's silhouette offset, as of set_offsets().
class CentreLeastSquares {
 public:
  using Hessian = Eigen::Matrix3d;
  using Gradient = Eigen::Vector3d;

  CentreLeastSquares(const RigGeometry& rig, const SphereViews& views, double radius)
      : rig_(rig), views_(views), radius_(radius) {}

  // The silhouette offsets at X; after this the residuals at X are the model's own.
  bool set_offsets(const Eigen::Vector3d& X) {
    for (std::size_t v = 0; v < views_.size(); ++v)
      if (!silhouette_offset(rig_, views_[v].camera, X, radius_, offset_[v])) return false;
    return true;
  }

  bool residual(const Eigen::Vector3d& X, std::size_t v, Eigen::Vector2d& r) const {
    const CameraModel& cam = rig_.camera(views_[v].camera);
    const Eigen::Vector3d p = cam.T_camera_rig() * X;
    if (p.z() <= 1e-6) return false;
    r = cam.project(p) + offset_[v] - views_[v].centroid_px;
    return true;
  }
  double cost(const Eigen::Vector3d& X) const {
    double c = 0.0;
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    for (std::size_t v = 0; v < views_.size(); ++v) {
      if (!residual(X, v, r)) return std::numeric_limits<double>::infinity();
      c += r.squaredNorm();
    }
    return c;
  }
  bool linearize(const Eigen::Vector3d& X, Hessian& H, Gradient& g) const {
    H.setZero();
    g.setZero();
    for (std::size_t v = 0; v < views_.size(); ++v) {
      Eigen::Vector2d r = Eigen::Vector2d::Zero();
      if (!residual(X, v, r)) return false;
      const CameraModel& cam = rig_.camera(views_[v].camera);
      const Eigen::Matrix<double, 2, 3> J =
          projection_jacobian(cam, cam.T_camera_rig() * X) * cam.T_camera_rig().linear();
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    return true;
  }
  static Eigen::Vector3d moved(const Eigen::Vector3d& X, const Gradient& dx) { return X + dx; }
  [[nodiscard]] const Eigen::Vector2d& offset(std::size_t v) const { return offset_[v]; }

 private:
  const RigGeometry& rig_;
  const SphereViews& views_;
  double radius_;
  std::array<Eigen::Vector2d, kMaxRigCameras> offset_{};
};

// Fills the kept views' errors and the covariance at X from the problem's residuals (its
// offsets set at or next to X) and H (J^T J at X); false where the model breaks.
inline bool finish_sphere(const CentreLeastSquares& problem, const SphereViews& views, const Eigen::Vector3d& X,
                          const Eigen::Matrix3d& H, TriangulatedSphere& out) {
  out.centre = X;
  out.views = views;
  out.error_px.clear();
  out.offset_px.clear();
  out.squared_error_px2 = 0.0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    if (!problem.residual(X, v, r)) return false;
    out.offset_px.push_back(problem.offset(v));
    out.error_px.push_back(r.norm());
    out.squared_error_px2 += r.squaredNorm();
  }
  out.covariance_per_px2 = (H + 1e-12 * Eigen::Matrix3d::Identity()).ldlt().solve(Eigen::Matrix3d::Identity());
  return true;
}

// The same for a centre X found some other way: the offsets and J^T J worked out at X.
inline bool finish_sphere(const RigGeometry& rig, const SphereViews& views, double radius, const Eigen::Vector3d& X,
                          TriangulatedSphere& out) {
  CentreLeastSquares problem(rig, views, radius);
  Eigen::Matrix3d H;
  Eigen::Vector3d g;
  if (!problem.set_offsets(X) || !problem.linearize(X, H, g)) return false;
  return finish_sphere(problem, views, X, H, out);
}

// Solves a sphere from its views (solve(views, out): false where it cannot), then drops the
// worst view while it is out of bounds and solves again; with two views left neither can be
// told from the other, so the sphere goes.
template <class Solve>
bool solve_dropping_worst(SphereViews views, double max_error_px, TriangulatedSphere& out, Solve&& solve) {
  for (int rejected = 0;; ++rejected) {
    if (!solve(views, out)) return false;
    std::size_t worst = 0;
    for (std::size_t v = 1; v < views.size(); ++v)
      if (out.error_px[v] > out.error_px[worst]) worst = v;
    if (out.error_px[worst] <= max_error_px) {
      out.rejected = rejected;
      return true;
    }
    if (views.size() <= 2) return false;
    for (std::size_t v = worst; v + 1 < views.size(); ++v) views[v] = views[v + 1];
    views.pop_back();
  }
}

}  // namespace detail

struct SilhouetteTriangulation {
  double max_view_error_px = 2.0;  // a view further than this from the refined centre is dropped
  LevenbergMarquardtOptions solver{.max_iterations = 10, .relative_tolerance = 1e-8, .hessian_at_solution = true};

  bool operator()(const RigGeometry& rig, const SphereViews& views, double radius, TriangulatedSphere& out) const {
    Eigen::Vector3d X;  // each solve starts where the last one ended
    if (!detail::triangulate_linear(rig, views, X)) return false;
    return detail::solve_dropping_worst(views, max_view_error_px, out, [&](const SphereViews& kept, TriangulatedSphere& o) {
      detail::CentreLeastSquares problem(rig, kept, radius);
      Eigen::Matrix3d H;
      for (int pass = 0; pass < 2; ++pass) {  // the silhouette offsets at the start, then at the end
        if (!problem.set_offsets(X)) return false;
        if (!std::isfinite(levenberg_marquardt(X, problem, H, solver).cost)) return false;
      }
      // The second pass starts where the first ended and moves the centre little: its
      // offsets stand for the model's at its end (test_rig's figures are the same to the
      // last printed digit as with the offsets worked out again).
      Eigen::Vector3d g;
      if (!solver.hessian_at_solution && !problem.linearize(X, H, g)) return false;
      return detail::finish_sphere(problem, kept, X, H, o);
    });
  }
};

struct PairwiseMidpoint {
  double max_view_error_px = 2.0;

  bool operator()(const RigGeometry& rig, const SphereViews& views, double radius, TriangulatedSphere& out) const {
    return detail::solve_dropping_worst(views, max_view_error_px, out, [&](const SphereViews& kept, TriangulatedSphere& o) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int pairs = 0;
      for (std::size_t i = 0; i < kept.size(); ++i)
        for (std::size_t j = i + 1; j < kept.size(); ++j) {
          Eigen::Vector3d m;
          if (!midpoint(rig, kept[i], kept[j], m)) continue;
          sum += m;
          ++pairs;
        }
      return pairs > 0 && detail::finish_sphere(rig, kept, radius, sum / pairs, o);
    });
  }

 private:
  // The midpoint of the closest points of the rays through two blob centres.
  static bool midpoint(const RigGeometry& rig, const SphereView& a, const SphereView& b, Eigen::Vector3d& m) {
    const Eigen::Vector3d oa = rig.centre(a.camera), ob = rig.centre(b.camera);
    const Eigen::Vector3d da =
        rig.camera(a.camera).T_camera_rig().linear().transpose() * Eigen::Vector3d(a.normalised.x(), a.normalised.y(), 1.0).normalized();
    const Eigen::Vector3d db =
        rig.camera(b.camera).T_camera_rig().linear().transpose() * Eigen::Vector3d(b.normalised.x(), b.normalised.y(), 1.0).normalized();
    const Eigen::Vector3d w = oa - ob;
    const double B = da.dot(db), D = da.dot(w), E = db.dot(w);
    const double den = 1.0 - B * B;  // unit directions
    if (den < 1e-9) return false;    // parallel rays
    const double s = (B * E - D) / den, t = (E - B * D) / den;
    if (s <= 0.0 || t <= 0.0) return false;  // behind a camera
    m = 0.5 * ((oa + s * da) + (ob + t * db));
    return true;
  }
};

}  // namespace otrack
