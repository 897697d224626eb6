// ROS camera_info YAML: otrack writes what ROS reads and reads what ROS writes, checked
// against ROS's own parser (camera_calibration_parsers' `convert`) where it is installed.

#include <catch2/catch.hpp>

#include "test_support.hpp"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <otrack/io/ros_camera_info.hpp>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

using otrack_test::TempDir;

using otrack_test::read_text;

otrack::CameraModel left_camera(std::size_t coefficients) {
  otrack::CameraModel c(640, 480, 535.91573396163199, 535.91573396163199, 342.28315473308373, 235.57082909788173);
  const double d[8] = {-0.26637260909660682, -0.038588898922304653, 0.0017831947042852964, -0.00028122100441115472,
                       0.23839153080878486, 0.0125, -0.0031, 0.1};
  c.set_distortion(d, coefficients);
  return c;
}

void require_same(const otrack::CameraModel& a, const otrack::CameraModel& b) {
  CHECK(a.width() == b.width());
  CHECK(a.height() == b.height());
  CHECK(a.K() == b.K());
  CHECK(a.distortion() == b.distortion());
}

// What ROS's convert writes for a camera (its own emitter, 17 digits).
const char* const kRosWritten = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [535.89999999999998, 0, 342.30000000000001, 0, 535.89999999999998, 235.59999999999999, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.26600000000000001, -0.038600000000000002, 0.0017800000000000001, -0.00028000000000000003, 0.23800000000000002]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [535.89999999999998, 0, 342.30000000000001, 0, 0, 535.89999999999998, 235.59999999999999, 0, 0, 0, 1, 0]
)";

const fs::path kRosConvert = "/usr/lib/camera_calibration_parsers/convert";

bool ros_convert(const fs::path& in, const fs::path& out) {
  const std::string command =
      otrack::detail::concat("'", kRosConvert.string(), "' '", in.string(), "' '", out.string(), "' >/dev/null 2>&1");
  return std::system(command.c_str()) == 0 && fs::exists(out);
}

}  // namespace

TEST_CASE("ROS camera_info: what otrack writes reads back exactly") {
  TempDir tmp;
  for (std::size_t n : {std::size_t{5}, std::size_t{8}}) {
    const otrack::CameraModel cam = left_camera(n);
    const fs::path p = tmp.dir / otrack::detail::concat("cam", std::to_string(n), ".yaml");
    otrack::save_ros_camera_info(p, cam, "left");
    const otrack::RosCameraInfo info = otrack::read_ros_camera_info(p);
    require_same(info.camera, cam);
    CHECK(info.camera_name == "left");
    CHECK(info.rectification == Eigen::Matrix3d::Identity());
    CHECK(info.projection.leftCols<3>() == cam.K());
    CHECK(info.projection.col(3).isZero());
  }
  // The model names ROS expects.
  const std::string t5 = read_text(tmp.dir / "cam5.yaml"), t8 = read_text(tmp.dir / "cam8.yaml");
  CHECK_THAT(t5, Contains("distortion_model: plumb_bob"));
  CHECK_THAT(t8, Contains("distortion_model: rational_polynomial"));
  // A 4-coefficient camera is written as plumb_bob with k3 = 0.
  otrack::save_ros_camera_info(tmp.dir / "cam4.yaml", left_camera(4));
  CHECK(otrack::load_ros_camera_info(tmp.dir / "cam4.yaml").distortion_count() == 5);
  CHECK(otrack::load_ros_camera_info(tmp.dir / "cam4.yaml").distortion() == left_camera(4).distortion());
  // Names that YAML would misread are quoted.
  otrack::save_ros_camera_info(tmp.dir / "odd.yaml", left_camera(5), "cam: #1");
  CHECK(otrack::read_ros_camera_info(tmp.dir / "odd.yaml").camera_name == "cam: #1");
}

TEST_CASE("ROS camera_info: a file as ROS writes it is read") {
  TempDir tmp;
  const otrack::RosCameraInfo info = otrack::read_ros_camera_info(tmp.write("ros.yaml", kRosWritten));
  CHECK(info.camera_name == "narrow_stereo");
  CHECK(info.camera.fx() == 535.9);
  CHECK(info.camera.cy() == 235.6);
  CHECK(info.camera.distortion_count() == 5);
  CHECK(info.camera.distortion()[0] == -0.266);
  CHECK(info.projection(1, 2) == 235.6);
}

