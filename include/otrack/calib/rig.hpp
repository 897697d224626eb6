#pragma once
// Extrinsics of a multi-camera rig (stereo is the case of two) from one board seen by
// several cameras at once, relative to a reference camera.
//
// Input: calibrated cameras and, per camera, the same list of shots (shot s of every
// camera taken at the same moment; a camera that did not see the board in a shot has a
// view with found == false). Three steps:
//  1. the board pose in every view (solvePnP with that camera's intrinsics);
//  2. pairwise estimates T_a_b from the shots a pair shares (a robust mean), chained
//     outwards from the reference camera along the pairs that share the most shots, so a
//     camera that never sees the board together with the reference still gets a pose;
//  3. a joint Levenberg-Marquardt refinement of every camera pose and every board pose
//     over the reprojection error of all corners in all cameras (intrinsics held fixed),
//     the same objective cv::stereoCalibrate minimises with CALIB_FIX_INTRINSIC (or, with
//     refine_intrinsics, the intrinsics too, as it does without that flag).
// Views whose board pose disagrees with the other cameras of the shot (a mis-detected
// board, a chessboard numbered from the other end) are dropped and reported.
//
// Result: each camera's T_camera_rig, rig = the reference camera's frame (mm), ready for
// save_camera (formats.md: rotation / translation).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/calib/board_pose.hpp>
#include <otrack/calib/board_view.hpp>
#include <otrack/calib/calibration_error.hpp>
#include <otrack/calib/detail/pose_math.hpp>
#include <otrack/calib/intrinsics.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/pose/levenberg_marquardt.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

struct RigOptions {
  std::size_t reference = 0;  // index of the camera whose frame is the rig frame
  int min_points = 6;         // corners a view needs to be used
  // A view is dropped when its board pose is further than this from the rest of its shot
  // (or from its pair's consensus): consistency_deg in rotation, or consistency_fraction
  // of the board's distance in translation.
  double consistency_deg = 10.0;
  double consistency_fraction = 0.1;
  int max_iterations = 100;
  // Also refine every camera's intrinsics in the joint step (as cv::stereoCalibrate without
  // CALIB_FIX_INTRINSIC). Intrinsic errors move the extrinsics (0.1 % of focal length is
  // 1.2 mm at 1.2 m), but rig shots that cover only part of each image pin the intrinsics
  // down worse than dedicated views do, so this helps only when the shots cover the images
  // well. `intrinsics` says which parameters stay fixed (fix_aspect_ratio,
  // fix_principal_point, zero_tangential, fix_k3).
  bool refine_intrinsics = false;
  IntrinsicsOptions intrinsics;
};

struct RigDroppedView {
  std::size_t camera = 0;
  std::size_t shot = 0;
  std::string name;
  std::string reason;
};

struct RigResult {
  std::vector<CameraModel> cameras;    // the input cameras with T_camera_rig set (and refined intrinsics)
  double rms_px = 0.0;                 // over every corner used, all cameras
  std::vector<double> camera_rms_px;   // per camera
  std::vector<std::size_t> camera_views;  // views used per camera
  std::size_t shots_used = 0;          // shots seen by at least two cameras
  std::vector<RigDroppedView> dropped;
  int iterations = 0;

  // Distance (mm) between camera c and the reference camera: the baseline, for a stereo pair.
  [[nodiscard]] double baseline_mm(std::size_t c) const { return cameras.at(c).T_camera_rig().translation().norm(); }
};

namespace detail::calib {

struct PoseDistance {
  double angle_deg;
  double translation;
};

inline PoseDistance pose_distance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return {rotation_angle(a.linear(), b.linear()) * 180.0 / std::numbers::pi, (a.translation() - b.translation()).norm()};
}

// The pose with the smallest summed distance to the others, then the mean of those close to
// it: a single wrong estimate (a flipped board) cannot drag the result.
inline Eigen::Isometry3d robust_mean(const std::vector<Eigen::Isometry3d>& poses, const RigOptions& o, double scale_mm,
                                     std::vector<bool>* inlier = nullptr) {
  std::size_t best = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    double cost = 0.0;
    for (const auto& other : poses) {
      const PoseDistance d = pose_distance(poses[i], other);
      cost += d.angle_deg / o.consistency_deg + d.translation / (o.consistency_fraction * scale_mm);
    }
    if (cost < best_cost) {
      best_cost = cost;
      best = i;
    }
  }
  std::vector<Eigen::Matrix3d> Rs;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  if (inlier != nullptr) inlier->assign(poses.size(), false);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const PoseDistance d = pose_distance(poses[best], poses[i]);
    if (d.angle_deg > o.consistency_deg || d.translation > o.consistency_fraction * scale_mm) continue;
    Rs.push_back(poses[i].linear());
    t += poses[i].translation();
    if (inlier != nullptr) (*inlier)[i] = true;
  }
  Eigen::Isometry3d mean = Eigen::Isometry3d::Identity();
  mean.linear() = mean_rotation(Rs);
  mean.translation() = t / static_cast<double>(Rs.size());
  return mean;
}

