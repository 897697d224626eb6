// What otrack promises when its input goes wrong: a bad frame is reported and accounted
// for, the run goes on, the outputs stay complete up to the last frame, and no stage crashes
// or invents a pose; a failing source, a closed pipe or a full disk end the run with a clear
// error and the outputs finalized.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <otrack/aruco.hpp>
#include <otrack/otrack.hpp>
#include <otrack/synth.hpp>
#include <otrack/synth/scene_files.hpp>

#include "common/stop_on_signal.hpp"
#include "frame_faults.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using otrack_test::read_text;
using otrack_test::TempDir;

std::vector<std::string> lines_of(const fs::path& p) {
  std::vector<std::string> lines;
  std::istringstream in(read_text(p));
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string field(const std::string& row, int k) {
  std::istringstream in(row);
  std::string f;
  for (int i = 0; i <= k; ++i) std::getline(in, f, ',');
  return f;
}

void truncate_to(const fs::path& p, double share) {
  const auto size = fs::file_size(p);
  fs::resize_file(p, static_cast<std::uintmax_t>(static_cast<double>(size) * share));
}

otrack::SceneConfig short_scene(const char* preset, std::uint64_t frames) {
  otrack::SceneConfig scene = otrack::scene_preset(preset);
  scene.frame_count = frames;
  return scene;
}

// A camera that delivers `frames` frames of a scene, then is unplugged.
struct UnpluggedAfter {
  otrack::SyntheticSource source;
  int frames;
  std::optional<otrack::BgrFrame> next() {
    if (frames-- == 0) throw std::runtime_error("camera 0 unplugged (VIDIOC_DQBUF: No such device)");
    return source.next();
  }
};

}  // namespace