TEST_CASE("ROS camera_info: broken files name file, line and key") {
  TempDir tmp;
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string text = kRosWritten;
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
    return tmp.write("bad.yaml", text);
  };
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(tmp.dir / "none.yaml"), Contains("none.yaml: cannot open: no such file"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("cols: 3\n  data: [535.89999999999998, 0, 342.30000000000001, 0,",
                                                      "cols: 3\n  data: [0, 342.30000000000001, 0,")),
                    Contains("bad.yaml:7: key 'camera_matrix.data': a 3x3 matrix needs 9 values, got 8"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("camera_matrix:", "camera_matrx:")),
                    Contains("bad.yaml:1: key 'camera_matrix': missing"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("plumb_bob", "equidistant")),
                    Contains("bad.yaml:8: key 'distortion_model': the equidistant (fisheye) model is not supported"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("plumb_bob", "kannala")), Contains("unsupported model 'kannala'"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("  cols: 5\n  data: [-0.26600000000000001,", "  cols: 6\n  data: [0, -0.26600000000000001,")),
                    Contains("key 'distortion_coefficients': plumb_bob has 5 coefficients (k1 k2 p1 p2 k3), got 6"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("image_width: 640", "image_width: wide")),
                    Contains("bad.yaml:1: key 'image_width': expected a number, got 'wide'"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("  rows: 3\n  cols: 4", "  rows: 3\n  cols: 3")),
                    Contains("key 'projection_matrix': expected a 3x4 matrix, got 3x3"));
  CHECK_THROWS_WITH(otrack::read_ros_camera_info(with("image_height: 480", "image_height: [480")),
                    Contains("bad.yaml:") && Contains("cannot parse YAML"));
  // A camera ROS has no model for is not written.
  otrack::CameraModel prism(640, 480, 500, 500, 320, 240);
  const double d[12] = {0.1, 0, 0, 0, 0, 0, 0, 0, 0.001, 0, 0, 0};
  prism.set_distortion(d, 12);
  CHECK_THROWS_WITH(otrack::save_ros_camera_info(tmp.dir / "prism.yaml", prism), Contains("thin-prism"));
}

TEST_CASE("ROS camera_info: round trip through ROS's own parser (camera_calibration_parsers convert)") {
  if (!fs::exists(kRosConvert)) {
    WARN("SKIPPED: " << kRosConvert << " not found (Debian package camera-calibration-parsers-tools)");
    return;
  }
  TempDir tmp;
  for (std::size_t n : {std::size_t{5}, std::size_t{8}}) {
    const otrack::CameraModel cam = left_camera(n);
    const fs::path ours = tmp.dir / "ours.yaml", theirs = tmp.dir / "theirs.yaml";
    otrack::save_ros_camera_info(ours, cam, "left_camera");
    // ROS reads otrack's file and writes its own; otrack reads that back unchanged.
    REQUIRE(ros_convert(ours, theirs));
    const otrack::RosCameraInfo back = otrack::read_ros_camera_info(theirs);
    require_same(back.camera, cam);
    CHECK(back.camera_name == "left_camera");
    CHECK(back.projection.leftCols<3>() == cam.K());
    fs::remove(theirs);
  }
  // And through ROS's INI format (5 decimals), which must at least parse the same camera.
  const fs::path ours = tmp.dir / "ours.yaml", ini = tmp.dir / "cam.ini", again = tmp.dir / "again.yaml";
  otrack::save_ros_camera_info(ours, left_camera(5), "left_camera");
  REQUIRE(ros_convert(ours, ini));
  REQUIRE(ros_convert(ini, again));
  const otrack::CameraModel back = otrack::load_ros_camera_info(again);
  CHECK(std::abs(back.fx() - left_camera(5).fx()) < 1e-4);
  CHECK(std::abs(back.distortion()[0] - left_camera(5).distortion()[0]) < 1e-5);
}

