#pragma once
// The pose of a tool carrying planar markers, from their corners, without flips.
//
// 1. Every marker seen gives its two IPPE_SQUARE solutions (cv::solvePnPGeneric keeps
//    both: a planar square seen in perspective is explained by two poses, mirror images
//    about the line of sight, that differ little in reprojection when the marker is small
//    or faces the camera).
// 2. The two solutions of the marker with the largest image area, moved into the tool
//    frame, start a Levenberg-Marquardt refinement on every corner of every marker seen
//    (with the camera's distortion): two candidate tool poses. With markers in several
//    planes the wrong one stops fitting; with one plane both may fit.
// 3. The choice: candidates whose tips agree within `same_tip_mm` are one answer. Else the
//    prediction (the feedback: a filter after it, else its own last poses) picks the candidate nearer to
//    it when it is clearly nearer; without a usable prediction the reprojection-error
//    ratio must be at least `ambiguity_ratio`. When the prediction and a clear image
//    disagree, or neither decides, the pose is lost with LostReason::ambiguous: a flipped
//    pose is worse than none.
//
// Allocation: cv::solvePnPGeneric allocates its outputs (accepted); otrack's refinement
// and covariance are fixed-size.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/config.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/planar/marker_observations.hpp>
#include <otrack/planar/track_state.hpp>

namespace otrack {

struct PlanarPoseOptions {
  double max_rms_px = 1.5;           // accepted RMS reprojection error
  double ambiguity_ratio = 3.0;      // wrong / right RMS, needed when no prediction decides
  double same_tip_mm = 1.0;          // candidates this close at the tip are the same answer
  double prediction_max_deg = 20.0;  // a candidate farther than this from the prediction is not "near"
  double prediction_gap = 2.0;       // the far candidate must be this many times farther (rotation)
  double pixel_sigma = 0.1;          // corner noise (px): floor of the covariance and of the ambiguity test
  double min_depth_mm = 50.0;        // working range of the tool origin
  double max_depth_mm = 3000.0;
  int iterations = 20;  // Levenberg-Marquardt steps per candidate
};

class PlanarPose {
 public:
  static constexpr std::size_t kMaxCorners = 4 * kMaxToolMarkers;

  PlanarPose(const Tool& tool, const CameraModel& camera, PlanarPoseOptions options = {});

  [[nodiscard]] const PlanarPoseOptions& options() const { return options_; }
  PlanarPoseOptions& options() { return options_; }

  // Parameters by name (core/parameters.hpp): pose.max_rms_px, ...
  static constexpr std::string_view stage_name = "pose";
  static constexpr auto parameters() {
    using P = PlanarPose;
    return std::tuple{
        param<P>("max_rms_px", [](P& p) -> double& { return p.options_.max_rms_px; }, {0.0, 100.0},
                 "accepted RMS reprojection error of the corners (px)"),
        param<P>("ambiguity_ratio", [](P& p) -> double& { return p.options_.ambiguity_ratio; }, {1.0, 100.0},
                 "wrong / right RMS needed when no prediction decides"),
        param<P>("same_tip_mm", [](P& p) -> double& { return p.options_.same_tip_mm; }, {0.0, 1000.0},
                 "candidates this close at the tip are the same answer (mm)"),
        param<P>("prediction_max_deg", [](P& p) -> double& { return p.options_.prediction_max_deg; }, {0.0, 180.0},
                 "a candidate farther than this from the prediction is not near it (degrees)"),
        param<P>("prediction_gap", [](P& p) -> double& { return p.options_.prediction_gap; }, {1.0, 100.0},
                 "the far candidate must be this many times farther from the prediction"),
        param<P>("pixel_sigma", [](P& p) -> double& { return p.options_.pixel_sigma; }, {1e-3, 100.0},
                 "corner noise: floor of the covariance and of the ambiguity test (px)"),
        param<P>("min_depth_mm", [](P& p) -> double& { return p.options_.min_depth_mm; }, {1.0, 1e5},
                 "nearest distance of the tool origin accepted (mm)"),
        param<P>("max_depth_mm", [](P& p) -> double& { return p.options_.max_depth_mm; }, {1.0, 1e5},
                 "farthest distance of the tool origin accepted (mm)"),
        param<P>("iterations", [](P& p) -> int& { return p.options_.iterations; }, {1, 1000},
                 "Levenberg-Marquardt steps per candidate")};
  }
  void parameters_changed() const {
    if (options_.min_depth_mm >= options_.max_depth_mm) throw std::invalid_argument("min_depth_mm is not below max_depth_mm");
  }

