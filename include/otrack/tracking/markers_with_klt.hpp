#pragma once
// A marker tool's pose from two experts, and optionally a third (Product of Tracking
// Experts, fusion/product_of_experts.hpp):
//
//   - the marker method's pose (absolute: a sphere or planar chain, core/branches.hpp's
//     Chain), which abstains when it finds no markers;
//   - a KLT pose (relative, edges/surface_klt.hpp): features on the tool's surface, tracked
//     from the last frame and fitted to a pose, which carries the track where the markers
//     are blurred or partly hidden (ArUco decodes no marker whose bits are covered);
//   - optionally the filter's prediction (a Kalman filter after this stage, fed back), which
//     is in any case KLT's start: its features begin where the prediction puts them.
//
// By default the marker pose stands wherever there is one and KLT's only where there is
// none (its markers_used is then 0); with `product`, the poses present are fused as a
// product of Gaussians in the tangent space of SE(3). docs/tracking.md compares the two.
//
// The surface KLT tracks on is the tool's edge model when it has one, else its printed
// markers (marker_surface()). Re-initialisation, as the Fraunhofer KLT + line tracker: KLT
// starts from the marker pose, and starts over from it whenever the two disagree (their
// Mahalanobis distance); it carries the pose alone for max_klt_frames at most, and finds
// new features only on frames the markers confirm. KLT alone never starts a track, and the
// prediction never makes a pose by itself: no measurement, no pose.
//
//   auto tracker = source
//                | otrack::MarkersWithKlt{otrack::chain(otrack::ArucoExtract{tool, camera},
//                                                       otrack::PlanarPose{tool, camera}), tool, camera}
//                | otrack::Kalman{};

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/edge_model.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/edges/surface_klt.hpp>
#include <otrack/fusion/product_of_experts.hpp>

namespace otrack {

// The surface of a tool's printed markers: each ArUco square, grown into its white rim by a
// twelfth of its side (half a cell of a 4x4 marker, two thirds of a 6x6's; the detector needs
// a rim of a whole cell), so that features at the square's outer corners lie on it. Both
// sides, so that it faces the camera either way.
inline EdgeModel marker_surface(const Tool& tool) {
  EdgeModel m;
  for (const ArucoMarker& a : tool.aruco) {
    const double h = a.size / 2.0 + a.size / 12.0;
    const int base = static_cast<int>(m.vertices.size());
    for (const auto& [x, y] : std::array<std::pair<double, double>, 4>{{{-h, h}, {h, h}, {h, -h}, {-h, -h}}})
      m.vertices.push_back(a.T_tool_marker * Eigen::Vector3d(x, y, 0.0));
    m.triangles.push_back({base, base + 1, base + 2});
    m.triangles.push_back({base, base + 2, base + 3});
    m.triangles.push_back({base, base + 2, base + 1});
    m.triangles.push_back({base, base + 3, base + 2});
  }
  return m;
}

struct MarkersWithKltOptions {
  // true: the product of the experts present (PoTE eq. 3 in SE(3)); false: the marker pose
  // when there is one, else KLT's. False by default: with a marker seen, fusing KLT's pose
  // made it no better on the scenes measured (docs/tracking.md).
  bool product = false;
  SurfaceKltOptions klt{.reseed_below = 20, .margin_px = 100.0, .min_features = 8, .flow_from_start = true};
  // KLT's covariance from its point errors leaves out its drift: scaled by this. In the
  // product on the aruco_occluded scene, 1 pulled the marker's pose off (tip median 0.56
  // against 0.43 mm); 30 kept it near; at 1000 the product is the marker's pose.
  double klt_covariance_scale = 30.0;
  double max_disagreement = 25.0;  // Mahalanobis^2 between KLT's pose and the markers': above, KLT starts over
  int max_klt_frames = 30;         // frames KLT may carry the pose without a marker pose
  // The fed-back prediction (with its covariance) as a third expert. Off by default: the
  // filter that gives it fuses it with this stage's pose again, and it gained nothing on the
  // scenes measured (docs/tracking.md).
  bool prediction_expert = false;
};

struct MarkersWithKltStats {
  std::uint64_t frames = 0, tracked = 0, marker_poses = 0, klt_poses = 0, klt_alone = 0, fused = 0, klt_restarts = 0,
                predictions = 0;
};

template <class Markers>
class MarkersWithKlt {
 public:
  MarkersWithKlt(Markers markers, const Tool& tool, const CameraModel& camera, MarkersWithKltOptions options = {})
      : markers_(std::move(markers)),
        surface_(tool.model.triangles.empty() ? marker_surface(tool) : tool.model),
        tip_(tool.tip),
        camera_(camera),
        o_(options),
        klt_(options.klt) {
    if (surface_.triangles.empty())
      throw std::invalid_argument("otrack::MarkersWithKlt: tool '" + tool.name +
                                  "' has no surface to track features on: no ArUco marker and no edge model");
  }

  // A bad frame, or one of another size than the camera's, is lost and the track kept.
  ToolPose process(const Frame<Bgr8>& frame) {
    if (!measurable(frame, camera_.width(), camera_.height())) return ToolPose::lost(frame.stamp, LostReason::bad_frame);
    return track(frame, markers_.process(frame), std::nullopt);
  }

