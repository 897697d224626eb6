#pragma once
// The definitions behind otrack/planar/planar_pose.hpp: inline in the header-only library,
// compiled once into otrack::compiled otherwise (core/config.hpp).

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/calib3d.hpp>

#include <otrack/core/se3.hpp>
#include <otrack/planar/planar_pose.hpp>
#include <otrack/pose/levenberg_marquardt.hpp>

namespace otrack {

OTRACK_INLINE PlanarPose::PlanarPose(const Tool& tool, const CameraModel& camera, PlanarPoseOptions options)
    : camera_(camera), options_(options), tip_(tool.tip) {
  if (tool.kind != MarkerKind::aruco || tool.aruco.empty())
    throw std::invalid_argument("otrack::PlanarPose: tool '" + tool.name + "' carries no ArUco marker");
  if (tool.aruco.size() > kMaxToolMarkers)
    throw std::invalid_argument("otrack::PlanarPose: tool '" + tool.name + "' has more than " +
                                std::to_string(kMaxToolMarkers) + " markers");
  n_ = tool.aruco.size();
  for (std::size_t i = 0; i < n_; ++i) {
    const ArucoMarker& m = tool.aruco[i];
    if (m.size <= 0.0) throw std::invalid_argument("otrack::PlanarPose: marker size must be positive");
    const double h = 0.5 * m.size;
    local_[i] = {{{-h, h, 0.0}, {h, h, 0.0}, {h, -h, 0.0}, {-h, -h, 0.0}}};
    T_tool_marker_[i] = m.T_tool_marker;
    for (std::size_t k = 0; k < 4; ++k) corners_tool_[i][k] = m.T_tool_marker * local_[i][k];
  }
}

OTRACK_INLINE ToolPose PlanarPose::estimate(const MarkerObservations& obs,
                                            const std::optional<PosePrediction>& predicted) {
  cand_ = {};
  if (obs.stamp.bad_frame) return ToolPose::lost(obs.stamp, LostReason::bad_frame);
  if (obs.markers.empty()) return ToolPose::lost(obs.stamp, LostReason::no_markers);
  m_ = 0;
  std::size_t largest = 0;
  double largest_area = -1.0;
  for (std::size_t j = 0; j < obs.markers.size(); ++j) {
    const MarkerCorners& mc = obs.markers[j];
    const auto i = static_cast<std::size_t>(mc.marker);
    for (std::size_t k = 0; k < 4; ++k) {
      px_[m_] = mc.corners[k];
      obj_[m_] = corners_tool_[i][k];
      ++m_;
    }
    const auto& c = mc.corners;  // shoelace
    double area = 0.0;
    for (std::size_t k = 0; k < 4; ++k) area += c[k].x() * c[(k + 1) % 4].y() - c[(k + 1) % 4].x() * c[k].y();
    if (std::abs(area) > largest_area) {
      largest_area = std::abs(area);
      largest = j;
    }
  }
  const int seen = static_cast<int>(obs.markers.size());

  // The two IPPE solutions of the largest marker, on undistorted normalised corners.
  const MarkerCorners& big = obs.markers[largest];
  const auto bi = static_cast<std::size_t>(big.marker);
  std::array<cv::Point3d, 4> object;
  std::array<cv::Point2d, 4> image;
  for (std::size_t k = 0; k < 4; ++k) {
    object[k] = {local_[bi][k].x(), local_[bi][k].y(), 0.0};
    const Eigen::Vector2d n = camera_.undistort(big.corners[k]);
    image[k] = {n.x(), n.y()};
  }
  const cv::Mat obj_mat(4, 1, CV_64FC3, object.data()), img_mat(4, 1, CV_64FC2, image.data());
  const int solutions = solve(obj_mat, img_mat, cv::SOLVEPNP_IPPE_SQUARE);
  if (solutions <= 0) return ToolPose::lost(obs.stamp, LostReason::no_consistent_match, seen);
  for (int s = 0; s < std::min(solutions, 2); ++s) start_candidate(cand_[static_cast<std::size_t>(s)], bi, s);
  if (cand_[1].valid && cand_[1].rms < cand_[0].rms) std::swap(cand_[0], cand_[1]);
  // OpenCV 4.6's IPPE_SQUARE fails on a square seen exactly face-on, where its two
  // solutions meet: NaN, or poses pixels off that no refinement repairs (OpenCV's
  // rendered tutorial boards are such squares). SQPnP is exact there: when IPPE's best
  // does not fit, SQPnP's solution, refined, takes its place if it fits better.
  if (!cand_[0].valid || cand_[0].rms > 0.5 * options_.max_rms_px) {
    Candidate c;
    if (solve(obj_mat, img_mat, cv::SOLVEPNP_SQPNP) > 0) start_candidate(c, bi, 0);
    if (c.valid && c.rms < cand_[0].rms) {
      cand_[1] = cand_[0];
      cand_[0] = c;
    }
  }
  if (!cand_[0].valid) return ToolPose::lost(obs.stamp, LostReason::no_consistent_match, seen);

  int chosen = choose(predicted);
  if (chosen < 0) return ToolPose::lost(obs.stamp, LostReason::ambiguous, seen);
  const Candidate& best = cand_[static_cast<std::size_t>(chosen)];
  if (best.rms > options_.max_rms_px) return ToolPose::lost(obs.stamp, LostReason::reprojection_error, seen);
  const double depth = best.T.translation().z();
  if (depth < options_.min_depth_mm || depth > options_.max_depth_mm)
    return ToolPose::lost(obs.stamp, LostReason::implausible_pose, seen);

  return ToolPose::tracked_pose(obs.stamp, best.T, tip_, seen, best.rms,
                                pose_covariance(best.JtJ, best.rms, m_, options_.pixel_sigma));
}

OTRACK_INLINE int PlanarPose::solve(const cv::Mat& object, const cv::Mat& image, cv::SolvePnPMethod method) {
  rvecs_.clear();
  tvecs_.clear();
  try {
    return cv::solvePnPGeneric(object, image, cv::Matx33d::eye(), cv::noArray(), rvecs_, tvecs_, false,
                               method);
  } catch (const cv::Exception&) {
    return 0;
  }
}

OTRACK_INLINE void PlanarPose::start_candidate(Candidate& c, std::size_t bi, int s) {
  const auto su = static_cast<std::size_t>(s);
  if (!cv::checkRange(rvecs_[su]) || !cv::checkRange(tvecs_[su])) return;  // NaN: not a candidate
  const cv::Vec3d r(rvecs_[su].ptr<double>()), t(tvecs_[su].ptr<double>());
  Eigen::Isometry3d T_camera_marker = Eigen::Isometry3d::Identity();
  T_camera_marker.linear() = so3_exp(Eigen::Vector3d(r[0], r[1], r[2]));
  T_camera_marker.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  c.T = T_camera_marker * T_tool_marker_[bi].inverse();
  c.rms = refine(c.T, c.JtJ);
  c.valid = std::isfinite(c.rms);
}

OTRACK_INLINE double PlanarPose::angle_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return rotation_angle(a.linear(), b.linear());
}

