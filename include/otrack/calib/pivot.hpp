#pragma once
// Pivot calibration of a tool tip: the tool is rocked about its tip, held still in a
// divot, while the tracker records its poses T_ref_tool (T_camera_tool with a fixed camera).
// The tip stays put, so for every pose i
//     R_i * tip_tool + t_i = pivot_ref,
// three linear equations in the six unknowns (tip_tool, pivot_ref), solved by least squares
// over all poses, then refitted without the poses that do not fit (a bump, a slip, a
// tracking glitch).
//
// A low RMS proves little on its own: poses that all rotate about one axis leave the tip
// free to slide along that axis at no cost. So the poses must rotate enough in every
// direction, measured by rotation_spread_deg (below), or the calibration is refused.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <otrack/calib/calibration_error.hpp>
#include <otrack/calib/detail/pose_math.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

struct PivotOptions {
  // Refuse poses whose rotation spread (see PivotResult) is below this. 15 deg is about what
  // rocking the tool +-11 deg in a cone gives; the tip error grows as the spread shrinks.
  double min_rotation_spread_deg = 15.0;
  std::size_t min_poses = 10;
  // A pose is an outlier when its residual exceeds outlier_factor x the median residual and
  // outlier_floor_mm; at most max_rejected_fraction of the poses are dropped.
  bool reject_outliers = true;
  double outlier_factor = 3.0;
  double outlier_floor_mm = 0.1;
  double max_rejected_fraction = 0.25;
};

struct PivotResult {
  Eigen::Vector3d tip_tool = Eigen::Vector3d::Zero();   // the tip in the tool frame (mm)
  Eigen::Vector3d pivot_ref = Eigen::Vector3d::Zero();  // the fixed point in the reference frame (mm)
  double rms_mm = 0.0;                // RMS of |R_i tip + t_i - pivot| over the used poses
  double max_residual_mm = 0.0;       // over the used poses
  std::vector<double> residuals_mm;   // every input pose, under the final solution
  std::vector<std::size_t> rejected;  // indices of the poses left out as outliers
  std::size_t used_poses = 0;
  // How much the used poses rotate, for the direction they constrain least: with R the mean
  // rotation, s = smallest singular value of the stacked (R_i - R) / sqrt(n) is the RMS
  // displacement of a unit vector in that direction; reported as twice the rotation angle
  // that displaces a vector by s (2 x 2 asin(s / 2)), roughly the peak-to-peak swing. 0 for
  // poses that all turn about one axis.
  double rotation_spread_deg = 0.0;
};

namespace detail::calib {

inline double rotation_spread_deg(const std::vector<Eigen::Isometry3d>& poses, const std::vector<std::size_t>& use) {
  if (use.size() < 2) return 0.0;
  std::vector<Eigen::Matrix3d> Rs;
  for (std::size_t i : use) Rs.push_back(poses[i].linear());
  const Eigen::Matrix3d R_mean = mean_rotation(Rs);
  Eigen::MatrixXd M(3 * static_cast<long>(use.size()), 3);
  for (std::size_t k = 0; k < Rs.size(); ++k) M.block<3, 3>(3 * static_cast<long>(k), 0) = Rs[k] - R_mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M);
  const double s = svd.singularValues()(2) / std::sqrt(static_cast<double>(use.size()));
  if (s < 1e-9) return 0.0;  // rounding noise of rotations about one axis, not a spread
  return 2.0 * 2.0 * std::asin(std::min(1.0, s / 2.0)) * 180.0 / std::numbers::pi;
}

