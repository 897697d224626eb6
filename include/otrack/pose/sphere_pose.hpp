#pragma once
// The pose of a tool carrying alike spheres, from blobs: which blob is which sphere,
// then a pose refined on the silhouette model, then checks that refuse to invent one.
//
// 1. Candidates: blobs round and full enough, whose size a sphere of the tool's radius can
//    have inside the working range (a patch of the right colour that cannot be a sphere is
//    dropped here: the JHU tracker's failure).
// 2. Each candidate's size gives its depth, so each blob is a rough 3-D point. Assignments
//    of blobs to spheres are enumerated depth-first and pruned as soon as a pairwise
//    distance disagrees with the tool's geometry (this is RANSAC's job when there are more
//    blobs than spheres, done exhaustively because the pruning makes it cheap).
// 3. Every surviving assignment gets a rigid fit of those 3-D points, then Levenberg-
//    Marquardt on the reprojection of the silhouette centres (sphere_image.hpp), so the
//    perspective bias of sphere centroids is modelled, not ignored.
// 4. The best is kept only if its RMS and every residual and blob size are within bounds
//    and no other assignment explains the image nearly as well; otherwise: lost, and why.
//
// Everything is fixed-size: no heap allocation per frame.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/observations.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/pose/levenberg_marquardt.hpp>
#include <otrack/pose/rigid_fit.hpp>
#include <otrack/pose/sphere_image.hpp>

namespace otrack {

struct SpherePoseOptions {
  double min_depth_mm = 100.0;         // working range, distance of the tool's spheres
  double max_depth_mm = 2000.0;
  double min_roundness = 0.6;          // blob shape bounds (Blob::roundness, Blob::fill)
  double min_fill = 0.8;
  // Blob::kurtosis: a sphere's image is an ellipse (4/3); a square patch is 1.4, a sphere
  // cut to half by an edge 1.37 (its centroid would be off).
  double max_kurtosis = 1.36;
  double size_tolerance = 0.25;        // blob radius vs the sphere's predicted image radius
  double distance_tolerance = 0.2;     // relative, pairwise distances from blob sizes
  double distance_tolerance_mm = 12.0;
  double max_rms_px = 1.0;             // accepted RMS reprojection error
  double max_residual_px = 2.5;        // accepted error of any one sphere
  double ambiguity_ratio = 3.0;        // a runner-up this close (RMS ratio) makes it ambiguous
  double pixel_sigma = 0.2;            // centroid noise assumed for the covariance
  std::size_t max_candidates = 16;
  std::size_t max_assignments = 64;    // refined assignments per frame, at most
};

class SpherePose {
 public:
  static constexpr std::size_t kMaxSpheres = 16;

  SpherePose(const Tool& tool, const CameraModel& camera, SpherePoseOptions options = {})
      : camera_(camera), options_(options), radius_(tool.spheres.radius), tip_(tool.tip) {
    if (tool.kind != MarkerKind::spheres)
      throw std::invalid_argument("otrack::SpherePose: tool '" + tool.name + "' does not carry spheres");
    n_ = tool.spheres.points.size();
    if (n_ < 3 || n_ > kMaxSpheres)
      throw std::invalid_argument("otrack::SpherePose: tool '" + tool.name + "' has " + std::to_string(n_) +
                                  " spheres; 3 to 16 are supported (4 or more recommended)");
    if (radius_ <= 0.0) throw std::invalid_argument("otrack::SpherePose: sphere radius must be positive");
    for (std::size_t i = 0; i < n_; ++i) points_[i] = tool.spheres.points[i];
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t j = 0; j < n_; ++j) dist_[i][j] = (points_[i] - points_[j]).norm();
  }

  [[nodiscard]] const SpherePoseOptions& options() const { return options_; }
  SpherePoseOptions& options() { return options_; }
  [[nodiscard]] std::size_t sphere_count() const { return n_; }

