#pragma once
// A calibrated rig: its cameras (each with T_camera_rig), where each sits, the epipolar
// geometry of every pair, and whether two cameras can see the same point at all.
//
// The first camera is the reference: a rig's poses are given in its frame (formats.md: the
// other camera files carry rotation / translation = T_camera_reference). Its own
// T_camera_rig need not be the identity (a synthetic rig's frame is its centre), so poses
// are carried from the rig frame into the reference camera's by T_reference_rig().

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/camera.hpp>

namespace otrack {

inline constexpr std::size_t kMaxRigCameras = 8;
inline constexpr std::size_t kMaxRigMarkers = 16;  // markers of one tool
inline constexpr std::size_t kMaxRigPoints = 32;   // spheres found in one bundle

class RigGeometry {
 public:
  RigGeometry() = default;
  explicit RigGeometry(std::vector<CameraModel> cameras) : cameras_(std::move(cameras)) {
    const std::size_t n = cameras_.size();
    if (n < 2 || n > kMaxRigCameras)
      throw std::invalid_argument("otrack::RigGeometry: " + std::to_string(n) + " cameras; a rig has 2 to " +
                                  std::to_string(kMaxRigCameras));
    for (std::size_t c = 0; c < n; ++c) {
      if (cameras_[c].width() <= 0 || cameras_[c].height() <= 0)
        throw std::invalid_argument("otrack::RigGeometry: camera " + std::to_string(c) + " has no image size");
      centres_.push_back(cameras_[c].T_camera_rig().inverse().translation());
    }
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        if ((centres_[a] - centres_[b]).norm() < 1e-6)
          throw std::invalid_argument("otrack::RigGeometry: cameras " + std::to_string(a) + " and " + std::to_string(b) +
                                      " sit at the same place (is a camera file's rotation / translation missing?)");
  }

  [[nodiscard]] std::size_t size() const { return cameras_.size(); }
  [[nodiscard]] const CameraModel& camera(std::size_t c) const { return cameras_[c]; }
  [[nodiscard]] const std::vector<CameraModel>& cameras() const { return cameras_; }
  // Camera c's centre in the rig frame (mm).
  [[nodiscard]] const Eigen::Vector3d& centre(std::size_t c) const { return centres_[c]; }
  [[nodiscard]] const Eigen::Isometry3d& T_reference_rig() const { return cameras_[0].T_camera_rig(); }

  // E with x_b^T E x_a = 0 for the normalised coordinates x = (x, y, 1) of one point seen
  // by cameras a and b.
  [[nodiscard]] Eigen::Matrix3d essential(std::size_t a, std::size_t b) const {
    const Eigen::Isometry3d T_b_a = cameras_[b].T_camera_rig() * cameras_[a].T_camera_rig().inverse();
    const Eigen::Vector3d& t = T_b_a.translation();
    Eigen::Matrix3d tx;
    tx << 0.0, -t.z(), t.y(), t.z(), 0.0, -t.x(), -t.y(), t.x(), 0.0;
    return tx * T_b_a.linear();
  }

  // Do cameras a and b see a common point between min_mm and max_mm from camera a? Points
  // on a grid over a's image at a few depths, projected into b.
  [[nodiscard]] bool share_view(std::size_t a, std::size_t b, double min_mm, double max_mm) const {
    const CameraModel& ca = cameras_[a];
    const CameraModel& cb = cameras_[b];
    const Eigen::Isometry3d T_b_a = cb.T_camera_rig() * ca.T_camera_rig().inverse();
    constexpr int kGrid = 12, kDepths = 8;
    for (int d = 0; d < kDepths; ++d) {
      const double z = min_mm + (max_mm - min_mm) * d / (kDepths - 1);
      for (int gy = 0; gy < kGrid; ++gy)
        for (int gx = 0; gx < kGrid; ++gx) {
          const Eigen::Vector2d px((gx + 0.5) * ca.width() / kGrid, (gy + 0.5) * ca.height() / kGrid);
          const Eigen::Vector2d n = ca.undistort(px);
          const Eigen::Vector3d p_b = T_b_a * Eigen::Vector3d(n.x() * z, n.y() * z, z);
          if (p_b.z() <= 1.0) continue;
          const Eigen::Vector2d xy = p_b.head<2>() / p_b.z();
          const Eigen::Vector2d q = cb.project(p_b);
          // Far outside the lens's field the distortion polynomial folds back into the
          // image: only a projection that undistorts to the same ray counts.
          if (cb.in_image(q) && (cb.undistort(q) - xy).norm() < 1e-3) return true;
        }
    }
    return false;
  }

 private:
  std::vector<CameraModel> cameras_;
  std::vector<Eigen::Vector3d> centres_;
};

}  // namespace otrack
