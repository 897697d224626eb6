// Tool files (formats.md): both kinds, the marker list and the edge model (inline or a mesh
// file) load into otrack::Tool, and every mistake a user can make in one is a FileError
// naming file, line and key.

#include <catch2/catch.hpp>

#include "test_support.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/aruco.hpp>

#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/io/mesh_file.hpp>
#include <otrack/io/tool_yaml.hpp>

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

std::string parse_error(const std::string& text, const std::string& name) {
  return file_error([&] { (void)otrack::parse_tool(text, name); }, name);
}

// formats.md's examples, verbatim.
const std::string kSpheres = R"(name: sphere_pointer
markers:
  kind: spheres
  radius: 10.0                 # sphere radius
  color:                       # HSV range, OpenCV units: H 0..179, S and V 0..255
    hsv_low:  [20, 100, 100]
    hsv_high: [35, 255, 255]
  points:                      # sphere centres, tool frame
    - [0.0, 0.0, 0.0]
    - [75.0, 0.0, 0.0]
    - [23.0, 104.0, 0.0]
    - [43.0, 42.0, 17.0]
tip: [0.0, -120.0, 0.0]        # tool tip, tool frame
)";

const std::string kAruco = R"(name: aruco_pointer
markers:
  kind: aruco
  dictionary: DICT_4X4_50      # any cv::aruco predefined dictionary name
  id: 7
  size: 50.0                   # side of the black square
tip: [0.0, -100.0, 0.0]
)";

const std::string kList = R"(name: cube
markers:
  - {kind: aruco, dictionary: DICT_6X6_250, id: 3, size: 40.0, T_tool_marker: [0, 0, 25, 0, 0, 0, 1]}
  - kind: aruco
    dictionary: DICT_6X6_250
    id: 4
    size: 40.0
    T_tool_marker: [25, 0, 0, 0, 0.7071, 0, 0.7071]
tip: [0, 0, -80]
)";

// Tool texts parse_tool must refuse, and what the message must say (file, line, key, problem).
struct Refused {
  std::string text;
  std::vector<std::string> expected;
};

void check_refused(const std::vector<Refused>& cases) {
  for (const Refused& c : cases) {
    INFO(c.text);
    const std::string m = parse_error(c.text, "bad.yaml");
    CHECK_THAT(m, Contains("bad.yaml"));
    for (const std::string& e : c.expected) CHECK_THAT(m, Contains(e));
  }
}

