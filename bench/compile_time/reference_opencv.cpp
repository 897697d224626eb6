// The reference: the sphere method written by hand with OpenCV and Eigen, as a user would
// without otrack (VideoCapture, cvtColor, inRange, findContours, solvePnPRansac, a few
// Eigen operations). Compile time only: it is not meant to track well.
#include <cstdio>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

int main() {
  cv::VideoCapture capture("session.mp4");
  const cv::Matx33d K(1400, 0, 960, 0, 1400, 540, 0, 0, 1);
  const std::vector<cv::Point3f> object{{0, 0, 0}, {50, 0, 0}, {0, 80, 0}, {30, 40, 20}};
  cv::Mat frame, hsv, mask;
  while (capture.read(frame)) {
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    cv::inRange(hsv, cv::Scalar(35, 80, 80), cv::Scalar(85, 255, 255), mask);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    std::vector<cv::Point2f> centres;
    for (const auto& c : contours) {
      const cv::Moments m = cv::moments(c);
      if (m.m00 > 20) centres.emplace_back(static_cast<float>(m.m10 / m.m00), static_cast<float>(m.m01 / m.m00));
    }
    if (centres.size() != object.size()) continue;
    cv::Mat rvec, tvec, R;
    if (!cv::solvePnPRansac(object, centres, K, cv::noArray(), rvec, tvec)) continue;
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d Re;
    Eigen::Vector3d te;
    cv::cv2eigen(R, Re);
    cv::cv2eigen(tvec, te);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Re;
    T.translation() = te;
    const Eigen::Vector3d tip = T * Eigen::Vector3d(0, 0, -120);
    const Eigen::Quaterniond q(T.linear());
    std::printf("%f %f %f %f\n", tip.x(), tip.y(), tip.z(), q.w());
  }
}