// Issue 15, "Bad files": each way a camera_info file can be wrong is refused with a message
// that names the file, the key and the problem (formats.md, "What a loader refuses").
namespace {

std::string ros_edit(const std::string& from, const std::string& to) {
  std::string text = kRosWritten;
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

struct RosRefused {
  std::string text;
  std::vector<std::string> expected;  // besides the file name: the key, the problem
};

void check_ros_refused(const TempDir& tmp, const std::vector<RosRefused>& cases) {
  for (const RosRefused& c : cases) {
    INFO(c.text);
    const fs::path p = tmp.write("bad.yaml", c.text);
    try {
      (void)otrack::read_ros_camera_info(p);
      FAIL_CHECK("did not throw");
    } catch (const otrack::FileError& e) {
      CHECK(e.path() == p);
      CHECK_THAT(e.what(), Contains("bad.yaml"));
      for (const std::string& x : c.expected) CHECK_THAT(e.what(), Contains(x));
    }
  }
}

}  // namespace

TEST_CASE("ROS camera_info: a file cut short is refused, naming the key it was cut in") {
  TempDir tmp;
  const std::string text = kRosWritten;
  const auto cut = [&](const std::string& after) { return text.substr(0, text.find(after) + after.size()); };
  check_ros_refused(tmp, {
      {cut("data: [535.89999999999998, 0, 342"), {"bad.yaml:7:", "'camera_matrix'", "cannot parse YAML", "cut short"}},
      {cut("camera_matrix:\n  rows: 3\n"), {"'camera_matrix.cols'", "missing", "cut short"}},
      {cut("camera_matrix:\n  rows: 3\n  cols: 3\n  data:"), {"'camera_matrix.data'", "has no value", "cut short"}},
      {cut("distortion_model: plumb_bob\n"), {"'distortion_coefficients'", "missing"}},
      {cut("distortion_model: plumb_bob\ndist"), {"'distortion_coefficients'", "missing"}},
  });

  SECTION("cut at any byte: a FileError naming a key, or (cut after the distortion) a camera") {
    for (std::size_t n = std::string("image_width").size() + 1; n < text.size(); ++n) {
      INFO("cut after " << n << " bytes: " << text.substr(0, n));
      const fs::path p = tmp.write("cut.yaml", text.substr(0, n));
      std::vector<std::string> warnings;  // the cut key, when it is one
      try {
        (void)otrack::read_ros_camera_info(p, &warnings);
        CHECK(n + 1 >= text.find("rectification_matrix"));
      } catch (const otrack::FileError& e) {
        CHECK_FALSE(e.key().empty());
        CHECK_THAT(e.what(), Contains("cut.yaml") && Contains(otrack::detail::concat("key '", e.key(), "'")));
      }
    }
  }
}

TEST_CASE("ROS camera_info: wrong types, NaN and infinite values are refused, naming the key") {
  TempDir tmp;
  check_ros_refused(tmp, {
      {ros_edit("image_width: 640", "image_width: [640]"), {"bad.yaml:1:", "'image_width'", "expected a number, got a list of 1"}},
      {ros_edit("image_height: 480", "image_height: 480.5"), {"'image_height'", "whole number"}},
      {ros_edit("camera_name: narrow_stereo", "camera_name: {a: 1}"), {"bad.yaml:3:", "'camera_name'", "expected a name"}},
      {ros_edit("camera_matrix:\n  rows: 3\n  cols: 3\n  data: [535.89999999999998, 0, 342.30000000000001, 0, 535.89999999999998, 235.59999999999999, 0, 0, 1]",
                "camera_matrix: 535.9"),
       {"bad.yaml:4:", "'camera_matrix'", "expected a matrix {rows, cols, data}"}},
      {ros_edit("  rows: 3\n  cols: 3\n  data: [535.89999999999998", "  rows: three\n  cols: 3\n  data: [535.89999999999998"),
       {"'camera_matrix.rows'", "expected a number, got 'three'"}},
      {ros_edit("data: [535.89999999999998, 0, 342.30000000000001", "data: [535.89999999999998, 0, cx"),
       {"bad.yaml:7:", "'camera_matrix.data[2]'", "expected a number, got 'cx'"}},
      {ros_edit("data: [535.89999999999998, 0, 342.30000000000001", "data: [.nan, 0, 342.30000000000001"),
       {"'camera_matrix.data[0]'", "finite", ".nan"}},
      {ros_edit("data: [-0.26600000000000001,", "data: [-.inf,"), {"'distortion_coefficients.data[0]'", "finite"}},
      {ros_edit("data: [1, 0, 0, 0, 1, 0, 0, 0, 1]", "data: [1, 0, 0, 0, 1, 0, 0, 0, .Inf]"), {"'rectification_matrix.data[8]'", "finite"}},
      {ros_edit("0, 535.89999999999998, 235.59999999999999, 0, 0, 0, 1, 0]", "0, 535.89999999999998, 235.59999999999999, 0, 0, 0, 1, .nan]"),
       {"'projection_matrix.data[11]'", "finite"}},
      {ros_edit("distortion_model: plumb_bob", "distortion_model: [plumb_bob]"), {"'distortion_model'", "expected a name"}},
  });
}

TEST_CASE("ROS camera_info: an impossible camera, rectification or projection matrix is refused") {
  TempDir tmp;
  const std::string k = "data: [535.89999999999998, 0, 342.30000000000001, 0, 535.89999999999998, 235.59999999999999, 0, 0, 1]";
  check_ros_refused(tmp, {
      {ros_edit(k, "data: [0, 0, 342.3, 0, 535.9, 235.6, 0, 0, 1]"), {"bad.yaml:4:", "'camera_matrix'", "focal lengths must be > 0"}},
      {ros_edit(k, "data: [1e-200, 0, 342.3, 0, 1e-200, 235.6, 0, 0, 1]"), {"'camera_matrix'", "singular", "det = 0"}},
      {ros_edit(k, "data: [535.9, 0, 342.3, 0, 535.9, 235.6, 0, 0.5, 1]"), {"'camera_matrix'", "[fx s cx; 0 fy cy; 0 0 1]"}},
      {ros_edit(k, "data: [535.9, 0, 700, 0, 535.9, 235.6, 0, 0, 1]"),
       {"'camera_matrix'", "principal point (cx 700, cy 235.6) lies outside the 640x480 image"}},
      {ros_edit("image_width: 640\nimage_height: 480", "image_width: 320\nimage_height: 240"), {"'camera_matrix'", "outside the 320x240 image"}},
      {ros_edit("image_height: 480", "image_height: 0"), {"bad.yaml:2:", "'image_height'", "must be > 0"}},
      {ros_edit("image_width: 640", "image_width: -640"), {"'image_width'", "whole number >= 0"}},
      {ros_edit("data: [1, 0, 0, 0, 1, 0, 0, 0, 1]", "data: [1, 0, 0, 0, 2, 0, 0, 0, 1]"),
       {"bad.yaml:13:", "'rectification_matrix'", "not a rotation matrix"}},
      {ros_edit("data: [1, 0, 0, 0, 1, 0, 0, 0, 1]", "data: [0, 0, 0, 0, 0, 0, 0, 0, 0]"), {"'rectification_matrix'", "not a rotation"}},
      {ros_edit("0, 535.89999999999998, 235.59999999999999, 0, 0, 0, 1, 0]", "0, 535.89999999999998, 235.59999999999999, 0, 0, 0, 0, 0]"),
       {"bad.yaml:17:", "'projection_matrix'", "[fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]"}},
      {ros_edit("  data: [-0.26600000000000001, -0.038600000000000002, 0.0017800000000000001, -0.00028000000000000003, 0.23800000000000002]",
                "  data: [[1], 0, 0, 0, 0]"),
       {"'distortion_coefficients.data[0]'", "expected a number"}},
  });
}

TEST_CASE("ROS camera_info: a key given twice is refused, unknown keys are warned about") {
  TempDir tmp;
  check_ros_refused(tmp, {
      {std::string(kRosWritten) + "image_width: 1280\n", {"bad.yaml:21:", "'image_width'", "duplicate key"}},
      {ros_edit("  rows: 3\n  cols: 3\n  data: [535.89999999999998", "  rows: 3\n  rows: 3\n  cols: 3\n  data: [535.89999999999998"),
       {"bad.yaml:6:", "'camera_matrix.rows'", "duplicate key"}},
  });

  const fs::path p = tmp.write("extra.yaml", std::string(kRosWritten) + "binning_x: 2\nroi: {x_offset: 0}\n");
  std::vector<std::string> warnings;
  CHECK(otrack::read_ros_camera_info(p, &warnings).camera.fx() == 535.9);
  REQUIRE(warnings.size() == 2);
  CHECK_THAT(warnings[0], Contains("extra.yaml:21: key 'binning_x': unknown key, ignored"));
  CHECK_THAT(warnings[1], Contains("extra.yaml:22: key 'roi': unknown key, ignored"));

  SECTION("what ROS writes and what otrack writes warn about nothing") {
    warnings.clear();
    (void)otrack::read_ros_camera_info(tmp.write("ros.yaml", kRosWritten), &warnings);
    otrack::save_ros_camera_info(tmp.dir / "ours.yaml", left_camera(8), "left");
    (void)otrack::load_ros_camera_info(tmp.dir / "ours.yaml", &warnings);
    CHECK(warnings.empty());
  }
}
