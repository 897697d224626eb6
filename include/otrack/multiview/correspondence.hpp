#pragma once
// Which blobs in different cameras are the same sphere, for spheres that all look alike.
//
// Every pair of blobs in two cameras that lies on each other's epipolar line (within
// epipolar_px) is a hypothesis. Its two rays give a point; the point's silhouette is looked
// for in every other camera (a blob within view_match_px of where the sphere model puts it),
// and the point is solved again from all its views. Hypotheses seen by the most cameras,
// then with the least error, are taken first; a blob belongs to one sphere only. What is
// left out here (a marker seen twice only where two markers share an epipolar line) the
// registration's second pass, which projects the fitted tool into every camera, takes
// back (multiview/rig_spheres.hpp).
//
// Spheres of distinct colours (the JHU tracker's; Blob::color, markers/color_blobs.hpp) are
// matched within their colour only: a blob pairs with, and is looked for among, blobs of
// its own colour, so that two spheres crossing each other's epipolar line stay apart.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include <otrack/core/observations.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/multiview/rig_geometry.hpp>
#include <otrack/multiview/triangulation.hpp>

namespace otrack {

struct CorrespondenceOptions {
  double epipolar_px = 3.0;    // distance of a blob from the other blob's epipolar line
  double view_match_px = 3.0;  // distance of a blob from where a point's silhouette should be
  double min_depth_mm = 1.0;   // a point must be at least this far in front of its cameras
};

inline constexpr std::size_t kMaxRigHypotheses = 128;

struct SphereHypothesis {
  SphereViews views;
  double squared_error_px2 = 0.0;
};

class SphereCorrespondence {
 public:
  SphereCorrespondence() = default;
  SphereCorrespondence(const RigGeometry& rig, double radius, CorrespondenceOptions options = {})
      : radius_(radius), options_(options) {
    for (std::size_t a = 0; a < rig.size(); ++a) {
      fx_[a] = rig.camera(a).fx();
      for (std::size_t b = 0; b < rig.size(); ++b) E_[a][b] = a == b ? Eigen::Matrix3d::Zero() : rig.essential(a, b);
    }
  }

  [[nodiscard]] const CorrespondenceOptions& options() const { return options_; }
  // Blob i of camera c undistorted (x/z, y/z, 1), as of the last call.
  [[nodiscard]] const Eigen::Vector3d& normalised(std::size_t c, std::size_t i) const { return normalised_[c][i]; }
  // Hypotheses that did not fit (more than kMaxRigHypotheses in one bundle).
  [[nodiscard]] std::size_t dropped() const { return dropped_; }

  // The spheres found in the cameras' blobs (obs[c]: camera c's; a bad frame has none),
  // each with the views that see it, at most one sphere per blob.
  // `rig`: the one this was made for.
  void operator()(const RigGeometry& rig, std::span<const BlobObservations> obs,
                  StaticVector<SphereViews, kMaxRigPoints>& spheres) {
    spheres.clear();
    hypotheses_.clear();
    dropped_ = 0;
    const std::size_t C = std::min(obs.size(), rig.size());
    for (std::size_t c = 0; c < C; ++c) {
      normalised_[c].clear();
      for (const Blob& b : obs[c].blobs) {
        const Eigen::Vector2d n = rig.camera(c).undistort(b.centroid);
        normalised_[c].push_back(Eigen::Vector3d(n.x(), n.y(), 1.0));
      }
    }
    for (std::size_t a = 0; a < C; ++a)
      for (std::size_t b = a + 1; b < C; ++b)
        for (std::size_t i = 0; i < normalised_[a].size(); ++i)
          for (std::size_t j = 0; j < normalised_[b].size(); ++j)
            if (obs[a].blobs[i].color == obs[b].blobs[j].color && epipolar_px(a, i, b, j) <= options_.epipolar_px)
              grow(rig, obs, a, i, b, j);
    // The most views first, then the least error.
    std::sort(hypotheses_.begin(), hypotheses_.end(), [](const SphereHypothesis& x, const SphereHypothesis& y) {
      if (x.views.size() != y.views.size()) return x.views.size() > y.views.size();
      return x.squared_error_px2 < y.squared_error_px2;
    });
    for (std::size_t c = 0; c < C; ++c) taken_[c].fill(false);
    for (const SphereHypothesis& h : hypotheses_) {
      bool free = true;
      for (const SphereView& v : h.views) free = free && !taken_[v.camera][v.blob];
      if (!free) continue;
      if (!spheres.push_back(h.views)) break;
      for (const SphereView& v : h.views) taken_[v.camera][v.blob] = true;
    }
  }

