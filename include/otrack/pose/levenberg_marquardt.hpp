#pragma once
// Levenberg-Marquardt: the one nonlinear least-squares solver behind the sphere pose, the
// planar pose and the rig calibration.
//
// A problem over parameters X provides
//   double cost(const X&)                          sum of squared residuals, +inf where the
//                                                  model breaks down (a point behind the camera)
//   bool linearize(const X&, Hessian& H, Gradient& g)   J^T J and J^T r at x (false: cannot)
//   X moved(const X&, const Gradient& dx)          x after the step dx
// with the types Hessian and Gradient (fixed-size for a pose: no allocation per call).
//
// refine_pose() wraps a pose's residual function as such a problem, with a central-difference
// Jacobian in otrack's pose tangent (core/se3.hpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/se3.hpp>

namespace otrack {

struct LevenbergMarquardtOptions {
  int max_iterations = 30;
  double initial_damping = 1e-4;      // lambda: H_ii <- H_ii (1 + lambda)
  int max_tries = 10;                 // damping raised tenfold per rejected step, this often
  double relative_tolerance = 1e-10;  // stop when a step lowers the cost by less than this share
                                      // (1e-12 cost the sphere pose ~15 % for nothing visible)
  bool hessian_at_solution = false;   // relinearize at the solution if the last step moved it
};

struct LevenbergMarquardtResult {
  double cost = std::numeric_limits<double>::infinity();  // at the solution
  int iterations = 0;                                      // steps taken
};

// Refines x in place. `H` ends as the normal matrix of the last linearization (of the
// solution itself with hessian_at_solution), for a covariance.
template <class X, class Problem>
LevenbergMarquardtResult levenberg_marquardt(X& x, Problem& problem, typename Problem::Hessian& H,
                                             const LevenbergMarquardtOptions& options = {}) {
  using Gradient = typename Problem::Gradient;
  LevenbergMarquardtResult result;
  result.cost = problem.cost(x);
  if (!std::isfinite(result.cost)) return result;
  Gradient g;
  double lambda = options.initial_damping;
  bool linearized_here = false;
  for (; result.iterations < options.max_iterations; ++result.iterations) {
    if (!problem.linearize(x, H, g)) {
      result.cost = std::numeric_limits<double>::infinity();
      return result;
    }
    linearized_here = true;
    bool improved = false, converged = false;
    for (int tries = 0; tries < options.max_tries && !improved; ++tries) {
      typename Problem::Hessian A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-9);
      const Gradient dx = A.ldlt().solve(-g);
      X next = problem.moved(x, dx);
      const double next_cost = problem.cost(next);
      if (next_cost < result.cost) {
        converged = result.cost - next_cost <= options.relative_tolerance * (1.0 + result.cost) ||
                    dx.template lpNorm<Eigen::Infinity>() < 1e-12;
        x = std::move(next);
        result.cost = next_cost;
        lambda = std::max(lambda * 0.1, 1e-12);
        improved = true;
        linearized_here = false;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;  // at a minimum, to the precision the cost can be evaluated
    if (converged) {
      ++result.iterations;
      break;
    }
  }
  if (options.hessian_at_solution && !linearized_here && !problem.linearize(x, H, g))
    result.cost = std::numeric_limits<double>::infinity();
  return result;
}

namespace detail {

// A pose problem from a residual function `bool residuals(const Isometry3d&, R& r)`, with at
// most MaxResiduals residuals; the Jacobian by central differences (1e-4 mm, 1e-7 rad).
template <int MaxResiduals, class ResidualFn>
class PoseLeastSquares {
 public:
  using Residuals = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, MaxResiduals, 1>;
  using Hessian = Eigen::Matrix<double, 6, 6>;
  using Gradient = PoseIncrement;

  explicit PoseLeastSquares(ResidualFn& residuals) : residuals_(residuals) {}

  double cost(const Eigen::Isometry3d& T) {
    return residuals_(T, r_) ? r_.squaredNorm() : std::numeric_limits<double>::infinity();
  }
  bool linearize(const Eigen::Isometry3d& T, Hessian& H, Gradient& g) {
    if (!residuals_(T, r_)) return false;
    J_.resize(r_.size(), 6);
    for (int p = 0; p < 6; ++p) {
      PoseIncrement d = PoseIncrement::Zero();
      d[p] = p < 3 ? 1e-4 : 1e-7;
      if (!residuals_(apply_increment(d, T), plus_) || !residuals_(apply_increment(-d, T), minus_)) return false;
      J_.col(p) = (plus_ - minus_) / (2.0 * d[p]);
    }
    H = J_.transpose() * J_;
    g = J_.transpose() * r_;
    return true;
  }
  static Eigen::Isometry3d moved(const Eigen::Isometry3d& T, const Gradient& d) { return apply_increment(d, T); }

 private:
  ResidualFn& residuals_;
  Residuals r_, plus_, minus_;
  Eigen::Matrix<double, Eigen::Dynamic, 6, 0, MaxResiduals, 6> J_;
};

}  // namespace detail

// Refines the pose T against `residuals(T, r)` (predicted minus measured, at most
// MaxResiduals of them; false where the model breaks down). JtJ receives the normal matrix
// (see levenberg_marquardt). No heap allocation.
template <int MaxResiduals, class ResidualFn>
LevenbergMarquardtResult refine_pose(Eigen::Isometry3d& T, ResidualFn&& residuals, Eigen::Matrix<double, 6, 6>& JtJ,
                                     const LevenbergMarquardtOptions& options = {}) {
  detail::PoseLeastSquares<MaxResiduals, std::remove_reference_t<ResidualFn>> problem(residuals);
  return levenberg_marquardt(T, problem, JtJ, options);
}

// The covariance of a pose fitted to `points` image points with normal matrix JtJ (pixel
// residuals): (J^T J)^-1 sigma^2 in the pose tangent, sigma the residual noise corrected for
// the 6 degrees of freedom the fit absorbed, at least `floor_px` (the assumed point noise).
inline Eigen::Matrix<double, 6, 6> pose_covariance(const Eigen::Matrix<double, 6, 6>& JtJ, double rms_px,
                                                   std::size_t points, double floor_px) {
  const double n = static_cast<double>(points);
  const double sigma = std::max(floor_px, rms_px * std::sqrt(2.0 * n / std::max(1.0, 2.0 * n - 6.0)));
  using M6 = Eigen::Matrix<double, 6, 6>;
  return (JtJ + 1e-12 * M6::Identity()).ldlt().solve(M6::Identity()) * (sigma * sigma);
}

}  // namespace otrack
