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
                    Contains("bad.yaml:") && Contains("cannot parse as YAML"));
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
