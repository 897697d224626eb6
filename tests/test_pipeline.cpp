// The pipeline runs MOTT's three phases, stops when asked, and fuses what can be fused.
#include <catch2/catch.hpp>

#include <algorithm>
#include <optional>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <otrack/core/pipeline.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/sources/decoded_frames.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/threshold/gray_threshold.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

namespace {

// A source of n blank frames (n = 0: endless), recording its lifecycle.
struct CountingSource {
  int n = 3;
  int produced = 0;
  std::vector<const char*>* log = nullptr;
  cv::Mat image = cv::Mat(4, 4, CV_8UC1, cv::Scalar(0));
  void initialize() { log->push_back("source.initialize"); }
  void finalize() { log->push_back("source.finalize"); }
  std::optional<otrack::GrayFrame> next() {
    if (n != 0 && produced == n) return std::nullopt;
    otrack::GrayFrame f{otrack::ImageView<otrack::Gray8>::from(image), {}};
    f.stamp.sequence = static_cast<std::uint64_t>(produced++);
    return f;
  }
};
static_assert(otrack::Source<CountingSource>);

struct Width {  // no lifecycle members at all: none are required
  int process(const otrack::GrayFrame& f) const { return f.image.width(); }
};
struct Doubler {
  std::vector<const char*>* log = nullptr;
  void initialize() { log->push_back("doubler.initialize"); }
  void finalize() { log->push_back("doubler.finalize"); }
  int process(const int& x) const { return 2 * x; }
};
struct Recorder {  // a sink: sees the value, passes it on
  std::vector<int>* seen = nullptr;
  void consume(const int& x) { seen->push_back(x); }
};

cv::Mat blob_scene() {
  cv::Mat bgr(240, 320, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::circle(bgr, {60, 60}, 12, cv::Scalar(0, 200, 230), cv::FILLED, cv::LINE_AA);   // yellow
  cv::circle(bgr, {200, 100}, 20, cv::Scalar(0, 210, 240), cv::FILLED, cv::LINE_AA);
  cv::rectangle(bgr, {100, 150}, {180, 160}, cv::Scalar(10, 220, 220), cv::FILLED);  // a bar
  cv::circle(bgr, {300, 230}, 15, cv::Scalar(0, 200, 230), cv::FILLED);  // cut by the border
  cv::circle(bgr, {250, 40}, 10, cv::Scalar(200, 50, 50), cv::FILLED);   // blue: not a marker
  return bgr;
}
const otrack::HsvRange kYellow{{20, 100, 100}, {35, 255, 255}};

}  // namespace

TEST_CASE("a run initializes every stage, processes every frame, then finalizes") {
  std::vector<const char*> log;
  std::vector<int> seen;
  auto p = otrack::make_pipeline(CountingSource{3, 0, &log}, Width{}, Doubler{&log}, Recorder{&seen});
  static_assert(std::is_same_v<decltype(p)::output_type, int>);
  int results = 0;
  const auto report = p.run([&](const int& v) { results += v; });
  REQUIRE(report.frames == 3);
  REQUIRE(report.reason == otrack::StopReason::source_exhausted);
  REQUIRE(seen == std::vector<int>{8, 8, 8});
  REQUIRE(results == 24);
  REQUIRE(log == std::vector<const char*>{"source.initialize", "doubler.initialize",
                                          "source.finalize", "doubler.finalize"});
}

TEST_CASE("a run stops at a frame limit, a time limit, or when asked from another thread") {
  std::vector<const char*> log;
  auto p = otrack::make_pipeline(CountingSource{0, 0, &log}, Width{});
  REQUIRE(p.run({}, {.max_frames = 5}).frames == 5);
  REQUIRE(p.run({}, {.max_frames = 5}).reason == otrack::StopReason::frame_limit);

  const auto timed = p.run({}, {.max_seconds = 0.05});
  REQUIRE(timed.reason == otrack::StopReason::time_limit);
  REQUIRE(timed.seconds >= 0.05);

  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    p.request_stop();
  });
  const auto stopped = p.run();
  stopper.join();
  REQUIRE(stopped.reason == otrack::StopReason::stop_requested);
  REQUIRE(stopped.frames > 0);
}

