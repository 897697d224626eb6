// The sinks that write a run down (formats.md): the TUM trajectory that evo reads and the
// per-frame CSV log. What a user relies on: a lost frame never becomes a TUM line, every
// frame is a CSV row, the files read back, the sinks sit in a pipeline, and writing costs no
// heap allocation per frame.

#include <catch2/catch.hpp>

#include "test_support.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <optional>
#include <stdexcept>
#include <utility>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <otrack/core/pipeline.hpp>
#include <otrack/io/csv_log.hpp>
#include <otrack/io/tum_writer.hpp>

// Counts operator new calls, to check that the sinks do not allocate per frame.
#include "count_allocations.hpp"  // g_allocations: every operator new of the program

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

using otrack_test::TempDir;

template <class F>
std::string file_error(F&& f, const fs::path& expected_path) {
  try {
    f();
  } catch (const otrack::FileError& e) {
    CHECK(e.path() == expected_path);
    return e.what();
  } catch (const std::exception& e) {
    FAIL_CHECK("threw something other than otrack::FileError: " << e.what());
    return {};
  }
  FAIL_CHECK("did not throw");
  return {};
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == sep) out.emplace_back();
    else out.back() += c;
  }
  return out;
}

otrack::ToolPose tracked_pose(std::uint64_t i) {
  otrack::ToolPose p;
  p.stamp.sequence = i;
  p.stamp.timestamp = static_cast<double>(i) / 30.0;
  const double a = 0.1 * static_cast<double>(i) + 0.05;
  // Angles past pi too, where Eigen's quaternion comes out with w < 0 unless flipped.
  p.T_camera_tool.linear() = Eigen::AngleAxisd(a * 7.0, Eigen::Vector3d(1.0, 2.0, -0.5 + a).normalized()).toRotationMatrix();
  p.T_camera_tool.translation() = Eigen::Vector3d(12.5 + a, -3.0 * a, 300.0 + 10.0 * a);
  p.tip_camera = p.T_camera_tool * Eigen::Vector3d(0.0, -120.0, 0.0);
  p.rms_reprojection_px = 0.25 + a;
  p.markers_used = 4;
  p.lost_reason = otrack::LostReason::none;
  return p;
}

// A source of blank frames and a stage that "tracks" every frame but the lost ones: enough
// of a pipeline to carry the sinks.
struct BlankSource {
  std::uint64_t n = 0, count = 5;
  std::optional<otrack::GrayFrame> next() {
    if (n == count) return std::nullopt;
    otrack::GrayFrame f;
    f.stamp.sequence = n;
    f.stamp.timestamp = static_cast<double>(n) / 30.0;
    ++n;
    return f;
  }
};
struct EveryOtherLost {
  otrack::ToolPose process(const otrack::GrayFrame& frame) {
    if (frame.stamp.sequence % 2 == 1) return otrack::ToolPose::lost(frame.stamp, otrack::LostReason::too_few_markers, 2);
    otrack::ToolPose p = tracked_pose(frame.stamp.sequence);
    p.stamp = frame.stamp;
    return p;
  }
};

}  // namespace

TEST_CASE("TumWriter writes tracked poses only and read_tum reads them back") {
  TempDir tmp;
  const fs::path p = tmp.dir / "trajectory.txt";
  std::vector<otrack::ToolPose> written;
  {
    otrack::TumWriter tum(p);
    for (std::uint64_t i = 0; i < 60; ++i) {
      otrack::ToolPose pose = tracked_pose(i);
      if (i % 7 == 3) pose = otrack::ToolPose::lost(pose.stamp, otrack::LostReason::no_consistent_match, 3);
      else written.push_back(pose);
      tum.consume(pose);
    }
    tum.close();
  }

  const auto lines = lines_of(p);
  REQUIRE(lines.size() == written.size() + 1);
  CHECK(lines[0] == "# timestamp tx ty tz qx qy qz qw");
  CHECK(lines[1].rfind("0.000000 ", 0) == 0);  // 6 decimals of seconds
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto fields = split(lines[i], ' ');
    REQUIRE(fields.size() == 8);
    const double qw = std::stod(fields[7]);
    CHECK(qw >= 0.0);  // one sign for q and -q
  }

  const std::vector<otrack::TumPose> read = otrack::read_tum(p);
  REQUIRE(read.size() == written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    INFO("line " << i + 2);
    CHECK(std::abs(read[i].timestamp - written[i].stamp.timestamp) <= 5e-7);
    CHECK((read[i].T.translation() - written[i].T_camera_tool.translation()).cwiseAbs().maxCoeff() <= 5e-7);
    CHECK((read[i].T.linear() - written[i].T_camera_tool.linear()).cwiseAbs().maxCoeff() < 1e-8);
  }
}

