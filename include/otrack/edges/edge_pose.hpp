#pragma once
// The pose that best explains the moving edges: iteratively reweighted Levenberg-Marquardt
// (the library's one LM, pose/levenberg_marquardt.hpp) on the distances from each found
// edge point to the projected model edge through its control point, with Tukey weights
// on a robust scale (the median absolute residual). ViSP's vpMbEdgeTracker minimises the
// same distances with the same weights (by Gauss-Newton on a virtual visual servo).
//
// The status is honest: too few points found, too few that agree, a poor fit, or a pose the
// edges leave loose (a shaft alone does not fix the turn about its axis) is `lost` with its
// reason, never a pose.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/edges/moving_edges.hpp>
#include <otrack/edges/visible_edges.hpp>
#include <otrack/pose/levenberg_marquardt.hpp>
#include <otrack/pose/projection_jacobian.hpp>

namespace otrack {

struct EdgePoseOptions {
  int irls_rounds = 3;             // weights re-estimated this often
  double tukey_c = 4.685;          // in robust sigmas
  double min_sigma_px = 0.5;       // the robust scale's floor (below it, noise is not the error)
  double inlier_px = 2.0;          // a point agrees with the pose within this (and 2.5 sigma)
  int min_inliers = 24;
  double min_inlier_share = 0.4;   // of the control points that were searched
  double max_rms_px = 1.5;         // over the points that agree
  double max_tip_sigma_mm = 2.0;   // the tip's standard deviation from the covariance (3D)
  double point_noise_px = 0.35;    // the covariance's floor on the point noise
  // The outline of a curved part (a shaft) is found a little inside it: its shading falls
  // toward the outline, which tilts the step (0.15 px on the scenes' shaft). Its points
  // count this much against a sharp edge's (0.25: the tip's p95 error on the instrument
  // scenes went from 1.8 to 0.8 mm; 1: no difference made).
  double silhouette_weight = 0.25;
};

struct EdgeFit {
  Eigen::Isometry3d T_camera_tool = Eigen::Isometry3d::Identity();
  PoseCovariance covariance = PoseCovariance::Identity() * 1e6;
  int points = 0;      // control points searched
  int found = 0;       // with an edge found
  int inliers = 0;     // that agree with the fitted pose
  double rms_px = 0.0; // over those
  double tip_sigma_mm = 0.0;
  LostReason why = LostReason::none;
  [[nodiscard]] bool ok() const { return why == LostReason::none; }
};

inline constexpr int kMaxEdgeResiduals = 512;

namespace detail {

// n . (m - q): the distance of the found point m to the model edge projected through q.
inline bool edge_residual(const CameraModel& camera, const Eigen::Isometry3d& T, const ControlPoint& cp,
                          const Eigen::Vector2d& found, double& r) {
  const Eigen::Vector3d p = T * cp.p_tool;
  if (p.z() <= 1.0) return false;
  const Eigen::Vector2d q = camera.project(p);
  const Eigen::Vector2d d = camera.project(p + 1e-2 * (T.linear() * cp.dir_tool)) - q;
  const double len = d.norm();
  if (!(len > 1e-12)) return false;
  r = (found.x() - q.x()) * (-d.y() / len) + (found.y() - q.y()) * (d.x() / len);
  return true;
}

// Weighted point-to-line distances as a Levenberg-Marquardt problem with an analytic
// Jacobian (the line's normal held at each linearization): one projection per point and
// step, where central differences would take twelve.
struct EdgePoseProblem {
  using Hessian = Eigen::Matrix<double, 6, 6>;
  using Gradient = PoseIncrement;
  const CameraModel& camera;
  std::span<const ControlPoint> points;
  const std::vector<int>& use;
  const std::vector<Eigen::Vector2d>& found;
  const std::vector<double>& w;