TEST_CASE("finalize runs even when a stage throws") {
  std::vector<const char*> log;
  struct Thrower {
    int process(const otrack::GrayFrame&) const { throw std::runtime_error("bad frame"); }
  };
  auto p = otrack::make_pipeline(CountingSource{3, 0, &log}, Thrower{});
  REQUIRE_THROWS_WITH(p.run(), "bad frame");
  REQUIRE(log.back() == std::string("source.finalize"));
}

TEST_CASE("source | stage | stage builds the same pipeline as make_pipeline") {
  auto p = otrack::MemorySource<otrack::Bgr8>(std::vector<cv::Mat>{blob_scene()}) | otrack::HsvThreshold{kYellow} |
           otrack::Blobs{{.min_area = 20}};
  static_assert(std::is_same_v<decltype(p),
                               otrack::Pipeline<otrack::MemorySource<otrack::Bgr8>,
                                                otrack::HsvThreshold, otrack::Blobs>>);
  std::size_t blobs = 0;
  p.run([&](const otrack::BlobObservations& obs) { blobs = obs.blobs.size(); });
  REQUIRE(blobs == 4);  // three yellow discs (one cut by the border) and the bar
}

TEST_CASE("fused and unfused thresholding give the same blobs") {
  const cv::Mat bgr = blob_scene();
  cv::Mat img = bgr.clone();
  const otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(img), {}};
  otrack::HsvThreshold threshold{kYellow};
  otrack::Blobs blobs{{.min_area = 20}};
  const auto fused = blobs.process_fused(frame, threshold);
  const auto unfused = blobs.process(threshold.process(frame));
  REQUIRE(fused.blobs.size() == unfused.blobs.size());
  for (std::size_t i = 0; i < fused.blobs.size(); ++i) {
    REQUIRE(fused.blobs[i].area == unfused.blobs[i].area);
    REQUIRE(fused.blobs[i].centroid == unfused.blobs[i].centroid);
  }
  // and the classifier is OpenCV's own HSV + inRange, pixel for pixel
  cv::Mat hsv, ref;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(20, 100, 100), cv::Scalar(35, 255, 255), ref);
  int disagreements = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x)
      disagreements += threshold.classify(bgr.ptr<std::uint8_t>(y) + 3 * x) != (ref.at<std::uint8_t>(y, x) != 0);
  REQUIRE(disagreements == 0);
}

TEST_CASE("the coarse-to-fine fused pass gives the full pass's blobs") {
  cv::Mat bgr(720, 1280, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::RNG rng(5);
  for (int i = 0; i < 25; ++i)
    cv::circle(bgr, {rng.uniform(0, 1280), rng.uniform(0, 720)}, rng.uniform(6, 60), cv::Scalar(0, 200, 230),
               cv::FILLED, cv::LINE_AA);
  cv::rectangle(bgr, {600, 300}, {900, 310}, cv::Scalar(0, 200, 230), cv::FILLED);  // a long thin bar
  const otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(bgr), {}};
  otrack::HsvThreshold threshold{kYellow};
  auto sorted = [](otrack::BlobObservations o) {
    std::sort(o.blobs.begin(), o.blobs.end(), [](const otrack::Blob& a, const otrack::Blob& b) {
      return a.centroid.y() != b.centroid.y() ? a.centroid.y() < b.centroid.y() : a.centroid.x() < b.centroid.x();
    });
    return o;
  };
  const auto full = sorted(otrack::Blobs{{.min_area = 20}}.process_fused(frame, threshold));
  for (int k : {2, 4, 6}) {
    CAPTURE(k);
    const auto coarse = sorted(otrack::Blobs{{.min_area = 20, .decimation = k}}.process_fused(frame, threshold));
    REQUIRE(coarse.blobs.size() == full.blobs.size());
    for (std::size_t i = 0; i < full.blobs.size(); ++i) {
      REQUIRE(coarse.blobs[i].area == full.blobs[i].area);
      REQUIRE(coarse.blobs[i].centroid == full.blobs[i].centroid);
    }
  }
}