TEST_CASE("read_tum skips comments and blank lines and accepts tabs and CRLF") {
  TempDir tmp;
  const fs::path p = tmp.write("evo.txt",
                               "# written by someone else\n\n"
                               "1.5 10 20 30 0 0 0 1\r\n"
                               "   # indented comment\n"
                               "2.5\t-1e1\t+2\t3.25\t0\t0\t0.7071067811865476\t0.7071067811865476\n"
                               "\t \n");
  const auto poses = otrack::read_tum(p);
  REQUIRE(poses.size() == 2);
  CHECK(poses[0].timestamp == 1.5);
  CHECK(poses[0].T.translation() == Eigen::Vector3d(10, 20, 30));
  CHECK(poses[0].T.linear() == Eigen::Matrix3d::Identity());
  CHECK(poses[1].timestamp == 2.5);
  CHECK(poses[1].T.translation() == Eigen::Vector3d(-10, 2, 3.25));
  CHECK(poses[1].T.linear().isApprox(Eigen::AngleAxisd(std::acos(-1.0) / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));
}

TEST_CASE("read_tum names file and line of a malformed line") {
  TempDir tmp;
  const std::string good = "# timestamp tx ty tz qx qy qz qw\n0.0 1 2 3 0 0 0 1\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"0.1 1 2 3 0 0 1\n", "got 7"},
      {"0.1 1 2 3 0 0 0 1 9\n", "got more"},
      {"0.1 1 2 x 0 0 0 1\n", "field 4 ('x')"},
      {"0.1,1,2,3,0,0,0,1\n", "not a finite number"},
      {"0.1 1 2 3 nan 0 0 1\n", "not a finite number"},
      {"0.1 1 2 3 0 0 0 0\n", "quaternion"},
  };
  int n = 0;
  for (const auto& [line, expected] : cases) {
    INFO(line);
    const fs::path p = tmp.write(otrack::detail::concat("bad_", std::to_string(n++), ".txt"), good + line);
    CHECK_THAT(file_error([&] { (void)otrack::read_tum(p); }, p), Contains(p.string() + ":3:") && Contains(expected));
  }
  const fs::path missing = tmp.dir / "no_such_trajectory.txt";
  CHECK_THAT(file_error([&] { (void)otrack::read_tum(missing); }, missing), Contains("no_such_trajectory.txt"));
}

TEST_CASE("CsvLog writes the contract's header and a row for every frame, pose columns empty when lost") {
  TempDir tmp;
  const fs::path p = tmp.dir / "run.csv";
  {
    otrack::CsvLog csv(p);
    otrack::ToolPose a = tracked_pose(0);
    a.stamp.arrival = std::chrono::steady_clock::now() - std::chrono::microseconds(1500);
    csv.consume(a);
    otrack::Stamp s;
    s.sequence = 1;
    s.timestamp = 1.0 / 30.0;
    csv.consume(otrack::ToolPose::lost(s, otrack::LostReason::too_few_markers, 2));  // no arrival time
    otrack::ToolPose c = tracked_pose(2);  // no arrival time
    csv.consume(c);
    csv.close();
  }
  const auto lines = lines_of(p);
  REQUIRE(lines.size() == 4);
  CHECK(lines[0] == "frame,timestamp,status,tx,ty,tz,qx,qy,qz,qw,tip_x,tip_y,tip_z,markers,reprojection_px,latency_us");
  for (const auto& l : lines) CHECK(split(l, ',').size() == 16);

  const auto tracked = split(lines[1], ',');
  const otrack::ToolPose a = tracked_pose(0);
  CHECK(tracked[0] == "0");
  CHECK(tracked[1] == "0.000000");
  CHECK(tracked[2] == "tracked");
  CHECK(std::abs(std::stod(tracked[3]) - a.T_camera_tool.translation().x()) <= 5e-7);
  CHECK(std::abs(std::stod(tracked[5]) - a.T_camera_tool.translation().z()) <= 5e-7);
  const Eigen::Quaterniond q(std::stod(tracked[9]), std::stod(tracked[6]), std::stod(tracked[7]), std::stod(tracked[8]));
  CHECK(std::abs(q.norm() - 1.0) < 1e-8);
  CHECK(q.toRotationMatrix().isApprox(a.T_camera_tool.linear(), 1e-8));
  CHECK(std::abs(std::stod(tracked[11]) - a.tip_camera.y()) <= 5e-7);
  CHECK(tracked[13] == "4");
  CHECK(std::abs(std::stod(tracked[14]) - a.rms_reprojection_px) <= 5e-5);
  REQUIRE_FALSE(tracked[15].empty());
  const long latency = std::stol(tracked[15]);
  CHECK(latency >= 1500);
  CHECK(latency < 10'000'000);

  const auto lost = split(lines[2], ',');
  CHECK(lost[0] == "1");
  CHECK(lost[1] == "0.033333");
  CHECK(lost[2] == "lost");
  for (int i = 3; i <= 12; ++i) CHECK(lost[static_cast<std::size_t>(i)].empty());
  CHECK(lost[13] == "2");
  CHECK(lost[14].empty());
  CHECK(lost[15].empty());

  CHECK(split(lines[3], ',')[2] == "tracked");
  CHECK(split(lines[3], ',')[15].empty());
}

