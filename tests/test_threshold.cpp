// Thresholders: the classifier and the mask agree with OpenCV's own colour conversions.
#include <catch2/catch.hpp>

#include <opencv2/imgproc.hpp>

#include <otrack/core/pipeline.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/threshold.hpp>

namespace {

// Every 5th value per channel: 52^3 colours, all regions of every colour space.
cv::Mat colour_sweep() {
  cv::Mat m(52 * 52, 52, CV_8UC3);
  for (int b = 0; b < 52; ++b)
    for (int g = 0; g < 52; ++g)
      for (int r = 0; r < 52; ++r)
        m.at<cv::Vec3b>(b * 52 + g, r) = cv::Vec3b(static_cast<std::uint8_t>(b * 5), static_cast<std::uint8_t>(g * 5),
                                                    static_cast<std::uint8_t>(r * 5));
  return m;
}

template <class T>
int disagreements(T& threshold, const cv::Mat& bgr, const cv::Mat& reference) {
  cv::Mat img = bgr.clone();
  const auto mask = threshold.process(otrack::BgrFrame{otrack::ImageView<otrack::Bgr8>::from(img), {}});
  int n = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const bool ref = reference.at<std::uint8_t>(y, x) != 0;
      n += threshold.classify(bgr.ptr<std::uint8_t>(y) + 3 * x) != ref;
      n += (mask.image.pixel(x, y)[0] != 0) != ref;
    }
  return n;
}

}  // namespace

TEST_CASE("HSV: classify and mask are OpenCV's cvtColor + inRange, also for a hue range that wraps") {
  const cv::Mat bgr = colour_sweep();
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  SECTION("yellow, 20..35") {
    otrack::HsvThreshold t{{{20, 100, 100}, {35, 255, 255}}};
    cv::Mat ref;
    cv::inRange(hsv, cv::Scalar(20, 100, 100), cv::Scalar(35, 255, 255), ref);
    REQUIRE(cv::countNonZero(ref) > 100);
    REQUIRE(disagreements(t, bgr, ref) == 0);
  }
  SECTION("red, 170..10 wraps around 180") {
    otrack::HsvThreshold t{{{170, 80, 80}, {10, 255, 255}}};
    cv::Mat a, b, ref;
    cv::inRange(hsv, cv::Scalar(170, 80, 80), cv::Scalar(179, 255, 255), a);
    cv::inRange(hsv, cv::Scalar(0, 80, 80), cv::Scalar(10, 255, 255), b);
    cv::bitwise_or(a, b, ref);
    REQUIRE(cv::countNonZero(a) > 50);
    REQUIRE(cv::countNonZero(b) > 50);
    REQUIRE(disagreements(t, bgr, ref) == 0);
    const std::uint8_t pure_red[3] = {0, 0, 255};
    REQUIRE(t.classify(pure_red));
  }
  SECTION("an out-of-range bound is refused") {
    REQUIRE_THROWS_WITH(otrack::HsvThreshold({{0, 0, 0}, {180, 255, 255}}), Catch::Contains("H 0..179"));
  }
}

TEST_CASE("YUV: classify and mask are OpenCV's BGR2YUV + inRange") {
  const cv::Mat bgr = colour_sweep();
  cv::Mat yuv, ref;
  cv::cvtColor(bgr, yuv, cv::COLOR_BGR2YUV);
  cv::inRange(yuv, cv::Scalar(90, 20, 130), cv::Scalar(255, 110, 200), ref);
  otrack::YuvThreshold t{{{90, 20, 130}, {255, 110, 200}}};
  REQUIRE(cv::countNonZero(ref) > 100);
  REQUIRE(disagreements(t, bgr, ref) == 0);
  REQUIRE_THROWS(otrack::YuvThreshold({{10, 0, 0}, {5, 255, 255}}));
}

TEST_CASE("grey level threshold on grey frames, fused and unfused alike") {
  cv::Mat grey(60, 80, CV_8UC1, cv::Scalar(20));
  cv::circle(grey, {40, 30}, 9, cv::Scalar(200), cv::FILLED);
  otrack::GrayThreshold t{128, 255};
  otrack::Blobs blobs{{.min_area = 5}};
  const otrack::GrayFrame f{otrack::ImageView<otrack::Gray8>::from(grey), {}};
  const auto fused = blobs.process_fused(f, t);
  const auto unfused = blobs.process(t.process(f));
  REQUIRE(fused.blobs.size() == 1);
  REQUIRE(unfused.blobs.size() == 1);
  REQUIRE(fused.blobs[0].area == unfused.blobs[0].area);
  REQUIRE(fused.blobs[0].centroid.x() == Approx(40.0));
}

TEST_CASE("morphology: opening removes specks, closing fills holes, and it sits between threshold and blobs") {
  cv::Mat bgr(100, 100, CV_8UC3, cv::Scalar(30, 30, 30));
  cv::circle(bgr, {50, 50}, 15, cv::Scalar(0, 200, 230), cv::FILLED);
  bgr.at<cv::Vec3b>(10, 10) = cv::Vec3b(0, 200, 230);  // a one-pixel speck of marker colour
  bgr.at<cv::Vec3b>(50, 50) = cv::Vec3b(30, 30, 30);   // a one-pixel hole in the disc
  auto pipeline = otrack::MemorySource<otrack::Bgr8>(std::vector<cv::Mat>{bgr}) |
                  otrack::HsvThreshold{{{20, 100, 100}, {35, 255, 255}}} |
                  otrack::Morphology{otrack::MorphologyOp::open_close, 1} | otrack::Blobs{{.min_area = 1}};
  std::size_t blobs = 0;
  double area = 0;
  pipeline.run([&](const otrack::BlobObservations& o) {
    blobs = o.blobs.size();
    area = o.blobs.empty() ? 0 : o.blobs[0].area;
  });
  REQUIRE(blobs == 1);  // the speck is gone
  cv::Mat disc(100, 100, CV_8UC1, cv::Scalar(0));
  cv::circle(disc, {50, 50}, 15, cv::Scalar(255), cv::FILLED);
  REQUIRE(area == Approx(cv::countNonZero(disc)).margin(8));  // the hole is filled
}