// Replaces the first occurrence of `from` (which must be there).
std::string edit(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("a sphere tool file loads with every field") {
  TempDir tmp;
  const otrack::Tool t = otrack::load_tool(tmp.write("pointer.yaml", kSpheres));
  CHECK(t.name == "sphere_pointer");
  CHECK(t.kind == otrack::MarkerKind::spheres);
  CHECK(t.spheres.radius == 10.0);
  CHECK(t.spheres.color.low == std::array<int, 3>{20, 100, 100});
  CHECK(t.spheres.color.high == std::array<int, 3>{35, 255, 255});
  REQUIRE(t.spheres.points.size() == 4);
  CHECK(t.spheres.points[2] == Eigen::Vector3d(23.0, 104.0, 0.0));
  CHECK(t.spheres.points[3] == Eigen::Vector3d(43.0, 42.0, 17.0));
  CHECK(t.tip == Eigen::Vector3d(0.0, -120.0, 0.0));
  CHECK(t.aruco.empty());
}

TEST_CASE("an ArUco tool file loads, the marker frame is the tool frame") {
  const otrack::Tool t = otrack::parse_tool(kAruco, "aruco.yaml");
  CHECK(t.name == "aruco_pointer");
  CHECK(t.kind == otrack::MarkerKind::aruco);
  REQUIRE(t.aruco.size() == 1);
  CHECK(t.aruco[0].dictionary == "DICT_4X4_50");
  CHECK(t.aruco[0].id == 7);
  CHECK(t.aruco[0].size == 50.0);
  CHECK(t.aruco[0].T_tool_marker.matrix() == Eigen::Matrix4d::Identity());
  CHECK(t.tip == Eigen::Vector3d(0.0, -100.0, 0.0));
}

TEST_CASE("a list of ArUco markers loads with each marker's place, quaternions are normalised") {
  const otrack::Tool t = otrack::parse_tool(kList, "cube.yaml");
  CHECK(t.kind == otrack::MarkerKind::aruco);
  REQUIRE(t.aruco.size() == 2);
  CHECK(t.aruco[0].id == 3);
  CHECK(t.aruco[0].T_tool_marker.translation() == Eigen::Vector3d(0, 0, 25));
  CHECK(t.aruco[0].T_tool_marker.linear() == Eigen::Matrix3d::Identity());
  CHECK(t.aruco[1].dictionary == "DICT_6X6_250");
  CHECK(t.aruco[1].T_tool_marker.translation() == Eigen::Vector3d(25, 0, 0));
  // [0, 0.7071, 0, 0.7071] (scalar last) is 90 degrees about y, once normalised.
  const Eigen::Matrix3d R = t.aruco[1].T_tool_marker.linear();
  CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  CHECK(R.isApprox(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix(), 1e-12));
  CHECK(t.tip == Eigen::Vector3d(0, 0, -80));
}

TEST_CASE("a tool without name or tip is named after its file and has its tip at the origin") {
  TempDir tmp;
  std::string text = edit(kAruco, "name: aruco_pointer\n", "");
  text = edit(text, "tip: [0.0, -100.0, 0.0]\n", "");
  const otrack::Tool t = otrack::load_tool(tmp.write("reference_body.yaml", text));
  CHECK(t.name == "reference_body");
  CHECK(t.tip == Eigen::Vector3d::Zero());
}

TEST_CASE("aruco_dictionary_id knows every predefined dictionary of cv::aruco, with its size") {
  for (const auto& d : otrack::kArucoDictionaries) {
    INFO(d.name);
    CHECK(otrack::aruco_dictionary_id(d.name) == d.id);
    CHECK(otrack::aruco_dictionary_size(d.id) == d.size);
    CHECK(cv::aruco::getPredefinedDictionary(d.id)->bytesList.rows == d.size);
  }
  CHECK(otrack::aruco_dictionary_id("DICT_4X4_50") == cv::aruco::DICT_4X4_50);
  CHECK(otrack::aruco_dictionary_id("DICT_APRILTAG_36h11") == cv::aruco::DICT_APRILTAG_36h11);
  CHECK(otrack::aruco_dictionary_id("DICT_ARUCO_ORIGINAL") == cv::aruco::DICT_ARUCO_ORIGINAL);
  CHECK_THROWS_AS(otrack::aruco_dictionary_id("DICT_4x4_50"), std::invalid_argument);
  CHECK_THROWS_WITH(otrack::aruco_dictionary_id("DICT_9X9_50"),
                    Contains("DICT_9X9_50") && Contains("DICT_4X4_50") && Contains("DICT_APRILTAG_36h11"));
}

TEST_CASE("every kind of broken tool file is a FileError naming the file, the line and the key") {
  struct Case {
    std::string text;
    std::vector<std::string> expected;
  };
  const std::vector<Case> cases = {
      // Spheres.
      {edit(kSpheres, "radius: 10.0", "radius: -10.0"), {"bad.yaml:4:", "'markers.radius'", "> 0"}},
      {edit(kSpheres, "radius: 10.0", "radius: 0"), {"'markers.radius'", "> 0"}},
      {edit(kSpheres, "radius: 10.0", "radius: big"), {"bad.yaml:4:", "'markers.radius'", "number", "'big'"}},
      {edit(kSpheres, "radius: 10.0", "radius: .nan"), {"'markers.radius'", "finite"}},
      {edit(kSpheres, "  radius: 10.0                 # sphere radius\n", ""), {"'markers.radius'", "missing"}},
      {edit(kSpheres, "[20, 100, 100]", "[180, 100, 100]"), {"bad.yaml:6:", "'markers.color.hsv_low[0]'", "0..179"}},
      {edit(kSpheres, "[35, 255, 255]", "[35, 256, 255]"), {"bad.yaml:7:", "'markers.color.hsv_high[1]'", "0..255"}},
      {edit(kSpheres, "[20, 100, 100]", "[20, -1, 100]"), {"'markers.color.hsv_low[1]'", "0..255"}},
      {edit(kSpheres, "[20, 100, 100]", "[20, 100]"), {"'markers.color.hsv_low'", "[H, S, V]"}},
      {edit(kSpheres, "[20, 100, 100]", "[20.5, 100, 100]"), {"'markers.color.hsv_low[0]'", "integer"}},
      {edit(kSpheres, "[35, 255, 255]", "[35, 255, 50]"), {"bad.yaml:6:", "'markers.color'", "V range is empty"}},
      {edit(kSpheres, "    hsv_high: [35, 255, 255]\n", ""), {"'markers.color.hsv_high'", "missing"}},
      {edit(kSpheres, "    - [23.0, 104.0, 0.0]\n    - [43.0, 42.0, 17.0]\n", ""),
       {"bad.yaml:9:", "'markers.points'", "at least 3"}},
      {edit(kSpheres, "[23.0, 104.0, 0.0]", "[23.0, 104.0]"), {"bad.yaml:11:", "'markers.points[2]'", "[x, y, z]"}},
      {edit(kSpheres, "[43.0, 42.0, 17.0]", "[80.0, 5.0, 0.0]"), {"bad.yaml:12:", "'markers.points[3]'", "overlaps sphere 1"}},
      {edit(edit(kSpheres, "[23.0, 104.0, 0.0]", "[150.0, 0.0, 0.0]"), "[43.0, 42.0, 17.0]", "[225.0, 0.0, 0.0]"),
       {"'markers.points'", "one line"}},
      {edit(kSpheres, "kind: spheres", "kind: leds"), {"bad.yaml:3:", "'markers.kind'", "spheres or aruco"}},
      // ArUco.
      {edit(kAruco, "DICT_4X4_50 ", "DICT_4X4_51 "), {"bad.yaml:4:", "'markers.dictionary'", "DICT_4X4_51", "DICT_APRILTAG_36h11"}},
      {edit(kAruco, "id: 7", "id: 50"), {"bad.yaml:5:", "'markers.id'", "0..49", "DICT_4X4_50"}},
      {edit(kAruco, "id: 7", "id: -1"), {"'markers.id'", "0..49"}},
      {edit(kAruco, "id: 7", "id: seven"), {"'markers.id'", "integer"}},
      {edit(kAruco, "size: 50.0", "size: 0.0"), {"bad.yaml:6:", "'markers.size'", "> 0"}},
      {edit(kAruco, "  id: 7\n", ""), {"'markers.id'", "missing"}},
      // The list form.
      {edit(kList, "T_tool_marker: [0, 0, 25, 0, 0, 0, 1]", "T_tool_marker: [0, 0, 25, 0, 0, 0, 0]"),
       {"bad.yaml:3:", "'markers[0].T_tool_marker'", "quaternion"}},
      {edit(kList, "T_tool_marker: [0, 0, 25, 0, 0, 0, 1]", "T_tool_marker: [0, 0, 25, 0, 0, 1]"),
       {"'markers[0].T_tool_marker'", "[tx, ty, tz, qx, qy, qz, qw]"}},
      {edit(kList, "    T_tool_marker: [25, 0, 0, 0, 0.7071, 0, 0.7071]\n", ""),
       {"'markers[1].T_tool_marker'", "missing"}},
      {edit(kList, "id: 4", "id: 3"), {"bad.yaml:6:", "'markers[1].id'", "already markers[0]"}},
      {edit(kList, "  - {kind: aruco,", "  - {kind: spheres,"), {"'markers[0].kind'", "ArUco markers only"}},
      {"name: empty_list\nmarkers: []\n", {"'markers'", "empty"}},
      // The file as a whole.
      {"name: x\n", {"'markers'", "missing"}},
      {edit(kSpheres, "tip:", "tipp:"), {"bad.yaml:13:", "'tipp'", "unknown key", "tip"}},
      {edit(kSpheres, "  radius:", "  radiuss:"), {"bad.yaml:4:", "'markers.radiuss'", "unknown key"}},
      {edit(kSpheres, "tip: [0.0, -120.0, 0.0]", "tip: [0.0, -120.0]"), {"bad.yaml:13:", "'tip'", "[x, y, z]"}},
      {edit(kSpheres, "  radius: 10.0", "  radius: 10.0\n  radius: -1.0\n"), {"bad.yaml:5:", "'markers.radius'", "duplicate"}},
      {"- 1\n- 2\n", {"bad.yaml:1:", "map"}},
      {"name: x\nmarkers: {kind: aruco\n", {"bad.yaml:", "cannot parse YAML"}},
      {"", {"bad.yaml", "empty"}},
  };
  for (const Case& c : cases) {
    INFO(c.text);
    const std::string m = parse_error(c.text, "bad.yaml");
    for (const std::string& e : c.expected) CHECK_THAT(m, Contains(e));
  }
}

// Spheres told apart by colour: one HSV range per sphere, in the order of the points.
const std::string kColored = R"(name: color_square
markers:
  kind: spheres
  radius: 10.0
  colors:
    - {hsv_low: [20, 100, 100], hsv_high: [35, 255, 255]}
    - {hsv_low: [50, 100, 100], hsv_high: [75, 255, 255]}
    - {hsv_low: [100, 100, 100], hsv_high: [125, 255, 255]}
    - {hsv_low: [20, 100, 100], hsv_high: [35, 255, 255]}
  points:
    - [0.0, 0.0, 0.0]
    - [70.0, 0.0, 0.0]
    - [70.0, 70.0, 0.0]
    - [0.0, 70.0, 0.0]
tip: [35.0, -120.0, 0.0]
)";

