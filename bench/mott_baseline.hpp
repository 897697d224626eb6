#pragma once
// The comparison a user would otherwise write: the sphere method as MOTT's paper
// describes it, with virtual module classes run in a list, composed from OpenCV calls
// (cvtColor + inRange + findContours + minEnclosingCircle + solvePnPRansac +
// cv::KalmanFilter). Kept as it is on purpose: it is the baseline, not a stage of otrack.

#include <algorithm>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/tool.hpp>

namespace mott {

struct FrameData {
  cv::Mat image, hsv, mask;
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Point2f> centres;
  cv::Mat rvec, tvec;
  bool found = false;
  double timestamp = 0.0;
};

class Module {
 public:
  virtual ~Module() = default;
  virtual void initialize() {}
  virtual void execute(FrameData& data) = 0;
  virtual void finalize() {}
};

class HsvThresholding : public Module {
 public:
  explicit HsvThresholding(otrack::HsvRange r) : r_(r) {}
  void execute(FrameData& d) override {
    cv::cvtColor(d.image, d.hsv, cv::COLOR_BGR2HSV);
    cv::inRange(d.hsv, cv::Scalar(r_.low[0], r_.low[1], r_.low[2]), cv::Scalar(r_.high[0], r_.high[1], r_.high[2]), d.mask);
  }

 private:
  otrack::HsvRange r_;
};

class ContourExtraction : public Module {
 public:
  explicit ContourExtraction(float min_radius) : min_radius_(min_radius) {}
  void execute(FrameData& d) override {
    d.contours.clear();
    d.centres.clear();
    cv::findContours(d.mask, d.contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    for (const auto& c : d.contours) {
      cv::Point2f centre;
      float radius = 0;
      cv::minEnclosingCircle(c, centre, radius);
      // Round enough to be a sphere: contour area against its enclosing circle's.
      if (radius >= min_radius_ && cv::contourArea(c) > 0.75 * CV_PI * radius * radius) d.centres.push_back(centre);
    }
  }

 private:
  float min_radius_;
};

// Correspondence by trying every ordering of four blobs, PnP with RANSAC on each.
class PnpRansacPose : public Module {
 public:
  PnpRansacPose(const otrack::Tool& tool, const otrack::CameraModel& cam) {
    for (const auto& p : tool.spheres.points) object_.emplace_back(float(p.x()), float(p.y()), float(p.z()));
    K_ = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
    D_ = cv::Mat(1, static_cast<int>(cam.distortion_count()), CV_64F);
    for (int i = 0; i < D_.cols; ++i) D_.at<double>(i) = cam.distortion()[static_cast<std::size_t>(i)];
  }
  void execute(FrameData& d) override {
    d.found = false;
    if (d.centres.size() < object_.size() || d.centres.size() > 7) return;
    std::vector<int> idx(d.centres.size());
    std::iota(idx.begin(), idx.end(), 0);
    double best = 1e9;
    std::vector<cv::Point2f> image(object_.size()), projected;
    do {
      // Orderings that differ only beyond the first four are the same choice: skip them.
      if (!std::is_sorted(idx.begin() + static_cast<long>(object_.size()), idx.end())) continue;
      for (std::size_t i = 0; i < object_.size(); ++i) image[i] = d.centres[static_cast<std::size_t>(idx[i])];
      cv::Mat rvec, tvec;
      if (!cv::solvePnPRansac(object_, image, K_, D_, rvec, tvec, false, 50, 4.0f, 0.99, cv::noArray(), cv::SOLVEPNP_EPNP))
        continue;
      cv::projectPoints(object_, rvec, tvec, K_, D_, projected);
      double err = 0;
      for (std::size_t i = 0; i < image.size(); ++i) err += cv::norm(projected[i] - image[i]);
      if (err < best && tvec.at<double>(2) > 0) {
        best = err;
        d.rvec = rvec;
        d.tvec = tvec;
        d.found = true;
      }
    } while (std::next_permutation(idx.begin(), idx.end()));
    if (d.found) {
      std::vector<cv::Point2f> best_image;
      cv::projectPoints(object_, d.rvec, d.tvec, K_, D_, projected);
      for (const auto& p : projected) {  // the blob nearest each projected sphere
        auto nearest = std::min_element(d.centres.begin(), d.centres.end(),
                                        [&](auto a, auto b) { return cv::norm(a - p) < cv::norm(b - p); });
        best_image.push_back(*nearest);
      }
      cv::solvePnP(object_, best_image, K_, D_, d.rvec, d.tvec, true, cv::SOLVEPNP_ITERATIVE);
    }
  }

