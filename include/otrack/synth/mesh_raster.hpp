#pragma once
// Triangles drawn into an image by casting a ray per sub-pixel: the nearest triangle along
// each ray wins (a depth buffer), and a pixel takes the mean colour of its ss x ss samples,
// so that edges carry their area coverage, as the sphere renderer's do. Rays follow the
// camera's lens model (its distortion), so the image matches CameraModel::project.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <otrack/core/camera.hpp>

namespace otrack {

// A triangle in the camera frame, mm, and what the caller's shader needs to know of it.
struct RasterTriangle {
  Eigen::Vector3d a, b, c;
  int id = 0;
};

// What a sample's ray met.
struct RasterHit {
  int triangle = -1;  // index into the span; -1: nothing
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // camera frame
};

// The buffers of one raster_triangles call, kept between calls (no allocation per frame).
struct RasterScratch {
  std::vector<cv::Rect> bounds;
  std::vector<Eigen::Vector3f> rays;
  std::vector<float> depth;
  std::vector<int> owner;
};

// Casts ss x ss rays per pixel of the triangles' image bounds and adds, into `accum`
// (CV_32FC3, the image size), `weight` times each pixel's colour: shade(hit) for samples
// that met a triangle, `background` (CV_32FC3) for the rest; pixels no triangle can reach
// get the background alone. shade(const RasterHit&) -> Eigen::Vector3f (BGR 0..255).
template <class Shade>
void raster_triangles(cv::Mat& accum, const cv::Mat& background, const CameraModel& camera,
                      std::span<const RasterTriangle> triangles, int ss, float weight, RasterScratch& scratch,
                      Shade&& shade) {
  // The pixels that may see a triangle: the bounds of the projected corners, a margin for
  // the lens' bending of straight edges.
  int x0 = camera.width(), y0 = camera.height(), x1 = -1, y1 = -1;
  std::vector<cv::Rect>& bounds = scratch.bounds;
  bounds.assign(triangles.size(), cv::Rect());
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const RasterTriangle& t = triangles[i];
    if (t.a.z() < 1.0 || t.b.z() < 1.0 || t.c.z() < 1.0) continue;  // behind or at the lens: not drawn
    double bx0 = 1e18, by0 = 1e18, bx1 = -1e18, by1 = -1e18;
    for (const Eigen::Vector3d* p : {&t.a, &t.b, &t.c}) {
      const Eigen::Vector2d q = camera.project(*p);
      bx0 = std::min(bx0, q.x());
      by0 = std::min(by0, q.y());
      bx1 = std::max(bx1, q.x());
      by1 = std::max(by1, q.y());
    }
    const int m = camera.has_distortion() ? 3 : 1;
    const cv::Rect r = cv::Rect(cv::Point(static_cast<int>(std::floor(bx0)) - m, static_cast<int>(std::floor(by0)) - m),
                                cv::Point(static_cast<int>(std::ceil(bx1)) + m + 1, static_cast<int>(std::ceil(by1)) + m + 1)) &
                       cv::Rect(0, 0, camera.width(), camera.height());
    bounds[i] = r;
    if (r.area() == 0) continue;
    x0 = std::min(x0, r.x);
    y0 = std::min(y0, r.y);
    x1 = std::max(x1, r.x + r.width);
    y1 = std::max(y1, r.y + r.height);
  }
  const cv::Mat& bg_f = background;
  cv::scaleAdd(bg_f, weight, accum, accum);
  if (x1 <= x0 || y1 <= y0) return;
  const int W = (x1 - x0) * ss, H = (y1 - y0) * ss;
  // The rays of the samples (z = 1), the nearest depth and triangle per sample.
  std::vector<Eigen::Vector3f>& rays = scratch.rays;
  rays.resize(static_cast<std::size_t>(W) * H);
  const bool pinhole = !camera.has_distortion() && camera.K()(0, 1) == 0.0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector2d px(x0 + (u + 0.5) / ss - 0.5, y0 + (v + 0.5) / ss - 0.5);
      const Eigen::Vector2d n = pinhole ? Eigen::Vector2d((px.x() - camera.cx()) / camera.fx(), (px.y() - camera.cy()) / camera.fy())
                                        : camera.undistort(px);
      rays[static_cast<std::size_t>(v) * W + u] = Eigen::Vector3f(static_cast<float>(n.x()), static_cast<float>(n.y()), 1.0f);
    }
  std::vector<float>& depth = scratch.depth;
  depth.assign(rays.size(), std::numeric_limits<float>::infinity());
  std::vector<int>& owner = scratch.owner;
  owner.assign(rays.size(), -1);
  const double margin = camera.has_distortion() ? 3.0 : 1.0;  // pixels: the lens bends straight edges
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const cv::Rect& r = bounds[i];
    if (r.area() == 0) continue;
    const Eigen::Vector3f a = triangles[i].a.cast<float>(), e1 = (triangles[i].b - triangles[i].a).cast<float>(),
                          e2 = (triangles[i].c - triangles[i].a).cast<float>();
    const std::array<Eigen::Vector2d, 3> q{camera.project(triangles[i].a), camera.project(triangles[i].b),
                                           camera.project(triangles[i].c)};
    for (int v = (r.y - y0) * ss; v < (r.y + r.height - y0) * ss; ++v) {
      // Scanline: where this row of samples crosses the projected triangle (a margin wider).
      const double py = y0 + (v + 0.5) / ss - 0.5;
      double lo = 1e18, hi = -1e18;
      for (int e = 0; e < 3; ++e) {
        const Eigen::Vector2d& p0 = q[static_cast<std::size_t>(e)];
        const Eigen::Vector2d& p1 = q[static_cast<std::size_t>((e + 1) % 3)];
        const double ya = std::min(p0.y(), p1.y()) - margin, yb = std::max(p0.y(), p1.y()) + margin;
        if (py < ya || py > yb) continue;
        const double dy = p1.y() - p0.y();
        const double x = std::abs(dy) < 1e-9 ? 0.5 * (p0.x() + p1.x())
                                             : p0.x() + (std::clamp(py, std::min(p0.y(), p1.y()), std::max(p0.y(), p1.y())) - p0.y()) * (p1.x() - p0.x()) / dy;
        lo = std::min(lo, x);
        hi = std::max(hi, x);
        if (std::abs(dy) < 1e-9) {
          lo = std::min(lo, std::min(p0.x(), p1.x()));
          hi = std::max(hi, std::max(p0.x(), p1.x()));
        }
      }
      if (hi < lo) continue;
      // Slanted edges move by up to |dx/dy| * margin over the margin band: widen by the
      // steepest edge's run over the band as well.
      double slope = 0.0;
      for (int e = 0; e < 3; ++e) {
        const Eigen::Vector2d d = q[static_cast<std::size_t>((e + 1) % 3)] - q[static_cast<std::size_t>(e)];
        if (std::abs(d.y()) > 1e-9) slope = std::max(slope, std::abs(d.x() / d.y()));
      }
      const double widen = margin * (1.0 + std::min(slope, 50.0));
      const int u0 = std::max((r.x - x0) * ss, static_cast<int>(std::floor((lo - widen - x0 + 0.5) * ss)));
      const int u1 = std::min((r.x + r.width - x0) * ss, static_cast<int>(std::ceil((hi + widen - x0 + 0.5) * ss)) + 1);
      for (int u = u0; u < u1; ++u) {
        const std::size_t k = static_cast<std::size_t>(v) * W + u;
        const Eigen::Vector3f& d = rays[k];
        // Moller-Trumbore: the ray s d meets a + p e1 + q e2.
        const Eigen::Vector3f pv = d.cross(e2);
        const float det = e1.dot(pv);
        if (std::abs(det) < 1e-12f) continue;
        const float inv = 1.0f / det;
        const Eigen::Vector3f tv = -a;
        const float p = tv.dot(pv) * inv;
        if (p < 0.0f || p > 1.0f) continue;
        const Eigen::Vector3f qv = tv.cross(e1);
        const float qq = d.dot(qv) * inv;
        if (qq < 0.0f || p + qq > 1.0f) continue;
        const float s = e2.dot(qv) * inv;
        if (s > 0.0f && s < depth[k]) {
          depth[k] = s;
          owner[k] = static_cast<int>(i);
        }
      }
    }
  }
  const float per_sample = weight / static_cast<float>(ss * ss);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      int hits = 0;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          const std::size_t k = static_cast<std::size_t>((y - y0) * ss + j) * W + (x - x0) * ss + i;
          if (owner[k] < 0) continue;
          ++hits;
          RasterHit h;
          h.triangle = owner[k];
          h.point = (rays[k] * depth[k]).cast<double>();
          sum += shade(static_cast<const RasterHit&>(h));
        }
      if (hits == 0) continue;
      const cv::Vec3f bg = bg_f.at<cv::Vec3f>(y, x);
      const Eigen::Vector3f bgv(bg[0], bg[1], bg[2]);
      sum += static_cast<float>(ss * ss - hits) * bgv;
      cv::Vec3f& out = accum.at<cv::Vec3f>(y, x);
      // The background went in whole above; replace it by the pixel's own mix.
      for (int c = 0; c < 3; ++c) out[c] += per_sample * sum[c] - weight * bgv[c];
    }
}

}  // namespace otrack
