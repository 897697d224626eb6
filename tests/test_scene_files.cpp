// A scene written to disk and read back gives the same frames and the same ground truth.
#include <catch2/catch.hpp>

#include <filesystem>

#include <otrack/io/tum_writer.hpp>
#include <otrack/sources/video_source.hpp>
#include <otrack/synth.hpp>
#include <otrack/synth/instrument_source.hpp>
#include <otrack/synth/scene_files.hpp>

TEST_CASE("write_scene round-trips frames, cameras, tools and ground truth") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "otrack_test_scene_files";
  fs::remove_all(dir);
  otrack::SceneConfig scene = otrack::scene_preset("occluded");
  scene.frame_count = 45;  // reaches into the first occlusion (frames 20..40)
  otrack::write_scene(scene, dir);

  const auto camera = otrack::load_camera(dir / "camera.yaml");
  REQUIRE(camera.K() == scene.rig[0].K());
  REQUIRE(camera.distortion() == scene.rig[0].distortion());
  const auto tool = otrack::load_tool(dir / "tool.yaml");
  REQUIRE(tool.spheres.points == scene.tools[0].spheres.points);
  REQUIRE(tool.tip == scene.tools[0].tip);

  otrack::VideoSource from_disk(dir / "frames" / "frame_%05d.png", scene.fps);
  otrack::SyntheticSource rendered(scene);
  const auto truth = otrack::read_tum(dir / "groundtruth.tum");
  const auto visibility = otrack::read_visibility(dir / "visibility.csv");
  REQUIRE(truth.size() == 45);
  REQUIRE(visibility.size() == 45);
  std::size_t frames = 0, hidden = 0;
  while (auto a = from_disk.next()) {
    auto b = rendered.next();
    REQUIRE(b);
    REQUIRE(a->stamp.sequence == b->stamp.sequence);
    REQUIRE(a->stamp.timestamp == Approx(b->stamp.timestamp));
    REQUIRE(cv::norm(a->image.mat(), b->image.mat(), cv::NORM_INF) == 0.0);  // PNG is lossless
    const auto& t = rendered.truth().tools[0];
    const auto& disk = truth[frames];
    REQUIRE(disk.timestamp == Approx(b->stamp.timestamp).margin(1e-6));
    REQUIRE((disk.T.translation() - t.T_camera_tool.translation()).norm() < 1e-5);
    REQUIRE(Eigen::AngleAxisd(disk.T.linear().transpose() * t.T_camera_tool.linear()).angle() < 1e-8);
    REQUIRE(visibility[frames].fully_visible == t.fully_visible);
    REQUIRE(visibility[frames].visible_mask == t.visible_mask);
    hidden += t.fully_visible ? 0 : 1;
    ++frames;
  }
  REQUIRE(frames == 45);
  REQUIRE(hidden > 0);  // the occlusion made it to disk
  fs::remove_all(dir);
}

// The instrument's frames are rendered on several threads (synth/render_frames.hpp): on
// disk they are the frames one source renders in order, and the truth files follow them.
TEST_CASE("write_instrument_scene writes the frames one source renders, and their truth") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "otrack_test_instrument_files";
  fs::remove_all(dir);
  otrack::InstrumentScene scene = otrack::instrument_preset("instrument_occluded");
  otrack::write_instrument_scene(scene, dir, 8);
  otrack::VideoSource from_disk(dir / "frames" / "frame_%05d.png", scene.fps);
  otrack::InstrumentSource rendered(scene);
  const auto truth = otrack::read_tum(dir / "groundtruth.tum");
  REQUIRE(truth.size() == 8);
  std::size_t frames = 0;
  while (auto a = from_disk.next()) {
    auto b = rendered.next();
    REQUIRE(b);
    REQUIRE(cv::norm(a->image.mat(), b->image.mat(), cv::NORM_INF) == 0.0);
    REQUIRE(truth[frames].timestamp == Approx(b->stamp.timestamp).margin(1e-6));
    REQUIRE((truth[frames].T.translation() - rendered.truth().tools[0].T_camera_tool.translation()).norm() < 1e-5);
    ++frames;
  }
  REQUIRE(frames == 8);
  fs::remove_all(dir);
}

TEST_CASE("a missing recording is an error naming it") {
  REQUIRE_THROWS_WITH(otrack::VideoSource("/nonexistent/otrack/clip.mp4"), Catch::Contains("/nonexistent/otrack/clip.mp4"));
  REQUIRE_THROWS_WITH(otrack::VideoSource(std::filesystem::temp_directory_path() / "otrack_no_such_dir" / "f_%05d.png"),
                      Catch::Contains("f_%05d.png"));
}
