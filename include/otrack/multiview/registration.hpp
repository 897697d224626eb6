#pragma once
// Triangulated points to the tool's geometry: which point is which marker, the rigid fit,
// its fiducial registration error (FRE), and the target registration error (TRE) expected
// at the tip, by Fitzpatrick, West and Maurer's formula (IEEE TMI 17(5), 1998):
//
//   TRE^2(r) = FLE^2 / N * (1 + 1/3 * sum_k d_k^2 / f_k^2)
//
// N markers, FLE^2 the expected squared marker localisation error, d_k the distance of the
// target r from the k-th principal axis of the markers, f_k the markers' RMS distance from
// that axis.
//
// The assignment is searched exhaustively among those whose every pairwise distance matches
// the tool's within a tolerance (the deterministic form of RANSAC over the points: every
// hypothesis is tried, not a random sample of them; with a handful of markers that is
// cheaper than sampling): the most markers, then the least FRE. Mirror images have the same
// distances; the FRE tells them apart. Markers of distinct colours take points of their own
// colour only: that tells apart what the geometry cannot (a symmetric tool's turns).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <otrack/core/pose.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/multiview/rig_geometry.hpp>
#include <otrack/pose/rigid_fit.hpp>

namespace otrack {

struct RegistrationOptions {
  double distance_tolerance_mm = 2.0;  // |measured - tool| for every pair of matched points
  int min_markers = 3;                 // fewer: no pose
  double max_fre_mm = 1.0;             // a fit worse than this is no match
};

struct Registration {
  bool found = false;
  Eigen::Isometry3d T_rig_tool = Eigen::Isometry3d::Identity();
  std::array<int, kMaxRigMarkers> point{};  // point[i]: the point of marker i, -1 if none
  int markers = 0;
  double fre_mm = std::numeric_limits<double>::infinity();  // RMS residual of the fit
};

class PointRegistration {
 public:
  PointRegistration() = default;
  // `markers`: the tool's marker positions (tool frame, mm), at most kMaxRigMarkers.
  // `colors[i]`: marker i's colour (SphereColors::sphere; -1: any point), one per marker, or
  // none for markers that look alike.
  template <class Points>
  explicit PointRegistration(const Points& markers, RegistrationOptions options = {},
                             const std::vector<int>& colors = {})
      : options_(options) {
    for (const Eigen::Vector3d& m : markers) markers_.push_back(m);
    for (std::size_t i = 0; i < markers_.size(); ++i)
      for (std::size_t j = 0; j < markers_.size(); ++j) dist_[i][j] = (markers_[i] - markers_[j]).norm();
    if (!colors.empty() && colors.size() != markers_.size())
      throw std::invalid_argument("otrack::PointRegistration: " + std::to_string(colors.size()) + " colours for " +
                                  std::to_string(markers_.size()) + " markers");
    color_.fill(-1);
    for (std::size_t i = 0; i < colors.size(); ++i) color_[i] = colors[i];
    colored_ = std::any_of(colors.begin(), colors.end(), [](int c) { return c >= 0; });
  }

  [[nodiscard]] std::size_t marker_count() const { return markers_.size(); }
  [[nodiscard]] const Eigen::Vector3d& marker(std::size_t i) const { return markers_[i]; }
  [[nodiscard]] int marker_color(std::size_t i) const { return color_[i]; }
  [[nodiscard]] const RegistrationOptions& options() const { return options_; }

  // The best assignment of `points` (rig frame) to the markers, and its fit; point_colors[p]
  // is point p's colour (Blob::color), needed when the markers have colours: a marker of a
  // colour takes only points of that colour, a marker of none (-1) takes any point.
  Registration operator()(const StaticVector<Eigen::Vector3d, kMaxRigPoints>& points,
                          const std::array<int, kMaxRigPoints>* point_colors = nullptr) {
    if (point_colors == nullptr && colored_)
      throw std::invalid_argument("otrack::PointRegistration: the markers have colours; give the points' colours");
    points_ = &points;
    point_colors_ = point_colors;
    best_ = Registration{};
    std::array<int, kMaxRigMarkers> assign{};
    assign.fill(-1);
    std::array<bool, kMaxRigPoints> used{};
    search(0, 0, assign, used);
    return best_;
  }

