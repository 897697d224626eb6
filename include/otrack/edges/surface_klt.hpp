#pragma once
// KLT on the model's surface: features found on the faces that look at the camera, each
// tied to the 3D point of the face under it, tracked frame to frame by pyramidal
// Lucas-Kanade (cv::calcOpticalFlowPyrLK), and a pose fitted to them by the library's LM
// with Tukey weights. This is the fast frame-to-frame half of the Fraunhofer line tracker:
// it carries the pose through blur and motion, and the edges correct its drift (the edge
// tracker drops features that the corrected pose no longer puts where they are, and
// starts them over when the two disagree).
//
// Only a crop around the tool is converted and searched, so the cost does not grow with the
// image; it is converted once a frame, and the edges read their pixels from it (grey_of).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/edge_model.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/pose/levenberg_marquardt.hpp>
#include <otrack/pose/projection_jacobian.hpp>

namespace otrack {

struct SurfaceKltOptions {
  int max_features = 120;
  int reseed_below = 70;         // look for more features when fewer are left
  double quality = 0.01;         // cv::goodFeaturesToTrack's, of the best corner
  double min_distance_px = 6.0;
  int window_px = 11;
  int pyramid_levels = 2;
  double max_lk_error = 25.0;    // LK's mean absolute difference per pixel of the window
  double edge_keep_out_px = 4.0; // features this near the silhouette slide with the background
  double margin_px = 60.0;       // around the tool, for the crop: the motion a frame may bring
  int min_features = 12;
  double inlier_px = 2.0;
  double point_noise_px = 0.5;
  // LK starts each feature where the start pose puts it, not where it was: for fast motion
  // with a good start (a filter's prediction), which LK's pyramid alone cannot reach.
  bool flow_from_start = false;
};

// A KLT pose: the fitted pose, its covariance, how many features agreed.
struct KltFit {
  Eigen::Isometry3d T_camera_tool = Eigen::Isometry3d::Identity();
  PoseCovariance covariance = PoseCovariance::Identity() * 1e6;
  int features = 0;
  int inliers = 0;
  double rms_px = 0.0;
};

inline constexpr int kMaxKltFeatures = 200;  // a cap on the features one fit uses

class SurfaceKlt {
 public:
  explicit SurfaceKlt(SurfaceKltOptions options = {}) : o_(options) {}

  void reset() {
    pixels_.clear();
    points_.clear();
    prev_.release();
    cur_valid_ = false;
  }
  // This frame's grey over r, as a view, when track() has converted a crop that holds it
  // (so that the edges need not convert the same pixels again); nothing otherwise.
  [[nodiscard]] std::optional<cv::Mat> grey_of(const cv::Rect& r) const {
    if (!cur_valid_ || (r & rect_) != r) return std::nullopt;
    return cur_(r - rect_.tl());
  }
  [[nodiscard]] std::size_t features() const { return points_.size(); }
  [[nodiscard]] const SurfaceKltOptions& options() const { return o_; }
  SurfaceKltOptions& options() { return o_; }