 private:
  std::vector<cv::Point3f> object_;
  cv::Mat K_, D_;
};

// MOTT's filter: a constant-velocity cv::KalmanFilter on the translation and the rotation
// vector (state t, r and their rates; the measurement t, r), with the noise of a hand-held
// tool: white-noise acceleration (500 mm/s², 5 rad/s², the same model as otrack's Kalman)
// over the frames' own time steps, and the measurement noise of a PnP pose (1 mm, 0.01 rad).
// Three things a correct one needs that a naive one lacks: the rotation vector is
// continuous only away from |r| = pi (past it the same rotation is written with the
// opposite axis), so each measured r is taken on the branch r/|r| (|r| + 2 pi k) nearest
// the prediction; the state starts at the first measurement (and again after a loss of
// more than `max_gap_s`), not at zero; and noise in physical units, not a fixed identity
// that makes the filter lag a moving tool by centimetres.
class KalmanFiltering : public Module {
 public:
  explicit KalmanFiltering(double max_gap_s = 0.5) : kf_(12, 6, 0, CV_64F), max_gap_s_(max_gap_s) {
    cv::setIdentity(kf_.transitionMatrix);
    kf_.measurementMatrix = cv::Mat::zeros(6, 12, CV_64F);
    for (int i = 0; i < 6; ++i) kf_.measurementMatrix.at<double>(i, i) = 1.0;
    kf_.measurementNoiseCov = cv::Mat::zeros(6, 6, CV_64F);
    for (int i = 0; i < 3; ++i) {
      kf_.measurementNoiseCov.at<double>(i, i) = kTranslationSigma * kTranslationSigma;
      kf_.measurementNoiseCov.at<double>(i + 3, i + 3) = kRotationSigma * kRotationSigma;
    }
  }
  void execute(FrameData& d) override {
    if (!started_ || d.timestamp - seen_ > max_gap_s_) {
      if (!d.found) return;
      start(d);
      return;
    }
    const double dt = d.timestamp > state_time_ ? d.timestamp - state_time_ : 1.0 / 30.0;
    state_time_ = d.timestamp;
    for (int i = 0; i < 6; ++i) kf_.transitionMatrix.at<double>(i, i + 6) = dt;
    set_process_noise(dt);
    const cv::Mat predicted = kf_.predict();
    if (!d.found) {  // the prediction becomes the state; no pose is reported
      predicted.copyTo(kf_.statePost);
      kf_.errorCovPre.copyTo(kf_.errorCovPost);
      return;
    }
    seen_ = d.timestamp;
    const cv::Vec3d r = nearest_branch(cv::Vec3d(d.rvec.at<double>(0), d.rvec.at<double>(1), d.rvec.at<double>(2)),
                                       cv::Vec3d(predicted.at<double>(3), predicted.at<double>(4), predicted.at<double>(5)));
    cv::Mat z(6, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      z.at<double>(i) = d.tvec.at<double>(i);
      z.at<double>(i + 3) = r[i];
    }
    const cv::Mat x = kf_.correct(z);
    for (int i = 0; i < 3; ++i) {
      d.tvec.at<double>(i) = x.at<double>(i);
      d.rvec.at<double>(i) = x.at<double>(i + 3);
    }
  }

  // The rotation vector equivalent to r (same rotation) nearest to `near`.
  static cv::Vec3d nearest_branch(const cv::Vec3d& r, const cv::Vec3d& near) {
    const double angle = cv::norm(r);
    if (angle < 1e-9) return r;
    const cv::Vec3d axis = r / angle;
    cv::Vec3d best = r;
    for (int k = -2; k <= 2; ++k) {
      const cv::Vec3d c = axis * (angle + 2.0 * CV_PI * k);
      if (cv::norm(c - near) < cv::norm(best - near)) best = c;
    }
    return best;
  }