inline void solve_pivot(const std::vector<Eigen::Isometry3d>& poses, const std::vector<std::size_t>& use,
                        Eigen::Vector3d& tip, Eigen::Vector3d& pivot) {
  const long n = static_cast<long>(use.size());
  Eigen::MatrixXd A(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (long k = 0; k < n; ++k) {
    const Eigen::Isometry3d& T = poses[use[static_cast<std::size_t>(k)]];
    A.block<3, 3>(3 * k, 0) = T.linear();
    A.block<3, 3>(3 * k, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(3 * k) = -T.translation();
  }
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  tip = x.head<3>();
  pivot = x.tail<3>();
}

}  // namespace detail::calib

// Pivot calibration from poses T_ref_tool (mm). Throws CalibrationError when there are too
// few poses or they do not rotate enough to pin the tip down.
inline PivotResult pivot_calibrate(const std::vector<Eigen::Isometry3d>& T_ref_tool, const PivotOptions& options = {}) {
  namespace dc = detail::calib;
  const std::size_t n = T_ref_tool.size();
  if (n < std::max<std::size_t>(options.min_poses, 3))
    throw CalibrationError(detail::concat("pivot: ", std::to_string(n), " poses; at least ",
                                          std::to_string(std::max<std::size_t>(options.min_poses, 3)),
                                          " are needed (record the tool while rocking it about its tip)"));
  std::vector<std::size_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = i;

  const auto refuse_if_degenerate = [&](const std::vector<std::size_t>& use, const char* which) {
    const double spread = dc::rotation_spread_deg(T_ref_tool, use);
    if (spread < options.min_rotation_spread_deg)
      throw CalibrationError(detail::concat(
          "pivot: the ", which, " poses rotate ", dc::short_number(spread), " deg in their least-rotated direction (at least ",
          dc::short_number(options.min_rotation_spread_deg),
          " deg needed); with so little rotation a wrong tip fits nearly as well as the right one. "
          "Rock the tool further, in two directions (a cone around the tip), not about one axis"));
    return spread;
  };
  refuse_if_degenerate(all, "recorded");

  PivotResult r;
  std::vector<std::size_t> use = all;
  dc::solve_pivot(T_ref_tool, use, r.tip_tool, r.pivot_ref);
  const auto residuals = [&] {
    std::vector<double> e(n);
    for (std::size_t i = 0; i < n; ++i) e[i] = (T_ref_tool[i] * r.tip_tool - r.pivot_ref).norm();
    return e;
  };
  if (options.reject_outliers) {
    const auto max_drop = static_cast<std::size_t>(std::floor(static_cast<double>(n) * options.max_rejected_fraction));
    // Inliers are chosen afresh from all poses each round, so a pose wrongly dropped while
    // an outlier still skewed the fit comes back once the fit is clean.
    for (int round = 0; round < 10; ++round) {
      const std::vector<double> e = residuals();
      std::vector<double> used_e;
      for (std::size_t i : use) used_e.push_back(e[i]);
      const double limit = std::max(options.outlier_factor * dc::median(used_e), options.outlier_floor_mm);
      std::vector<std::size_t> order = all;
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return e[a] < e[b]; });
      std::size_t keep = n;
      while (keep > n - max_drop && e[order[keep - 1]] > limit) --keep;
      std::vector<std::size_t> next(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep));
      std::sort(next.begin(), next.end());
      if (next == use) break;
      use = std::move(next);
      dc::solve_pivot(T_ref_tool, use, r.tip_tool, r.pivot_ref);
    }
  }
  r.rotation_spread_deg = use.size() == n ? dc::rotation_spread_deg(T_ref_tool, use) : refuse_if_degenerate(use, "remaining");

  r.residuals_mm = residuals();
  double sum = 0.0;
  std::vector<bool> used(n, false);
  for (std::size_t i : use) {
    used[i] = true;
    sum += r.residuals_mm[i] * r.residuals_mm[i];
    r.max_residual_mm = std::max(r.max_residual_mm, r.residuals_mm[i]);
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!used[i]) r.rejected.push_back(i);
  r.used_poses = use.size();
  r.rms_mm = std::sqrt(sum / static_cast<double>(use.size()));
  return r;
}

}  // namespace otrack
