// Image views wrap cv::Mat without copying, and know their pixel format.
#include <catch2/catch.hpp>

#include <otrack/core/image.hpp>
#include <otrack/core/static_vector.hpp>

TEST_CASE("an ImageView shares the cv::Mat's pixels both ways") {
  cv::Mat mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
  const auto view = otrack::ImageView<otrack::Bgr8>::from(mat);
  REQUIRE(view.width() == 64);
  REQUIRE(view.height() == 48);
  REQUIRE(view.data() == mat.data);
  REQUIRE(view.pixel(5, 7)[2] == 3);
  view.pixel(5, 7)[0] = 200;
  REQUIRE(mat.at<cv::Vec3b>(7, 5)[0] == 200);

  const cv::Mat back = view.mat();
  REQUIRE(back.data == mat.data);
  REQUIRE(back.type() == CV_8UC3);
  REQUIRE(back.step[0] == mat.step[0]);
}

TEST_CASE("an ImageView of a sub-matrix keeps the parent's stride") {
  cv::Mat mat(100, 100, CV_8UC1, cv::Scalar(0));
  cv::Mat roi = mat(cv::Rect(10, 20, 30, 40));
  const auto view = otrack::ImageView<otrack::Gray8>::from(roi);
  REQUIRE(view.stride() == 100);
  view.pixel(0, 0)[0] = 9;
  REQUIRE(mat.at<std::uint8_t>(20, 10) == 9);
}

TEST_CASE("an ImageView refuses a cv::Mat of another pixel format") {
  cv::Mat grey(10, 10, CV_8UC1);
  REQUIRE_THROWS_WITH(otrack::ImageView<otrack::Bgr8>::from(grey),
                      Catch::Contains("CV_8UC1") && Catch::Contains("expected CV_8UC3"));
}

TEST_CASE("a StaticVector holds up to its capacity and then refuses") {
  otrack::StaticVector<int, 3> v;
  REQUIRE(v.push_back(1));
  REQUIRE(v.push_back(2));
  REQUIRE(v.push_back(3));
  REQUIRE_FALSE(v.push_back(4));
  REQUIRE(v.size() == 3);
  REQUIRE(v.back() == 3);
  int sum = 0;
  for (int x : v) sum += x;
  REQUIRE(sum == 6);
}
