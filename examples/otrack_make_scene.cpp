// otrack-make-scene: writes one of otrack's synthetic scenes to disk (formats.md), with
// its ground truth, so that otrack-track, otrack-evaluate or any other tool can use it.
//
//   otrack-make-scene --preset spheres --out scene/
//   otrack-track --camera scene/camera.yaml --tool scene/tool.yaml
//                --input scene/frames/frame_%05d.png --tum scene/estimate.tum
//   otrack-make-scene --preset aruco --dictionary DICT_APRILTAG_36h11 --marker-id 3 --out tag/
//   otrack-make-scene --preset imu --out imu/     (also imu.csv: a 200 Hz IMU on the tool)
//   otrack-make-scene --preset imu --size 640x360 --out small/   (a smaller camera, e.g. for 200 Hz)
//   otrack-make-scene --preset jhu_rig --calibration-views 24 --out rig/
//   otrack-make-scene --preset instrument_occluded --out grasper/   (a tool without markers)
//     (also writes rig/calibration/camera_<c>/board_<NNN>.png: ChArUco views for otrack-calibrate)
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/synth.hpp>
#include <otrack/synth/instrument_source.hpp>
#include <otrack/synth/board_views.hpp>
#include <otrack/synth/scene_files.hpp>

int main(int argc, char** argv) {
  CLI::App app{"otrack-make-scene: a synthetic scene with exact ground truth, written to disk"};
  std::string preset = "spheres", out;
  otrack::SceneFileOptions options;
  std::string names;
  for (auto n : otrack::scene_preset_names()) names += (names.empty() ? "" : ", ") + std::string(n);
  for (auto n : otrack::instrument_preset_names()) names += ", " + std::string(n);
  app.add_option("--preset", preset, "scene: " + names)->capture_default_str();
  app.add_option("--out", out, "folder to write (created)")->required();
  app.add_option("--frames", options.max_frames, "write only the first N frames (0: all)");
  app.add_flag("--video", options.video, "write frames.avi (MJPG, lossy) instead of PNG frames");
  std::string dictionary;
  int marker_id = -1;
  app.add_option("--dictionary", dictionary, "planar scenes: the marker's dictionary (e.g. DICT_APRILTAG_36h11)");
  app.add_option("--marker-id", marker_id, "planar scenes: the marker's id");
  std::string background;
  app.add_option("--background", background, "a photograph behind the scene (resized to the frame), e.g. to train a detector over")
      ->check(CLI::ExistingFile);
  std::optional<double> imu_rate;
  app.add_option("--imu-rate", imu_rate, "a simulated IMU on the tool at this rate, Hz (0: none; default: the preset's, "
                                          "200 for 'imu'): writes imu.csv and groundtruth_imu.tum");
  std::string size;
  app.add_option("--size", size,
                 "render at WxH instead of the preset's size (each camera's focal lengths and principal point scale "
                 "with it), e.g. 640x360 for a small, fast camera");
  std::optional<std::uint64_t> seed;
  app.add_option("--seed", seed, "the scene's seed (its motion and noise; default: the preset's)");
  otrack::BoardViewsOptions board_views;
  board_views.shots = 0;
  app.add_option("--calibration-views", board_views.shots,
                 "also write this many ChArUco board views per camera under calibration/ (for otrack-calibrate)");
  app.add_option("--calibration-seed", board_views.seed, "where the board is held for those views")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const auto parse_size = [](const std::string& text, int& w, int& h) {
    int used = 0;
    if (std::sscanf(text.c_str(), "%dx%d%n", &w, &h, &used) != 2 || used != static_cast<int>(text.size()) || w < 16 || h < 16)
      throw std::invalid_argument("--size " + text + ": expected WxH, like 640x360");
  };
  const auto scale_camera = [](otrack::CameraModel& camera, int w, int h) {
    const double sx = static_cast<double>(w) / camera.width(), sy = static_cast<double>(h) / camera.height();
    Eigen::Matrix3d K = camera.K();
    K.row(0) *= sx;
    K.row(1) *= sy;
    camera.set_camera_matrix(K);
    camera.set_image_size(w, h);
  };
  try {
    if (preset.starts_with("instrument")) {  // an edge model (synth/instrument_source.hpp), a marker or none
      auto scene = otrack::instrument_preset(preset);
      if (!dictionary.empty() || marker_id >= 0 || imu_rate || board_views.shots > 0 || options.video)
        throw std::invalid_argument("--dictionary, --marker-id, --imu-rate, --calibration-views and --video do not apply to '" +
                                    preset + "'");
      if (!background.empty()) scene.background.image_path = background;
      if (seed) scene.seed = *seed;
      if (!size.empty()) {
        int w = 0, h = 0;
        parse_size(size, w, h);
        scale_camera(scene.camera, w, h);
      }
      otrack::write_instrument_scene(scene, out, options.max_frames);
      std::printf("otrack-make-scene: '%s' written to %s (%s: tool.yaml, instrument.obj, model.cao; "
                  "%llu frames at %.0f fps)\n",
                  preset.c_str(), out.c_str(),
                  scene.marker ? "an instrument with its edge model and an ArUco marker" : "a tool without markers",
                  static_cast<unsigned long long>(options.max_frames ? std::min(options.max_frames, scene.frame_count) : scene.frame_count),
                  scene.fps);
      return 0;
    }
    auto scene = otrack::scene_preset(preset);
    if (!dictionary.empty() || marker_id >= 0) {
      if (scene.tools.empty() || scene.tools[0].aruco.empty())
        throw std::invalid_argument("--dictionary and --marker-id apply to planar-marker scenes (--preset aruco), not '" + preset + "'");
      otrack::ArucoMarker& m = scene.tools[0].aruco[0];
      if (!dictionary.empty()) m.dictionary = dictionary;
      if (marker_id >= 0) m.id = marker_id;
      const otrack::ArucoDictionaryInfo* info = otrack::find_aruco_dictionary(m.dictionary);
      if (info == nullptr)
        throw std::invalid_argument("--dictionary: unknown dictionary '" + m.dictionary + "'; expected one of " +
                                    otrack::aruco_dictionary_names());
      if (m.id >= info->size)
        throw std::invalid_argument("--marker-id: " + m.dictionary + " has ids 0.." + std::to_string(info->size - 1));
    }
    if (!background.empty()) scene.background.image_path = background;
    if (seed) scene.seed = *seed;
    if (!size.empty()) {
      int w = 0, h = 0;
      parse_size(size, w, h);
      for (otrack::CameraModel& camera : scene.rig) scale_camera(camera, w, h);
    }
    if (imu_rate) scene.imu.rate_hz = *imu_rate;
    scene.validate();
    otrack::write_scene(scene, out, options);
    std::printf("otrack-make-scene: '%s' written to %s (%zu camera(s), %zu tool(s), %llu frames at %.0f fps)\n",
                preset.c_str(), out.c_str(), scene.rig.size(), scene.tools.size(),
                static_cast<unsigned long long>(options.max_frames ? std::min(options.max_frames, scene.frame_count) : scene.frame_count),
                scene.fps);
    if (board_views.shots > 0) {
      const std::filesystem::path dir = std::filesystem::path(out) / "calibration";
      otrack::write_board_views(scene, dir, board_views);
      const otrack::CharucoBoard& b = board_views.board;
      std::printf("calibration views: %zu per camera under %s; calibrate with\n  otrack-calibrate%s --charuco %d %d %g %g %s",
                  board_views.shots, dir.c_str(), scene.rig.size() > 1 ? " --rig --refine-intrinsics" : "", b.squares_x, b.squares_y,
                  b.square_mm, b.marker_mm, b.dictionary.c_str());
      for (std::size_t c = 0; c < scene.rig.size(); ++c)
        std::printf(" --images %s -o camera_%zu.yaml", (dir / ("camera_" + std::to_string(c))).c_str(), c);
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-make-scene: %s\n", e.what());
    return 2;
  }
  return 0;
}
