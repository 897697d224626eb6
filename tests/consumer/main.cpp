// Uses the installed headers the way a robotics project would: a typed pipeline, from the
// headers of the stages it uses (the umbrella otrack/otrack.hpp works as well, and costs a
// header-only build 3x the compile time).
#include <cstdio>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <otrack/core/pipeline.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

int main() {
  cv::Mat image(120, 160, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::circle(image, {80, 60}, 10, cv::Scalar(0, 200, 230), cv::FILLED);
  auto tracker = otrack::MemorySource<otrack::Bgr8>(std::vector<cv::Mat>{image}) |
                 otrack::HsvThreshold{{{20, 100, 100}, {35, 255, 255}}} | otrack::Blobs{};
  std::size_t blobs = 0;
  tracker.run([&](const otrack::BlobObservations& o) { blobs = o.blobs.size(); });
  // A function otrack::compiled defines (inline in the header-only build).
  otrack::Kalman filter;
  const bool passes_lost = !filter.process(otrack::ToolPose{}).tracked();
  std::printf("consumer: %zu blob(s)\n", blobs);
  return blobs == 1 && passes_lost ? 0 : 1;
}
