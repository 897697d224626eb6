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
#include <string_view>
#include <tuple>

#include <Eigen/Core>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/config.hpp>
#include <otrack/core/observations.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/pose/sphere_image.hpp>

namespace otrack {

struct SpherePoseOptions {
  double min_depth_mm = 100.0;  // working range, distance of the tool's spheres
  double max_depth_mm = 2000.0;
  double min_roundness = 0.6;  // blob shape bounds (Blob::roundness, Blob::fill)
  double min_fill = 0.8;
  // Blob::kurtosis: a sphere's image is an ellipse (4/3); a square patch is 1.4, a sphere
  // cut to half by an edge 1.37 (its centroid would be off).
  double max_kurtosis = 1.36;
  double size_tolerance = 0.25;     // blob radius vs the sphere's predicted image radius
  double distance_tolerance = 0.2;  // relative, pairwise distances from blob sizes
  double distance_tolerance_mm = 12.0;
  double max_rms_px = 1.0;       // accepted RMS reprojection error
  double max_residual_px = 2.5;  // accepted error of any one sphere
  double ambiguity_ratio = 3.0;  // a runner-up this close (RMS ratio) makes it ambiguous
  double pixel_sigma = 0.2;      // centroid noise assumed for the covariance
  std::size_t max_candidates = 16;
  std::size_t max_assignments = 64;  // refined assignments per frame, at most
};

class SpherePose {
 public:
  static constexpr std::size_t kMaxSpheres = 16;

  SpherePose(const Tool& tool, const CameraModel& camera, SpherePoseOptions options = {});

  [[nodiscard]] const SpherePoseOptions& options() const { return options_; }
  SpherePoseOptions& options() { return options_; }
  [[nodiscard]] std::size_t sphere_count() const { return n_; }

  // Parameters by name (core/parameters.hpp): pose.max_rms_px, ...
  static constexpr std::string_view stage_name = "pose";
  static constexpr auto parameters() {
    using P = SpherePose;
    return std::tuple{
        param<P>("min_depth_mm", [](P& p) -> double& { return p.options_.min_depth_mm; }, {1.0, 1e5},
                 "nearest distance of the spheres accepted (mm)"),
        param<P>("max_depth_mm", [](P& p) -> double& { return p.options_.max_depth_mm; }, {1.0, 1e5},
                 "farthest distance of the spheres accepted (mm)"),
        param<P>("min_roundness", [](P& p) -> double& { return p.options_.min_roundness; }, {0.0, 1.0},
                 "a blob taken for a sphere: minor / major axis, at least (blobs.* is what is extracted)"),
        param<P>("min_fill", [](P& p) -> double& { return p.options_.min_fill; }, {0.0, 1.0},
                 "a blob taken for a sphere: area / area of its moment ellipse, at least"),
        param<P>("max_kurtosis", [](P& p) -> double& { return p.options_.max_kurtosis; }, {0.0, 1e9},
                 "a blob taken for a sphere: kurtosis, at most (an ellipse: 4/3, a square 1.4)"),
        param<P>("size_tolerance", [](P& p) -> double& { return p.options_.size_tolerance; }, {0.0, 10.0},
                 "blob radius against the sphere's predicted image radius (relative)"),
        param<P>("distance_tolerance", [](P& p) -> double& { return p.options_.distance_tolerance; }, {0.0, 10.0},
                 "pairwise distances estimated from blob sizes (relative)"),
        param<P>("distance_tolerance_mm", [](P& p) -> double& { return p.options_.distance_tolerance_mm; },
                 {0.0, 1000.0}, "pairwise distances estimated from blob sizes (mm, added)"),
        param<P>("max_rms_px", [](P& p) -> double& { return p.options_.max_rms_px; }, {0.0, 100.0},
                 "accepted RMS reprojection error (px)"),
        param<P>("max_residual_px", [](P& p) -> double& { return p.options_.max_residual_px; }, {0.0, 100.0},
                 "accepted reprojection error of any one sphere (px)"),
        param<P>("ambiguity_ratio", [](P& p) -> double& { return p.options_.ambiguity_ratio; }, {1.0, 100.0},
                 "a runner-up within this RMS ratio makes the pose ambiguous (lost)"),
        param<P>("pixel_sigma", [](P& p) -> double& { return p.options_.pixel_sigma; }, {1e-3, 100.0},
                 "centroid noise assumed for the pose covariance (px)"),
        param<P>("max_candidates", [](P& p) -> std::size_t& { return p.options_.max_candidates; }, {3, 64},
                 "blobs considered per frame, at most"),
        param<P>("max_assignments", [](P& p) -> std::size_t& { return p.options_.max_assignments; }, {1, 100000},
                 "sphere assignments refined per frame, at most")};
  }
  void parameters_changed() const {
    if (options_.min_depth_mm >= options_.max_depth_mm) throw std::invalid_argument("min_depth_mm is not below max_depth_mm");
  }

  ToolPose process(const BlobObservations& obs);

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

  void gather_candidates(const BlobObservations& obs);

  // Depth-first over spheres; a blob is tried for sphere k only if its distances to the
  // blobs already chosen match the tool's.
  void search(std::size_t k, std::array<int, kMaxSpheres>& assign, std::array<bool, kMaxBlobs>& used);

  // Predicted minus measured centroids; offset_ holds the distortion's centroid shift.
  bool residuals(const Eigen::Isometry3d& T, const std::array<int, kMaxSpheres>& assign, Residuals& r) const;

  // The pose refined for one assignment (a handful of spheres: a numeric Jacobian is cheap).
  // Returns the final cost (sum of squares), infinity if the model breaks down.
  double refine(Eigen::Isometry3d& T, const std::array<int, kMaxSpheres>& assign,
                Eigen::Matrix<double, 6, 6>& JtJ, int iterations) const;

  void evaluate(const std::array<int, kMaxSpheres>& assign);

  ToolPose accept(const Stamp& stamp) const;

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

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/pose/detail/sphere_pose_impl.hpp>
#endif