namespace {
// Counts the pixels a pass classifies: what the pass costs, without a clock.
struct CountingThreshold {
  otrack::GrayThreshold threshold{128, 255};
  std::uint64_t* count;
  [[nodiscard]] bool classify(const std::uint8_t* p) const {
    ++*count;
    return threshold.classify(p);
  }
};
}  // namespace

TEST_CASE("max_rows: a tall blob is read on every s-th row and pixel, its run ends exact: the pixels read stop growing with its size") {
  // Discs of radius 30 to 240, centred off the pixel grid; max_rows 64 leaves the smallest whole.
  std::vector<double> per_disc;
  for (const int r : {30, 60, 120, 240}) {
    CAPTURE(r);
    const int size = 2 * r + 100;
    cv::Mat img(size, size, CV_8UC1, cv::Scalar(0));
    const double cx = size / 2.0 + 0.37, cy = size / 2.0 - 0.21;
    cv::circle(img, {static_cast<int>(cx * 256), static_cast<int>(cy * 256)}, r * 256, cv::Scalar(255), cv::FILLED,
               cv::LINE_AA, 8);
    const otrack::GrayFrame frame{otrack::ImageView<otrack::Gray8>::from(img), {}};
    std::uint64_t exact_count = 0, bounded_count = 0;
    const auto exact = otrack::Blobs{{.min_area = 20, .decimation = 8}}.process_fused(
        frame, CountingThreshold{.count = &exact_count});
    const auto bounded = otrack::Blobs{{.min_area = 20, .decimation = 8, .max_rows = 64}}.process_fused(
        frame, CountingThreshold{.count = &bounded_count});
    REQUIRE(exact.blobs.size() == 1);
    REQUIRE(bounded.blobs.size() == 1);
    const otrack::Blob& e = exact.blobs[0];
    const otrack::Blob& b = bounded.blobs[0];
    CHECK(e.centroid.x() == Approx(cx).margin(0.06));  // the anti-aliased drawing's own error
    CHECK(e.centroid.y() == Approx(cy).margin(0.06));
    // Rows are sampled, each run's ends are exact: the centroid moves by a tenth of a pixel
    // at most (0.08 px at radius 120, every 3rd row; 0.11 px at 240, every 7th).
    INFO("moved " << (b.centroid - e.centroid).norm() << " px");
    CHECK((b.centroid - e.centroid).norm() < 0.15);
    CHECK(b.area == Approx(e.area).epsilon(0.01));
    CHECK(b.roundness > 0.97);
    CHECK(b.fill == Approx(1.0).margin(0.03));
    CHECK(b.kurtosis == Approx(4.0 / 3.0).margin(0.02));
    // Under 2 x 64 rows tall (r 30, 60): read whole, exactly as without max_rows.
    if (r <= 60) CHECK(bounded_count == exact_count);
    if (r <= 60) CHECK(b.centroid == e.centroid);
    per_disc.push_back(static_cast<double>(bounded_count));
  }
  // 64x the disc's area from the first to the last, 49x the pixels read without max_rows;
  // with it, no disc reads more than the one just under 128 rows (r 60).
  CHECK(per_disc[2] < per_disc[1]);
  CHECK(per_disc[3] < per_disc[1]);
}

