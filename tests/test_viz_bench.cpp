// otrack-bench as a user runs it (the built program, its output and bench.json): a short
// run of the compared methods on the 'spheres' scene writes bench.json with the expected
// keys and the plots, prints the table, and shows its progress as plain lines on a
// non-terminal; a planar tool gets the planar methods, scored; a recording is scored
// against --truth. (Driving the program, not including it, keeps this test's compile
// small: the program's methods are compiled once, in otrack-bench.)

#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;

namespace {

struct Run {
  int status = -1;
  std::string out, err;
};

std::string read_all(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The program with `args`, its stdout and stderr kept (stdout is a file: no terminal).
Run run(const char* program, const std::string& args, const fs::path& work) {
  fs::create_directories(work);
  const std::string cmd = std::string(program) + " " + args + " > '" + (work / "stdout.txt").string() + "' 2> '" +
                          (work / "stderr.txt").string() + "'";
  const int rc = std::system(cmd.c_str());
  Run r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = read_all(work / "stdout.txt");
  r.err = read_all(work / "stderr.txt");
  return r;
}
Run bench(const std::string& args, const fs::path& work) { return run(OTRACK_BENCH, args, work); }

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  REQUIRE(f);
  return nlohmann::json::parse(f);
}

}  // namespace

TEST_CASE("otrack-bench: JSON keys, table, plots and progress", "[viz][bench]") {
  const fs::path dir = fs::temp_directory_path() / "otrack_test_viz_bench";
  fs::remove_all(dir);
  const Run r = bench("--scene spheres --frames 6 --methods fused,unfused,mott,fused+overlay,fused+overlay-off --out '" +
                          dir.string() + "'",
                      dir / "run");
  INFO(r.out << r.err);
  REQUIRE(r.status == 0);
  CHECK(r.err.empty());

  const nlohmann::json j = read_json(dir / "bench.json");
  for (const char* key : {"input", "frames", "cpu_cores", "methods", "plots", "decode_seconds", "decoded_mib"})
    CHECK(j.contains(key));
  CHECK(j["frames"] == 6);
  // Rendered once for all five methods: 6 frames of 1920x1080 BGR.
  CHECK(j["decoded_mib"].get<double>() == Approx(6 * 1920 * 1080 * 3 / 1048576.0));
  CHECK(r.out.find("6 frames rendered once in") != std::string::npos);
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
  const std::string& s = r.out;
  CHECK(s.find("lat med ms") != std::string::npos);
  CHECK(s.find("tip med mm") != std::string::npos);
  CHECK(s.find("fused: 6/6 frames (100 %)\n") != std::string::npos);
  CHECK(s.find("mott: 6/6 frames (100 %)\n") != std::string::npos);
  CHECK(s.find('\r') == std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("otrack-bench: an unknown method is an error naming the valid ones", "[viz][bench]") {
  const Run r = bench("--methods fused,fastest --quiet --no-plots", fs::temp_directory_path() / "otrack_test_viz_bench_unknown");
  CHECK(r.status == 2);
  CHECK(r.err.find("unknown method 'fastest'") != std::string::npos);
  CHECK(r.err.find("mott") != std::string::npos);
}

TEST_CASE("otrack-bench: a planar tool's methods by default, scored, and a sphere method refused for it", "[viz][bench]") {
  const fs::path dir = fs::temp_directory_path() / "otrack_test_viz_bench_planar";
  fs::remove_all(dir);
  const std::string common = "--scene aruco --frames 8 --no-plots --quiet --out '" + dir.string() + "'";
  const Run r = bench(common, dir / "run");
  INFO(r.out << r.err);
  REQUIRE(r.status == 0);
  const nlohmann::json j = read_json(dir / "bench.json");
  REQUIRE(j["methods"].size() >= 2);
  CHECK(j["methods"][0]["name"] == "aruco");
  CHECK(j["methods"][1]["name"] == "aruco-whole-frame");
  for (const auto& m : j["methods"]) {
    REQUIRE(m["accuracy"].is_object());
    CHECK(m["accuracy"]["detection_rate"].get<double>() >= 0.99);
    CHECK(m["accuracy"]["false_poses"] == 0);
    CHECK(m["accuracy"]["tip_mm"]["median"].get<double>() < 0.5);
  }

  const Run refused = bench(common + " --methods aruco,fused", dir / "refused");
  CHECK(refused.status == 2);
  CHECK(refused.err.find("method 'fused' does not track 'aruco_pointer' (planar markers)") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("otrack-bench: a recording scored against its --truth as a scene is against its own", "[viz][bench]") {
  const fs::path dir = fs::temp_directory_path() / "otrack_test_viz_bench_truth";
  fs::remove_all(dir);
  const fs::path scene = dir / "scene";
  REQUIRE(run(OTRACK_MAKE_SCENE, "--preset spheres --frames 8 --out '" + scene.string() + "'", dir / "make").status == 0);
  const std::string truth = "--truth '" + (scene / "groundtruth.tum").string() + "'";
  const Run r = bench("--camera '" + (scene / "camera.yaml").string() + "' --tool '" + (scene / "tool.yaml").string() +
                          "' --input '" + (scene / "frames" / "frame_%05d.png").string() + "' " + truth +
                          " --methods fused --no-plots --quiet --out '" + (dir / "out").string() + "'",
                      dir / "run");
  INFO(r.out << r.err);
  REQUIRE(r.status == 0);
  const nlohmann::json j = read_json(dir / "out" / "bench.json");
  REQUIRE(j["methods"].size() == 1);
  const auto& m = j["methods"][0];
  REQUIRE(m["accuracy"].is_object());
  CHECK(m["frames"] == 8);
  CHECK(m["accuracy"]["detection_rate"].get<double>() >= 0.99);
  CHECK(m["accuracy"]["tip_mm"]["median"].get<double>() < 0.3);
  CHECK(r.out.find("scored against") != std::string::npos);
  CHECK(r.out.find("8 frames decoded once in") != std::string::npos);

  // A truth without a recording is refused.
  const Run refused = bench(truth + " --quiet --no-plots", dir / "refused");
  CHECK(refused.status == 2);
  CHECK(refused.err.find("--truth scores a recording") != std::string::npos);
  fs::remove_all(dir);
}