TEST_CASE("a sphere tool may give each sphere its own colour, and sphere_colors lists each colour once") {
  const otrack::Tool t = otrack::parse_tool(kColored, "square.yaml");
  REQUIRE(t.spheres.colors.size() == 4);
  CHECK(t.spheres.colors[2].low == std::array<int, 3>{100, 100, 100});
  const otrack::SphereColors c = otrack::sphere_colors(t.spheres);
  REQUIRE(c.colors.size() == 3);  // yellow twice
  CHECK(c.sphere == std::vector<int>{0, 1, 2, 0});
  CHECK(c.colors[1].high == std::array<int, 3>{75, 255, 255});
  // One colour for all: a single class, the spheres unlabelled.
  const otrack::SphereColors alike = otrack::sphere_colors(otrack::parse_tool(kSpheres, "pointer.yaml").spheres);
  CHECK(alike.colors.size() == 1);
  CHECK(alike.sphere == std::vector<int>{-1, -1, -1, -1});
  // Written and read back.
  const otrack::Tool back = otrack::parse_tool(otrack::format_tool(t), "back.yaml");
  CHECK(back.spheres.colors == t.spheres.colors);
  CHECK(back.spheres.points == t.spheres.points);

  const auto refused = [](const std::string& text, std::vector<std::string> expected) {
    INFO(text);
    const std::string m = parse_error(text, "bad.yaml");
    for (const std::string& e : expected) CHECK_THAT(m, Contains(e));
  };
  refused(edit(kColored, "    - {hsv_low: [20, 100, 100], hsv_high: [35, 255, 255]}\n  points:", "  points:"),
          {"bad.yaml:6:", "'markers.colors'", "one colour per sphere (4)", "a list of 3"});
  refused(edit(kColored, "  colors:\n", "  color: {hsv_low: [20, 100, 100], hsv_high: [35, 255, 255]}\n  colors:\n"),
          {"'markers.color'", "not both"});
  refused(edit(kColored, "[125, 255, 255]", "[125, 255, 300]"), {"bad.yaml:8:", "'markers.colors[2].hsv_high[2]'", "0..255"});
  refused(edit(kColored, "{hsv_low: [50, 100, 100], hsv_high: [75, 255, 255]}", "green"),
          {"'markers.colors[1]'", "map"});
}

TEST_CASE("load_tool's errors name the file it was given") {
  TempDir tmp;
  const fs::path p = tmp.write("my_pointer.yaml", edit(kAruco, "size: 50.0", "size: -5"));
  CHECK_THAT(file_error([&] { (void)otrack::load_tool(p); }, p),
             Contains(p.string() + ":6:") && Contains("'markers.size'"));
  const fs::path missing = tmp.dir / "no_such_tool.yaml";
  CHECK_THAT(file_error([&] { (void)otrack::load_tool(missing); }, missing),
             Contains("no_such_tool.yaml") && Contains("no such file"));
}

TEST_CASE("save_tool writes what load_tool reads back, for both kinds") {
  otrack::Tool spheres;
  spheres.name = "sphere_pointer";
  spheres.kind = otrack::MarkerKind::spheres;
  spheres.spheres.radius = 10.0;
  spheres.spheres.color = {{170, 100, 90}, {10, 255, 255}};
  spheres.spheres.points = {{0, 0, 0}, {75, 0, 0}, {23.25, 104, 0}, {43, 42, 17.125}};
  spheres.tip = {0.1, -120, 0.3};
  otrack::Tool aruco;
  aruco.name = "two_markers";
  aruco.kind = otrack::MarkerKind::aruco;
  otrack::ArucoMarker m;
  m.dictionary = "DICT_4X4_50";
  m.id = 7;
  m.size = 50;
  aruco.aruco = {m, m};
  aruco.aruco[1].id = 9;
  aruco.aruco[1].T_tool_marker.translation() = Eigen::Vector3d(80, 0, 0);
  aruco.aruco[1].T_tool_marker.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();
  aruco.tip = {0, -100, 0};
  for (const auto& tool : {spheres, aruco}) {
    const auto path = std::filesystem::temp_directory_path() / ("otrack_save_tool_" + tool.name + ".yaml");
    otrack::save_tool(path, tool);
    const auto back = otrack::load_tool(path);
    std::filesystem::remove(path);
    REQUIRE(back.name == tool.name);
    REQUIRE(back.kind == tool.kind);
    REQUIRE(back.tip == tool.tip);
    REQUIRE(back.spheres.points == tool.spheres.points);
    REQUIRE(back.spheres.radius == tool.spheres.radius);
    REQUIRE(back.spheres.color.low == tool.spheres.color.low);
    REQUIRE(back.spheres.color.high == tool.spheres.color.high);
    REQUIRE(back.aruco.size() == tool.aruco.size());
    for (std::size_t i = 0; i < tool.aruco.size(); ++i) {
      REQUIRE(back.aruco[i].id == tool.aruco[i].id);
      REQUIRE(back.aruco[i].dictionary == tool.aruco[i].dictionary);
      REQUIRE(back.aruco[i].T_tool_marker.isApprox(tool.aruco[i].T_tool_marker, 1e-12));
    }
  }
}

// Issue 15, "Bad files": each way a tool file can be wrong is refused with a message that
// names the file, the key and the problem (formats.md, "What a loader refuses").

TEST_CASE("a tool file cut short is refused, naming the key it was cut in") {
  const auto cut = [](const std::string& text, const std::string& after) {
    const auto at = text.find(after);
    REQUIRE(at != std::string::npos);
    return text.substr(0, at + after.size());
  };
  check_refused({
      {cut(kSpheres, "tip: [0.0, -12"), {"bad.yaml:13:", "'tip'", "cannot parse YAML", "cut short"}},
      {cut(kSpheres, "    - [75.0, 0"), {"'markers'", "cannot parse YAML", "cut short"}},
      {cut(kSpheres, "tip:"), {"bad.yaml:13:", "'tip'", "has no value"}},
      {cut(kSpheres, "\nti"), {"bad.yaml:13:", "'ti'", "unknown key"}},
      {cut(kSpheres, "  radius:"), {"bad.yaml:4:", "'markers.radius'", "has no value"}},
      {cut(kAruco, "size:"), {"'markers.size'", "has no value"}},
      {cut(kList, "T_tool_marker: [0, 0, 25, 0, 0"), {"bad.yaml:3:", "'markers'", "cut short"}},
  });

  SECTION("cut at any byte: a FileError naming a key, or (cut between keys) a tool") {
    for (const std::string& text : {kSpheres, kAruco, kList}) {
      for (std::size_t n = std::string("name").size() + 1; n < text.size(); ++n) {
        INFO("cut after " << n << " bytes: " << text.substr(0, n));
        try {
          (void)otrack::parse_tool(text.substr(0, n), "cut.yaml");
        } catch (const otrack::FileError& e) {
          CHECK_FALSE(e.key().empty());
          CHECK_THAT(e.what(), Contains("cut.yaml") && Contains(otrack::detail::concat("key '", e.key(), "'")));
        }
      }
    }
  }
}

