// Graph shapes: a chain as a stage, parallel branches over a bundle joined into one value,
// and experts that may abstain, fanned in to one stage.
#include <catch2/catch.hpp>

#include <array>
#include <chrono>
#include <optional>
#include <thread>
#include <tuple>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <otrack/core/branches.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/threshold/gray_threshold.hpp>

namespace {

// Two cameras' frames of one instant.
using Bundle = std::array<otrack::GrayFrame, 2>;

// A bundle source: n instants of two frames with a bright disc each, at different places.
struct TwoCameras {
  int n = 3;
  int produced = 0;
  cv::Mat a = cv::Mat(60, 80, CV_8UC1, cv::Scalar(0)), b = cv::Mat(60, 80, CV_8UC1, cv::Scalar(0));
  TwoCameras() {
    cv::circle(a, {20, 30}, 6, cv::Scalar(255), cv::FILLED);
    cv::circle(b, {60, 20}, 9, cv::Scalar(255), cv::FILLED);
  }
  std::optional<Bundle> next() {
    if (produced == n) return std::nullopt;
    Bundle out{otrack::GrayFrame{otrack::ImageView<otrack::Gray8>::from(a), {}},
               otrack::GrayFrame{otrack::ImageView<otrack::Gray8>::from(b), {}}};
    out[1].stamp.camera_id = 1;
    for (auto& f : out) f.stamp.sequence = static_cast<std::uint64_t>(produced);
    ++produced;
    return out;
  }
};

// Records the thread each call runs on; takes 5 ms, as a camera's work would.
struct Where {
  std::thread::id id;
  int process(const otrack::GrayFrame& f) {
    id = std::this_thread::get_id();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return f.image.width();
  }
};

}  // namespace

TEST_CASE("a chain is one stage: threshold and blobs fused inside it, as in a pipeline") {
  TwoCameras cams;
  const auto bundle = *cams.next();
  auto per_camera = otrack::chain(otrack::GrayThreshold{128, 255}, otrack::Blobs{});
  const otrack::BlobObservations obs = per_camera.process(bundle[0]);
  REQUIRE(obs.blobs.size() == 1);
  CHECK(obs.blobs[0].centroid.x() == Approx(20.0).margin(0.05));
  CHECK(obs.blobs[0].centroid.y() == Approx(30.0).margin(0.05));
}

// Stages that say whether they were handed feedback.
struct Doubler {
  int process(int v) { return 2 * v; }
};
struct SeesPrediction {
  bool fed = false;
  int process(int v) {
    fed = false;
    return v;
  }
  template <otrack::Predictor P>
  int process(int v, const P& p) {
    fed = true;
    return p.predict(0.0) ? v + 1000 : v;
  }
};
struct AlwaysPredicts {
  [[nodiscard]] std::optional<otrack::PosePrediction> predict(double) const { return otrack::PosePrediction{}; }
};

TEST_CASE("a chain given feedback hands it to each stage that takes it, and without it to none") {
  auto c = otrack::chain(Doubler{}, SeesPrediction{});
  CHECK(c.process(3) == 6);
  CHECK_FALSE(c.stage<1>().fed);
  CHECK(c.process(3, AlwaysPredicts{}) == 1006);  // Doubler has no feedback form: used as it is
  CHECK(c.stage<1>().fed);
  CHECK(c.process(3, otrack::NoPrediction{}) == 6);
  STATIC_REQUIRE(otrack::TakesFeedback<decltype(c), int, AlwaysPredicts>);
}