OTRACK_INLINE int PlanarPose::choose(const std::optional<PosePrediction>& prediction) const {
  const Candidate& a = cand_[0];
  const Candidate& b = cand_[1];
  if (!b.valid || b.rms > 4.0 * options_.max_rms_px + 10.0) return 0;  // only one fits at all
  if (((a.T * tip_) - (b.T * tip_)).norm() < options_.same_tip_mm && angle_between(a.T, b.T) < 0.02) return 0;
  // Four corners leave two degrees of freedom of residual, so a.rms alone is a poor
  // noise estimate: the assumed corner noise is its floor.
  const bool image_clear = b.rms >= options_.ambiguity_ratio * std::max(a.rms, options_.pixel_sigma);
  if (prediction) {
    const Eigen::Isometry3d& predicted = prediction->T_camera_tool;
    const double da = angle_between(predicted, a.T), db = angle_between(predicted, b.T);
    const double limit = options_.prediction_max_deg * 3.14159265358979323846 / 180.0;
    int near = -1;
    if (da < limit && db > options_.prediction_gap * da)
      near = 0;
    else if (db < limit && da > options_.prediction_gap * db)
      near = 1;
    if (near == 1 && image_clear) return -1;  // the prediction and the image disagree
    if (near >= 0) return near;
  }
  return image_clear ? 0 : -1;
}

OTRACK_INLINE bool PlanarPose::residuals(const Eigen::Isometry3d& T, Residuals& r) const {
  r.resize(static_cast<Eigen::Index>(2 * m_));
  for (std::size_t i = 0; i < m_; ++i) {
    const Eigen::Vector3d p = T * obj_[i];
    if (p.z() <= 1e-6) return false;
    r.segment<2>(static_cast<Eigen::Index>(2 * i)) = camera_.project(p) - px_[i];
  }
  return true;
}

OTRACK_INLINE double PlanarPose::refine(Eigen::Isometry3d& T, Eigen::Matrix<double, 6, 6>& JtJ) const {
  const auto r = [this](const Eigen::Isometry3d& pose, Residuals& out) { return residuals(pose, out); };
  const LevenbergMarquardtResult fit = refine_pose<2 * kMaxCorners>(
      T, r, JtJ, {.max_iterations = options_.iterations, .hessian_at_solution = true});
  return std::sqrt(fit.cost / static_cast<double>(m_));
}

}  // namespace otrack