TEST_CASE("bad files in a numbered image sequence are bad frames in their place, every frame gets a row") {
  TempDir tmp;
  const auto scene = short_scene("spheres", 10);
  otrack::write_scene(scene, tmp.dir);
  const fs::path frames = tmp.dir / "frames";
  truncate_to(frames / "frame_00002.png", 0.5);                      // truncated
  std::ofstream(frames / "frame_00004.png", std::ios::trunc).close();  // empty
  {
    std::mt19937 rng(3);
    std::ofstream out(frames / "frame_00005.png", std::ios::binary | std::ios::trunc);
    for (int i = 0; i < 5000; ++i) out.put(static_cast<char>(rng()));  // random bytes
  }
  cv::imwrite((frames / "frame_00006.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(40)));  // wrong size
  fs::remove(frames / "frame_00008.png");                                                              // missing

  const auto camera = otrack::load_camera(tmp.dir / "camera.yaml");
  const auto tool = otrack::load_tool(tmp.dir / "tool.yaml");
  otrack::VideoSource source(frames / "frame_%05d.png", scene.fps);
  source.expect_size(camera.width(), camera.height());
  auto tracker = otrack::sphere_tracker(std::move(source), camera, tool) | otrack::CsvLog(tmp.dir / "log.csv") |
                 otrack::TumWriter(tmp.dir / "out.tum");
  const auto report = tracker.run();
  REQUIRE(report.reason == otrack::StopReason::source_exhausted);
  REQUIRE(report.frames == 10);
  const auto& read = std::get<0>(tracker.stages());
  CHECK(read.bad_frames() == 5);
  CHECK_THAT(read.last_problem(), Catch::Contains("frame_%05d.png number 8") && Catch::Contains("missing"));

  const auto rows = lines_of(tmp.dir / "log.csv");
  REQUIRE(rows.size() == 11);  // the header and a row for every frame
  const std::vector<std::string> expected{"tracked", "tracked", "bad_frame", "tracked", "bad_frame",
                                          "bad_frame", "bad_frame", "tracked", "bad_frame", "tracked"};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    INFO("frame " << i << ": " << rows[i + 1]);
    CHECK(field(rows[i + 1], 0) == std::to_string(i));
    CHECK(field(rows[i + 1], 2) == expected[i]);
  }
  CHECK(lines_of(tmp.dir / "out.tum").size() == 1 + 5);  // the header and the five good frames
}

TEST_CASE("the bad frames of a folder keep their place in time") {
  TempDir tmp;
  cv::Mat img(20, 30, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::imwrite((tmp.dir / "a.png").string(), img);
  tmp.write("b.png", "not a png");
  cv::imwrite((tmp.dir / "c.png").string(), img);
  cv::Mat gray16(20, 30, CV_16UC1, cv::Scalar(1000));  // read as 8-bit BGR: not bad
  cv::imwrite((tmp.dir / "d.png").string(), gray16);
  otrack::VideoSource source(tmp.dir, 10.0);
  std::vector<std::uint64_t> good, bad;
  while (auto f = source.next()) {
    (f->stamp.bad_frame ? bad : good).push_back(f->stamp.sequence);
    CHECK(f->stamp.bad_frame == f->image.mat().empty());
  }
  CHECK(good == std::vector<std::uint64_t>{0, 2, 3});
  CHECK(bad == std::vector<std::uint64_t>{1});
  CHECK(source.bad_frames() == 1);
  CHECK_THAT(source.last_problem(), Catch::Contains("b.png") && Catch::Contains("cannot be decoded"));
}

TEST_CASE("a truncated JPEG is a bad frame, though OpenCV decodes it grey below the cut") {
  TempDir tmp;
  cv::Mat img(240, 320, CV_8UC3);
  cv::randu(img, 0, 256);
  cv::imwrite((tmp.dir / "a.jpg").string(), img);
  cv::imwrite((tmp.dir / "b.jpg").string(), img);
  truncate_to(tmp.dir / "b.jpg", 0.6);
  REQUIRE_FALSE(cv::imread((tmp.dir / "b.jpg").string()).empty());  // what OpenCV alone would track
  otrack::VideoSource source(tmp.dir);
  auto a = source.next();
  auto b = source.next();
  REQUIRE((a && b));
  CHECK_FALSE(a->stamp.bad_frame);
  CHECK(b->stamp.bad_frame);
  CHECK_THAT(source.last_problem(), Catch::Contains("b.jpg") && Catch::Contains("no JPEG end-of-image marker"));
}

TEST_CASE("a pattern that matches nothing, or has no number field, is an error naming it") {
  TempDir tmp;
  REQUIRE_THROWS_WITH(otrack::VideoSource(tmp.dir / "f_%05d.png"), Catch::Contains("no file matches") &&
                                                                       Catch::Contains("f_%05d.png"));
  REQUIRE_THROWS_WITH(otrack::VideoSource(tmp.dir / "f_%s.png"), Catch::Contains("one number field"));
}

TEST_CASE("a video cut short or damaged ends where its frames end, says so, and invents none") {
  TempDir tmp;
  const fs::path video = tmp.dir / "clip.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, {160, 120});
    REQUIRE(writer.isOpened());
    for (int i = 0; i < 60; ++i) {
      cv::Mat img(120, 160, CV_8UC3);
      cv::randu(img, 0, 255);
      writer.write(img);
    }
  }
  const fs::path cut = tmp.dir / "cut.avi";
  fs::copy_file(video, cut);
  truncate_to(cut, 0.5);
  otrack::VideoSource source(cut);
  std::uint64_t frames = 0;
  while (auto f = source.next()) frames += f->stamp.bad_frame ? 0 : 1;
  CHECK(frames > 0);
  CHECK(frames < 60);
  CHECK(source.ended_early());
  CHECK_THAT(source.last_problem(), Catch::Contains("cut.avi") && Catch::Contains("of the 60 it announces"));

  // Garbage over the middle of the file: each frame is decoded, bad, or the video ends; never a crash.
  const fs::path damaged = tmp.dir / "damaged.avi";
  fs::copy_file(video, damaged);
  {
    std::fstream f(damaged, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(damaged) / 2));
    std::mt19937 rng(2);
    for (int i = 0; i < 20000; ++i) f.put(static_cast<char>(rng()));
  }
  otrack::VideoSource damaged_source(damaged);
  std::uint64_t seen = 0;
  while (auto f = damaged_source.next()) ++seen;
  CHECK(seen > 0);
  CHECK(seen <= 60);
}

TEST_CASE("every method passes a bad frame on as lost and tracks again on the next good one") {
  const auto spheres = short_scene("spheres", 3);
  const auto planar = short_scene("aruco", 3);
  SECTION("spheres") {
    otrack_test::check_bad_frame_mid_track(
        otrack::sphere_tracker(otrack::SyntheticSource{spheres}, spheres.rig[0], spheres.tools[0]),
        otrack_test::rendered_frames(spheres, 3));
  }
  SECTION("aruco") {
    otrack_test::check_bad_frame_mid_track(
        otrack::aruco_tracker(otrack::SyntheticSource{planar}, planar.rig[0], planar.tools[0]),
        otrack_test::rendered_frames(planar, 3));
  }
}

