// load_tool on any bytes: a tool, or otrack::FileError naming what is wrong.
#include <otrack/io/errors.hpp>
#include <otrack/io/tool_yaml.hpp>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = otrack_fuzz::input_file(data, size, ".yaml");
  try {
    (void)otrack::load_tool(path);
  } catch (const otrack::FileError&) {
  }
  return 0;
}
