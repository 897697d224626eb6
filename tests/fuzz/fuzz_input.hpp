#pragma once
// The fuzz targets' shared part: the bytes libFuzzer hands over, as a file the loaders read
// (they take paths, as users call them). One file per process, in memory where possible.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace otrack_fuzz {

inline std::filesystem::path input_file(const std::uint8_t* data, std::size_t size, const char* extension) {
  static const std::filesystem::path dir =
      std::filesystem::exists("/dev/shm") ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path();
  const std::filesystem::path path = dir / ("otrack_fuzz_" + std::to_string(getpid()) + extension);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) __builtin_trap();  // the fuzzer cannot run without its input file
  if (size != 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

}  // namespace otrack_fuzz