  // With feedback, the marker chain gets it too (its search windows, its choice between
  // mirror poses), and KLT starts from the prediction.
  template <Predictor P>
  ToolPose process(const Frame<Bgr8>& frame, const P& predictor) {
    if (!measurable(frame, camera_.width(), camera_.height())) return ToolPose::lost(frame.stamp, LostReason::bad_frame);
    ToolPose marker;
    if constexpr (TakesFeedback<Markers, Frame<Bgr8>, P>)
      marker = markers_.process(frame, predictor);
    else
      marker = markers_.process(frame);
    return track(frame, marker, last_ ? predictor.predict(frame.stamp.timestamp) : std::nullopt);
  }

  [[nodiscard]] const MarkersWithKltStats& stats() const { return stats_; }
  [[nodiscard]] const MarkersWithKltOptions& options() const { return o_; }
  Markers& markers() { return markers_; }

  // Parameters by name: the marker chain's, and klt.* (core/parameters.hpp).
  static constexpr std::string_view stage_name = "klt";
  static constexpr auto parameters() {
    using S = MarkersWithKlt;
    return std::tuple{
        param<S>("product", [](S& s) -> bool& { return s.o_.product; }, {0, 1},
                 "fuse KLT's pose with the markers' (false: the markers' when seen, else KLT's)"),
        param<S>("covariance_scale", [](S& s) -> double& { return s.o_.klt_covariance_scale; }, {1.0, 1e6},
                 "KLT's pose covariance is scaled by this before it is fused (its drift)"),
        param<S>("max_disagreement", [](S& s) -> double& { return s.o_.max_disagreement; }, {0.0, 1e9},
                 "squared Mahalanobis distance of KLT's pose from the markers': above, KLT starts over"),
        param<S>("max_frames_alone", [](S& s) -> int& { return s.o_.max_klt_frames; }, {0, 100000},
                 "frames KLT may carry the pose without a marker pose"),
        param<S>("prediction", [](S& s) -> bool& { return s.o_.prediction_expert; }, {0, 1},
                 "the filter's prediction as a third expert")};
  }
  template <class F>
  void for_each_part(F&& f) {
    f(std::string_view{}, markers_);
  }

 private:
  ToolPose track(const Frame<Bgr8>& frame, const ToolPose& marker, const std::optional<PosePrediction>& prediction) {
    ++stats_.frames;
    const cv::Mat image = frame.image.mat();
    if (marker.tracked()) ++stats_.marker_poses;
    std::optional<ToolPose> klt;
    if (last_) {
      const Eigen::Isometry3d start = prediction ? prediction->T_camera_tool : *last_;
      if (const auto fit = klt_.track(image, camera_, start)) {
        klt = ToolPose::tracked_pose(frame.stamp, fit->T_camera_tool, tip_, fit->inliers, fit->rms_px,
                                     fit->covariance * o_.klt_covariance_scale);
        ++stats_.klt_poses;
      }
    }
    if (klt && marker.tracked() && pose_mahalanobis2(*klt, marker) > o_.max_disagreement) {
      klt.reset();  // drifted: start over from the markers
      klt_.reset();
      ++stats_.klt_restarts;
    }
    if (klt && !marker.tracked() && ++klt_alone_ > o_.max_klt_frames) klt.reset();  // too long without a check
    if (marker.tracked()) klt_alone_ = 0;

    StaticVector<ToolPose, 3> experts;
    if (marker.tracked()) experts.push_back(marker);
    if (klt && (o_.product || !marker.tracked())) experts.push_back(*klt);
    if (experts.empty()) return lose(frame, marker);
    if (o_.prediction_expert && prediction && prediction->has_covariance) {
      const ToolPose p = ToolPose::tracked_pose(frame.stamp, prediction->T_camera_tool, tip_, 0, 0.0, prediction->covariance);
      if (pose_mahalanobis2(p, experts[0]) <= o_.max_disagreement) {
        experts.push_back(p);
        ++stats_.predictions;
      }
    }
    // (every expert is tracked, so the product is never empty)
    ToolPose pose = experts.size() == 1 ? experts[0] : *fuse_poses(experts.span());
    if (experts.size() > 1) ++stats_.fused;
    if (!marker.tracked()) ++stats_.klt_alone;
    pose.stamp = frame.stamp;
    pose.tip_camera = pose.T_camera_tool * tip_;
    pose.markers_used = marker.tracked() ? marker.markers_used : 0;  // markers, not KLT's corners
    // New features only where the markers confirm the pose: while KLT carries it alone, an
    // occluder over the surface would be taken for it and drag the pose along.
    klt_.refresh(image, camera_, surface_, pose.T_camera_tool, marker.tracked());
    last_ = pose.T_camera_tool;
    ++stats_.tracked;
    return pose;
  }

  ToolPose lose(const Frame<Bgr8>& frame, const ToolPose& marker) {
    last_.reset();
    klt_.reset();
    klt_alone_ = 0;
    return ToolPose::lost(frame.stamp, marker.lost_reason, marker.markers_used);
  }

  Markers markers_;
  EdgeModel surface_;
  Eigen::Vector3d tip_;
  CameraModel camera_;
  MarkersWithKltOptions o_;
  SurfaceKlt klt_;
  std::optional<Eigen::Isometry3d> last_;
  int klt_alone_ = 0;
  MarkersWithKltStats stats_;
};

}  // namespace otrack
