#pragma once
// The whole of a text file, for the loaders that check it before a parser sees it. Throws
// FileError saying why it cannot be read.
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include <otrack/io/errors.hpp>

namespace otrack::detail {

inline std::string read_file_text(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "cannot open: no such file");
  if (std::filesystem::is_directory(path, ec)) throw FileError(path, "cannot open: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open for reading");
  std::string text;
  char buffer[4096];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) text.append(buffer, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw FileError(path, "cannot read: read error");
  return text;
}

}  // namespace otrack::detail