TEST_CASE("a tool file with a value of the wrong type is refused, naming the key") {
  check_refused({
      {edit(kSpheres, "name: sphere_pointer", "name: [a, b]"), {"bad.yaml:1:", "'name'", "expected a name", "a list of 2"}},
      {edit(kSpheres, "radius: 10.0", "radius: [10.0]"), {"'markers.radius'", "expected a number", "a list of 1"}},
      {edit(kSpheres, "hsv_low:  [20, 100, 100]", "hsv_low: yellow"), {"'markers.color.hsv_low'", "[H, S, V]", "'yellow'"}},
      {edit(kSpheres, "                       # HSV range, OpenCV units: H 0..179, S and V 0..255\n    hsv_low:  [20, 100, 100]\n"
                      "    hsv_high: [35, 255, 255]", " red"),
       {"bad.yaml:5:", "'markers.color'", "expected a map", "'red'"}},
      {edit(kSpheres, "[43.0, 42.0, 17.0]", "{x: 43.0, y: 42.0, z: 17.0}"), {"bad.yaml:12:", "'markers.points[3]'", "[x, y, z]", "a map"}},
      {edit(kSpheres, "[23.0, 104.0, 0.0]", "[23.0, one, 0.0]"), {"'markers.points[2][1]'", "expected a number", "'one'"}},
      {edit(kSpheres, "tip: [0.0, -120.0, 0.0]", "tip: -120.0"), {"bad.yaml:13:", "'tip'", "[x, y, z]", "'-120.0'"}},
      {edit(kSpheres, "kind: spheres", "kind: [spheres]"), {"'markers.kind'", "expected a name"}},
      {"name: x\nmarkers: spheres\n", {"bad.yaml:2:", "'markers'", "expected a map", "'spheres'"}},
      {edit(kAruco, "id: 7", "id: 7.5"), {"'markers.id'", "expected an integer", "'7.5'"}},
      {edit(kAruco, "size: 50.0", "size: fifty"), {"'markers.size'", "expected a number", "'fifty'"}},
      {edit(kList, "T_tool_marker: [0, 0, 25, 0, 0, 0, 1]", "T_tool_marker: identity"),
       {"'markers[0].T_tool_marker'", "[tx, ty, tz, qx, qy, qz, qw]", "'identity'"}},
      {edit(kList, "  - {kind: aruco, dictionary: DICT_6X6_250, id: 3, size: 40.0, T_tool_marker: [0, 0, 25, 0, 0, 0, 1]}", "  - 3"),
       {"'markers[0]'", "expected a map", "'3'"}},
  });
}

TEST_CASE("a tool file without a required key is refused, naming the key") {
  check_refused({
      {edit(kSpheres, "  kind: spheres\n", ""), {"'markers.kind'", "missing"}},
      {edit(kSpheres, "    hsv_low:  [20, 100, 100]\n", ""), {"'markers.color.hsv_low'", "missing"}},
      {edit(edit(kSpheres, "  color:                       # HSV range, OpenCV units: H 0..179, S and V 0..255\n", ""),
            "    hsv_low:  [20, 100, 100]\n    hsv_high: [35, 255, 255]\n", ""),
       {"'markers.color'", "missing"}},
      {edit(kSpheres, "  points:                      # sphere centres, tool frame\n    - [0.0, 0.0, 0.0]\n    - [75.0, 0.0, 0.0]\n"
                      "    - [23.0, 104.0, 0.0]\n    - [43.0, 42.0, 17.0]\n", ""),
       {"'markers.points'", "missing"}},
      {edit(kAruco, "  dictionary: DICT_4X4_50      # any cv::aruco predefined dictionary name\n", ""), {"'markers.dictionary'", "missing"}},
      {edit(kAruco, "  size: 50.0                   # side of the black square\n", ""), {"'markers.size'", "missing"}},
      {"tip: [0, 0, 0]\n", {"bad.yaml:1:", "'markers'", "missing"}},
  });
}

TEST_CASE("a key given without a value is refused, not taken as left out") {
  // "tip:" with nothing after it would otherwise put the tip at the tool origin.
  check_refused({
      {edit(kSpheres, "tip: [0.0, -120.0, 0.0]", "tip:"), {"bad.yaml:13:", "'tip'", "has no value", "leave the key out"}},
      {edit(kSpheres, "tip: [0.0, -120.0, 0.0]", "tip: ~"), {"'tip'", "has no value"}},
      {edit(kSpheres, "name: sphere_pointer", "name:"), {"bad.yaml:1:", "'name'", "has no value"}},
      {edit(kAruco, "size: 50.0", "size: null"), {"bad.yaml:6:", "'markers.size'", "has no value"}},
      {edit(kAruco, "  size: 50.0", "  T_tool_marker:\n  size: 50.0"), {"'markers.T_tool_marker'", "has no value"}},
  });
}

TEST_CASE("a tool file with NaN or infinite values is refused, naming the key") {
  check_refused({
      {edit(kSpheres, "tip: [0.0, -120.0, 0.0]", "tip: [.nan, -120.0, 0.0]"), {"bad.yaml:13:", "'tip[0]'", "finite", ".nan"}},
      {edit(kSpheres, "tip: [0.0, -120.0, 0.0]", "tip: [0.0, -.inf, 0.0]"), {"'tip[1]'", "finite", "-.inf"}},
      {edit(kSpheres, "tip: [0.0, -120.0, 0.0]", "tip: [0.0, 0.0, .Inf]"), {"'tip[2]'", "finite"}},
      {edit(kSpheres, "[75.0, 0.0, 0.0]", "[.inf, 0.0, 0.0]"), {"bad.yaml:10:", "'markers.points[1][0]'", "finite"}},
      {edit(kSpheres, "radius: 10.0", "radius: .inf"), {"'markers.radius'", "finite"}},
      {edit(kAruco, "size: 50.0", "size: .NaN"), {"'markers.size'", "finite"}},
      {edit(kList, "T_tool_marker: [0, 0, 25, 0, 0, 0, 1]", "T_tool_marker: [0, 0, 25, 0, 0, .nan, 1]"),
       {"'markers[0].T_tool_marker[5]'", "finite"}},
  });
}