TEST_CASE("two spheres a pixel apart, joined on the coarse grid, are still both found, and a square patch is still not read") {
  // The sphere method's shape bounds. On the grid the two discs are one component of
  // kurtosis about 1.38 and roundness 0.4, which alone would fail those bounds.
  const otrack::BlobLimits sphere{.min_area = 20, .min_roundness = 0.6, .max_kurtosis = 1.36};
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(0));
  cv::circle(img, {100, 100}, 10, cv::Scalar(255), cv::FILLED);
  cv::circle(img, {96, 120}, 9, cv::Scalar(255), cv::FILLED);  // a pixel below the first
  std::uint64_t count = 0;
  const CountingThreshold threshold{.count = &count};
  const otrack::GrayFrame frame{otrack::ImageView<otrack::Gray8>::from(img), {}};
  const auto full = otrack::Blobs{sphere}.process_fused(frame, threshold);
  REQUIRE(full.blobs.size() == 2);
  for (int k : {2, 3, 4}) {
    CAPTURE(k);
    otrack::BlobLimits limits = sphere;
    limits.decimation = k;
    const auto coarse = otrack::Blobs{limits}.process_fused(frame, threshold);
    REQUIRE(coarse.blobs.size() == 2);
    for (std::size_t i = 0; i < 2; ++i) CHECK(coarse.blobs[i].centroid == full.blobs[i].centroid);
    // A square patch of marker colour beside them is dropped on the grid: its 6400 pixels
    // are not read.
    cv::Mat with_square = img.clone();
    cv::rectangle(with_square, {200, 60}, {279, 139}, cv::Scalar(255), cv::FILLED);
    const otrack::GrayFrame frame2{otrack::ImageView<otrack::Gray8>::from(with_square), {}};
    std::uint64_t without = 0, with = 0;
    otrack::Blobs{limits}.process_fused(frame, CountingThreshold{.count = &without});
    const auto seen = otrack::Blobs{limits}.process_fused(frame2, CountingThreshold{.count = &with});
    CHECK(seen.blobs.size() == 2);
    CHECK(static_cast<double>(with - without) < 1000.0);
  }
  // Two tall spheres (120 rows, max_rows 16: each alone read on every 7th row) one to six
  // pixels apart, side by side, stacked and diagonal, at every phase of the 7-pixel step:
  // they share a region (joined on the grid or not), which is read on every row and pixel,
  // and both are found as the full pass finds them.
  for (int j = 0; j < 7; ++j)
  for (int d = 122; d <= 127; ++d)
  for (const cv::Point offset : {cv::Point{d, 0}, cv::Point{0, d}, cv::Point{d - 40, d - 30}}) {
    CAPTURE(j, offset.x, offset.y);
    cv::Mat pair(400, 400, CV_8UC1, cv::Scalar(0));
    const cv::Point c{100 + j, 100 + j};
    cv::circle(pair, c, 60, cv::Scalar(255), cv::FILLED);
    cv::circle(pair, c + offset, 60, cv::Scalar(255), cv::FILLED);
    const otrack::GrayFrame pair_frame{otrack::ImageView<otrack::Gray8>::from(pair), {}};
    const auto every_pixel = otrack::Blobs{sphere}.process_fused(pair_frame, threshold);
    REQUIRE(every_pixel.blobs.size() == 2);
    otrack::BlobLimits tall = sphere;
    tall.decimation = 8;
    tall.max_rows = 16;
    const auto sampled = otrack::Blobs{tall}.process_fused(pair_frame, threshold);
    REQUIRE(sampled.blobs.size() == 2);
    for (std::size_t i = 0; i < 2; ++i) CHECK(sampled.blobs[i].centroid == every_pixel.blobs[i].centroid);
  }
}

TEST_CASE("max_rows below 8 is refused: so few rows do not give a blob's shape") {
  CHECK_THROWS_WITH(otrack::Blobs{{.max_rows = 4}}, Catch::Contains("max_rows is 4"));
  CHECK_NOTHROW(otrack::Blobs{{.max_rows = 0}});
  CHECK_NOTHROW(otrack::Blobs{{.max_rows = 8}});
}