  // The candidates of the last frame (for tests and diagnostics).
  struct Candidate {
    bool valid = false;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    double rms = std::numeric_limits<double>::infinity();
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Identity();
  };
  [[nodiscard]] const std::array<Candidate, 2>& candidates() const { return cand_; }

  // Without feedback the prediction that breaks a tie is its own: the last poses it returned.
  ToolPose process(const MarkerObservations& obs) { return process(obs, history_); }
  // With feedback (a filter after it in a pipeline): that prediction.
  template <Predictor P>
  ToolPose process(const MarkerObservations& obs, const P& predictor) {
    ToolPose pose = estimate(obs, predictor.predict(obs.stamp.timestamp));
    history_.update(pose);
    return pose;
  }

  // A Predictor itself (its last poses, constant velocity): the feedback for an extractor
  // before it when no filter follows.
  [[nodiscard]] std::optional<PosePrediction> predict(double t) const { return history_.predict(t); }

 private:
  ToolPose estimate(const MarkerObservations& obs, const std::optional<PosePrediction>& predicted);

  // cv::solvePnPGeneric on undistorted normalised corners into rvecs_/tvecs_: the number of
  // solutions, 0 when OpenCV refuses the points.
  int solve(const cv::Mat& object, const cv::Mat& image, cv::SolvePnPMethod method);

  // Candidate from solution s of rvecs_/tvecs_ (marker bi's pose), refined on every corner.
  void start_candidate(Candidate& c, std::size_t bi, int s);

  static double angle_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

  // Index of the candidate to return, or -1 when the choice is unsafe.
  int choose(const std::optional<PosePrediction>& prediction) const;

  // Reprojection residuals (predicted - measured) over every corner seen, pixels.
  using Residuals = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * kMaxCorners, 1>;
  bool residuals(const Eigen::Isometry3d& T, Residuals& r) const;

  // The pose refined on every corner; returns the RMS reprojection error (per corner) and
  // leaves J^T J at the optimum for the covariance.
  double refine(Eigen::Isometry3d& T, Eigen::Matrix<double, 6, 6>& JtJ) const;

  CameraModel camera_;
  PlanarPoseOptions options_;
  TrackState history_;
  Eigen::Vector3d tip_;
  std::size_t n_ = 0;
  std::array<std::array<Eigen::Vector3d, 4>, kMaxToolMarkers> local_{};         // marker frame
  std::array<std::array<Eigen::Vector3d, 4>, kMaxToolMarkers> corners_tool_{};  // tool frame
  std::array<Eigen::Isometry3d, kMaxToolMarkers> T_tool_marker_{};

  // Per-frame scratch, kept in the stage.
  std::array<Eigen::Vector2d, kMaxCorners> px_{};
  std::array<Eigen::Vector3d, kMaxCorners> obj_{};
  std::size_t m_ = 0;
  std::array<Candidate, 2> cand_{};
  std::vector<cv::Mat> rvecs_, tvecs_;
};
static_assert(PoseEstimator<PlanarPose, MarkerObservations>);
static_assert(Predictor<PlanarPose>);
static_assert(TakesFeedback<PlanarPose, MarkerObservations, Kalman>);
static_assert(!std::is_polymorphic_v<PlanarPose>);

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/planar/detail/planar_pose_impl.hpp>
#endif
