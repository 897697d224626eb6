// Product of Tracking Experts: the product of Gaussian experts (PoTE eq. 3, Fig. 3), boxes
// as Gaussians (eq. 4), experts that abstain, poses fused in the tangent space of SE(3),
// and the box overlap trackers are scored by.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/core/pipeline.hpp>
#include <otrack/fusion/product_of_experts.hpp>

TEST_CASE("PoTE Fig. 3: two experts fuse to mean [250, 272.5] and variance diag(8.33, 12.5)") {
  otrack::Gaussian2 a, b;
  a.mean = {245, 270};
  b.mean = {255, 275};
  a.covariance = b.covariance = Eigen::Vector2d(16.66, 25).asDiagonal();
  const auto fused = otrack::product_of_experts<2>(a, b);
  REQUIRE(fused);
  CHECK(fused->mean.x() == Approx(250.0));
  CHECK(fused->mean.y() == Approx(272.5));
  CHECK(fused->covariance(0, 0) == Approx(8.33));
  CHECK(fused->covariance(1, 1) == Approx(12.5));
  CHECK(fused->covariance(0, 1) == Approx(0.0).margin(1e-12));
}

TEST_CASE("PoTE eq. 4: a box is a Gaussian at its centre with diag(w, h) / 6") {
  const auto g = otrack::box_gaussian({.x = 200, .y = 195, .w = 100, .h = 150});
  CHECK(g.mean.x() == Approx(250));
  CHECK(g.mean.y() == Approx(270));
  CHECK(g.covariance(0, 0) == Approx(100.0 / 6.0));  // 16.67: Fig. 3's expert
  CHECK(g.covariance(1, 1) == Approx(25.0));
}

TEST_CASE("experts that abstain drop out of the product, none present gives nothing") {
  otrack::Gaussian2 a;
  a.mean = {10, 20};
  a.covariance = Eigen::Matrix2d::Identity() * 4.0;
  const std::optional<otrack::Gaussian2> absent;
  const auto only_a = otrack::product_of_experts<2>(absent, std::optional(a), absent);
  REQUIRE(only_a);
  CHECK(only_a->mean.isApprox(a.mean));
  CHECK(only_a->covariance.isApprox(a.covariance));
  CHECK_FALSE(otrack::product_of_experts<2>(absent, absent));

  // A confident expert dominates an unsure one, in proportion to their information.
  otrack::Gaussian2 sure = a, unsure = a;
  sure.mean = {0, 0};
  sure.covariance = Eigen::Matrix2d::Identity() * 1.0;
  unsure.mean = {9, 9};
  unsure.covariance = Eigen::Matrix2d::Identity() * 8.0;
  const std::vector<otrack::Gaussian2> list{sure, unsure};
  const auto f = otrack::product_of_experts<2>(std::span<const otrack::Gaussian2>(list));
  REQUIRE(f);
  CHECK(f->mean.x() == Approx(1.0));  // (0 * 1 + 9 * 1/8) / (1 + 1/8)
  CHECK(f->covariance(0, 0) == Approx(8.0 / 9.0));
}

TEST_CASE("poses fuse in the tangent space of SE(3): the information-weighted middle, lost ones abstain") {
  const auto pose = [](const Eigen::Vector3d& t, double angle, double sigma_t, double sigma_r) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = t;
    otrack::PoseCovariance c = otrack::PoseCovariance::Zero();
    c.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * sigma_t * sigma_t;
    c.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * sigma_r * sigma_r;
    return otrack::ToolPose::tracked_pose({}, T, Eigen::Vector3d(0, 0, 100), 4, 0.3, c);
  };
  const std::array<otrack::ToolPose, 3> poses{
      pose({10, 0, 300}, 0.10, 1.0, 0.01), pose({12, 0, 300}, 0.20, 1.0, 0.01),
      otrack::ToolPose::lost({}, otrack::LostReason::too_few_markers)};
  const auto fused = otrack::fuse_poses(poses);
  REQUIRE(fused);
  CHECK(fused->tracked());
  CHECK(fused->T_camera_tool.translation().x() == Approx(11.0));
  const double angle = Eigen::AngleAxisd(fused->T_camera_tool.linear()).angle();
  CHECK(angle == Approx(0.15));
  CHECK(fused->covariance(0, 0) == Approx(0.5));  // two equal experts: half the variance
  CHECK(fused->covariance(5, 5) == Approx(0.5e-4));
  CHECK(fused->markers_used == 8);
  // The tip rides with the fused pose.
  CHECK((fused->tip_camera - fused->T_camera_tool * Eigen::Vector3d(0, 0, 100)).norm() < 1e-9);

  const std::array<otrack::ToolPose, 1> none{otrack::ToolPose::lost({}, otrack::LostReason::no_markers)};
  CHECK_FALSE(otrack::fuse_poses(none));
}

namespace {
struct Step {  // the frame number, as the experts' input
  int process(const otrack::GrayFrame& f) const { return static_cast<int>(f.stamp.sequence); }
};
struct Frames {
  std::optional<otrack::GrayFrame> next() {
    if (n == 3) return std::nullopt;
    otrack::GrayFrame f{otrack::ImageView<otrack::Gray8>::from(image), {}};
    f.stamp.sequence = static_cast<std::uint64_t>(n++);
    return f;
  }
  int n = 0;
  cv::Mat image = cv::Mat(2, 2, CV_8UC1, cv::Scalar(0));
};
// Fig. 3's two experts; the second abstains on odd frames (a detector below its threshold).
struct Left {
  std::optional<otrack::Gaussian2> process(const int&) const {
    return otrack::box_gaussian({.x = 195, .y = 195, .w = 100, .h = 150});
  }
};
struct Right {
  std::optional<otrack::Gaussian2> process(const int& frame) const {
    if (frame % 2 == 1) return std::nullopt;
    return otrack::box_gaussian({.x = 205, .y = 200, .w = 100, .h = 150});
  }
};
}  // namespace

TEST_CASE("in a pipeline: Experts, then ProductOfExperts over those that answered this frame") {
  std::vector<double> x;
  auto p = otrack::make_pipeline(Frames{}, Step{}, otrack::Experts<Left, Right>{Left{}, Right{}},
                                 otrack::ProductOfExperts{});
  p.run([&](const std::optional<otrack::Gaussian2>& g) { x.push_back(g ? g->mean.x() : -1.0); });
  REQUIRE(x.size() == 3);
  CHECK(x[0] == Approx(250.0));  // both: Fig. 3's fused mean
  CHECK(x[1] == Approx(245.0));  // the right expert abstained: the left one alone
  CHECK(x[2] == Approx(250.0));
}

TEST_CASE("IoU: the PASCAL overlap of two boxes") {
  const otrack::Box a{.x = 0, .y = 0, .w = 10, .h = 10};
  CHECK(otrack::iou(a, a) == Approx(1.0));
  CHECK(otrack::iou(a, {.x = 5, .y = 0, .w = 10, .h = 10}) == Approx(50.0 / 150.0));
  CHECK(otrack::iou(a, {.x = 10, .y = 0, .w = 10, .h = 10}) == 0.0);  // touching: no overlap
  CHECK(otrack::iou(a, {.x = 2, .y = 2, .w = 0, .h = 5}) == 0.0);     // empty
}
