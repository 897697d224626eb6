// Parameters by name (core/parameters.hpp, io/parameter_yaml.hpp): a pipeline lists its
// stages' parameters as stage.param, sets them from text with errors that name the
// parameter and its range, takes changes from other threads at the next frame, and reads
// them from a YAML file.
#include <catch2/catch.hpp>

#include <algorithm>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <variant>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/core/branches.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/pipeline_menu.hpp>
#include <otrack/io/parameter_yaml.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/viz/tuning_window.hpp>

#include "test_support.hpp"

namespace {

// n blank frames, numbered.
struct Frames {
  int n = 10;
  int produced = 0;
  cv::Mat image = cv::Mat(4, 4, CV_8UC1, cv::Scalar(0));
  std::optional<otrack::GrayFrame> next() {
    if (produced == n) return std::nullopt;
    otrack::GrayFrame f{otrack::ImageView<otrack::Gray8>::from(image), {}};
    f.stamp.sequence = static_cast<std::uint64_t>(produced++);
    return f;
  }
};

// A stage with one parameter of each type; it refuses a factor of 13.
class Scale {
 public:
  double process(const otrack::GrayFrame& f) const {
    return enabled_ ? static_cast<double>(f.stamp.sequence) * factor_ + offset_ : 0.0;
  }
  static constexpr std::string_view stage_name = "scale";
  static constexpr auto parameters() {
    return std::tuple{
        otrack::param<Scale>("factor", [](Scale& s) -> int& { return s.factor_; }, {1, 100}, "multiplies the frame number"),
        otrack::param<Scale>("offset", [](Scale& s) -> double& { return s.offset_; }, {-1.0, 1.0}, "added"),
        otrack::param<Scale>("enabled", [](Scale& s) -> bool& { return s.enabled_; }, {0, 1}, "false: zero")};
  }
  void parameters_changed() {
    ++changes;
    if (factor_ == 13) throw std::invalid_argument("13 is unlucky");
  }
  int changes = 0;

 private:
  int factor_ = 2;
  double offset_ = 0.0;
  bool enabled_ = true;
};

struct Negate {
  double process(double v) const { return -v; }
};

std::vector<std::string> names(const std::vector<otrack::ParameterRef>& table) {
  std::vector<std::string> out;
  for (const auto& p : table) out.push_back(p.name);
  return out;
}

std::string refusal(auto&& f) {
  try {
    f();
  } catch (const otrack::ParameterError& e) {
    return e.what();
  }
  return "not refused";
}

bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

}  // namespace

TEST_CASE("a pipeline lists its stages' parameters as stage.param, with type, value and range") {
  auto p = otrack::make_pipeline(Frames{}, Scale{});
  const auto table = p.parameters();
  REQUIRE(names(table) == std::vector<std::string>{"scale.factor", "scale.offset", "scale.enabled"});
  CHECK(table[0].type == "int");
  CHECK(otrack::current_value(table[0]) == "2");
  CHECK(otrack::describe_range(table[0]) == "[1, 100]");
  CHECK(table[1].type == "double");
  CHECK(otrack::describe_range(table[1]) == "[-1, 1]");
  CHECK(table[2].type == "bool");
  CHECK(otrack::current_value(table[2]) == "true");
  CHECK(table[0].description == "multiplies the frame number");
}

