#pragma once
// The comparison a user would otherwise write: the sphere method as MOTT's paper
// describes it, with virtual module classes run in a list, composed from OpenCV calls
// (cvtColor + inRange + findContours + minEnclosingCircle + solvePnPRansac +
// cv::KalmanFilter). Kept as it is on purpose: it is the baseline, not a stage of otrack.

#include <algorithm>
#include <memory>
#include <numeric>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <otrack/core/camera.hpp>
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

class KalmanFiltering : public Module {
 public:
  KalmanFiltering() : kf_(12, 6, 0, CV_64F) {
    cv::setIdentity(kf_.transitionMatrix);
    kf_.measurementMatrix = cv::Mat::zeros(6, 12, CV_64F);
    for (int i = 0; i < 6; ++i) kf_.measurementMatrix.at<double>(i, i) = 1.0;
    cv::setIdentity(kf_.processNoiseCov, cv::Scalar::all(1e-2));
    cv::setIdentity(kf_.measurementNoiseCov, cv::Scalar::all(1e-1));
    cv::setIdentity(kf_.errorCovPost, cv::Scalar::all(1));
  }
  void execute(FrameData& d) override {
    const double dt = 1.0 / 30.0;
    for (int i = 0; i < 6; ++i) kf_.transitionMatrix.at<double>(i, i + 6) = dt;
    kf_.predict();
    if (!d.found) return;
    cv::Mat z(6, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      z.at<double>(i) = d.tvec.at<double>(i);
      z.at<double>(i + 3) = d.rvec.at<double>(i);
    }
    const cv::Mat x = kf_.correct(z);
    for (int i = 0; i < 3; ++i) {
      d.tvec.at<double>(i) = x.at<double>(i);
      d.rvec.at<double>(i) = x.at<double>(i + 3);
    }
  }

 private:
  cv::KalmanFilter kf_;
};

// MOTT's pipeline: a list of modules called in order, through virtual functions.
class Pipeline {
 public:
  Pipeline(const otrack::Tool& tool, const otrack::CameraModel& cam, float min_radius) {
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

  const FrameData& execute(const cv::Mat& image) {
    data_.image = image;
    for (auto& m : modules_) m->execute(data_);
    return data_;
  }

 private:
  std::vector<std::unique_ptr<Module>> modules_;
  FrameData data_;
};

}  // namespace mott