TEST_CASE("branches over a bundle: each camera's part through its own chain, joined as an array") {
  for (const int threads : {1, 2}) {
    auto per_camera = otrack::chain(otrack::GrayThreshold{128, 255}, otrack::Blobs{});
    std::vector<std::array<otrack::BlobObservations, 2>> joined;
    auto rig = otrack::make_pipeline(TwoCameras{}, otrack::BranchArray<decltype(per_camera), 2>{per_camera, {threads}});
    rig.run([&](const std::array<otrack::BlobObservations, 2>& j) { joined.push_back(j); });
    REQUIRE(joined.size() == 3);
    for (const auto& j : joined) {
      REQUIRE(j[0].blobs.size() == 1);
      REQUIRE(j[1].blobs.size() == 1);
      CHECK(j[0].blobs[0].centroid.x() == Approx(20.0).margin(0.05));
      CHECK(j[1].blobs[0].centroid.x() == Approx(60.0).margin(0.05));
      CHECK(j[1].stamp.camera_id == 1);
      CHECK(j[1].blobs[0].area > j[0].blobs[0].area);  // the larger disc, camera 1's
    }
  }
}

TEST_CASE("branches of different types join as a tuple, with two threads they run on two threads") {
  TwoCameras cams;
  const auto bundle = *cams.next();
  const std::tuple<otrack::GrayFrame, otrack::GrayFrame> parts{bundle[0], bundle[1]};
  otrack::Branches<Where, Where> two({.threads = 2}, Where{}, Where{});
  bool distinct = false;
  for (int i = 0; i < 20 && !distinct; ++i) {  // oneTBB may run both on one thread; rarely
    const auto [w0, w1] = two.process(parts);
    CHECK(w0 == 80);
    CHECK(w1 == 80);
    distinct = two.branch<0>().id != two.branch<1>().id;
  }
  CHECK(distinct);
  otrack::Branches<Where, Where> one({.threads = 1}, Where{}, Where{});
  (void)one.process(parts);
  CHECK(one.branch<0>().id == std::this_thread::get_id());  // one thread: one after the other, here
  CHECK(one.branch<1>().id == std::this_thread::get_id());
}

namespace {
// An expert that answers on even frames only, with its own id, and one that always does.
struct EvenOnly {
  std::optional<int> process(const int& frame) const {
    if (frame % 2 != 0) return std::nullopt;
    return 100 + frame;
  }
};
struct Always {
  std::optional<int> process(const int& frame) const { return 200 + frame; }
};
struct Frame {
  int process(const otrack::GrayFrame& f) const { return static_cast<int>(f.stamp.sequence); }
};
struct Singles {
  std::optional<otrack::GrayFrame> next() {
    if (n == 4) return std::nullopt;
    otrack::GrayFrame f{otrack::ImageView<otrack::Gray8>::from(image), {}};
    f.stamp.sequence = static_cast<std::uint64_t>(n++);
    return f;
  }
  int n = 0;
  cv::Mat image = cv::Mat(2, 2, CV_8UC1, cv::Scalar(0));
};
// The fan-in stage: the sum of the answers it got (PoTE multiplies Gaussians here).
struct Sum {
  int process(const otrack::ExpertAnswers<int, 2>& a) const {
    int s = 0;
    for (std::size_t i = 0; i < a.answers.size(); ++i) s += a.answers[i];
    return s * 10 + static_cast<int>(a.answers.size());
  }
};
}  // namespace

TEST_CASE("experts that may abstain: the fan-in stage gets those that answered, and knows which") {
  std::vector<int> out;
  auto p = otrack::make_pipeline(Singles{}, Frame{}, otrack::Experts<EvenOnly, Always>{EvenOnly{}, Always{}}, Sum{});
  p.run([&](int v) { out.push_back(v); });
  // Frame 0: 100 + 200 from two experts; 1: only Always (201); 2: 102 + 202; 3: 203.
  CHECK(out == std::vector<int>{3002, 2011, 3042, 2031});

  otrack::Experts<EvenOnly, Always> experts{EvenOnly{}, Always{}};
  const auto a = experts.process(1);
  REQUIRE(a.answers.size() == 1);
  CHECK(a.expert[0] == 1);  // the second expert answered
  CHECK(a.answers[0] == 201);
}
