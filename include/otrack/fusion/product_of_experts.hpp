#pragma once
// Product of Tracking Experts (PoTE): several trackers, each an "expert" giving a Gaussian
// over the same quantity, fused as the product of their densities, which is again a
// Gaussian (PoTE eq. 3):
//
//   Sigma^-1 = sum_k Sigma_k^-1,   mu = Sigma * sum_k Sigma_k^-1 mu_k
//
// The experts are a compile-time pack; whether each is present is decided per frame (an
// expert that abstains is an empty std::optional), so a detector below its score threshold
// simply drops out of the product. A box becomes a Gaussian by PoTE eq. 4; poses are fused
// the same way in the tangent space of SE(3) (fuse_poses).

#include <algorithm>
#include <cstddef>
#include <optional>
#include <span>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/box.hpp>
#include <otrack/core/branches.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/se3.hpp>

namespace otrack {

template <int D>
struct Gaussian {
  Eigen::Matrix<double, D, 1> mean = Eigen::Matrix<double, D, 1>::Zero();
  Eigen::Matrix<double, D, D> covariance = Eigen::Matrix<double, D, D>::Identity();
};
using Gaussian2 = Gaussian<2>;

// PoTE eq. 4: a box's centre as the mean, its width and height as the spread,
// Sigma = diag(w, h) / 6 (pixels, as the paper has it).
inline Gaussian2 box_gaussian(const Box& b) {
  Gaussian2 g;
  g.mean = {b.cx(), b.cy()};
  g.covariance = Eigen::Vector2d(b.w / 6.0, b.h / 6.0).asDiagonal();
  return g;
}

namespace detail {
template <int D>
struct InformationSum {
  Eigen::Matrix<double, D, D> information = Eigen::Matrix<double, D, D>::Zero();
  Eigen::Matrix<double, D, 1> weighted = Eigen::Matrix<double, D, 1>::Zero();
  int experts = 0;
  void add(const Gaussian<D>& g) {
    const Eigen::Matrix<double, D, D> inv = g.covariance.ldlt().solve(Eigen::Matrix<double, D, D>::Identity());
    information += inv;
    weighted += inv * g.mean;
    ++experts;
  }
  [[nodiscard]] std::optional<Gaussian<D>> result() const {
    if (experts == 0) return std::nullopt;
    Gaussian<D> g;
    g.covariance = information.ldlt().solve(Eigen::Matrix<double, D, D>::Identity());
    g.mean = g.covariance * weighted;
    return g;
  }
};
}  // namespace detail

// An expert of a compile-time pack: always present (Gaussian<D>) or present per frame
// (std::optional<Gaussian<D>>).
template <class E, int D>
concept GaussianExpert = std::is_same_v<E, Gaussian<D>> || std::is_same_v<E, std::optional<Gaussian<D>>>;

// The product of the experts present; empty if none is. product_of_experts<2>(klt, flow, detector).
template <int D, GaussianExpert<D>... Experts>
std::optional<Gaussian<D>> product_of_experts(const Experts&... experts) {
  detail::InformationSum<D> sum;
  const auto add = [&](const auto& e) {
    if constexpr (std::is_same_v<std::remove_cvref_t<decltype(e)>, Gaussian<D>>)
      sum.add(e);
    else if (e)
      sum.add(*e);
  };
  (add(experts), ...);
  return sum.result();
}

// The same over a run-time list (a varying number of KLT features, detections, ...).
template <int D>
std::optional<Gaussian<D>> product_of_experts(std::span<const Gaussian<D>> experts) {
  detail::InformationSum<D> sum;
  for (const auto& e : experts) sum.add(e);
  return sum.result();
}

// Tracked poses, each with its 6x6 covariance (ToolPose's tangent order: translation of the
// tool origin in mm, then a rotation in camera axes applied on the left, rad), fused as a
// product of Gaussians in the tangent space of SE(3), re-linearised at the fused pose until
// it stops moving. Lost poses abstain. Empty if no pose is tracked. The fused pose carries
// the first tracked pose's stamp and tip (in the tool frame), the summed marker count, the
// worst reprojection error among the experts, and the fused covariance.
inline std::optional<ToolPose> fuse_poses(std::span<const ToolPose> poses, int iterations = 5) {
  const ToolPose* first = nullptr;
  for (const ToolPose& p : poses)
    if (p.tracked()) {
      first = &p;
      break;
    }
  if (first == nullptr) return std::nullopt;
  Eigen::Vector3d t = first->T_camera_tool.translation();
  Eigen::Matrix3d R = first->T_camera_tool.linear();
  PoseCovariance covariance = first->covariance;
  for (int it = 0; it < iterations; ++it) {
    detail::InformationSum<6> sum;
    for (const ToolPose& p : poses) {
      if (!p.tracked()) continue;
      Gaussian<6> g;  // the expert in the tangent space at (t, R)
      g.mean.head<3>() = p.T_camera_tool.translation() - t;
      g.mean.tail<3>() = so3_log(p.T_camera_tool.linear() * R.transpose());
      g.covariance = p.covariance;
      sum.add(g);
    }
    const Gaussian<6> fused = *sum.result();
    t += fused.mean.head<3>();
    R = so3_exp(fused.mean.tail<3>()) * R;
    covariance = fused.covariance;
    if (fused.mean.norm() < 1e-12) break;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = nearest_rotation(R);
  T.translation() = t;
  // The tip: carried with the fused pose from the first pose's tool-frame tip.
  const Eigen::Vector3d tip_tool = first->T_camera_tool.inverse() * first->tip_camera;
  int markers = 0;
  double rms = 0.0;
  for (const ToolPose& p : poses)
    if (p.tracked()) {
      markers += p.markers_used;
      rms = std::max(rms, p.rms_reprojection_px);
    }
  return ToolPose::tracked_pose(first->stamp, T, tip_tool, markers, rms, covariance);
}

// How far two poses are apart for their uncertainties: (a - b)^T (Sa + Sb)^-1 (a - b) in the
// tangent at b (chi-square with 6 degrees of freedom when both are right).
inline double pose_mahalanobis2(const ToolPose& a, const ToolPose& b) {
  PoseIncrement d;
  d.head<3>() = a.T_camera_tool.translation() - b.T_camera_tool.translation();
  d.tail<3>() = so3_log(a.T_camera_tool.linear() * b.T_camera_tool.linear().transpose());
  const PoseCovariance S = a.covariance + b.covariance;
  return d.dot(S.ldlt().solve(d));
}

// The fan-in stage after otrack::Experts (core/branches.hpp): the product of the Gaussians
// of the experts that answered this frame; nothing when none did.
//
//   auto tracker = source | otrack::Experts<KltBox, FlowBox, Detector>{klt, flow, detector}
//                | otrack::ProductOfExperts{};          // std::optional<Gaussian2> per frame
struct ProductOfExperts {
  template <int D, std::size_t N>
  std::optional<Gaussian<D>> process(const ExpertAnswers<Gaussian<D>, N>& a) const {
    return product_of_experts<D>(std::span<const Gaussian<D>>(a.answers.begin(), a.answers.size()));
  }
};

}  // namespace otrack
