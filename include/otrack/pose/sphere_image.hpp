#pragma once
// Where a sphere appears in the image: the centre and size of its silhouette.
//
// The centroid of a sphere's image is not the image of its centre: off the optical axis
// the silhouette is an ellipse stretched away from the axis, and its centre lies outward
// of the projected centre. The pose estimator compares blob centroids with this model,
// which removes the bias instead of ignoring it.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/LU>

#include <otrack/core/camera.hpp>

namespace otrack {

struct SphereImage {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // the silhouette ellipse's centre, distorted
  double radius_px = 0.0;     // radius of the disc with the silhouette's area
  Eigen::Vector2d axis = Eigen::Vector2d::UnitX();      // radial direction, normalised plane
  Eigen::Vector2d centre_n = Eigen::Vector2d::Zero();   // the ellipse centre, normalised plane
  double a = 0.0, b = 0.0;                              // semi-axes, normalised plane
};

// A sphere of radius r centred at c (camera frame, mm). Returns false when the sphere is
// behind the camera or its silhouette is not a bounded ellipse.
inline bool sphere_image(const CameraModel& cam, const Eigen::Vector3d& c, double r, SphereImage& out) {
  const double d = c.norm();
  if (c.z() <= 0.0 || d <= r) return false;
  const double sin_a = r / d;
  const double cos_t = c.z() / d;
  const double q = cos_t * cos_t - sin_a * sin_a;  // > 0 while the cone stays in front
  if (q <= 1e-9) return false;
  const double cos_a = std::sqrt(1.0 - sin_a * sin_a);
  const double a = sin_a * cos_a / q;        // semi-major axis, normalised units (radial)
  const double b = sin_a / std::sqrt(q);     // semi-minor axis
  // Silhouette centre on the radial line: (tan(t+a) + tan(t-a)) / 2 = tan(t) cos^2(t) / q.
  const Eigen::Vector2d proj(c.x() / c.z(), c.y() / c.z());
  const Eigen::Vector2d centre = proj * (cos_t * cos_t / q);
  // Local area scale of the distortion, so the size check holds near the border too.
  Eigen::Matrix2d J;
  const Eigen::Vector2d xd = cam.distort(centre, J);
  const double det = std::abs(J.determinant());
  out.centre_px = cam.to_pixel(xd);
  out.radius_px = std::sqrt(a * b * det * cam.fx() * cam.fy());
  const double rho = proj.norm();
  out.axis = rho > 1e-12 ? Eigen::Vector2d(proj / rho) : Eigen::Vector2d::UnitX();
  out.centre_n = centre;
  out.a = a;
  out.b = b;
  return true;
}

// Lens distortion bends the ellipse, so the centroid of the distorted silhouette is not the
// distorted ellipse centre (a few tenths of a pixel off axis). This is the area centroid
// of the distorted ellipse by quadrature: a ring of 8 points at radius sqrt(1/2) of the unit
// disc is exact for polynomials to degree 3, each weighted by the distortion's area scale.
inline Eigen::Vector2d distorted_centroid(const CameraModel& cam, const SphereImage& s) {
  if (!cam.has_distortion()) return s.centre_px;
  const Eigen::Vector2d perp(-s.axis.y(), s.axis.x());
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0.0;
  // sqrt(1/2) (cos, sin) of k * 45 deg.
  constexpr double h = 0.70710678118654752440, q = 0.5;
  constexpr double ring[8][2] = {{h, 0.0}, {q, q}, {0.0, h}, {-q, q}, {-h, 0.0}, {-q, -q}, {0.0, -h}, {q, -q}};
  for (const auto& c : ring) {
    const Eigen::Vector2d x = s.centre_n + (s.a * c[0]) * s.axis + (s.b * c[1]) * perp;
    Eigen::Matrix2d J;
    const Eigen::Vector2d xd = cam.distort(x, J);
    const double w = std::abs(J.determinant());
    sum += w * xd;
    weight += w;
  }
  return cam.to_pixel(sum / weight);
}

}  // namespace otrack
