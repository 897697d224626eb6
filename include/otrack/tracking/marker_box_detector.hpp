#pragma once
// A marker method as a box detector: the method's pose, where it has one, projected to the
// box the tool's markers cover (core/tool_box.hpp, the same box the scenes' truth is). Its
// score is the share of the tool's markers the pose used, so a pose from every marker
// scores 1. The box centre's covariance is the pose's carried into the image (J Sigma J^T,
// J by central differences), with a floor for what the pose's covariance leaves out.
//
//   otrack::MarkerBoxDetector detector{otrack::chain(otrack::ArucoExtract{tool, camera},
//                                                    otrack::PlanarPose{tool, camera}),
//                                      camera, tool};

#include <optional>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/core/tool_box.hpp>
#include <otrack/tracking/box_experts.hpp>

namespace otrack {

// Method: a stage (a Chain of stages) taking a BgrFrame and giving a ToolPose.
template <class Method>
class MarkerBoxDetector {
 public:
  MarkerBoxDetector(Method method, CameraModel camera, Tool tool, double floor_px = 0.5)
      : method_(std::move(method)), camera_(std::move(camera)), tool_(std::move(tool)), floor_px_(floor_px),
        markers_(static_cast<double>(tool_.kind == MarkerKind::spheres ? tool_.spheres.points.size() : tool_.aruco.size())) {}

  std::optional<BoxAnswer> detect(const BoxFrame& f) {
    last_pose_ = method_.process(f.frame);
    if (!last_pose_.tracked()) return std::nullopt;
    const Eigen::Isometry3d& T = last_pose_.T_camera_tool;
    const std::optional<Box> box = tool_box(camera_, tool_, T);
    if (!box) return std::nullopt;
    // d(box centre) / d(pose tangent): translation (mm), then a rotation on the left (rad).
    Eigen::Matrix<double, 2, 6> J;
    for (int i = 0; i < 6; ++i) {
      const double h = i < 3 ? 1e-3 : 1e-5;
      const auto centre_at = [&](double s) {
        Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
        d[i] = s * h;
        Eigen::Isometry3d Tp = T;
        Tp.linear() = so3_exp(d.tail<3>()) * T.linear();
        Tp.translation() += d.head<3>();
        const std::optional<Box> b = tool_box(camera_, tool_, Tp);
        return b ? Eigen::Vector2d(b->cx(), b->cy()) : Eigen::Vector2d(box->cx(), box->cy());
      };
      J.col(i) = (centre_at(1.0) - centre_at(-1.0)) / (2.0 * h);
    }
    const Eigen::Matrix2d covariance =
        J * last_pose_.covariance * J.transpose() + floor_px_ * floor_px_ * Eigen::Matrix2d::Identity();
    return BoxAnswer{*box, covariance, markers_ > 0.0 ? last_pose_.markers_used / markers_ : 0.0};
  }

  [[nodiscard]] const ToolPose& last_pose() const { return last_pose_; }
  Method& method() { return method_; }

 private:
  Method method_;
  CameraModel camera_;
  Tool tool_;
  double floor_px_;
  double markers_;
  ToolPose last_pose_;
};

}  // namespace otrack