 private:
  void start(const FrameData& d) {
    kf_.statePost = cv::Mat::zeros(12, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      kf_.statePost.at<double>(i) = d.tvec.at<double>(i);
      kf_.statePost.at<double>(i + 3) = d.rvec.at<double>(i);
    }
    // Known to the measurement noise; the rates unknown (about 1 m/s, a few rad/s).
    kf_.errorCovPost = cv::Mat::zeros(12, 12, CV_64F);
    for (int i = 0; i < 6; ++i) kf_.errorCovPost.at<double>(i, i) = kf_.measurementNoiseCov.at<double>(i, i);
    for (int i = 6; i < 9; ++i) kf_.errorCovPost.at<double>(i, i) = 1e6;
    for (int i = 9; i < 12; ++i) kf_.errorCovPost.at<double>(i, i) = 10.0;
    started_ = true;
    seen_ = state_time_ = d.timestamp;
  }

  // White-noise acceleration over dt, per axis: [dt^3/3 dt^2/2; dt^2/2 dt] * sigma^2.
  // Written into the filter's own 12x12 matrix: no allocation per frame.
  void set_process_noise(double dt) {
    kf_.processNoiseCov.setTo(0.0);
    for (int i = 0; i < 6; ++i) {
      const double a = i < 3 ? kTranslationAccel : kRotationAccel, q = a * a;
      kf_.processNoiseCov.at<double>(i, i) = q * dt * dt * dt / 3.0;
      kf_.processNoiseCov.at<double>(i, i + 6) = kf_.processNoiseCov.at<double>(i + 6, i) = q * dt * dt / 2.0;
      kf_.processNoiseCov.at<double>(i + 6, i + 6) = q * dt;
    }
  }

  static constexpr double kTranslationSigma = 1.0, kRotationSigma = 0.01;     // mm, rad
  static constexpr double kTranslationAccel = 500.0, kRotationAccel = 5.0;    // mm/s², rad/s²
  cv::KalmanFilter kf_;
  double max_gap_s_;
  bool started_ = false;
  double seen_ = 0.0, state_time_ = 0.0;  // of the last measurement, of the state
};

// MOTT's pipeline: a list of modules called in order, through virtual functions.
class Pipeline {
 public:
  Pipeline(const otrack::Tool& tool, const otrack::CameraModel& cam, float min_radius) {
    if (!tool.spheres.colors.empty())
      throw std::invalid_argument("MOTT baseline: tool '" + tool.name + "' tells its spheres apart by colour; MOTT did not");
    modules_.push_back(std::make_unique<HsvThresholding>(tool.spheres.color));
    modules_.push_back(std::make_unique<ContourExtraction>(min_radius));
    modules_.push_back(std::make_unique<PnpRansacPose>(tool, cam));
    modules_.push_back(std::make_unique<KalmanFiltering>());
    for (auto& m : modules_) m->initialize();
  }
  ~Pipeline() {
    for (auto& m : modules_) m->finalize();
  }
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  const FrameData& execute(const cv::Mat& image, double timestamp) {
    data_.image = image;
    data_.timestamp = timestamp;
    for (auto& m : modules_) m->execute(data_);
    return data_;
  }

 private:
  std::vector<std::unique_ptr<Module>> modules_;
  FrameData data_;
};

// The baseline's answer as otrack reports a pose, so that both run under the same metrics.
inline otrack::ToolPose to_tool_pose(const FrameData& d, const otrack::Tool& tool, const otrack::Stamp& stamp) {
  const int seen = static_cast<int>(d.centres.size());
  const int needed = static_cast<int>(tool.spheres.points.size());
  if (!d.found)
    return otrack::ToolPose::lost(
        stamp, seen < needed ? otrack::LostReason::too_few_markers : otrack::LostReason::no_consistent_match, seen);
  cv::Mat R;
  cv::Rodrigues(d.rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.matrix()(r, c) = R.at<double>(r, c);
  T.translation() = Eigen::Vector3d(d.tvec.at<double>(0), d.tvec.at<double>(1), d.tvec.at<double>(2));
  return otrack::ToolPose::tracked_pose(stamp, T, tool.tip, needed);
}

}  // namespace mott