  // Tracks the features from the last `refresh` into `frame` and fits a pose from T_start.
  // Nothing when too few features survive or the fit fails.
  std::optional<KltFit> track(const cv::Mat& frame_bgr, const CameraModel& camera, const Eigen::Isometry3d& T_start) {
    if (prev_.empty() || static_cast<int>(points_.size()) < std::max(o_.min_features, 6)) return std::nullopt;
    if ((rect_ & cv::Rect(0, 0, frame_bgr.cols, frame_bgr.rows)) != rect_) return std::nullopt;  // not the last frame's size
    crop_gray(frame_bgr, rect_, cur_);
    cur_valid_ = true;
    prev_px_.clear();
    for (const cv::Point2f& p : pixels_) prev_px_.emplace_back(p.x - static_cast<float>(rect_.x), p.y - static_cast<float>(rect_.y));
    next_px_.clear();
    status_.clear();
    error_.clear();
    int flags = 0;
    if (o_.flow_from_start) {
      for (std::size_t i = 0; i < points_.size(); ++i) {
        const Eigen::Vector3d p = T_start * points_[i];
        const Eigen::Vector2d q = p.z() > 1.0 ? camera.project(p) : Eigen::Vector2d(pixels_[i].x, pixels_[i].y);
        next_px_.emplace_back(static_cast<float>(q.x() - rect_.x), static_cast<float>(q.y() - rect_.y));
      }
      flags = cv::OPTFLOW_USE_INITIAL_FLOW;
    }
    cv::calcOpticalFlowPyrLK(prev_, cur_, prev_px_, next_px_, status_, error_, cv::Size(o_.window_px, o_.window_px),
                             o_.pyramid_levels, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03),
                             flags);
    std::size_t kept = 0;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      if (!status_[i] || !(error_[i] <= o_.max_lk_error)) continue;
      pixels_[kept] = cv::Point2f(next_px_[i].x + static_cast<float>(rect_.x), next_px_[i].y + static_cast<float>(rect_.y));
      points_[kept] = points_[i];
      ++kept;
    }
    pixels_.resize(kept);
    points_.resize(kept);
    if (static_cast<int>(kept) < std::max(o_.min_features, 6)) return std::nullopt;
    return fit(camera, T_start);
  }

  // After the frame's final pose T: drops features T does not put where they are, looks for
  // new ones on the visible faces when few are left (unless `seed` is false: T is KLT's own
  // and what covers the faces is not known), and keeps this frame's crop for the next track().
  void refresh(const cv::Mat& frame_bgr, const CameraModel& camera, const EdgeModel& model, const Eigen::Isometry3d& T,
               bool seed = true) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const Eigen::Vector3d p = T * points_[i];
      if (p.z() <= 1.0) continue;
      const Eigen::Vector2d q = camera.project(p);
      if ((q - Eigen::Vector2d(pixels_[i].x, pixels_[i].y)).norm() > o_.inlier_px) continue;
      pixels_[kept] = pixels_[i];
      points_[kept] = points_[i];
      ++kept;
    }
    pixels_.resize(kept);
    points_.resize(kept);
    const bool have_cur = cur_valid_;
    cur_valid_ = false;
    // The crop: the projected model and a margin for the next frame's motion.
    verts_.resize(model.vertices.size());
    double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
    for (std::size_t i = 0; i < model.vertices.size(); ++i) {
      verts_[i] = T * model.vertices[i];
      if (verts_[i].z() <= 1.0) {
        reset();
        return;
      }
      const Eigen::Vector2d q = camera.project(verts_[i]);
      x0 = std::min(x0, q.x());
      y0 = std::min(y0, q.y());
      x1 = std::max(x1, q.x());
      y1 = std::max(y1, q.y());
    }
    const cv::Rect frame_rect(0, 0, frame_bgr.cols, frame_bgr.rows);
    const auto around = [&](double m) {
      return cv::Rect(cv::Point(static_cast<int>(x0 - m), static_cast<int>(y0 - m)),
                      cv::Point(static_cast<int>(x1 + m), static_cast<int>(y1 + m))) &
             frame_rect;
    };
    // The crop stays while the tool keeps three quarters of the margin inside it: this
    // frame's grey crop, converted by track(), is then the next frame's previous one.
    if (const cv::Rect needed = around(0.75 * o_.margin_px); have_cur && (needed & rect_) == needed) {
      std::swap(prev_, cur_);
    } else {
      rect_ = around(o_.margin_px);
      if (rect_.area() < 16) {
        reset();
        return;
      }
      crop_gray(frame_bgr, rect_, prev_);
    }
    if (!seed || static_cast<int>(points_.size()) >= o_.reseed_below) return;
    // Where new features may be: the faces toward the camera, shrunk away from the outline,
    // and not too near a feature already tracked.
    mask_.create(rect_.size(), CV_8UC1);
    mask_.setTo(0);
    for (const auto& t : model.triangles) {
      const Eigen::Vector3d& a = verts_[static_cast<std::size_t>(t[0])];
      const Eigen::Vector3d n = (verts_[static_cast<std::size_t>(t[1])] - a).cross(verts_[static_cast<std::size_t>(t[2])] - a);
      if (n.dot(a) >= 0.0) continue;
      cv::Point poly[3];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d q = camera.project(verts_[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])]);
        poly[k] = cv::Point(static_cast<int>(std::lround(q.x())) - rect_.x, static_cast<int>(std::lround(q.y())) - rect_.y);
      }
      cv::fillConvexPoly(mask_, poly, 3, cv::Scalar(255));
    }
    const int k = 2 * static_cast<int>(o_.edge_keep_out_px) + 1;
    cv::erode(mask_, mask_, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
    for (const cv::Point2f& p : pixels_)
      cv::circle(mask_, cv::Point(static_cast<int>(p.x) - rect_.x, static_cast<int>(p.y) - rect_.y),
                 static_cast<int>(o_.min_distance_px), cv::Scalar(0), -1);
    const int wanted = std::min(o_.max_features, kMaxKltFeatures) - static_cast<int>(points_.size());
    if (wanted <= 0) return;
    corners_.clear();
    cv::goodFeaturesToTrack(prev_, corners_, wanted, o_.quality, o_.min_distance_px, mask_);
    const Eigen::Isometry3d T_inv = T.inverse();
    for (const cv::Point2f& c : corners_) {
      const Eigen::Vector2d px(static_cast<double>(c.x) + rect_.x, static_cast<double>(c.y) + rect_.y);
      const Eigen::Vector3d d = camera.ray(px);
      // The nearest face toward the camera under the feature.
      double best = 1e18;
      for (const auto& t : model.triangles) {
        const Eigen::Vector3d& a = verts_[static_cast<std::size_t>(t[0])];
        const Eigen::Vector3d e1 = verts_[static_cast<std::size_t>(t[1])] - a, e2 = verts_[static_cast<std::size_t>(t[2])] - a;
        if (e1.cross(e2).dot(a) >= 0.0) continue;
        const Eigen::Vector3d pv = d.cross(e2);
        const double det = e1.dot(pv);
        if (std::abs(det) < 1e-12) continue;
        const Eigen::Vector3d tv = -a;
        const double u = tv.dot(pv) / det;
        if (u < 0.0 || u > 1.0) continue;
        const Eigen::Vector3d qv = tv.cross(e1);
        const double v = d.dot(qv) / det;
        if (v < 0.0 || u + v > 1.0) continue;
        const double s = e2.dot(qv) / det;
        if (s > 0.0) best = std::min(best, s);
      }
      if (best >= 1e17) continue;
      pixels_.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
      points_.push_back(T_inv * (best * d));
    }
  }

 private:
  static void crop_gray(const cv::Mat& bgr, const cv::Rect& r, cv::Mat& out) {
    cv::cvtColor(bgr(r), out, cv::COLOR_BGR2GRAY);
  }

  // Weighted reprojection errors of the features, with an analytic Jacobian.
  struct KltProblem {
    using Hessian = Eigen::Matrix<double, 6, 6>;
    using Gradient = PoseIncrement;
    const CameraModel& camera;
    const std::vector<Eigen::Vector3d>& points;
    const std::vector<cv::Point2f>& pixels;
    const std::vector<double>& w;
    int n;
    double cost(const Eigen::Isometry3d& T) const {
      double c = 0.0;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d p = T * points[static_cast<std::size_t>(i)];
        if (p.z() <= 1.0) return std::numeric_limits<double>::infinity();
        const cv::Point2f& m = pixels[static_cast<std::size_t>(i)];
        c += w[static_cast<std::size_t>(i)] * (camera.project(p) - Eigen::Vector2d(m.x, m.y)).squaredNorm();
      }
      return c;
    }
    bool linearize(const Eigen::Isometry3d& T, Hessian& H, Gradient& g) const {
      H.setZero();
      g.setZero();
      Eigen::Matrix<double, 2, 6> J;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d arm = T.linear() * points[static_cast<std::size_t>(i)];
        const Eigen::Vector3d p = T.translation() + arm;
        if (p.z() <= 1.0) return false;
        const cv::Point2f& m = pixels[static_cast<std::size_t>(i)];
        const Eigen::Vector2d e = project_with_jacobian(camera, p, arm, J) - Eigen::Vector2d(m.x, m.y);
        const double wi = w[static_cast<std::size_t>(i)];
        H.noalias() += wi * J.transpose() * J;
        g.noalias() += wi * J.transpose() * e;
      }
      return true;
    }
    static Eigen::Isometry3d moved(const Eigen::Isometry3d& T, const Gradient& d) { return apply_increment(d, T); }
  };

  std::optional<KltFit> fit(const CameraModel& camera, const Eigen::Isometry3d& T_start) {
    const int n = static_cast<int>(std::min<std::size_t>(points_.size(), kMaxKltFeatures));
    std::vector<double>& w = w_;
    std::vector<double>& err = err_;
    w.assign(static_cast<std::size_t>(n), 1.0);
    err.assign(static_cast<std::size_t>(n), 0.0);
    Eigen::Isometry3d T = T_start;
    Eigen::Matrix<double, 6, 6> JtJ;
    LevenbergMarquardtOptions lm;
    lm.max_iterations = 10;
    lm.relative_tolerance = 1e-6;  // each round is reweighted anyway (as the edge fit's)
    lm.hessian_at_solution = true;
    const auto errors_at = [&](const Eigen::Isometry3d& X) {
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d p = X * points_[static_cast<std::size_t>(i)];
        if (p.z() <= 1.0) return false;
        err[static_cast<std::size_t>(i)] =
            (camera.project(p) - Eigen::Vector2d(pixels_[static_cast<std::size_t>(i)].x, pixels_[static_cast<std::size_t>(i)].y)).norm();
      }
      return true;
    };
    const KltProblem problem{camera, points_, pixels_, w, n};
    for (int round = 0; round < 3; ++round) {
      const LevenbergMarquardtResult res = levenberg_marquardt(T, problem, JtJ, lm);
      if (!std::isfinite(res.cost) || !errors_at(T)) return std::nullopt;
      // Tukey weights on the robust scale of the point errors.
      std::vector<double>& sorted = sorted_;
      sorted = err;
      std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
      const double sigma = std::max(0.5, 1.4826 * sorted[static_cast<std::size_t>(n / 2)]);
      for (int i = 0; i < n; ++i) {
        const double u = err[static_cast<std::size_t>(i)] / (4.685 * sigma);
        w[static_cast<std::size_t>(i)] = u < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
      }
    }
    KltFit f;
    f.T_camera_tool = T;
    f.features = n;
    double ss = 0.0;
    for (int i = 0; i < n; ++i)
      if (err[static_cast<std::size_t>(i)] <= o_.inlier_px) {
        ++f.inliers;
        ss += err[static_cast<std::size_t>(i)] * err[static_cast<std::size_t>(i)];
      }
    if (f.inliers < o_.min_features) return std::nullopt;
    f.rms_px = std::sqrt(ss / f.inliers);
    f.covariance = pose_covariance(JtJ, f.rms_px, static_cast<std::size_t>(f.inliers), o_.point_noise_px);
    return f;
  }

  SurfaceKltOptions o_;
  std::vector<cv::Point2f> pixels_;        // where each feature is, frame pixels
  std::vector<Eigen::Vector3d> points_;    // its point on the model, tool frame
  cv::Mat prev_, cur_, mask_;
  cv::Rect rect_;
  bool cur_valid_ = false;  // cur_ holds this frame's crop (between track() and refresh())
  std::vector<cv::Point2f> prev_px_, next_px_, corners_;
  std::vector<std::uint8_t> status_;
  std::vector<float> error_;
  std::vector<Eigen::Vector3d> verts_;
  std::vector<double> w_, err_, sorted_;  // fit()'s weights, point errors and their sorted copy
};

}  // namespace otrack