// One intrinsic parameter the joint refinement may move.
struct IntrinsicParameter {
  enum Kind { focal, fx, fy, cx, cy, distortion } kind;
  std::size_t k = 0;  // distortion coefficient index
};

// The intrinsics of `camera` that the refinement moves; the rest stay as calibrated.
inline std::vector<IntrinsicParameter> free_intrinsics(const CameraModel& camera, const IntrinsicsOptions& o) {
  using P = IntrinsicParameter;
  std::vector<P> p;
  if (o.fix_aspect_ratio) {
    p.push_back({P::focal, 0});
  } else {
    p.push_back({P::fx, 0});
    p.push_back({P::fy, 0});
  }
  if (!o.fix_principal_point) {
    p.push_back({P::cx, 0});
    p.push_back({P::cy, 0});
  }
  for (std::size_t k = 0; k < camera.distortion_count(); ++k) {
    if (o.zero_tangential && (k == 2 || k == 3)) continue;
    if (o.fix_k3 && k == 4) continue;
    p.push_back({P::distortion, k});
  }
  return p;
}

inline CameraModel with_intrinsic_moved(const CameraModel& camera, const IntrinsicParameter& p, double delta) {
  CameraModel out = camera;
  Eigen::Matrix3d K = camera.K();
  switch (p.kind) {
    case IntrinsicParameter::focal: K(0, 0) += delta * K(0, 0) / K(1, 1); K(1, 1) += delta; break;  // keeps fx / fy
    case IntrinsicParameter::fx: K(0, 0) += delta; break;
    case IntrinsicParameter::fy: K(1, 1) += delta; break;
    case IntrinsicParameter::cx: K(0, 2) += delta; break;
    case IntrinsicParameter::cy: K(1, 2) += delta; break;
    case IntrinsicParameter::distortion: {
      auto d = camera.distortion();
      d[p.k] += delta;
      out.set_distortion(d.data(), camera.distortion_count());
      break;
    }
  }
  out.set_camera_matrix(K);
  return out;
}

// Central-difference steps: pixels for K, unitless for the distortion coefficients.
inline double step(const IntrinsicParameter& p) { return p.kind == IntrinsicParameter::distortion ? 1e-6 : 1e-4; }

// The joint refinement: every corner of every used view, reprojected through its camera.
struct RigProblem {
  struct Observation {
    std::size_t camera;
    std::size_t shot;  // index into T_ref_board
    std::vector<Eigen::Vector3d> board;
    std::vector<Eigen::Vector2d> pixels;
  };
  struct State {
    std::vector<CameraModel> cameras;           // intrinsics
    std::vector<Eigen::Isometry3d> T_camera_ref;  // per camera (reference: identity, fixed)
    std::vector<Eigen::Isometry3d> T_ref_board;   // per used shot
  };

  std::size_t reference = 0;
  std::vector<Observation> observations;
  std::vector<std::vector<IntrinsicParameter>> intrinsics;  // free ones, per camera (empty: fixed)
  State state;

  // Parameter layout: [camera poses (6, none for the reference)] [intrinsics] [shot poses (6)].
  std::vector<long> pose_offset, intrinsic_offset;
  long shots_offset = 0;

  void layout() {
    const std::size_t C = state.cameras.size();
    intrinsics.resize(C);
    pose_offset.assign(C, -1);
    intrinsic_offset.assign(C, -1);
    long n = 0;
    for (std::size_t c = 0; c < C; ++c)
      if (c != reference) {
        pose_offset[c] = n;
        n += 6;
      }
    for (std::size_t c = 0; c < C; ++c) {
      intrinsic_offset[c] = n;
      n += static_cast<long>(intrinsics[c].size());
    }
    shots_offset = n;
  }
  [[nodiscard]] long parameters() const { return shots_offset + 6 * static_cast<long>(state.T_ref_board.size()); }

