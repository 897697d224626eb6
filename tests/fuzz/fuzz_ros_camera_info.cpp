// read_ros_camera_info on any bytes: a camera, or otrack::FileError naming what is wrong.
#include <otrack/io/errors.hpp>
#include <otrack/io/ros_camera_info.hpp>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = otrack_fuzz::input_file(data, size, ".yaml");
  try {
    (void)otrack::read_ros_camera_info(path);
  } catch (const otrack::FileError&) {
  }
  return 0;
}