TEST_CASE("set_parameter takes text of the parameter's type within its range, and refuses the rest by name") {
  auto p = otrack::make_pipeline(Frames{}, Scale{});
  p.set_parameter("scale.factor", "7");
  p.set_parameter("scale.offset", "-0.5");
  p.set_parameter("scale.enabled", "false");
  auto table = p.parameters();
  CHECK(otrack::current_value(table[0]) == "7");
  CHECK(otrack::current_value(table[1]) == "-0.5");
  CHECK(otrack::current_value(table[2]) == "false");
  CHECK(p.stage<Scale>().changes == 3);

  CHECK(refusal([&] { p.set_parameter("scale.factor", "101"); }) ==
        "scale.factor = '101': out of range (int in [1, 100])");
  CHECK(refusal([&] { p.set_parameter("scale.factor", "2.5"); }) ==
        "scale.factor = '2.5': not a whole number (int in [1, 100])");
  CHECK(refusal([&] { p.set_parameter("scale.offset", "abc"); }) ==
        "scale.offset = 'abc': not a number (double in [-1, 1])");
  CHECK(refusal([&] { p.set_parameter("scale.offset", "nan"); }) ==
        "scale.offset = 'nan': not a number (double in [-1, 1])");
  CHECK(refusal([&] { p.set_parameter("scale.offset", "0.1x"); }).find("not a number") != std::string::npos);
  CHECK(refusal([&] { p.set_parameter("scale.enabled", "maybe"); }) ==
        "scale.enabled = 'maybe': not a bool (bool in true or false)");
  CHECK(refusal([&] { p.set_parameter("scale.gain", "1"); }) ==
        "unknown parameter 'scale.gain' (this stage has scale.factor, scale.offset, scale.enabled)");
  CHECK(refusal([&] { p.set_parameter("pose.gain", "1"); }) == "unknown parameter 'pose.gain' (stages with parameters: scale)");
  // What its stage refuses: the old value stays.
  CHECK(refusal([&] { p.set_parameter("scale.factor", "13"); }) == "scale.factor = 13: refused by its stage: 13 is unlucky");
  table = p.parameters();
  CHECK(otrack::current_value(table[0]) == "7");
}

TEST_CASE("a change posted from another thread while the pipeline runs applies from the next frame") {
  auto p = otrack::make_pipeline(Frames{.n = 10}, Scale{});
  std::vector<double> out;
  std::string refused_now;
  p.run([&](double v) {
    out.push_back(v);
    if (out.size() == 4) {  // after frame 3: another thread posts, and a wrong value is refused at once
      std::thread([&] {
        p.post_parameter("scale.factor", "10");
        refused_now = refusal([&] { p.post_parameter("scale.factor", "1000"); });
      }).join();
    }
    if (out.size() == 7) std::thread([&] { p.post_parameter("scale.factor", "13"); }).join();
  });
  REQUIRE(out.size() == 10);
  CHECK(out[3] == 6.0);   // 3 * 2
  CHECK(out[4] == 40.0);  // 4 * 10: the next frame
  CHECK(out[9] == 90.0);  // 13 was refused by the stage when applied: 10 stays
  CHECK(refused_now == "scale.factor = '1000': out of range (int in [1, 100])");
  const auto refused = p.refused_parameters();
  REQUIRE(refused.size() == 1);
  CHECK(refused[0] == "scale.factor = 13: refused by its stage: 13 is unlucky");
  CHECK(p.refused_parameters().empty());
}

TEST_CASE("the sphere method's parameters: each stage's, set on the stage the name gives") {
  const otrack::Tool tool = otrack::load_tool(OTRACK_TEST_DATA_DIR "/sphere_pointer.yaml");
  const otrack::CameraModel camera(1280, 720, 900, 900, 640, 360);
  auto tracker = otrack::sphere_tracker(otrack::MemorySource<otrack::Bgr8>({}), camera, tool, {.range = {200, 600}});
  const auto list = names(tracker.parameters());
  for (const char* name : {"threshold.h_min", "threshold.v_max", "blobs.min_area", "blobs.decimation",
                           "windows.enabled", "windows.sigmas", "pose.max_rms_px", "pose.min_depth_mm",
                           "filter.max_gap_s"})
    CHECK(has(list, name));
  // Values are the stages' own: the working range reached the pose stage.
  auto table = tracker.parameters();
  CHECK(otrack::current_value(otrack::find_parameter(table, "pose.min_depth_mm")) == "200");
  CHECK(otrack::current_value(otrack::find_parameter(table, "threshold.h_min")) == "20");

  tracker.set_parameter("pose.max_rms_px", "1.5");
  tracker.set_parameter("windows.enabled", "false");
  tracker.set_parameter("threshold.v_min", "90");
  tracker.set_parameter("filter.max_gap_s", "0.5");
  CHECK(tracker.stage<otrack::SpherePose>().options().max_rms_px == 1.5);
  CHECK_FALSE(tracker.stage<otrack::WindowedBlobs>().windows().options().enabled);
  CHECK(tracker.stage<otrack::HsvThreshold>().range().low[2] == 90);
  CHECK(tracker.stage<otrack::Kalman>().options().max_gap_s == 0.5);
  // Cross-checks of a stage: the range stays consistent.
  CHECK(refusal([&] { tracker.set_parameter("threshold.s_max", "50"); }) ==
        "threshold.s_max = 50: refused by its stage: otrack::HsvThreshold: S or V low above high");
  CHECK(refusal([&] { tracker.set_parameter("pose.min_depth_mm", "900"); }).find("refused by its stage") !=
        std::string::npos);
  CHECK(tracker.stage<otrack::SpherePose>().options().min_depth_mm == 200.0);
}

