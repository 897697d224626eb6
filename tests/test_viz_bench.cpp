// otrack-bench's core, run_bench(), as the program runs it: a short run of the three
// compared methods on the 'spheres' scene writes bench.json with the expected keys and the
// plots, prints the table, and shows its progress as plain lines on a non-terminal; a planar
// tool gets the planar methods, scored; a recording is scored against --truth.

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <otrack/synth/scene_files.hpp>

#include "otrack_bench.cpp"

namespace fs = std::filesystem;

TEST_CASE("otrack-bench: JSON keys, table, plots and progress", "[viz][bench]") {
  const fs::path dir = fs::temp_directory_path() / "otrack_test_viz_bench";
  fs::remove_all(dir);
  otrack_bench::Config c;
  c.scene = "spheres";
  c.frames = 6;
  c.methods = {"fused", "unfused", "mott", "fused+overlay", "fused+overlay-off"};
  c.out = dir;
  c.terminal = false;
  std::ostringstream out, err;
  otrack::ComparisonReport report;
  REQUIRE(otrack_bench::run_bench(c, out, err, &report) == 0);
  INFO(out.str() << err.str());
  CHECK(err.str().empty());

  std::ifstream f(dir / "bench.json");
  REQUIRE(f);
  const nlohmann::json j = nlohmann::json::parse(f);
  for (const char* key : {"input", "frames", "cpu_cores", "methods", "plots", "decode_seconds", "decoded_mib"})
    CHECK(j.contains(key));
  CHECK(j["frames"] == 6);
  // Rendered once for all five methods: 6 frames of 1920x1080 BGR.
  CHECK(j["decoded_mib"].get<double>() == Approx(6 * 1920 * 1080 * 3 / 1048576.0));
  CHECK(out.str().find("6 frames rendered once in") != std::string::npos);
  REQUIRE(j["methods"].size() == 5);
  for (const auto& m : j["methods"]) {
    for (const char* key : {"name", "description", "frames", "tracked", "fps", "latency_ms", "cpu_percent",
                            "peak_rss_mib", "stages", "fps_series", "performance", "accuracy"})
      CHECK(m.contains(key));
    CHECK(m["frames"] == 6);
    CHECK(m["latency_ms"].contains("median"));
    CHECK(m["latency_ms"].contains("p95"));
    CHECK(m["accuracy"].is_object());  // the scene has ground truth
    CHECK(m["accuracy"].contains("tip_mm"));
    CHECK(m["stages"].size() >= 2);
    CHECK(m["stages"][0]["name"] == "source (decoded once)");
  }
  CHECK(j["methods"][0]["name"] == "fused");
  CHECK(j["methods"][2]["name"] == "mott");
  CHECK(j["methods"][0]["tracked"].get<int>() >= 5);  // the tool is in view throughout
  CHECK(j["methods"][2]["stages"].size() == 6);       // source, mott, its four modules

  // The plots exist and are images; the overlay method left its last image.
  for (const char* name : {"process_usage.png", "tracking_error.png", "stage_latency.png", "overlay.png"}) {
    const cv::Mat img = cv::imread((dir / name).string());
    CHECK_FALSE(img.empty());
  }
  CHECK(j["plots"].size() == 4);

  // Table and progress, as plain text.
  const std::string s = out.str();
  CHECK(s.find("lat med ms") != std::string::npos);
  CHECK(s.find("tip med mm") != std::string::npos);
  CHECK(s.find("fused: 6/6 frames (100 %)\n") != std::string::npos);
  CHECK(s.find("mott: 6/6 frames (100 %)\n") != std::string::npos);
  CHECK(s.find('\r') == std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("otrack-bench: an unknown method is an error naming the valid ones", "[viz][bench]") {
  otrack_bench::Config c;
  c.methods = {"fused", "fastest"};
  c.quiet = true;
  std::ostringstream out, err;
  CHECK(otrack_bench::run_bench(c, out, err) == 2);
  CHECK(err.str().find("unknown method 'fastest'") != std::string::npos);
  CHECK(err.str().find("mott") != std::string::npos);
}

TEST_CASE("otrack-bench: a planar tool's methods by default, scored, and a sphere method refused for it", "[viz][bench]") {
  const fs::path dir = fs::temp_directory_path() / "otrack_test_viz_bench_planar";
  fs::remove_all(dir);
  otrack_bench::Config c;
  c.scene = "aruco";
  c.frames = 8;
  c.out = dir;
  c.plots = false;
  c.quiet = true;
  std::ostringstream out, err;
  otrack::ComparisonReport report;
  REQUIRE(otrack_bench::run_bench(c, out, err, &report) == 0);
  INFO(out.str() << err.str());
  REQUIRE(report.methods.size() >= 2);
  CHECK(report.methods[0].name == "aruco");
  CHECK(report.methods[1].name == "aruco-whole-frame");
  for (const auto& m : report.methods) {
    REQUIRE(m.accuracy.has_value());
    CHECK(m.accuracy->detection_rate >= 0.99);
    CHECK(m.accuracy->false_poses == 0);
    CHECK(m.accuracy->tip_mm.median < 0.5);
  }

  c.methods = {"aruco", "fused"};
  std::ostringstream out2, err2;
  CHECK(otrack_bench::run_bench(c, out2, err2) == 2);
  CHECK(err2.str().find("method 'fused' does not track 'aruco_pointer' (planar markers)") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("otrack-bench: a recording scored against its --truth as a scene is against its own", "[viz][bench]") {
  const fs::path dir = fs::temp_directory_path() / "otrack_test_viz_bench_truth";
  fs::remove_all(dir);
  otrack::SceneConfig scene = otrack::scene_preset("spheres");
  scene.frame_count = 8;
  otrack::write_scene(scene, dir / "scene");
  otrack_bench::Config c;
  c.camera = (dir / "scene" / "camera.yaml").string();
  c.tool = (dir / "scene" / "tool.yaml").string();
  c.input = (dir / "scene" / "frames" / "frame_%05d.png").string();
  c.truth = (dir / "scene" / "groundtruth.tum").string();
  c.methods = {"fused"};
  c.out = dir / "out";
  c.plots = false;
  c.quiet = true;
  std::ostringstream out, err;
  otrack::ComparisonReport report;
  REQUIRE(otrack_bench::run_bench(c, out, err, &report) == 0);
  INFO(out.str() << err.str());
  REQUIRE(report.methods.size() == 1);
  const auto& run = report.methods[0];
  REQUIRE(run.accuracy.has_value());
  CHECK(run.report.frames == 8);
  CHECK(run.accuracy->detection_rate >= 0.99);
  CHECK(run.accuracy->tip_mm.median < 0.3);
  CHECK(out.str().find("scored against") != std::string::npos);

  // A truth without a recording is refused.
  otrack_bench::Config no_input;
  no_input.truth = c.truth;
  no_input.quiet = true;
  std::ostringstream out2, err2;
  CHECK(otrack_bench::run_bench(no_input, out2, err2) == 2);
  CHECK(err2.str().find("--truth scores a recording") != std::string::npos);
  fs::remove_all(dir);
}