TEST_CASE("blob moments: sub-pixel centroid, area and shape of a known disc") {
  cv::Mat mask(200, 200, CV_8UC1, cv::Scalar(0));
  // A disc of radius 30 centred between pixels: pixel centres inside it are set.
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      if ((x - 100.5) * (x - 100.5) + (y - 80.25) * (y - 80.25) <= 900.0) mask.at<std::uint8_t>(y, x) = 255;
  cv::rectangle(mask, {10, 150}, {109, 159}, cv::Scalar(255), cv::FILLED);  // 100 x 10 bar
  otrack::Blobs blobs{{.min_area = 10}};
  const auto obs = blobs.process({otrack::ImageView<otrack::Mask8>::from(mask), {}});
  REQUIRE(obs.blobs.size() == 2);
  const auto& disc = obs.blobs[0];
  CHECK(disc.centroid.x() == Approx(100.5).margin(0.05));
  CHECK(disc.centroid.y() == Approx(80.25).margin(0.05));
  CHECK(disc.area == Approx(std::numbers::pi * 30 * 30).epsilon(0.005));
  CHECK(disc.roundness > 0.97);
  CHECK(disc.fill == Approx(1.0).margin(0.03));
  const auto& bar = obs.blobs[1];
  CHECK(bar.area == 1000);
  CHECK(bar.centroid.x() == Approx(59.5));
  CHECK(bar.centroid.y() == Approx(154.5));
  CHECK(bar.roundness == Approx(0.1).margin(0.01));
  CHECK(bar.x_min == 10);
  CHECK(bar.x_max == 109);
  CHECK(bar.y_min == 150);
  CHECK(bar.y_max == 159);

  SECTION("limits reject what cannot be a marker") {
    otrack::Blobs round_only{{.min_area = 10, .min_roundness = 0.8}};
    const auto kept = round_only.process({otrack::ImageView<otrack::Mask8>::from(mask), {}});
    REQUIRE(kept.blobs.size() == 1);
    REQUIRE(kept.blobs[0].area == disc.area);
  }
}

TEST_CASE("blob kurtosis: 4/3 for ellipses, 1.4 for squares however turned, squares rejected on the grid and at full resolution alike") {
  cv::Mat bgr(720, 1280, CV_8UC3, cv::Scalar(40, 40, 40));
  const cv::Scalar yellow(0, 200, 230);
  cv::ellipse(bgr, {200, 200}, {70, 50}, 30.0, 0, 360, yellow, cv::FILLED, cv::LINE_AA);  // a sphere seen off-axis
  cv::circle(bgr, {200, 500}, 45, yellow, cv::FILLED, cv::LINE_AA);
  const auto square = [&](cv::Point2f c, float side, float angle) {
    cv::Point2f p[4];
    cv::RotatedRect(c, {side, side}, angle).points(p);
    cv::Point q[4];
    for (int i = 0; i < 4; ++i) q[i] = cv::Point(cvRound(p[i].x * 16), cvRound(p[i].y * 16));
    cv::fillConvexPoly(bgr, q, 4, yellow, cv::LINE_AA, 4);
  };
  square({600, 200}, 150, 0);
  square({900, 250}, 140, 27);
  square({700, 530}, 120, 45);
  // A disc cut to half by an edge (a sphere half behind an occluder).
  cv::circle(bgr, {1100, 550}, 60, yellow, cv::FILLED, cv::LINE_AA);
  cv::rectangle(bgr, {1100, 450}, {1200, 650}, cv::Scalar(40, 40, 40), cv::FILLED);
  const otrack::BgrFrame frame{otrack::ImageView<otrack::Bgr8>::from(bgr), {}};
  otrack::HsvThreshold threshold{kYellow};

  const auto all = otrack::Blobs{{.min_area = 100}}.process_fused(frame, threshold);
  REQUIRE(all.blobs.size() == 6);
  int ellipses = 0, squares = 0;
  for (const auto& b : all.blobs) {
    CAPTURE(b.centroid.x(), b.centroid.y(), b.kurtosis);
    if (b.centroid.x() < 300) {
      CHECK(b.kurtosis == Approx(4.0 / 3.0).margin(0.005));
      ++ellipses;
    } else if (b.centroid.x() > 1050) {
      CHECK(b.kurtosis > 1.36);  // half a disc: about 1.41
    } else {
      CHECK(b.kurtosis == Approx(1.4).margin(0.01));
      ++squares;
    }
  }
  CHECK(ellipses == 2);
  CHECK(squares == 3);

  // With the sphere method's bound: only the ellipses, from the full pass, the mask, and the
  // coarse-to-fine pass (which drops the squares before reading their pixels).
  for (int k : {1, 8, 16}) {
    CAPTURE(k);
    otrack::Blobs blobs{{.min_area = 100, .max_kurtosis = 1.36, .decimation = k}};
    const auto fused = blobs.process_fused(frame, threshold);
    const auto unfused = blobs.process(threshold.process(frame));
    REQUIRE(fused.blobs.size() == 2);
    REQUIRE(unfused.blobs.size() == 2);
    for (std::size_t i = 0; i < 2; ++i) {
      CHECK(fused.blobs[i].area == unfused.blobs[i].area);
      CHECK(fused.blobs[i].centroid == unfused.blobs[i].centroid);
      CHECK(fused.blobs[i].centroid.x() < 300);
    }
  }
}