TEST_CASE("branches and repeated stages get names of their own") {
  const otrack::Tool tool = otrack::load_tool(OTRACK_TEST_DATA_DIR "/sphere_pointer.yaml");
  auto branch = otrack::chain(otrack::HsvThreshold{tool.spheres.color}, otrack::Blobs{});
  auto twice = otrack::chain(Scale{}, Scale{});
  CHECK(names(otrack::parameters_of(twice)) == std::vector<std::string>{"scale.factor", "scale.offset", "scale.enabled",
                                                                         "scale2.factor", "scale2.offset", "scale2.enabled"});
  otrack::BranchArray<decltype(branch), 2> rig{branch};
  auto table = otrack::parameters_of(rig);
  const auto list = names(table);
  CHECK(has(list, "branch0.threshold.v_min"));
  CHECK(has(list, "branch1.blobs.min_area"));
  otrack::set_parameter(table, "branch1.threshold.v_min", "120");
  CHECK(rig.branch(0).stage<0>().range().low[2] == 100);
  CHECK(rig.branch(1).stage<0>().range().low[2] == 120);
}

TEST_CASE("a parameter file sets nested and dotted names, and says where a value is wrong") {
  const otrack_test::TempDir tmp;
  auto p = otrack::make_pipeline(Frames{}, Scale{});
  otrack::apply_parameter_file(p, tmp.write("good.yaml", "scale:\n  factor: 5\n  enabled: false\nscale.offset: 0.25\n"));
  auto table = p.parameters();
  CHECK(otrack::current_value(table[0]) == "5");
  CHECK(otrack::current_value(table[1]) == "0.25");
  CHECK(otrack::current_value(table[2]) == "false");

  const auto file_error = [&](const std::string& text) -> std::string {
    try {
      otrack::apply_parameter_file(p, tmp.write("bad.yaml", text));
    } catch (const otrack::FileError& e) {
      return e.what();
    }
    return "no error";
  };
  const std::string bad = (tmp.dir / "bad.yaml").string();
  CHECK(file_error("scale:\n  factor: 500\n") ==
        bad + ":2: key 'scale.factor': scale.factor = '500': out of range (int in [1, 100])");
  CHECK(file_error("scale:\n  factor: [1, 2]\n").find("got a list") != std::string::npos);
  CHECK(file_error("factor: 3\n").find("expected stage.param") != std::string::npos);
  CHECK(file_error("scale:\n  colour: 3\n").find("unknown parameter 'scale.colour'") != std::string::npos);
  CHECK(file_error("- 1\n- 2\n").find("expected a map") != std::string::npos);
  CHECK(file_error("scale: {factor: 3\n").find("cannot parse YAML") != std::string::npos);
  CHECK(otrack::read_parameter_file(tmp.write("empty.yaml", "")).empty());
  // A file may name the pipeline to run; it is not a parameter.
  const auto with_pipeline = tmp.write("named.yaml", "pipeline: spheres-whole-frame\nscale.factor: 4\n");
  CHECK(otrack::pipeline_named_in(with_pipeline) == "spheres-whole-frame");
  otrack::apply_parameter_file(p, with_pipeline);
  CHECK(otrack::current_value(p.parameters()[0]) == "4");
  CHECK(otrack::pipeline_named_in(tmp.write("unnamed.yaml", "scale.factor: 4\n")).empty());
}

// ---- pipelines chosen by name (core/pipeline_menu.hpp) ------------------------------------

