#pragma once
// Feedback: what a later stage knows, after the previous frame, about where the tool will
// be in the next one. A filter (Kalman) or a pose stage that remembers its last poses is a
// Predictor; an extractor that searches a window around the prediction takes one beside its
// input: process(const In&, const P& predictor). The pipeline hands each such stage the
// last Predictor that follows it (pipeline.hpp), for the previous frame's state, so the
// wiring is part of the pipeline's type: no pointer to a stage, nothing to set up after the
// pipeline is built, and a tracker that can be moved, returned and kept in a container.
//
//   auto tracker = source | ArucoExtract{tool, camera}   // gets Kalman's prediction
//                         | PlanarPose{tool, camera}      // gets Kalman's prediction
//                         | Kalman{};                    // the Predictor
//
// A stage that takes feedback works without it too (process(const In&): every frame a cold
// start), so it can be used alone and in pipelines with no Predictor after it.

#include <concepts>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace otrack {

struct PosePrediction {
  Eigen::Isometry3d T_camera_tool = Eigen::Isometry3d::Identity();  // expected at the asked time
  Eigen::Isometry3d T_camera_tool_last = Eigen::Isometry3d::Identity();  // the last tracked pose
  double last_time = 0.0;     // its time (s)
  bool has_velocity = false;  // false: the last pose itself, no motion known yet
  // Of T_camera_tool, translation (mm^2) then rotation (rad^2), when known.
  bool has_covariance = false;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

// A Predictor says where the tool is expected at time t, or nothing (never tracked, or the
// last pose is too old to extrapolate from).
template <class P>
concept Predictor = requires(const P& p, double t) {
  { p.predict(t) } -> std::same_as<std::optional<PosePrediction>>;
};

// A stage that can take feedback: process(const In&, const P&) for the Predictor P, giving
// what process(const In&) gives.
template <class S, class In, class P>
concept TakesFeedback = Predictor<P> && requires(S& s, const In& in, const P& p) {
  { s.process(in, p) } -> std::same_as<decltype(s.process(in))>;
};

// An extractor fused with its thresholder that also takes feedback (search windows while
// tracking: markers/sphere_windows.hpp): process_fused(const In&, threshold, const P&).
template <class Extract, class Threshold, class In, class P>
concept FusesWithFeedback = Predictor<P> && requires(Extract& e, Threshold& t, const In& in, const P& p) {
  e.process_fused(in, t, p);
};

// The Predictor that knows nothing: handed to a stage, it makes every frame a cold start.
struct NoPrediction {
  [[nodiscard]] std::optional<PosePrediction> predict(double) const { return std::nullopt; }
};
static_assert(Predictor<NoPrediction>);

namespace detail {
// Stands for "some Predictor" where the pipeline checks a stage before it knows which.
using any_predictor = NoPrediction;
}  // namespace detail

// A stage that only works with feedback (it has no process(const In&)).
template <class S, class In>
concept NeedsFeedback = !requires(S& s, const In& in) { s.process(in); } &&
                        requires(S& s, const In& in, const detail::any_predictor& p) { s.process(in, p); };

}  // namespace otrack