TEST_CASE("8-connected runs join: a U shape and a diagonal are one blob each") {
  cv::Mat mask(20, 20, CV_8UC1, cv::Scalar(0));
  cv::rectangle(mask, {2, 2}, {3, 10}, cv::Scalar(255), cv::FILLED);
  cv::rectangle(mask, {8, 2}, {9, 10}, cv::Scalar(255), cv::FILLED);
  cv::rectangle(mask, {2, 11}, {9, 12}, cv::Scalar(255), cv::FILLED);
  for (int i = 0; i < 5; ++i) mask.at<std::uint8_t>(14 + i, 12 + i) = 255;
  otrack::Blobs blobs{{.min_area = 1}};
  const auto obs = blobs.process({otrack::ImageView<otrack::Mask8>::from(mask), {}});
  REQUIRE(obs.blobs.size() == 2);
  REQUIRE(obs.blobs[0].area == 2 * 18 + 16);
  REQUIRE(obs.blobs[1].area == 5);
}

namespace {

// Feedback: a Predictor that "predicts" the sequence number of the last frame it saw (in
// the translation's x), and a stage before it that records what it is told.
struct LastSeen {
  double seen = -1.0;
  double time = 0.0;
  int process(const int& frame) {
    seen = frame;
    time = frame;
    return frame;
  }
  [[nodiscard]] std::optional<otrack::PosePrediction> predict(double) const {
    if (seen < 0.0) return std::nullopt;
    otrack::PosePrediction p;
    p.T_camera_tool.translation().x() = seen;
    return p;
  }
};
static_assert(otrack::Predictor<LastSeen>);
struct Scaled : LastSeen {  // a second Predictor: 1000 times the frame
  int process(const int& frame) {
    LastSeen::process(frame * 1000);
    return frame;
  }
};

// Takes feedback when there is some; told, on each frame, what the predictor said.
struct Listener {
  std::vector<double> heard;  // -1: no prediction
  int process(const otrack::GrayFrame& f) { return static_cast<int>(f.stamp.sequence); }
  template <otrack::Predictor P>
  int process(const otrack::GrayFrame& f, const P& predictor) {
    const auto p = predictor.predict(0.0);
    heard.push_back(p ? p->T_camera_tool.translation().x() : -1.0);
    return static_cast<int>(f.stamp.sequence);
  }
};

}  // namespace

TEST_CASE("feedback: a stage hears the last Predictor after it, as it stood after the previous frame") {
  std::vector<const char*> log;
  auto p = otrack::make_pipeline(CountingSource{4, 0, &log}, Listener{}, LastSeen{});
  p.run();
  CHECK(p.stage<Listener>().heard == std::vector<double>{-1.0, 0.0, 1.0, 2.0});

  // With two Predictors after it, the last one (the filter's place) is the feedback.
  auto q = otrack::make_pipeline(CountingSource{3, 0, &log}, Listener{}, LastSeen{}, Scaled{});
  q.run();
  CHECK(q.stage<Listener>().heard == std::vector<double>{-1.0, 0.0, 1000.0});

  // No Predictor after it: the stage runs without feedback (its process(frame)).
  auto r = otrack::make_pipeline(CountingSource{3, 0, &log}, Listener{});
  r.run();
  CHECK(r.stage<Listener>().heard.empty());
}

