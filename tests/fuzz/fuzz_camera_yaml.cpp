// load_camera on any bytes: a camera, or otrack::FileError naming what is wrong. Any other
// exception escapes and libFuzzer reports it; so do crashes and sanitizer findings.
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/errors.hpp>

#include <string>
#include <vector>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = otrack_fuzz::input_file(data, size, ".yaml");
  try {
    std::vector<std::string> warnings;  // (not printed: the fuzzer would spend its time writing them)
    const otrack::CameraModel camera = otrack::load_camera(path, &warnings);
    if (!(camera.fx() > 0.0 && camera.fy() > 0.0 && camera.width() > 0 && camera.height() > 0)) __builtin_trap();
  } catch (const otrack::FileError&) {
  }
  return 0;
}