  double cost(const Eigen::Isometry3d& T) const {
    double c = 0.0, r = 0.0;
    for (std::size_t k = 0; k < use.size(); ++k) {
      if (!edge_residual(camera, T, points[static_cast<std::size_t>(use[k])], found[k], r))
        return std::numeric_limits<double>::infinity();
      c += w[k] * r * r;
    }
    return c;
  }
  bool linearize(const Eigen::Isometry3d& T, Hessian& H, Gradient& g) const {
    H.setZero();
    g.setZero();
    Eigen::Matrix<double, 2, 6> J;
    for (std::size_t k = 0; k < use.size(); ++k) {
      const ControlPoint& cp = points[static_cast<std::size_t>(use[k])];
      const Eigen::Vector3d arm = T.linear() * cp.p_tool;
      const Eigen::Vector3d p = T.translation() + arm;
      if (p.z() <= 1.0) return false;
      const Eigen::Vector2d q = otrack::project_with_jacobian(camera, p, arm, J);
      const Eigen::Vector2d d = camera.project(p + 1e-2 * (T.linear() * cp.dir_tool)) - q;
      const double len = d.norm();
      if (!(len > 1e-12)) return false;
      const Eigen::Vector2d n(-d.y() / len, d.x() / len);
      const double r = n.dot(found[k] - q);
      const Eigen::Matrix<double, 1, 6> Jr = -n.transpose() * J;  // r = n . (m - q)
      H.noalias() += w[k] * Jr.transpose() * Jr;
      g.noalias() += w[k] * r * Jr.transpose();
    }
    return true;
  }
  static Eigen::Isometry3d moved(const Eigen::Isometry3d& T, const Gradient& d) { return apply_increment(d, T); }
};

inline double median_abs(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace detail

// What fit_edge_pose works with, kept by the caller (no allocation per frame once warm).
struct EdgeFitScratch {
  std::vector<int> use;                // the found points fitted (indices into the control points)
  std::vector<Eigen::Vector2d> found;  // where their edges were found
  std::vector<double> w, r, abs_r;     // weights, residuals, |residuals| (for the median)
};

// Fits T_camera_tool from T0 to the matches of `points`; `inlier` receives 1 for the points
// that agree. The tip (tool frame) sets the looseness check.
inline EdgeFit fit_edge_pose(const CameraModel& camera, const Eigen::Isometry3d& T0, std::span<const ControlPoint> points,
                             std::span<const EdgeMatch> matches, const Eigen::Vector3d& tip_tool, const EdgePoseOptions& o,
                             std::vector<std::uint8_t>& inlier, EdgeFitScratch& s) {
  EdgeFit fit;
  fit.T_camera_tool = T0;
  fit.points = static_cast<int>(points.size());
  inlier.assign(points.size(), 0);
  // The found points, at most kMaxEdgeResiduals (evenly thinned).
  std::vector<int>& use = s.use;
  std::vector<Eigen::Vector2d>& found = s.found;
  use.clear();
  found.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (matches[i].found) ++fit.found;
  const std::size_t stride = std::max<std::size_t>(1, (static_cast<std::size_t>(fit.found) + kMaxEdgeResiduals - 1) / kMaxEdgeResiduals);
  std::size_t seen = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!matches[i].found || seen++ % stride != 0) continue;
    use.push_back(static_cast<int>(i));
    found.push_back(points[i].pixel + matches[i].offset * points[i].normal);
  }
  const int n = static_cast<int>(use.size());
  if (n < std::max(o.min_inliers, 7)) {
    fit.why = LostReason::too_few_markers;
    return fit;
  }
  std::vector<double>& w = s.w;
  std::vector<double>& r = s.r;
  std::vector<double>& scratch = s.abs_r;
  w.assign(static_cast<std::size_t>(n), 1.0);
  r.assign(static_cast<std::size_t>(n), 0.0);
  const auto residuals_at = [&](const Eigen::Isometry3d& T) {
    for (int k = 0; k < n; ++k)
      if (!detail::edge_residual(camera, T, points[static_cast<std::size_t>(use[static_cast<std::size_t>(k)])],
                                 found[static_cast<std::size_t>(k)], r[static_cast<std::size_t>(k)]))
        return false;
    return true;
  };
  Eigen::Isometry3d T = T0;
  Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Identity();
  double sigma = o.min_sigma_px;
  const auto reweigh = [&]() {
    scratch.resize(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) scratch[static_cast<std::size_t>(k)] = std::abs(r[static_cast<std::size_t>(k)]);
    sigma = std::max(o.min_sigma_px, 1.4826 * detail::median_abs(scratch));
    for (int k = 0; k < n; ++k) {
      const double u = r[static_cast<std::size_t>(k)] / (o.tukey_c * sigma);
      w[static_cast<std::size_t>(k)] = std::abs(u) < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
      if (points[static_cast<std::size_t>(use[static_cast<std::size_t>(k)])].silhouette) w[static_cast<std::size_t>(k)] *= o.silhouette_weight;
    }
  };
  if (!residuals_at(T)) {
    fit.why = LostReason::implausible_pose;
    return fit;
  }
  reweigh();
  LevenbergMarquardtOptions lm;
  lm.max_iterations = 10;
  lm.relative_tolerance = 1e-6;  // each round is reweighted anyway: 1e-10 cost 8 % of a frame for no change in the poses
  lm.hessian_at_solution = true;
  const detail::EdgePoseProblem problem{camera, points, use, found, w};
  for (int round = 0; round < o.irls_rounds; ++round) {
    const LevenbergMarquardtResult res = levenberg_marquardt(T, problem, JtJ, lm);
    if (!std::isfinite(res.cost) || !residuals_at(T)) {
      fit.why = LostReason::implausible_pose;
      return fit;
    }
    reweigh();
  }
  fit.T_camera_tool = T;
  // Agreement: within inlier_px and 2.5 robust sigmas.
  const double gate = std::min(o.inlier_px, 2.5 * sigma);
  double ss = 0.0;
  for (int k = 0; k < n; ++k) {
    const double rk = r[static_cast<std::size_t>(k)];
    if (std::abs(rk) > gate) continue;
    ++fit.inliers;
    ss += rk * rk;
    inlier[static_cast<std::size_t>(use[static_cast<std::size_t>(k)])] = 1;
  }
  // Points thinned out above take the verdict of the pose too.
  if (stride > 1)
    for (std::size_t i = 0; i < points.size(); ++i) {
      double ri = 0.0;
      if (matches[i].found && !inlier[i] &&
          detail::edge_residual(camera, T, points[i], points[i].pixel + matches[i].offset * points[i].normal, ri) &&
          std::abs(ri) <= gate)
        inlier[i] = 1;
    }
  fit.rms_px = fit.inliers > 0 ? std::sqrt(ss / fit.inliers) : 0.0;
  const double dof = std::max(1.0, static_cast<double>(fit.inliers) - 6.0);
  const double noise = std::max(o.point_noise_px, fit.rms_px * std::sqrt(fit.inliers / dof));
  fit.covariance = (JtJ + 1e-12 * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity()) *
                   (noise * noise);
  // The tip's spread: tip = t + R tip_tool moves by dt - [R tip_tool]x dr.
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>().setIdentity();
  J.rightCols<3>() = -skew(T.linear() * tip_tool);
  fit.tip_sigma_mm = std::sqrt(std::max(0.0, (J * fit.covariance * J.transpose()).trace()));
  if (fit.inliers < o.min_inliers || fit.inliers < o.min_inlier_share * fit.points)
    fit.why = LostReason::too_few_markers;
  else if (fit.rms_px > o.max_rms_px)
    fit.why = LostReason::reprojection_error;
  else if (!(fit.tip_sigma_mm <= o.max_tip_sigma_mm))
    fit.why = LostReason::uncertain;
  return fit;
}

// The same for a single fit (tests, one-off use): its own scratch.
inline EdgeFit fit_edge_pose(const CameraModel& camera, const Eigen::Isometry3d& T0, std::span<const ControlPoint> points,
                             std::span<const EdgeMatch> matches, const Eigen::Vector3d& tip_tool, const EdgePoseOptions& o,
                             std::vector<std::uint8_t>& inlier) {
  EdgeFitScratch s;
  return fit_edge_pose(camera, T0, points, matches, tip_tool, o, inlier, s);
}

}  // namespace otrack