TEST_CASE("the sinks cost no heap allocation per frame") {
  TempDir tmp;
  otrack::TumWriter tum(tmp.dir / "t.txt");
  otrack::CsvLog csv(tmp.dir / "t.csv");
  std::vector<otrack::ToolPose> poses;
  for (std::uint64_t i = 0; i < 200; ++i) {
    poses.push_back(tracked_pose(i));
    poses.back().stamp.arrival = std::chrono::steady_clock::now();
    if (i % 3 == 0) poses.back() = otrack::ToolPose::lost(poses.back().stamp, otrack::LostReason::no_markers);
  }
  {
    // The counter sees allocations (a direct call, which the compiler may not elide).
    const long start = g_allocations.load();
    void* volatile block = ::operator new(64);
    ::operator delete(block);
    REQUIRE(g_allocations.load() == start + 1);
  }
  tum.consume(poses[1]);  // the first call may set up the stream's buffer
  csv.consume(poses[1]);
  const long before = g_allocations.load();
  for (const auto& p : poses) {
    tum.consume(p);
    csv.consume(p);
  }
  CHECK(g_allocations.load() - before == 0);
}

TEST_CASE("the sinks move (as pipelines move their stages) and run at the end of a pipeline") {
  TempDir tmp;
  const fs::path tum_path = tmp.dir / "pipe.txt", csv_path = tmp.dir / "pipe.csv";

  SECTION("moved, the writer keeps writing; the moved-from one refuses") {
    otrack::TumWriter a(tum_path);
    otrack::TumWriter b(std::move(a));
    b.consume(tracked_pose(0));
    CHECK_THROWS_AS(a.consume(tracked_pose(1)), std::logic_error);  // NOLINT(bugprone-use-after-move)
    b.close();
    CHECK(otrack::read_tum(tum_path).size() == 1);
  }

  SECTION("in a pipeline; finalize makes the files complete without close()") {
    auto pipeline = otrack::make_pipeline(BlankSource{}, EveryOtherLost{}, otrack::TumWriter(tum_path),
                                          otrack::CsvLog(csv_path));
    int results = 0;
    const auto report = pipeline.run([&](const otrack::ToolPose&) { ++results; });
    CHECK(report.frames == 5);
    CHECK(results == 5);
    const auto poses = otrack::read_tum(tum_path);
    REQUIRE(poses.size() == 3);  // frames 0, 2, 4
    CHECK(std::abs(poses[1].timestamp - 2.0 / 30.0) < 1e-6);
    const auto rows = lines_of(csv_path);
    REQUIRE(rows.size() == 6);
    CHECK(split(rows[2], ',')[2] == "lost");
    CHECK_FALSE(split(rows[2], ',')[15].empty());  // the pipeline stamps arrival times
  }
}

TEST_CASE("a sink that cannot open its file says which file") {
  TempDir tmp;
  const fs::path p = tmp.dir / "no_dir" / "trajectory.txt";
  CHECK_THAT(file_error([&] { otrack::TumWriter w(p); }, p), Contains(p.string()) && Contains("cannot open"));
  const fs::path c = tmp.dir / "no_dir" / "run.csv";
  CHECK_THAT(file_error([&] { otrack::CsvLog w(c); }, c), Contains(c.string()) && Contains("cannot open"));
}
