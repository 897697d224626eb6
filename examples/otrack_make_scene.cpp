// otrack-make-scene: writes one of otrack's synthetic scenes to disk (formats.md), with
// its ground truth, so that otrack-track, otrack-evaluate or any other tool can use it.
//
//   otrack-make-scene --preset spheres --out scene/
//   otrack-track --camera scene/camera.yaml --tool scene/tool.yaml
//                --input scene/frames/frame_%05d.png --tum scene/estimate.tum
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include <otrack/synth.hpp>
#include <otrack/synth/scene_files.hpp>

int main(int argc, char** argv) {
  CLI::App app{"otrack-make-scene: a synthetic scene with exact ground truth, written to disk"};
  std::string preset = "spheres", out;
  otrack::SceneFileOptions options;
  std::string names;
  for (auto n : otrack::scene_preset_names()) names += (names.empty() ? "" : ", ") + std::string(n);
  app.add_option("--preset", preset, "scene: " + names)->capture_default_str();
  app.add_option("--out", out, "folder to write (created)")->required();
  app.add_option("--frames", options.max_frames, "write only the first N frames (0: all)");
  app.add_flag("--video", options.video, "write frames.avi (MJPG, lossy) instead of PNG frames");
  CLI11_PARSE(app, argc, argv);
  try {
    const auto scene = otrack::scene_preset(preset);
    otrack::write_scene(scene, out, options);
    std::printf("otrack-make-scene: '%s' written to %s (%zu camera(s), %zu tool(s), %llu frames at %.0f fps)\n",
                preset.c_str(), out.c_str(), scene.rig.size(), scene.tools.size(),
                static_cast<unsigned long long>(options.max_frames ? std::min(options.max_frames, scene.frame_count) : scene.frame_count),
                scene.fps);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-make-scene: %s\n", e.what());
    return 2;
  }
  return 0;
}
