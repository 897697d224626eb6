// otrack-bench's core, run_bench(), as the program runs it: a short run of the three
// compared methods on the 'spheres' scene writes bench.json with the expected keys and the
// plots, prints the table, and shows its progress as plain lines on a non-terminal.

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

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
  for (const char* key : {"input", "frames", "cpu_cores", "methods", "plots"}) CHECK(j.contains(key));
  CHECK(j["frames"] == 6);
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
    CHECK(m["stages"][0]["name"] == "source (render)");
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