TEST_CASE("duplicate or degenerate marker geometry is refused, naming the marker") {
  check_refused({
      // Spheres: too few, non-positive size, two in one place or overlapping, all on a line.
      {edit(kSpheres, "    - [23.0, 104.0, 0.0]\n    - [43.0, 42.0, 17.0]\n", ""), {"'markers.points'", "at least 3"}},
      {edit(kSpheres, "radius: 10.0", "radius: 0"), {"'markers.radius'", "must be > 0, got 0"}},
      {edit(kSpheres, "radius: 10.0", "radius: -10"), {"'markers.radius'", "must be > 0, got -10"}},
      {edit(kSpheres, "[43.0, 42.0, 17.0]", "[75.0, 0.0, 0.0]"), {"bad.yaml:12:", "'markers.points[3]'", "same place as sphere 1"}},
      {edit(kSpheres, "[43.0, 42.0, 17.0]", "[80.0, 5.0, 0.0]"), {"'markers.points[3]'", "overlaps sphere 1"}},
      {edit(edit(kSpheres, "[23.0, 104.0, 0.0]", "[150.0, 0.0, 0.0]"), "[43.0, 42.0, 17.0]", "[225.0, 0.0, 0.0]"),
       {"'markers.points'", "one line"}},
      // ArUco: non-positive size, one marker listed twice (also across the nested dictionaries),
      // two printed over each other.
      {edit(kAruco, "size: 50.0", "size: -50.0"), {"'markers.size'", "must be > 0"}},
      {edit(kList, "id: 4", "id: 3"), {"bad.yaml:6:", "'markers[1].id'", "DICT_6X6_250 id 3 is already markers[0]"}},
      {edit(edit(kList, "id: 4", "id: 3"), "    dictionary: DICT_6X6_250", "    dictionary: DICT_6X6_1000"),
       {"'markers[1].id'", "DICT_6X6_1000 id 3 is already markers[0]", "first markers of the larger"}},
      {edit(kList, "T_tool_marker: [25, 0, 0, 0, 0.7071, 0, 0.7071]", "T_tool_marker: [10, 5, 25, 0, 0, 0, 1]"),
       {"bad.yaml:8:", "'markers[1].T_tool_marker'", "overlaps markers[0]"}},
      // Planar markers have no corner list: their corners follow from size and T_tool_marker.
      {edit(kAruco, "  size: 50.0", "  corners: [[0, 0, 0], [50, 0, 0], [50, 50, 0], [50, 50, 0]]\n  size: 50.0"),
       {"'markers.corners'", "unknown key"}},
  });

  SECTION("markers back to back, or side by side, are a real tool") {
    const otrack::Tool paddle = otrack::parse_tool(R"(name: paddle
markers:
  - {kind: aruco, dictionary: DICT_4X4_50, id: 1, size: 40, T_tool_marker: [0, 0, 1, 0, 0, 0, 1]}
  - {kind: aruco, dictionary: DICT_4X4_50, id: 2, size: 40, T_tool_marker: [0, 0, -1, 1, 0, 0, 0]}
  - {kind: aruco, dictionary: DICT_4X4_50, id: 3, size: 40, T_tool_marker: [40, 0, 1, 0, 0, 0, 1]}
  - {kind: aruco, dictionary: DICT_4X4_100, id: 4, size: 40, T_tool_marker: [80, 0, 1, 0, 0, 0, 1]}
)", "paddle.yaml");
    CHECK(paddle.aruco.size() == 4);
  }
}

TEST_CASE("input yaml-cpp might choke on is a FileError, not a crash") {
  check_refused({
      {"name: x\nmarkers: " + std::string(100000, '['), {"bad.yaml:", "cannot parse YAML"}},
      {"name: x\nmarkers: " + std::string(100000, '{'), {"bad.yaml:", "cannot parse YAML"}},
      {std::string("name: x\0\xff\xfe\nmarkers: 1\n", 22), {"bad.yaml"}},
      {"&a [*a]\n", {"bad.yaml"}},
  });
}

// Edge models (formats.md, "Edge model"): inline, or a mesh file read with assimp.

namespace {

// A 20 mm cube about the tool origin, its faces quads counter-clockwise seen from outside.
const std::string kCubeModel = R"(name: cube
model:
  vertices:
    - [-10, -10, -10]
    - [10, -10, -10]
    - [10, 10, -10]
    - [-10, 10, -10]
    - [-10, -10, 10]
    - [10, -10, 10]
    - [10, 10, 10]
    - [-10, 10, 10]
  faces:
    - [0, 3, 2, 1]
    - [4, 5, 6, 7]
    - [0, 1, 5, 4]
    - [1, 2, 6, 5]
    - [2, 3, 7, 6]
    - [3, 0, 4, 7]
  sharp_angle_deg: 30
tip: [0, 0, 40]
)";

const std::vector<Eigen::Vector3d> kCubeVertices = {{-10, -10, -10}, {10, -10, -10}, {10, 10, -10}, {-10, 10, -10},
                                                    {-10, -10, 10},  {10, -10, 10},  {10, 10, 10},  {-10, 10, 10}};