  ToolPose process(const BlobObservations& obs) {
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

 private:
  struct Candidate {
    Eigen::Vector2d px;
    double radius_px;
    Eigen::Vector3d point;  // rough 3-D centre from the blob's size (camera frame)
  };
  struct Solution {
    bool valid = false;
    double rms = std::numeric_limits<double>::infinity();
    double max_residual = 0.0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    std::array<int, kMaxSpheres> assign{};
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Identity();
  };
  using Residuals = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * kMaxSpheres, 1>;

  void gather_candidates(const BlobObservations& obs) {
    m_ = 0;
    const double f = std::sqrt(camera_.fx() * camera_.fy());
    const double r_max = f * radius_ / std::sqrt(std::max(1.0, options_.min_depth_mm * options_.min_depth_mm - radius_ * radius_));
    const double r_min = f * radius_ / options_.max_depth_mm;
    for (const Blob& b : obs.blobs) {
      if (b.roundness < options_.min_roundness || b.fill < options_.min_fill || b.kurtosis > options_.max_kurtosis) continue;
      if (b.radius < r_min * (1.0 - options_.size_tolerance) || b.radius > r_max * (1.0 + options_.size_tolerance))
        continue;
      if (m_ == options_.max_candidates || m_ == kMaxBlobs) break;
      Candidate& c = cand_[m_++];
      c.px = b.centroid;
      c.radius_px = b.radius;
      const double depth = radius_ / std::sin(std::atan(b.radius / f));  // distance to the centre
      c.point = camera_.ray(b.centroid) * depth;
    }
  }

  // Depth-first over spheres; a blob is tried for sphere k only if its distances to the
  // blobs already chosen match the tool's.
  void search(std::size_t k, std::array<int, kMaxSpheres>& assign, std::array<bool, kMaxBlobs>& used) {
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
        fits = std::abs(measured - expected) <= options_.distance_tolerance_mm + options_.distance_tolerance * expected;
      }
      if (!fits) continue;
      used[c] = true;
      assign[k] = static_cast<int>(c);
      search(k + 1, assign, used);
      used[c] = false;
    }
  }

  // Predicted minus measured centroids; offset_ holds the distortion's centroid shift.
  bool residuals(const Eigen::Isometry3d& T, const std::array<int, kMaxSpheres>& assign, Residuals& r) const {
    r.resize(static_cast<Eigen::Index>(2 * n_));
    for (std::size_t i = 0; i < n_; ++i) {
      SphereImage img;
      if (!sphere_image(camera_, T * points_[i], radius_, img)) return false;
      const Eigen::Vector2d e = img.centre_px + offset_[i] - cand_[static_cast<std::size_t>(assign[i])].px;
      r.segment<2>(static_cast<Eigen::Index>(2 * i)) = e;
    }
    return true;
  }

  // The pose refined for one assignment (a handful of spheres: a numeric Jacobian is cheap).
  // Returns the final cost (sum of squares), infinity if the model breaks down.
  double refine(Eigen::Isometry3d& T, const std::array<int, kMaxSpheres>& assign, Eigen::Matrix<double, 6, 6>& JtJ,
                int iterations) const {
    const auto r = [&](const Eigen::Isometry3d& pose, Residuals& out) { return residuals(pose, assign, out); };
    return refine_pose<2 * kMaxSpheres>(T, r, JtJ, {.max_iterations = iterations}).cost;
  }

  void evaluate(const std::array<int, kMaxSpheres>& assign) {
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
        best_.max_residual = std::max(best_.max_residual, r.segment<2>(static_cast<Eigen::Index>(2 * i)).norm());
    } else if (rms < second_rms_) {
      second_rms_ = rms;
    }
  }

  ToolPose accept(const Stamp& stamp) const {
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
    if (second_rms_ < options_.max_rms_px && second_rms_ < options_.ambiguity_ratio * std::max(best_.rms, options_.pixel_sigma))
      return ToolPose::lost(stamp, LostReason::ambiguous, used);

    return ToolPose::tracked_pose(stamp, best_.T, tip_, used, best_.rms,
                                  pose_covariance(best_.JtJ, best_.rms, n_, options_.pixel_sigma));
  }

  CameraModel camera_;
  SpherePoseOptions options_;
  double radius_;
  Eigen::Vector3d tip_;
  std::size_t n_ = 0;
  std::array<Eigen::Vector3d, kMaxSpheres> points_{};
  std::array<std::array<double, kMaxSpheres>, kMaxSpheres> dist_{};

  // Per-frame scratch, kept in the stage so that a frame needs no allocation.
  std::array<Candidate, kMaxBlobs> cand_{};
  std::array<Eigen::Vector2d, kMaxSpheres> offset_{};
  std::size_t m_ = 0;
  Solution best_;
  double second_rms_ = 0.0;
  std::size_t refined_ = 0;
};
static_assert(PoseEstimator<SpherePose, BlobObservations>);
static_assert(!std::is_polymorphic_v<SpherePose>);

}  // namespace otrack