TEST_CASE("no method crashes or finds a pose on random or odd-sized images") {
  const auto spheres = short_scene("spheres", 1);
  const auto planar = short_scene("aruco", 1);
  SECTION("spheres") {
    otrack_test::check_odd_frames(otrack::sphere_tracker(otrack::SyntheticSource{spheres}, spheres.rig[0], spheres.tools[0]));
  }
  SECTION("aruco") {
    otrack_test::check_odd_frames(otrack::aruco_tracker(otrack::SyntheticSource{planar}, planar.rig[0], planar.tools[0]));
  }
}

TEST_CASE("a source that fails mid-run ends the run with its message, what was tracked is on disk") {
  TempDir tmp;
  const auto scene = short_scene("spheres", 20);
  auto tracker = otrack::sphere_tracker(UnpluggedAfter{otrack::SyntheticSource{scene}, 6}, scene.rig[0], scene.tools[0]) |
                 otrack::CsvLog(tmp.dir / "log.csv");
  const auto report = tracker.run();
  CHECK(report.reason == otrack::StopReason::source_failed);
  CHECK(report.frames == 6);
  CHECK_THAT(report.error, Catch::Contains("unplugged"));
  const auto rows = lines_of(tmp.dir / "log.csv");  // finalized: flushed though the log is still open
  REQUIRE(rows.size() == 7);
  CHECK(field(rows[6], 2) == "tracked");
}

TEST_CASE("an output whose reader went away fails with a clear error, the other outputs are finalized") {
  TempDir tmp;
  std::signal(SIGPIPE, SIG_IGN);  // as otrack-track does: a closed pipe is a failed write, not death
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const fs::path pipe_path = "/proc/self/fd/" + std::to_string(fds[1]);
  otrack::CsvLog to_pipe(pipe_path);
  close(fds[1]);
  close(fds[0]);  // the reader is gone
  const auto scene = short_scene("spheres", 200);
  auto tracker = otrack::sphere_tracker(otrack::SyntheticSource{scene}, scene.rig[0], scene.tools[0]) |
                 otrack::TumWriter(tmp.dir / "out.tum") | std::move(to_pipe);
  REQUIRE_THROWS_WITH(tracker.run(), Catch::Contains(pipe_path.string()) && Catch::Contains("Broken pipe"));
  const auto tum = lines_of(tmp.dir / "out.tum");
  CHECK(tum.size() > 1);  // what was tracked before the failure reached the file
}

TEST_CASE("a full disk is a failed write that names the file") {
  const auto scene = short_scene("aruco", 100);
  auto tracker = otrack::aruco_tracker(otrack::SyntheticSource{scene}, scene.rig[0], scene.tools[0]) |
                 otrack::CsvLog("/dev/full");
  REQUIRE_THROWS_WITH(tracker.run(), Catch::Contains("/dev/full") && Catch::Contains("No space left on device"));
}

TEST_CASE("the logs reach the disk at least once a second") {
  TempDir tmp;
  otrack::CsvLog log(tmp.dir / "log.csv");
  otrack::TumWriter tum(tmp.dir / "out.tum");
  const auto pose = otrack::ToolPose::tracked_pose({}, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 4);
  log.consume(pose);
  tum.consume(pose);
  std::this_thread::sleep_for(std::chrono::milliseconds(1050));
  log.consume(pose);  // a second after the files were opened: this flushes
  tum.consume(pose);
  CHECK(lines_of(tmp.dir / "log.csv").size() == 3);  // both still open
  CHECK(lines_of(tmp.dir / "out.tum").size() == 3);
}

TEST_CASE("SIGINT and SIGTERM stop a run cleanly before the next frame, the outputs complete") {
  otrack_examples::install_stop_on_signal();
  for (const int sig : {SIGINT, SIGTERM}) {
    TempDir tmp;
    otrack_examples::stop_signal = false;
    const auto scene = short_scene("spheres", 30);
    struct RaiseAt {
      int sig;
      std::uint64_t at;
      void consume(const otrack::ToolPose& p) const {
        if (p.stamp.sequence == at) std::raise(sig);
      }
    };
    auto tracker = otrack::sphere_tracker(otrack::SyntheticSource{scene}, scene.rig[0], scene.tools[0]) |
                   RaiseAt{sig, 7} | otrack::CsvLog(tmp.dir / "log.csv");
    const auto report = tracker.run({}, {.stop = &otrack_examples::stop_signal});
    CHECK(report.reason == otrack::StopReason::stop_requested);
    CHECK(report.frames == 8);
    CHECK(lines_of(tmp.dir / "log.csv").size() == 9);
  }
  otrack_examples::stop_signal = false;
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}