  [[nodiscard]] double cost(const State& x, std::vector<double>* per_camera_sq = nullptr) const {
    double sum = 0.0;
    for (const auto& obs : observations) {
      const Eigen::Isometry3d T = x.T_camera_ref[obs.camera] * x.T_ref_board[obs.shot];
      const CameraModel& cam = x.cameras[obs.camera];
      for (std::size_t i = 0; i < obs.board.size(); ++i) {
        const double e = (cam.project(T * obs.board[i]) - obs.pixels[i]).squaredNorm();
        sum += e;
        if (per_camera_sq != nullptr) (*per_camera_sq)[obs.camera] += e;
      }
    }
    return sum;
  }

  // For levenberg_marquardt (pose/levenberg_marquardt.hpp).
  using Hessian = Eigen::MatrixXd;
  using Gradient = Eigen::VectorXd;

  // Gauss-Newton normal equations H dx = -g at x. Poses move by apply_increment (core/se3.hpp:
  // (t, r), t <- t + v, R <- exp(r) R); intrinsics additively.
  bool linearize(const State& x, Eigen::MatrixXd& H, Eigen::VectorXd& g) const {
    const long n = parameters();
    H.setZero(n, n);
    g.setZero(n);
    std::vector<long> index;
    Eigen::Matrix<double, 2, Eigen::Dynamic> J;
    for (const auto& obs : observations) {
      const CameraModel& cam = x.cameras[obs.camera];
      const Eigen::Isometry3d& Tc = x.T_camera_ref[obs.camera];
      const Eigen::Isometry3d& Ts = x.T_ref_board[obs.shot];
      const std::vector<IntrinsicParameter>& free = intrinsics[obs.camera];
      std::vector<CameraModel> plus, minus;
      for (const auto& p : free) {
        plus.push_back(with_intrinsic_moved(cam, p, step(p)));
        minus.push_back(with_intrinsic_moved(cam, p, -step(p)));
      }
      // Columns: shot pose, then camera pose (unless the reference), then free intrinsics.
      index.clear();
      const long os = shots_offset + 6 * static_cast<long>(obs.shot);
      for (long k = 0; k < 6; ++k) index.push_back(os + k);
      const bool moving_camera = pose_offset[obs.camera] >= 0;
      if (moving_camera)
        for (long k = 0; k < 6; ++k) index.push_back(pose_offset[obs.camera] + k);
      for (std::size_t k = 0; k < free.size(); ++k) index.push_back(intrinsic_offset[obs.camera] + static_cast<long>(k));
      J.resize(2, static_cast<long>(index.size()));

      for (std::size_t i = 0; i < obs.board.size(); ++i) {
        const Eigen::Vector3d rotated_board = Ts.linear() * obs.board[i];
        const Eigen::Vector3d q = rotated_board + Ts.translation();
        const Eigen::Vector3d p = Tc * q;
        const Eigen::Vector2d r = cam.project(p) - obs.pixels[i];
        // d pixel / d p by central differences: the distortion model has many branches.
        Eigen::Matrix<double, 2, 3> Jp;
        const double h = 1e-6 * std::max(1.0, p.norm());
        for (int k = 0; k < 3; ++k) {
          Eigen::Vector3d d = Eigen::Vector3d::Zero();
          d[k] = h;
          Jp.col(k) = (cam.project(p + d) - cam.project(p - d)) / (2.0 * h);
        }
        J.leftCols<3>() = Jp * Tc.linear();
        J.middleCols<3>(3) = -Jp * Tc.linear() * skew(rotated_board);
        long col = 6;
        if (moving_camera) {
          J.middleCols<3>(6) = Jp;
          J.middleCols<3>(9) = -Jp * skew(Tc.linear() * q);
          col = 12;
        }
        for (std::size_t k = 0; k < free.size(); ++k, ++col)
          J.col(col) = (plus[k].project(p) - minus[k].project(p)) / (2.0 * step(free[k]));

        const Eigen::MatrixXd JtJ = J.transpose() * J;
        const Eigen::VectorXd Jtr = J.transpose() * r;
        for (std::size_t a = 0; a < index.size(); ++a) {
          g(index[a]) += Jtr(static_cast<long>(a));
          for (std::size_t b = 0; b < index.size(); ++b)
            H(index[a], index[b]) += JtJ(static_cast<long>(a), static_cast<long>(b));
        }
      }
    }
    return true;
  }

