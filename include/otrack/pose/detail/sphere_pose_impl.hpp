#pragma once
// The definitions behind otrack/pose/sphere_pose.hpp: inline in the header-only library,
// compiled once into otrack::compiled otherwise (core/config.hpp).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <otrack/pose/levenberg_marquardt.hpp>
#include <otrack/pose/rigid_fit.hpp>
#include <otrack/pose/sphere_image.hpp>
#include <otrack/pose/sphere_pose.hpp>

namespace otrack {

OTRACK_INLINE SpherePose::SpherePose(const Tool& tool, const CameraModel& camera, SpherePoseOptions options)
    : camera_(camera), options_(options), radius_(tool.spheres.radius), tip_(tool.tip) {
  if (tool.kind != MarkerKind::spheres)
    throw std::invalid_argument("otrack::SpherePose: tool '" + tool.name + "' does not carry spheres");
  n_ = tool.spheres.points.size();
  if (n_ < 3 || n_ > kMaxSpheres)
    throw std::invalid_argument("otrack::SpherePose: tool '" + tool.name + "' has " + std::to_string(n_) +
                                " spheres; 3 to 16 are supported (4 or more recommended)");
  if (radius_ <= 0.0) throw std::invalid_argument("otrack::SpherePose: sphere radius must be positive");
  if (!tool.spheres.colors.empty())
    throw std::invalid_argument("otrack::SpherePose: tool '" + tool.name +
                                "' tells its spheres apart by colour (`colors`), which the one-camera sphere method "
                                "does not yet do; track it with a rig (otrack::rig_sphere_tracker), or give one `color`");
  for (std::size_t i = 0; i < n_; ++i) points_[i] = tool.spheres.points[i];
  for (std::size_t i = 0; i < n_; ++i)
    for (std::size_t j = 0; j < n_; ++j) dist_[i][j] = (points_[i] - points_[j]).norm();
}

OTRACK_INLINE ToolPose SpherePose::process(const BlobObservations& obs) {
  if (obs.stamp.bad_frame) return ToolPose::lost(obs.stamp, LostReason::bad_frame);
  if (obs.blobs.empty()) return ToolPose::lost(obs.stamp, LostReason::no_markers);
  gather_candidates(obs);
  if (m_ < n_) return ToolPose::lost(obs.stamp, LostReason::too_few_markers, static_cast<int>(m_));

  best_ = Solution{};
  second_rms_ = std::numeric_limits<double>::infinity();
  refined_ = 0;
  std::array<int, kMaxSpheres> assign{};
  std::array<bool, kMaxBlobs> used{};
  search(0, assign, used);
  if (!best_.valid) return ToolPose::lost(obs.stamp, LostReason::no_consistent_match, static_cast<int>(m_));
  return accept(obs.stamp);
}

OTRACK_INLINE void SpherePose::gather_candidates(const BlobObservations& obs) {
  m_ = 0;
  const double f = std::sqrt(camera_.fx() * camera_.fy());
  const double r_max =
      f * radius_ /
      std::sqrt(std::max(1.0, options_.min_depth_mm * options_.min_depth_mm - radius_ * radius_));
  const double r_min = f * radius_ / options_.max_depth_mm;
  for (const Blob& b : obs.blobs) {
    if (b.roundness < options_.min_roundness || b.fill < options_.min_fill ||
        b.kurtosis > options_.max_kurtosis)
      continue;
    if (b.radius < r_min * (1.0 - options_.size_tolerance) ||
        b.radius > r_max * (1.0 + options_.size_tolerance))
      continue;
    if (m_ == options_.max_candidates || m_ == kMaxBlobs) break;
    Candidate& c = cand_[m_++];
    c.px = b.centroid;
    c.radius_px = b.radius;
    const double depth = radius_ / std::sin(std::atan(b.radius / f));  // distance to the centre
    c.point = camera_.ray(b.centroid) * depth;
  }
}

OTRACK_INLINE void SpherePose::search(std::size_t k, std::array<int, kMaxSpheres>& assign,
                                      std::array<bool, kMaxBlobs>& used) {
  if (refined_ >= options_.max_assignments) return;
  if (k == n_) {
    evaluate(assign);
    return;
  }
  for (std::size_t c = 0; c < m_; ++c) {
    if (used[c]) continue;
    bool fits = true;
    for (std::size_t j = 0; j < k && fits; ++j) {
      const double measured = (cand_[c].point - cand_[static_cast<std::size_t>(assign[j])].point).norm();
      const double expected = dist_[k][j];
      fits = std::abs(measured - expected) <=
             options_.distance_tolerance_mm + options_.distance_tolerance * expected;
    }
    if (!fits) continue;
    used[c] = true;
    assign[k] = static_cast<int>(c);
    search(k + 1, assign, used);
    used[c] = false;
  }
}

OTRACK_INLINE bool SpherePose::residuals(const Eigen::Isometry3d& T,
                                         const std::array<int, kMaxSpheres>& assign, Residuals& r) const {
  r.resize(static_cast<Eigen::Index>(2 * n_));
  for (std::size_t i = 0; i < n_; ++i) {
    SphereImage img;
    if (!sphere_image(camera_, T * points_[i], radius_, img)) return false;
    const Eigen::Vector2d e = img.centre_px + offset_[i] - cand_[static_cast<std::size_t>(assign[i])].px;
    r.segment<2>(static_cast<Eigen::Index>(2 * i)) = e;
  }
  return true;
}

OTRACK_INLINE double SpherePose::refine(Eigen::Isometry3d& T, const std::array<int, kMaxSpheres>& assign,
                                        Eigen::Matrix<double, 6, 6>& JtJ, int iterations) const {
  const auto r = [&](const Eigen::Isometry3d& pose, Residuals& out) { return residuals(pose, assign, out); };
  return refine_pose<2 * kMaxSpheres>(T, r, JtJ, {.max_iterations = iterations}).cost;
}

OTRACK_INLINE void SpherePose::evaluate(const std::array<int, kMaxSpheres>& assign) {
  ++refined_;
  std::array<Eigen::Vector3d, kMaxSpheres> measured;
  measured.fill(Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < n_; ++i) measured[i] = cand_[static_cast<std::size_t>(assign[i])].point;
  Eigen::Isometry3d T = detail::fit_rigid<kMaxSpheres>(points_.data(), measured.data(), n_);

  Eigen::Matrix<double, 6, 6> JtJ;
  for (std::size_t i = 0; i < n_; ++i) offset_[i].setZero();
  double cost = refine(T, assign, JtJ, 30);
  if (!std::isfinite(cost)) return;
  // Only a candidate that could win pays for the distortion's centroid shift.
  if (camera_.has_distortion() && std::sqrt(cost / static_cast<double>(n_)) < 4.0 * options_.max_rms_px) {
    for (std::size_t i = 0; i < n_; ++i) {
      SphereImage img;
      sphere_image(camera_, T * points_[i], radius_, img);
      offset_[i] = distorted_centroid(camera_, img) - img.centre_px;
    }
    cost = refine(T, assign, JtJ, 10);
    if (!std::isfinite(cost)) return;
  }
  const double rms = std::sqrt(cost / static_cast<double>(n_));
  if (rms < best_.rms) {
    second_rms_ = best_.rms;
    best_.valid = true;
    best_.rms = rms;
    best_.T = T;
    best_.assign = assign;
    best_.JtJ = JtJ;
    best_.max_residual = 0.0;
    Residuals r;
    residuals(T, assign, r);
    for (std::size_t i = 0; i < n_; ++i)
      best_.max_residual =
          std::max(best_.max_residual, r.segment<2>(static_cast<Eigen::Index>(2 * i)).norm());
  } else if (rms < second_rms_) {
    second_rms_ = rms;
  }
}

OTRACK_INLINE ToolPose SpherePose::accept(const Stamp& stamp) const {
  const int used = static_cast<int>(n_);
  if (best_.rms > options_.max_rms_px || best_.max_residual > options_.max_residual_px)
    return ToolPose::lost(stamp, LostReason::reprojection_error, used);
  for (std::size_t i = 0; i < n_; ++i) {
    const Eigen::Vector3d c = best_.T * points_[i];
    const double depth = c.norm();
    if (depth < options_.min_depth_mm || depth > options_.max_depth_mm)
      return ToolPose::lost(stamp, LostReason::implausible_pose, used);
    SphereImage img;
    sphere_image(camera_, c, radius_, img);
    const double blob_r = cand_[static_cast<std::size_t>(best_.assign[i])].radius_px;
    if (std::abs(blob_r - img.radius_px) > options_.size_tolerance * img.radius_px)
      return ToolPose::lost(stamp, LostReason::implausible_pose, used);  // a part-hidden sphere
  }
  // Two different assignments that fit about equally well: do not guess.
  if (second_rms_ < options_.max_rms_px &&
      second_rms_ < options_.ambiguity_ratio * std::max(best_.rms, options_.pixel_sigma))
    return ToolPose::lost(stamp, LostReason::ambiguous, used);

  return ToolPose::tracked_pose(stamp, best_.T, tip_, used, best_.rms,
                                pose_covariance(best_.JtJ, best_.rms, n_, options_.pixel_sigma));
}

}  // namespace otrack