const std::vector<std::array<int, 4>> kCubeQuads = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                    {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

std::vector<std::array<int, 3>> cube_triangles() {
  std::vector<std::array<int, 3>> t;
  for (const auto& q : kCubeQuads) {
    t.push_back({q[0], q[1], q[2]});
    t.push_back({q[0], q[2], q[3]});
  }
  return t;
}

std::string cube_obj() {
  std::string s = "# a 20 mm cube\n";
  for (const auto& v : kCubeVertices)
    s += "v " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
  for (const auto& t : cube_triangles())
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  return s;
}

// As CAD programs write it: every facet with its own normal and its own three corners.
std::string cube_stl_ascii() {
  std::string s = "solid cube\n";
  for (const auto& t : cube_triangles()) {
    const Eigen::Vector3d& a = kCubeVertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d n =
        (kCubeVertices[static_cast<std::size_t>(t[1])] - a).cross(kCubeVertices[static_cast<std::size_t>(t[2])] - a).normalized();
    s += "  facet normal " + std::to_string(n.x()) + " " + std::to_string(n.y()) + " " + std::to_string(n.z()) +
         "\n    outer loop\n";
    for (int k : t) {
      const Eigen::Vector3d& v = kCubeVertices[static_cast<std::size_t>(k)];
      s += "      vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid cube\n";
}

std::string cube_stl_binary() {
  std::string s(80, ' ');
  const auto put = [&](const void* p, std::size_t n) { s.append(static_cast<const char*>(p), n); };
  const auto count = static_cast<std::uint32_t>(cube_triangles().size());
  put(&count, 4);
  for (const auto& t : cube_triangles()) {
    const Eigen::Vector3d& a = kCubeVertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3f n =
        (kCubeVertices[static_cast<std::size_t>(t[1])] - a).cross(kCubeVertices[static_cast<std::size_t>(t[2])] - a).normalized().cast<float>();
    put(n.data(), 12);
    for (int k : t) {
      const Eigen::Vector3f v = kCubeVertices[static_cast<std::size_t>(k)].cast<float>();
      put(v.data(), 12);
    }
    const std::uint16_t attributes = 0;
    put(&attributes, 2);
  }
  return s;
}

void check_same_model(const otrack::EdgeModel& a, const otrack::EdgeModel& b) {
  CHECK(a.vertices == b.vertices);
  CHECK(a.triangles == b.triangles);
  REQUIRE(a.edges.size() == b.edges.size());
  for (std::size_t i = 0; i < a.edges.size(); ++i) {
    INFO("edge " << i);
    CHECK(a.edges[i].a == b.edges[i].a);
    CHECK(a.edges[i].b == b.edges[i].b);
    CHECK(a.edges[i].face0 == b.edges[i].face0);
    CHECK(a.edges[i].face1 == b.edges[i].face1);
    CHECK(a.edges[i].sharp == b.edges[i].sharp);
  }
  CHECK(a.mesh_path == b.mesh_path);
  CHECK(a.sharp_angle_deg == b.sharp_angle_deg);
}

// A closed cube: 18 edges, each between two triangles; the 12 of the cube sharp (90
// degrees), the 6 diagonals of its square faces flat (0 degrees), and every triangle's
// normal pointing out.
void check_cube(const otrack::EdgeModel& m) {
  CHECK(m.vertices.size() == 8);
  REQUIRE(m.triangles.size() == 12);
  REQUIRE(m.edges.size() == 18);
  int sharp = 0;
  for (const auto& e : m.edges) {
    CHECK(e.face0 >= 0);
    CHECK(e.face1 >= 0);
    const double length = (m.vertices[static_cast<std::size_t>(e.a)] - m.vertices[static_cast<std::size_t>(e.b)]).norm();
    if (e.sharp) {
      ++sharp;
      CHECK(length == Approx(20.0));
    } else {
      CHECK(length == Approx(20.0 * std::sqrt(2.0)));
      CHECK(m.normal(e.face0).dot(m.normal(e.face1)) == Approx(1.0));
    }
  }
  CHECK(sharp == 12);
  for (int f = 0; f < 12; ++f) {
    const auto& t = m.triangles[static_cast<std::size_t>(f)];
    const Eigen::Vector3d centre = (m.vertices[static_cast<std::size_t>(t[0])] + m.vertices[static_cast<std::size_t>(t[1])] +
                                    m.vertices[static_cast<std::size_t>(t[2])]) / 3.0;
    CHECK(m.normal(f).dot(centre) > 0.0);
  }
}

}  // namespace

TEST_CASE("a tool may have an inline edge model instead of markers, and it is written back exactly") {
  const otrack::Tool t = otrack::parse_tool(kCubeModel, "cube.yaml");
  CHECK(t.kind == otrack::MarkerKind::none);
  CHECK(t.spheres.points.empty());
  CHECK(t.aruco.empty());
  CHECK(t.tip == Eigen::Vector3d(0, 0, 40));
  CHECK(t.model.mesh_path.empty());
  CHECK(t.model.sharp_angle_deg == 30.0);
  CHECK(t.model.triangles == cube_triangles());  // the quads fanned from their first vertex
  check_cube(t.model);
  const otrack::Tool back = otrack::parse_tool(otrack::format_tool(t), "back.yaml");
  CHECK(back.kind == otrack::MarkerKind::none);
  CHECK(back.tip == t.tip);
  check_same_model(back.model, t.model);

  SECTION("sharp_angle_deg: 30 by default; above 90 the cube's own edges are smooth too") {
    CHECK(otrack::parse_tool(edit(kCubeModel, "  sharp_angle_deg: 30\n", ""), "cube.yaml").model.sharp_angle_deg == 30.0);
    const otrack::Tool round = otrack::parse_tool(edit(kCubeModel, "sharp_angle_deg: 30", "sharp_angle_deg: 95.5"), "cube.yaml");
    CHECK(round.model.sharp_angle_deg == 95.5);
    CHECK(std::none_of(round.model.edges.begin(), round.model.edges.end(), [](const auto& e) { return e.sharp; }));
    check_same_model(otrack::parse_tool(otrack::format_tool(round), "back.yaml").model, round.model);
  }

  SECTION("with markers as well: both are kept") {
    std::string both = edit(kSpheres, "tip: [0.0, -120.0, 0.0]        # tool tip, tool frame\n", "");
    both += kCubeModel.substr(kCubeModel.find("model:"));
    const otrack::Tool s = otrack::parse_tool(both, "both.yaml");
    CHECK(s.kind == otrack::MarkerKind::spheres);
    CHECK(s.spheres.points.size() == 4);
    check_cube(s.model);
    const otrack::Tool s_back = otrack::parse_tool(otrack::format_tool(s), "back.yaml");
    CHECK(s_back.kind == otrack::MarkerKind::spheres);
    CHECK(s_back.spheres.points == s.spheres.points);
    check_same_model(s_back.model, s.model);
  }

  SECTION("explicit segments are the edges, all sharp; the faces only hide them") {
    const otrack::Tool seg = otrack::parse_tool(edit(kCubeModel, "  sharp_angle_deg: 30\n",
                                                     "  segments: [[0, 1], [1, 2], [6, 7], [2, 6]]\n"),
                                                "cube.yaml");
    REQUIRE(seg.model.edges.size() == 4);
    CHECK(seg.model.triangles == cube_triangles());
    for (const auto& e : seg.model.edges) {
      CHECK(e.sharp);
      CHECK(e.face0 == -1);
      CHECK(e.face1 == -1);
    }
    CHECK(seg.model.edges[2].a == 6);
    CHECK(seg.model.edges[2].b == 7);
    const std::string text = otrack::format_tool(seg);
    CHECK_THAT(text, Contains("segments"));
    check_same_model(otrack::parse_tool(text, "back.yaml").model, seg.model);

    // A wireframe hidden by nothing: segments without faces.
    const otrack::Tool wire = otrack::parse_tool(R"(name: wire
model:
  vertices: [[0, 0, 0], [30, 0, 0], [0, 30, 0], [0, 0, 30]]
  segments: [[0, 1], [0, 2], [0, 3]]
)", "wire.yaml");
    CHECK(wire.kind == otrack::MarkerKind::none);
    CHECK(wire.model.edges.size() == 3);
    CHECK(wire.model.triangles.empty());
    const std::string wire_text = otrack::format_tool(wire);
    CHECK_THAT(wire_text, !Contains("faces"));
    check_same_model(otrack::parse_tool(wire_text, "back.yaml").model, wire.model);
  }

  SECTION("save_tool and load_tool") {
    TempDir tmp;
    const fs::path p = tmp.dir / "cube.yaml";
    otrack::save_tool(p, t);
    check_same_model(otrack::load_tool(p).model, t.model);
  }
}

TEST_CASE("formats.md's inline edge model loads: a closed wedge") {
  // formats.md's example, verbatim.
  const otrack::Tool t = otrack::parse_tool(R"(name: wedge
model:
  vertices:                    # tool frame
    - [0.0, 0.0, 0.0]
    - [40.0, 0.0, 0.0]
    - [40.0, 20.0, 0.0]
    - [0.0, 20.0, 0.0]
    - [0.0, 0.0, 10.0]
    - [0.0, 20.0, 10.0]
  faces:                       # vertex indices from 0, counter-clockwise seen from outside
    - [0, 3, 2, 1]             # convex polygons, fanned from their first vertex
    - [0, 1, 4]
    - [3, 5, 2]
    - [0, 4, 5, 3]
    - [1, 2, 5, 4]
  # segments: [[0, 1], [1, 2]] # optional: the edges to track, instead of the faces' edges
  sharp_angle_deg: 30
tip: [40.0, 10.0, 0.0]
)", "wedge.yaml");
  CHECK(t.kind == otrack::MarkerKind::none);
  CHECK(t.model.triangles.size() == 8);
  REQUIRE(t.model.edges.size() == 12);  // 9 of the wedge, 3 diagonals of its rectangles
  CHECK(std::count_if(t.model.edges.begin(), t.model.edges.end(), [](const auto& e) { return e.sharp; }) == 9);
  CHECK(std::all_of(t.model.edges.begin(), t.model.edges.end(), [](const auto& e) { return e.face1 >= 0; }));  // closed
  const Eigen::Vector3d inside(10, 10, 2);
  for (int f = 0; f < 8; ++f) {
    const auto& tri = t.model.triangles[static_cast<std::size_t>(f)];
    CHECK(t.model.normal(f).dot(t.model.vertices[static_cast<std::size_t>(tri[0])] - inside) > 0.0);  // outward
  }
}

#if defined(OTRACK_HAS_ASSIMP) && OTRACK_HAS_ASSIMP

TEST_CASE("a tool's edge model may be a mesh file (OBJ, STL), found from the tool file's folder") {
  CHECK(otrack::kHasMeshFiles);
  TempDir tmp;
  fs::create_directories(tmp.dir / "meshes");
  tmp.write("meshes/cube.obj", cube_obj());
  tmp.write("meshes/cube.stl", cube_stl_ascii());
  tmp.write("meshes/cube_binary.stl", cube_stl_binary());
  for (const std::string name : {"meshes/cube.obj", "meshes/cube.stl", "meshes/cube_binary.stl"}) {
    INFO(name);
    // The STL files have 36 corners, merged into the cube's 8 by position.
    const fs::path tool_file = tmp.write("grasper.yaml", "name: grasper\nmodel:\n  mesh: " + name + "\ntip: [23.6, 0, 0]\n");
    const otrack::Tool t = otrack::load_tool(tool_file);
    CHECK(t.kind == otrack::MarkerKind::none);
    CHECK(t.tip == Eigen::Vector3d(23.6, 0, 0));
    CHECK(t.model.mesh_path == name);  // as the file gives it
    CHECK(t.model.sharp_angle_deg == 30.0);
    check_cube(t.model);
    // Written back as the mesh's name, and read again from the same folder.
    const std::string text = otrack::format_tool(t);
    CHECK_THAT(text, Contains("mesh: " + name) && !Contains("vertices"));
    const otrack::Tool back = otrack::load_tool(tmp.write("back.yaml", text));
    check_same_model(back.model, t.model);
  }

  SECTION("the sharp angle applies to the mesh; load_mesh_model reads one directly") {
    const otrack::Tool t = otrack::load_tool(
        tmp.write("round.yaml", "name: round\nmodel: {mesh: meshes/cube.stl, sharp_angle_deg: 120}\n"));
    CHECK(t.model.sharp_angle_deg == 120.0);
    CHECK(std::none_of(t.model.edges.begin(), t.model.edges.end(), [](const auto& e) { return e.sharp; }));
    const otrack::EdgeModel direct = otrack::load_mesh_model(tmp.dir / "meshes/cube.obj");
    CHECK(direct.mesh_path.empty());
    check_cube(direct);
    CHECK_THROWS_AS(otrack::load_mesh_model(tmp.dir / "meshes/cube.obj", 180.0), std::invalid_argument);
  }

  SECTION("parse_tool finds a relative mesh from the current folder, an absolute one anywhere") {
    const std::string absolute = "name: a\nmodel:\n  mesh: " + (tmp.dir / "meshes/cube.obj").string() + "\n";
    check_cube(otrack::parse_tool(absolute, "a.yaml").model);
    const fs::path before = fs::current_path();
    fs::current_path(tmp.dir);
    const auto restore = [&] { fs::current_path(before); };
    try {
      check_cube(otrack::parse_tool("name: r\nmodel:\n  mesh: meshes/cube.obj\n", "r.yaml").model);
    } catch (...) {
      restore();
      throw;
    }
    restore();
  }
}

TEST_CASE("a mesh file missing, unreadable or without triangles is refused, naming the tool file and the mesh") {
  TempDir tmp;
  const auto refused = [&](const std::string& mesh, std::vector<std::string> expected) {
    INFO(mesh);
    const fs::path tool_file = tmp.write("grasper.yaml", "name: grasper\nmodel:\n  mesh: " + mesh + "\n");
    const std::string m = file_error([&] { (void)otrack::load_tool(tool_file); }, tool_file);
    CHECK_THAT(m, Contains(tool_file.string() + ":3:") && Contains("'model.mesh'") &&
                      Contains((tmp.dir / mesh).string()));
    for (const std::string& e : expected) CHECK_THAT(m, Contains(e));
  };
  refused("no_such_mesh.obj", {"no such file"});
  std::mt19937 random(7);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(random() & 0xff);
  tmp.write("garbage.stl", garbage);
  refused("garbage.stl", {"cannot read the mesh"});
  tmp.write("garbage.ply", garbage);
  refused("garbage.ply", {"cannot read the mesh"});
  tmp.write("garbage.obj", garbage);  // assimp's OBJ reader takes garbage for an empty scene
  refused("garbage.obj", {"no mesh"});
  tmp.write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  refused("points.obj", {"cannot read the mesh"});
  tmp.write("line.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n");
  refused("line.obj", {"no triangles"});
  tmp.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  refused("flat.obj", {"no triangles", "area"});
  fs::create_directories(tmp.dir / "folder.obj");
  refused("folder.obj", {"is a directory"});
  CHECK_THAT(parse_error("name: x\nmodel: {mesh: /dev/zero}\n", "bad.yaml"),
             Contains("'model.mesh'") && Contains("/dev/zero: cannot open the mesh: not a regular file"));
  // The relative name, as the file gives it, found from the tool file's folder.
  CHECK_THAT(parse_error("name: x\nmodel: {mesh: no_such_mesh.obj}\n", "bad.yaml"),
             Contains("bad.yaml:2:") && Contains("'model.mesh'") && Contains("no_such_mesh.obj: cannot open the mesh"));
}

#else

TEST_CASE("a build without assimp refuses a mesh file, saying so") {
  CHECK_FALSE(otrack::kHasMeshFiles);
  CHECK_THAT(parse_error("name: x\nmodel: {mesh: cube.obj}\n", "bad.yaml"),
             Contains("bad.yaml:2:") && Contains("'model.mesh'") && Contains("no assimp") && Contains("libassimp-dev"));
}

#endif

TEST_CASE("every kind of broken edge model is refused, naming the file, the line and the key") {
  check_refused({
      // Indices.
      {edit(kCubeModel, "[1, 2, 6, 5]", "[1, 2, 12, 5]"), {"bad.yaml:16:", "'model.faces[3]'", "vertex 12 of 8"}},
      {edit(kCubeModel, "[1, 2, 6, 5]", "[1, 2, -1, 5]"), {"bad.yaml:16:", "'model.faces[3]'", "vertex -1 of 8"}},
      {edit(kCubeModel, "[1, 2, 6, 5]", "[1, 2, 6.5, 5]"), {"'model.faces[3][2]'", "integer"}},
      {edit(kCubeModel, "[1, 2, 6, 5]", "[1, 2]"), {"bad.yaml:16:", "'model.faces[3]'", "at least 3", "a list of 2"}},
      {edit(kCubeModel, "[1, 2, 6, 5]", "[1, 2, 1, 5]"), {"'model.faces[3]'", "vertex 1 twice"}},
      {edit(kCubeModel, "[1, 2, 6, 5]", "five"), {"'model.faces[3]'", "at least 3", "'five'"}},
      {edit(kCubeModel, "  sharp_angle_deg: 30\n", "  segments: [[0, 1], [1, 8]]\n"), {"bad.yaml:19:", "'model.segments[1]'", "vertex 8 of 8"}},
      {edit(kCubeModel, "  sharp_angle_deg: 30\n", "  segments: [[0, 1], [1, 1]]\n"), {"'model.segments[1]'", "to itself"}},
      {edit(kCubeModel, "  sharp_angle_deg: 30\n", "  segments: [[0, 1], [1, 0]]\n"), {"'model.segments[1]'", "same segment as model.segments[0]"}},
      {edit(kCubeModel, "  sharp_angle_deg: 30\n", "  segments: [[0, 1, 2]]\n"), {"'model.segments[0]'", "[i, j]"}},
      {edit(kCubeModel, "  sharp_angle_deg: 30\n", "  segments: []\n"), {"'model.segments'", "a list of 0"}},
      // Geometry.
      {edit(kCubeModel, "[10, -10, -10]", "[-10, -10, -10]"), {"bad.yaml:13:", "'model.faces[0]'", "no area"}},
      {"name: flat\nmodel:\n  vertices: [[0, 0, 0], [1, 0, 0], [2, 0, 0]]\n  faces: [[0, 1, 2]]\n",
       {"bad.yaml:4:", "'model.faces[0]'", "no area", "one line"}},
      {"name: few\nmodel:\n  vertices: [[0, 0, 0], [1, 0, 0]]\n  faces: [[0, 1, 0]]\n",
       {"bad.yaml:3:", "'model.vertices'", "at least 3", "a list of 2"}},
      {edit(kCubeModel, "[10, 10, 10]", "[10, .nan, 10]"), {"bad.yaml:10:", "'model.vertices[6][1]'", "finite"}},
      {edit(kCubeModel, "[10, 10, 10]", "[10, 10]"), {"'model.vertices[6]'", "[x, y, z]"}},
      {edit(kCubeModel, "sharp_angle_deg: 30", "sharp_angle_deg: 0"), {"bad.yaml:19:", "'model.sharp_angle_deg'", "(0, 180)"}},
      {edit(kCubeModel, "sharp_angle_deg: 30", "sharp_angle_deg: 180"), {"'model.sharp_angle_deg'", "(0, 180)", "180"}},
      {edit(kCubeModel, "sharp_angle_deg: 30", "sharp_angle_deg: -5"), {"'model.sharp_angle_deg'", "(0, 180)"}},
      {edit(kCubeModel, "sharp_angle_deg: 30", "sharp_angle_deg: .inf"), {"'model.sharp_angle_deg'", "finite"}},
      {edit(kCubeModel, "sharp_angle_deg: 30", "sharp_angle_deg:"), {"'model.sharp_angle_deg'", "has no value"}},
      // Keys.
      {edit(kCubeModel, "  faces:", "  mesh: cube.obj\n  faces:"), {"bad.yaml:3:", "'model.vertices'", "not both"}},
      {"name: x\nmodel:\n  mesh: cube.obj\n  segments: [[0, 1]]\n", {"bad.yaml:4:", "'model.segments'", "not both"}},
      {edit(kCubeModel, "  faces:", "  facets:"), {"bad.yaml:12:", "'model.facets'", "unknown key", "faces"}},
      {edit(kCubeModel, "  vertices:", "  verts:"), {"'model.verts'", "unknown key"}},
      {"name: x\nmodel:\n  sharp_angle_deg: 30\n", {"bad.yaml:3:", "'model.vertices'", "missing", "mesh"}},
      {"name: x\nmodel:\n  vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n", {"'model.faces'", "missing", "segments"}},
      {"name: x\nmodel:\n  vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n  faces: []\n", {"'model.faces'", "a list of 0"}},
      {"name: x\nmodel:\n  mesh: [cube.obj]\n", {"bad.yaml:3:", "'model.mesh'", "expected a name"}},
      {"name: x\nmodel:\n  mesh:\n", {"'model.mesh'", "has no value"}},
      {"name: x\nmodel: cube.obj\n", {"bad.yaml:2:", "'model'", "expected a map", "'cube.obj'"}},
      {"name: x\nmodel:\n", {"'model'", "has no value"}},
      {"name: x\nmarkers:\n" + kCubeModel.substr(kCubeModel.find("model:")), {"'markers'", "has no value", "model alone"}},
      // Neither markers nor a model.
      {"name: x\ntip: [0, 0, 0]\n", {"bad.yaml:1:", "'markers'", "missing", "edge model", "model:"}},
  });
}
