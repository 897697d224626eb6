#pragma once
// A pinhole camera with OpenCV's distortion model, in Eigen.
//
// The distortion coefficients are OpenCV's, in OpenCV's order:
// (k1, k2, p1, p2[, k3[, k4, k5, k6[, s1, s2, s3, s4[, tau_x, tau_y]]]]).

#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace otrack {

class CameraModel {
 public:
  static constexpr std::size_t kMaxDistortion = 14;

  CameraModel() = default;
  CameraModel(int width, int height, double fx, double fy, double cx, double cy)
      : width_(width), height_(height) {
    K_ << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  }

  // Coefficients in OpenCV order; 0, 4, 5, 8, 12 or 14 of them.
  void set_distortion(const double* coeffs, std::size_t count) {
    if (count != 0 && count != 4 && count != 5 && count != 8 && count != 12 && count != 14)
      throw std::invalid_argument("otrack::CameraModel: " + std::to_string(count) +
                                  " distortion coefficients; OpenCV uses 4, 5, 8, 12 or 14");
    d_.fill(0.0);
    for (std::size_t i = 0; i < count; ++i) d_[i] = coeffs[i];
    n_dist_ = count;
    update_tilt();
  }
  void set_camera_matrix(const Eigen::Matrix3d& K) { K_ = K; }
  void set_image_size(int width, int height) { width_ = width; height_ = height; }
  // Where the camera sits in its rig: maps rig (world / reference camera) points into this camera.
  void set_T_camera_rig(const Eigen::Isometry3d& T) { T_camera_rig_ = T; }

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] const Eigen::Matrix3d& K() const { return K_; }
  [[nodiscard]] double fx() const { return K_(0, 0); }
  [[nodiscard]] double fy() const { return K_(1, 1); }
  [[nodiscard]] double cx() const { return K_(0, 2); }
  [[nodiscard]] double cy() const { return K_(1, 2); }
  [[nodiscard]] std::size_t distortion_count() const { return n_dist_; }
  [[nodiscard]] const std::array<double, kMaxDistortion>& distortion() const { return d_; }
  [[nodiscard]] const Eigen::Isometry3d& T_camera_rig() const { return T_camera_rig_; }
  [[nodiscard]] bool has_distortion() const {
    for (double c : d_) if (c != 0.0) return true;
    return false;
  }

  // Normalised, undistorted coordinates (x/z, y/z) -> distorted normalised coordinates.
  [[nodiscard]] Eigen::Vector2d distort(const Eigen::Vector2d& xy) const {
    const double x = xy.x(), y = xy.y();
    const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    const double radial = (1.0 + d_[0] * r2 + d_[1] * r4 + d_[4] * r6) /
                          (1.0 + d_[5] * r2 + d_[6] * r4 + d_[7] * r6);
    double xd = x * radial + 2.0 * d_[2] * x * y + d_[3] * (r2 + 2.0 * x * x) + d_[8] * r2 + d_[9] * r4;
    double yd = y * radial + d_[2] * (r2 + 2.0 * y * y) + 2.0 * d_[3] * x * y + d_[10] * r2 + d_[11] * r4;
    if (has_tilt_) {
      const Eigen::Vector3d v = tilt_ * Eigen::Vector3d(xd, yd, 1.0);
      xd = v.x() / v.z();
      yd = v.y() / v.z();
    }
    return {xd, yd};
  }

  // The same, with J = d(distorted) / d(undistorted) (analytic: the pose and triangulation
  // solvers and the sphere silhouette model call this in their inner loops).
  [[nodiscard]] Eigen::Vector2d distort(const Eigen::Vector2d& xy, Eigen::Matrix2d& J) const {
    const double x = xy.x(), y = xy.y();
    const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    const double num = 1.0 + d_[0] * r2 + d_[1] * r4 + d_[4] * r6;
    const double den = 1.0 + d_[5] * r2 + d_[6] * r4 + d_[7] * r6;
    const double radial = num / den;
    const double dnum = d_[0] + 2.0 * d_[1] * r2 + 3.0 * d_[4] * r4;
    const double dden = d_[5] + 2.0 * d_[6] * r2 + 3.0 * d_[7] * r4;
    const double drad = (dnum * den - num * dden) / (den * den);  // d radial / d r2
    const double p1 = d_[2], p2 = d_[3];
    double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) + d_[8] * r2 + d_[9] * r4;
    double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y + d_[10] * r2 + d_[11] * r4;
    J(0, 0) = radial + 2.0 * x * x * drad + 2.0 * p1 * y + 6.0 * p2 * x + 2.0 * x * (d_[8] + 2.0 * d_[9] * r2);
    J(0, 1) = 2.0 * x * y * drad + 2.0 * p1 * x + 2.0 * p2 * y + 2.0 * y * (d_[8] + 2.0 * d_[9] * r2);
    J(1, 0) = 2.0 * x * y * drad + 2.0 * p1 * x + 2.0 * p2 * y + 2.0 * x * (d_[10] + 2.0 * d_[11] * r2);
    J(1, 1) = radial + 2.0 * y * y * drad + 6.0 * p1 * y + 2.0 * p2 * x + 2.0 * y * (d_[10] + 2.0 * d_[11] * r2);
    if (has_tilt_) {
      const Eigen::Vector3d v = tilt_ * Eigen::Vector3d(xd, yd, 1.0);
      xd = v.x() / v.z();
      yd = v.y() / v.z();
      Eigen::Matrix2d T;
      T.row(0) = (tilt_.block<1, 2>(0, 0) - xd * tilt_.block<1, 2>(2, 0)) / v.z();
      T.row(1) = (tilt_.block<1, 2>(1, 0) - yd * tilt_.block<1, 2>(2, 0)) / v.z();
      J = T * J;
    }
    return {xd, yd};
  }

  // Normalised distorted coordinates -> pixels.
  [[nodiscard]] Eigen::Vector2d to_pixel(const Eigen::Vector2d& xd) const {
    return {K_(0, 0) * xd.x() + K_(0, 1) * xd.y() + K_(0, 2), K_(1, 1) * xd.y() + K_(1, 2)};
  }

  // A point in the camera frame (mm) -> pixel. The point must be in front (z > 0).
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const {
    const Eigen::Vector2d xy(p_camera.x() / p_camera.z(), p_camera.y() / p_camera.z());
    return to_pixel(distort(xy));
  }

  // Pixel -> normalised undistorted coordinates (the ray direction (x, y, 1)).
  // Gauss-Newton on the forward model, so it converges also where OpenCV's fixed-point
  // iteration needs many steps (strong distortion near the image border).
  [[nodiscard]] Eigen::Vector2d undistort(const Eigen::Vector2d& pixel) const {
    const double yd = (pixel.y() - K_(1, 2)) / K_(1, 1);
    const double xd = (pixel.x() - K_(0, 2) - K_(0, 1) * yd) / K_(0, 0);
    const Eigen::Vector2d target(xd, yd);
    if (!has_distortion()) return target;
    Eigen::Vector2d x = target;
    for (int it = 0; it < 20; ++it) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d f = distort(x, J) - target;
      if (f.squaredNorm() < 1e-24) break;
      const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);  // 2x2: solved in closed form
      if (std::abs(det) < 1e-12) break;
      x -= Eigen::Vector2d(J(1, 1) * f.x() - J(0, 1) * f.y(), J(0, 0) * f.y() - J(1, 0) * f.x()) / det;
    }
    return x;
  }

  // The unit ray through a pixel, camera frame.
  [[nodiscard]] Eigen::Vector3d ray(const Eigen::Vector2d& pixel) const {
    const Eigen::Vector2d n = undistort(pixel);
    return Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
  }

  [[nodiscard]] bool in_image(const Eigen::Vector2d& px, double margin = 0.0) const {
    return px.x() >= -0.5 + margin && px.y() >= -0.5 + margin && px.x() < width_ - 0.5 - margin &&
           px.y() < height_ - 0.5 - margin;
  }

 private:
  // OpenCV's tilted-sensor model (Scheimpflug), coefficients tau_x, tau_y.
  void update_tilt() {
    const double tx = d_[12], ty = d_[13];
    has_tilt_ = tx != 0.0 || ty != 0.0;
    if (!has_tilt_) return;
    const double cx = std::cos(tx), sx = std::sin(tx), cy = std::cos(ty), sy = std::sin(ty);
    Eigen::Matrix3d rot_x, rot_y, proj_z;
    rot_x << 1, 0, 0, 0, cx, sx, 0, -sx, cx;
    rot_y << cy, 0, -sy, 0, 1, 0, sy, 0, cy;
    const Eigen::Matrix3d rot_xy = rot_y * rot_x;
    proj_z << rot_xy(2, 2), 0, -rot_xy(0, 2), 0, rot_xy(2, 2), -rot_xy(1, 2), 0, 0, 1;
    tilt_ = proj_z * rot_xy;
  }

  int width_ = 0;
  int height_ = 0;
  Eigen::Matrix3d K_ = Eigen::Matrix3d::Identity();
  std::array<double, kMaxDistortion> d_{};
  std::size_t n_dist_ = 0;
  bool has_tilt_ = false;
  Eigen::Matrix3d tilt_ = Eigen::Matrix3d::Identity();
  Eigen::Isometry3d T_camera_rig_ = Eigen::Isometry3d::Identity();
};

}  // namespace otrack