TEST_CASE("a pipeline menu makes the pipeline a name picks, as that type, and names the choices otherwise") {
  struct Setup {
    int frames = 5;
  };
  const auto menu = otrack::pipeline_menu(
      otrack::named("scaled", [](const Setup& s) { return otrack::make_pipeline(Frames{.n = s.frames}, Scale{}); }),
      otrack::named("negated", [](const Setup& s) { return otrack::make_pipeline(Frames{.n = s.frames}, Scale{}, Negate{}); }),
      otrack::named("plain", [](const Setup& s) { return otrack::make_pipeline(Frames{.n = s.frames}); }));
  CHECK(menu.list() == "scaled, negated, plain");
  CHECK(menu.contains("negated"));
  CHECK_FALSE(menu.contains("Scaled"));

  auto tracker = menu.make("scaled", Setup{.frames = 4});
  REQUIRE(tracker.index() == 0);
  std::vector<double> out;
  // The one dispatch: around the run, not in it.
  const auto report = std::visit(
      [&](auto& p) {
        if constexpr (requires { p.set_parameter("scale.factor", "3"); }) p.set_parameter("scale.factor", "3");
        return p.run([&](const auto& v) {
          if constexpr (std::is_same_v<std::remove_cvref_t<decltype(v)>, double>) out.push_back(v);
        });
      },
      tracker);
  CHECK(report.frames == 4);
  CHECK(out == std::vector<double>{0.0, 3.0, 6.0, 9.0});
  CHECK(menu.make("plain", Setup{}).index() == 2);

  CHECK(refusal([&] {
          try {
            (void)menu.make("scaled-twice", Setup{});
          } catch (const std::invalid_argument& e) {
            throw otrack::ParameterError(e.what());
          }
        }) == "no pipeline named 'scaled-twice' (there are: scaled, negated, plain)");
  CHECK_THROWS_WITH(otrack::pipeline_menu(otrack::named("a", [](const Setup&) { return otrack::make_pipeline(Frames{}); }),
                                          otrack::named("a", [](const Setup&) { return otrack::make_pipeline(Frames{}); })),
                    "otrack::PipelineMenu: two pipelines named 'a'");
}

// ---- the tuning window (viz/tuning_window.hpp), headless ------------------------------------

TEST_CASE("the tuning window has a trackbar per parameter, and a moved one applies from the next frame") {
  auto p = otrack::make_pipeline(Frames{.n = 6}, Scale{}) | otrack::TuningWindow{otrack::CameraModel(4, 4, 4, 4, 2, 2)};
  auto& window = p.stage<otrack::TuningWindow>();
  window.attach(p, [] () -> const cv::Mat& { static const cv::Mat none; return none; });
  REQUIRE(window.trackbars() == std::vector<std::string>{"scale.factor", "scale.offset", "scale.enabled"});
  // An int of a narrow range: one position per value; a double: steps over its range; a bool: 0 or 1.
  CHECK(window.value_at(0, 0) == "1");
  CHECK(window.value_at(0, 99) == "100");
  CHECK(window.value_at(1, 0) == "-1");
  CHECK(window.value_at(1, 500) == "0");
  CHECK(window.value_at(2, 1) == "true");
  std::vector<double> out;
  p.run([&](double v) {
    out.push_back(v);
    if (out.size() == 2) window.move_trackbar(0, 9);  // factor 10, as a user drags it
  });
  REQUIRE(out.size() == 6);
  CHECK(out[1] == 2.0);
  CHECK(out[2] == 20.0);
  CHECK(window.message() == "scale.factor = 10");
  window.move_trackbar(0, 12);  // 13: the stage refuses it when applied
  p.run([](double) {});
  CHECK(p.stage<Scale>().changes >= 2);
  const auto refused = p.refused_parameters();
  REQUIRE(refused.size() == 1);
  CHECK(refused[0] == "scale.factor = 13: refused by its stage: 13 is unlucky");
  // The refused value's trackbar goes back to the value the stage kept (the window does this
  // when it sees the refusal; headless here, by hand).
  CHECK(window.position(0) == 12);
  window.resync();
  CHECK(window.position(0) == 9);
  CHECK(window.position(1) == 500);
}
