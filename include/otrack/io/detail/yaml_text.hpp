#pragma once
// YAML text parsed by yaml-cpp, its errors as FileErrors that say more than yaml-cpp does:
// the key at the line where it stopped, and whether that is the end of the text (a file
// cut short). For the tool and ROS camera_info readers.
#include <algorithm>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>

#include <yaml-cpp/yaml.h>

#include <otrack/io/errors.hpp>

namespace otrack::detail {

inline YAML::Node load_yaml(std::string_view text, const std::filesystem::path& file) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    const int line = e.mark.is_null() ? 0 : e.mark.line + 1;
    const auto lines = std::count(text.begin(), text.end(), '\n') + (text.empty() || text.back() == '\n' ? 0 : 1);
    std::string problem = concat("cannot parse YAML: ", e.msg);
    if (line > 0 && line >= lines) problem += " (at the end of the file: is it cut short?)";
    throw FileError(file, line > 0 ? yaml_key_at_line(text, line) : std::string(), line, problem);
  } catch (const std::exception& e) {
    throw FileError(file, concat("cannot parse YAML: ", e.what()));
  }
}

}  // namespace otrack::detail