TEST_CASE("feedback: a pipeline moved, or kept in a container, still feeds its own stages") {
  std::vector<const char*> log;
  std::vector<otrack::Pipeline<CountingSource, Listener, LastSeen>> pipelines;
  for (int i = 0; i < 3; ++i) pipelines.push_back(otrack::make_pipeline(CountingSource{3, 0, &log}, Listener{}, LastSeen{}));
  auto moved = std::move(pipelines[2]);
  moved.run();
  pipelines[0].run();
  CHECK(moved.stage<Listener>().heard == std::vector<double>{-1.0, 0.0, 1.0});
  CHECK(pipelines[0].stage<Listener>().heard == std::vector<double>{-1.0, 0.0, 1.0});
  CHECK(pipelines[1].stage<Listener>().heard.empty());  // not run: nothing shared between them
}

namespace {

// Frames 0..n-1 of value 10 * i; frame `bad` unreadable (a bad frame), and a throw at `fail`.
struct NumberedSource {
  int n = 0, bad = -1, fail = -1, i = 0;
  cv::Mat buffer = cv::Mat(4, 6, CV_8UC3);  // reused, as real sources do
  std::optional<otrack::BgrFrame> next() {
    if (i == fail) throw std::runtime_error("camera unplugged");
    if (i >= n) return std::nullopt;
    otrack::BgrFrame f;
    f.stamp.sequence = static_cast<std::uint64_t>(i);
    f.stamp.timestamp = 0.5 * i;
    if (i == bad) {
      f.stamp.bad_frame = true;
    } else {
      buffer.setTo(cv::Scalar::all(10 * i));
      f.image = otrack::ImageView<otrack::Bgr8>::from(buffer);
    }
    ++i;
    return f;
  }
};

}  // namespace

TEST_CASE("DecodedFrames: read once, every replay the same frames and stamps, bad frames in their place") {
  NumberedSource source{.n = 5, .bad = 2};
  const auto frames = otrack::DecodedFrames<otrack::Bgr8>::read(source);
  REQUIRE(frames.size() == 5);
  CHECK(frames.bytes() == 4 * 4 * 6 * 3);  // the bad frame keeps no pixels
  CHECK(frames.problem().empty());
  for (int pass = 0; pass < 2; ++pass) {
    auto replay = frames.replay();
    for (int i = 0; i < 5; ++i) {
      const auto f = replay.next();
      REQUIRE(f);
      CHECK(f->stamp.sequence == static_cast<std::uint64_t>(i));
      CHECK(f->stamp.timestamp == 0.5 * i);
      CHECK(f->stamp.bad_frame == (i == 2));
      if (i != 2) CHECK(f->image.mat().at<cv::Vec3b>(3, 5)[1] == 10 * i);  // not the source's reused buffer
      else CHECK(f->image.empty());
    }
    CHECK_FALSE(replay.next());
  }

  NumberedSource many{.n = 100};
  CHECK(otrack::DecodedFrames<otrack::Bgr8>::read(many, {.max_frames = 7}).size() == 7);
  NumberedSource big{.n = 100};
  try {
    (void)otrack::DecodedFrames<otrack::Bgr8>::read(big, {.max_bytes = 1000});
    FAIL("kept more than the limit");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "otrack::DecodedFrames: 14 decoded frames take more than 0 MiB: compare fewer frames "
                                   "(otrack-bench --frames), or raise the limit");
  }
  NumberedSource failing{.n = 10, .fail = 4};
  const auto partial = otrack::DecodedFrames<otrack::Bgr8>::read(failing);
  CHECK(partial.size() == 4);  // what was read before it failed
  CHECK(partial.problem() == "camera unplugged");
}
