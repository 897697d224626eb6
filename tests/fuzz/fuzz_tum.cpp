// read_tum on any bytes: poses with unit quaternions, or otrack::FileError naming the line.
#include <cmath>

#include <otrack/io/errors.hpp>
#include <otrack/io/tum_writer.hpp>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = otrack_fuzz::input_file(data, size, ".tum");
  try {
    for (const otrack::TumPose& p : otrack::read_tum(path)) {
      if (!std::isfinite(p.timestamp) || !p.T.matrix().allFinite()) __builtin_trap();
      if (std::abs(p.T.linear().determinant() - 1.0) > 1e-6) __builtin_trap();
    }
  } catch (const otrack::FileError&) {
  }
  return 0;
}