  [[nodiscard]] State moved(const State& from, const Eigen::VectorXd& dx) const {
    State x = from;
    for (std::size_t c = 0; c < x.cameras.size(); ++c) {
      if (pose_offset[c] >= 0) x.T_camera_ref[c] = apply_increment(dx.segment<6>(pose_offset[c]), x.T_camera_ref[c]);
      for (std::size_t k = 0; k < intrinsics[c].size(); ++k)
        x.cameras[c] = with_intrinsic_moved(x.cameras[c], intrinsics[c][k], dx(intrinsic_offset[c] + static_cast<long>(k)));
    }
    for (std::size_t s = 0; s < x.T_ref_board.size(); ++s)
      x.T_ref_board[s] = apply_increment(dx.segment<6>(shots_offset + 6 * static_cast<long>(s)), x.T_ref_board[s]);
    return x;
  }

  // Returns the iterations taken.
  int refine(int max_iterations) {
    layout();
    Eigen::MatrixXd H;
    return levenberg_marquardt(state, *this, H, {.max_iterations = max_iterations}).iterations;
  }
};

}  // namespace detail::calib

// Calibrates the rig: views[c][s] is camera c's view of shot s. Throws CalibrationError when
// the input does not fit together or a camera shares no shot with the others.
inline RigResult calibrate_rig(const std::vector<CameraModel>& cameras, const std::vector<std::vector<BoardView>>& views,
                               const RigOptions& options = {}) {
  namespace dc = detail::calib;
  const std::size_t C = cameras.size();
  if (C < 2) throw CalibrationError(detail::concat("rig: needs at least 2 cameras, got ", std::to_string(C)));
  if (views.size() != C)
    throw CalibrationError(detail::concat("rig: ", std::to_string(C), " cameras but views for ", std::to_string(views.size())));
  if (options.reference >= C)
    throw CalibrationError(detail::concat("rig: reference camera ", std::to_string(options.reference), " of ",
                                          std::to_string(C), " cameras"));
  const std::size_t S = views[0].size();
  for (std::size_t c = 0; c < C; ++c)
    if (views[c].size() != S)
      throw CalibrationError(detail::concat("rig: camera 0 has ", std::to_string(S), " shots, camera ", std::to_string(c),
                                            " has ", std::to_string(views[c].size()), "; every camera needs one view per shot"));

  RigResult result;
  const auto drop = [&](std::size_t c, std::size_t s, std::string reason) {
    result.dropped.push_back({c, s, views[c][s].name, std::move(reason)});
  };

  // 1. Board poses per view.
  std::vector<std::vector<bool>> usable(C, std::vector<bool>(S, false));
  std::vector<std::vector<Eigen::Isometry3d>> T_cb(C, std::vector<Eigen::Isometry3d>(S, Eigen::Isometry3d::Identity()));
  for (std::size_t c = 0; c < C; ++c)
    for (std::size_t s = 0; s < S; ++s) {
      const BoardView& v = views[c][s];
      if (!v.found) continue;
      if (static_cast<int>(v.size()) < std::max(4, options.min_points)) {
        drop(c, s, detail::concat("only ", std::to_string(v.size()), " corners"));
        continue;
      }
      T_cb[c][s] = board_pose(cameras[c], v);
      usable[c][s] = true;
    }

  // 2. Pairwise estimates T_a_b = T_a_board * T_b_board^-1, with how many shots agree.
  std::vector<std::vector<Eigen::Isometry3d>> T_pair(C, std::vector<Eigen::Isometry3d>(C, Eigen::Isometry3d::Identity()));
  std::vector<std::vector<std::size_t>> shared(C, std::vector<std::size_t>(C, 0));
  for (std::size_t a = 0; a < C; ++a)
    for (std::size_t b = a + 1; b < C; ++b) {
      std::vector<Eigen::Isometry3d> estimates;
      double scale = 0.0;
      for (std::size_t s = 0; s < S; ++s)
        if (usable[a][s] && usable[b][s]) {
          estimates.push_back(T_cb[a][s] * T_cb[b][s].inverse());
          scale += T_cb[a][s].translation().norm();
        }
      if (estimates.empty()) continue;
      std::vector<bool> inlier;
      T_pair[a][b] = dc::robust_mean(estimates, options, scale / static_cast<double>(estimates.size()), &inlier);
      T_pair[b][a] = T_pair[a][b].inverse();
      shared[a][b] = shared[b][a] = static_cast<std::size_t>(std::count(inlier.begin(), inlier.end(), true));
    }

  // Chain outwards from the reference along the pairs with the most shared shots (Prim).
  std::vector<Eigen::Isometry3d> T_camera_ref(C, Eigen::Isometry3d::Identity());
  std::vector<bool> placed(C, false);
  placed[options.reference] = true;
  for (std::size_t n = 1; n < C; ++n) {
    std::size_t best_from = C, best_to = C, best_count = 0;
    for (std::size_t a = 0; a < C; ++a)
      for (std::size_t b = 0; b < C; ++b)
        if (placed[a] && !placed[b] && shared[a][b] > best_count) {
          best_count = shared[a][b];
          best_from = a;
          best_to = b;
        }
    if (best_to == C) {
      std::string missing;
      for (std::size_t c = 0; c < C; ++c)
        if (!placed[c]) missing += detail::concat(missing.empty() ? "" : ", ", std::to_string(c));
      throw CalibrationError(detail::concat("rig: camera(s) ", missing,
                                            " never see the board in the same shot as the others; take shots where "
                                            "they overlap with a calibrated camera"));
    }
    T_camera_ref[best_to] = T_pair[best_to][best_from] * T_camera_ref[best_from];
    placed[best_to] = true;
  }

  // 3. Board pose per shot in the rig frame, from every camera that saw it; views that
  //    disagree with the others are dropped.
  dc::RigProblem problem;
  problem.reference = options.reference;
  problem.state.cameras = cameras;
  problem.state.T_camera_ref = T_camera_ref;
  if (options.refine_intrinsics)
    for (const auto& cam : cameras) problem.intrinsics.push_back(dc::free_intrinsics(cam, options.intrinsics));
  for (std::size_t s = 0; s < S; ++s) {
    std::vector<std::size_t> seen;
    std::vector<Eigen::Isometry3d> estimates;
    double scale = 0.0;
    for (std::size_t c = 0; c < C; ++c)
      if (usable[c][s]) {
        seen.push_back(c);
        estimates.push_back(T_camera_ref[c].inverse() * T_cb[c][s]);
        scale += T_cb[c][s].translation().norm();
      }
    if (seen.size() < 2) continue;  // a shot one camera saw says nothing about the rig
    std::vector<bool> inlier;
    const Eigen::Isometry3d T_ref_board = dc::robust_mean(estimates, options, scale / static_cast<double>(seen.size()), &inlier);
    std::vector<std::size_t> agreeing;
    for (std::size_t k = 0; k < seen.size(); ++k) {
      if (inlier[k]) {
        agreeing.push_back(seen[k]);
        continue;
      }
      const dc::PoseDistance d = dc::pose_distance(T_ref_board, estimates[k]);
      drop(seen[k], s, detail::concat("board pose disagrees with the other cameras of the shot by ",
                                      dc::short_number(d.angle_deg), " deg, ", dc::short_number(d.translation), " mm",
                                      d.angle_deg > 150.0 ? " (corners numbered from the other end?)" : ""));
    }
    if (agreeing.size() < 2) continue;
    const std::size_t index = problem.state.T_ref_board.size();
    problem.state.T_ref_board.push_back(T_ref_board);
    for (std::size_t c : agreeing) {
      dc::RigProblem::Observation obs{c, index, {}, {}};
      for (std::size_t i = 0; i < views[c][s].size(); ++i) {
        const cv::Point3f& o = views[c][s].object_points[i];
        obs.board.emplace_back(o.x, o.y, o.z);
        obs.pixels.emplace_back(views[c][s].image_points[i].x, views[c][s].image_points[i].y);
      }
      problem.observations.push_back(std::move(obs));
    }
  }
  if (problem.state.T_ref_board.empty())
    throw CalibrationError("rig: no shot shows the board to two cameras at once (with consistent poses)");

  result.iterations = problem.refine(options.max_iterations);

  std::vector<double> per_camera_sq(C, 0.0);
  const double total = problem.cost(problem.state, &per_camera_sq);
  std::vector<std::size_t> points(C, 0);
  result.camera_views.assign(C, 0);
  std::size_t all_points = 0;
  for (const auto& obs : problem.observations) {
    points[obs.camera] += obs.board.size();
    ++result.camera_views[obs.camera];
    all_points += obs.board.size();
  }
  result.rms_px = std::sqrt(total / static_cast<double>(all_points));
  result.shots_used = problem.state.T_ref_board.size();
  for (std::size_t c = 0; c < C; ++c) {
    result.camera_rms_px.push_back(points[c] == 0 ? 0.0 : std::sqrt(per_camera_sq[c] / static_cast<double>(points[c])));
    CameraModel cam = problem.state.cameras[c];
    cam.set_T_camera_rig(c == options.reference ? Eigen::Isometry3d::Identity() : problem.state.T_camera_ref[c]);
    result.cameras.push_back(cam);
  }
  return result;
}

}  // namespace otrack