 private:
  // Mean distance (px) of each blob from the other's epipolar line.
  [[nodiscard]] double epipolar_px(std::size_t a, std::size_t i, std::size_t b, std::size_t j) const {
    const Eigen::Vector3d& xa = normalised_[a][i];
    const Eigen::Vector3d& xb = normalised_[b][j];
    const Eigen::Vector3d lb = E_[a][b] * xa;  // in b
    const Eigen::Vector3d la = E_[b][a] * xb;  // in a
    const double db = std::abs(lb.dot(xb)) / std::max(1e-12, lb.head<2>().norm()) * fx_[b];
    const double da = std::abs(la.dot(xa)) / std::max(1e-12, la.head<2>().norm()) * fx_[a];
    return 0.5 * (da + db);
  }

  // The point of blobs (a, i) and (b, j), looked for in every other camera.
  void grow(const RigGeometry& rig, std::span<const BlobObservations> obs, std::size_t a, std::size_t i, std::size_t b,
            std::size_t j) {
    SphereHypothesis h;
    h.views.push_back(view(obs, a, i));
    h.views.push_back(view(obs, b, j));
    Eigen::Vector3d X;
    if (!detail::triangulate_linear(rig, h.views, X) || !in_front(rig, X, h.views)) return;
    for (std::size_t c = 0; c < obs.size() && c < rig.size(); ++c) {
      if (c == a || c == b || obs[c].blobs.empty()) continue;
      // Where its silhouette should be (detail::silhouette_centre_px): well inside
      // view_match_px, at a fraction of the full model's cost.
      const Eigen::Vector3d p = rig.camera(c).T_camera_rig() * X;
      if (p.z() < options_.min_depth_mm || p.z() <= radius_) continue;
      const Eigen::Vector2d px = detail::silhouette_centre_px(rig.camera(c), p, radius_);
      const int color = obs[a].blobs[i].color;
      std::size_t nearest = 0;
      double best = options_.view_match_px;
      bool found = false;
      for (std::size_t k = 0; k < obs[c].blobs.size(); ++k) {
        if (obs[c].blobs[k].color != color) continue;
        const double d = (obs[c].blobs[k].centroid - px).norm();
        if (d <= best) { best = d; nearest = k; found = true; }
      }
      if (found) h.views.push_back(view(obs, c, nearest));
    }
    if (h.views.size() > 2 && !detail::triangulate_linear(rig, h.views, X)) return;
    if (!in_front(rig, X, h.views)) return;
    for (const SphereView& v : h.views)
      h.squared_error_px2 += (rig.camera(v.camera).project(rig.camera(v.camera).T_camera_rig() * X) - v.centroid_px).squaredNorm();
    if (!hypotheses_.push_back(h)) ++dropped_;
  }

  [[nodiscard]] SphereView view(std::span<const BlobObservations> obs, std::size_t c, std::size_t i) const {
    return {static_cast<std::uint8_t>(c), static_cast<std::uint8_t>(i), obs[c].blobs[i].centroid, normalised_[c][i].head<2>()};
  }

  [[nodiscard]] bool in_front(const RigGeometry& rig, const Eigen::Vector3d& X, const SphereViews& views) const {
    for (const SphereView& v : views)
      if ((rig.camera(v.camera).T_camera_rig() * X).z() < options_.min_depth_mm) return false;
    return true;
  }

  double radius_ = 0.0;
  CorrespondenceOptions options_;
  std::array<std::array<Eigen::Matrix3d, kMaxRigCameras>, kMaxRigCameras> E_{};
  std::array<double, kMaxRigCameras> fx_{};
  std::array<StaticVector<Eigen::Vector3d, kMaxBlobs>, kMaxRigCameras> normalised_{};
  std::array<std::array<bool, kMaxBlobs>, kMaxRigCameras> taken_{};
  StaticVector<SphereHypothesis, kMaxRigHypotheses> hypotheses_;
  std::size_t dropped_ = 0;
};

}  // namespace otrack
