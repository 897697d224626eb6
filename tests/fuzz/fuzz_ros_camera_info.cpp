// read_ros_camera_info on any bytes: a camera, or otrack::FileError naming what is wrong.
#include <otrack/io/errors.hpp>
#include <otrack/io/ros_camera_info.hpp>

#include <string>
#include <vector>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = otrack_fuzz::input_file(data, size, ".yaml");
  try {
    std::vector<std::string> warnings;  // (not printed: the fuzzer would spend its time writing them)
    (void)otrack::read_ros_camera_info(path, &warnings);
  } catch (const otrack::FileError&) {
  }
  return 0;
}