  // The rigid fit of a given assignment (point[i] = -1: marker i unused).
  [[nodiscard]] Registration fit(const StaticVector<Eigen::Vector3d, kMaxRigPoints>& points,
                                 const std::array<int, kMaxRigMarkers>& point) const {
    std::array<Eigen::Vector3d, kMaxRigMarkers> a, b;
    std::size_t n = 0;
    for (std::size_t i = 0; i < markers_.size(); ++i)
      if (point[i] >= 0) {
        a[n] = markers_[i];
        b[n] = points[static_cast<std::size_t>(point[i])];
        ++n;
      }
    Registration r;
    r.point = point;
    r.markers = static_cast<int>(n);
    if (n < 3) return r;
    r.T_rig_tool = detail::fit_rigid<static_cast<int>(kMaxRigMarkers)>(a.data(), b.data(), n);
    double sum = 0.0;
    for (std::size_t k = 0; k < n; ++k) sum += (r.T_rig_tool * a[k] - b[k]).squaredNorm();
    r.fre_mm = std::sqrt(sum / static_cast<double>(n));
    r.found = true;
    return r;
  }

 private:
  // Marker i gets each unused point whose distances to the points given so far match, or none.
  void search(std::size_t i, int assigned, std::array<int, kMaxRigMarkers>& assign, std::array<bool, kMaxRigPoints>& used) {
    const auto& pts = *points_;
    const int left = static_cast<int>(markers_.size() - i);
    if (assigned + left < std::max(options_.min_markers, best_.markers)) return;  // cannot beat the best
    if (i == markers_.size()) {
      const Registration r = fit(pts, assign);
      if (!r.found || r.fre_mm > options_.max_fre_mm) return;
      if (r.markers > best_.markers || (r.markers == best_.markers && r.fre_mm < best_.fre_mm)) best_ = r;
      return;
    }
    for (std::size_t p = 0; p < pts.size(); ++p) {
      if (used[p]) continue;
      if (color_[i] >= 0 && (*point_colors_)[p] != color_[i]) continue;
      bool consistent = true;
      for (std::size_t j = 0; j < i && consistent; ++j)
        if (assign[j] >= 0)
          consistent = std::abs((pts[p] - pts[static_cast<std::size_t>(assign[j])]).norm() - dist_[i][j]) <=
                       options_.distance_tolerance_mm;
      if (!consistent) continue;
      assign[i] = static_cast<int>(p);
      used[p] = true;
      search(i + 1, assigned + 1, assign, used);
      used[p] = false;
    }
    assign[i] = -1;
    search(i + 1, assigned, assign, used);
  }

  StaticVector<Eigen::Vector3d, kMaxRigMarkers> markers_;
  std::array<std::array<double, kMaxRigMarkers>, kMaxRigMarkers> dist_{};
  std::array<int, kMaxRigMarkers> color_{};
  bool colored_ = false;  // some marker has a colour
  RegistrationOptions options_;
  const StaticVector<Eigen::Vector3d, kMaxRigPoints>* points_ = nullptr;
  const std::array<int, kMaxRigPoints>* point_colors_ = nullptr;
  Registration best_;
};

// Fitzpatrick's expected TRE (mm) at `target` (tool frame) for markers `used` (tool frame)
// localised with expected squared error fle2_mm2 (the trace of a marker's covariance).
template <class Points>
double expected_tre_mm(const Points& used, const Eigen::Vector3d& target, double fle2_mm2) {
  std::size_t n = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : used) { mean += p; ++n; }
  if (n < 3) return std::numeric_limits<double>::infinity();
  mean /= static_cast<double>(n);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : used) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d r = target - mean;
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = eig.eigenvectors().col(k);
    // f_k^2: mean squared distance of the markers from axis k.
    double f2 = 0.0;
    for (const Eigen::Vector3d& p : used) {
      const Eigen::Vector3d q = p - mean;
      f2 += q.squaredNorm() - std::pow(q.dot(axis), 2);
    }
    f2 /= static_cast<double>(n);
    const double d2 = r.squaredNorm() - std::pow(r.dot(axis), 2);
    if (f2 <= 1e-12) return std::numeric_limits<double>::infinity();  // markers on a line
    sum += d2 / f2;
  }
  return std::sqrt(fle2_mm2 / static_cast<double>(n) * (1.0 + sum / 3.0));
}

// The covariance of the rigid fit (otrack's pose tangent, core/pose.hpp, rig axes) from the
// covariances of the matched points: the fit is unweighted least squares, so the sandwich
// H^-1 (sum A_k^T S_k A_k) H^-1 with A_k = [I, -[R m_k]x], H = sum A_k^T A_k.
template <class Markers, class Covariances>
PoseCovariance registration_covariance(const Eigen::Isometry3d& T_rig_tool, const Markers& markers,
                                       const Covariances& covariances, std::size_t n) {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero(), M = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d q = T_rig_tool.linear() * markers[k];
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>().setIdentity();
    A.rightCols<3>() << 0.0, q.z(), -q.y(), -q.z(), 0.0, q.x(), q.y(), -q.x(), 0.0;
    H += A.transpose() * A;
    M += A.transpose() * covariances[k] * A;
  }
  const Eigen::Matrix<double, 6, 6> Hi = H.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  return Hi * M * Hi;
}

}  // namespace otrack
