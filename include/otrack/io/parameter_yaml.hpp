#pragma once
// Parameter files (docs/formats.md, "Parameter files"): YAML maps of `stage.param` names to
// values, nested or dotted, as otrack-track --list-params names them:
//
//   pose:
//     max_rms_px: 1.5
//   filter.max_gap_s: 0.5
//   branch1.threshold: {v_min: 90}
//   pipeline: spheres-whole-frame     # optional: which pipeline of a menu to run
//
// Every leaf is a scalar. A value a pipeline refuses (unknown name, wrong type, out of
// range) is a FileError naming the file, the line and the parameter.

#include <filesystem>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include <otrack/core/parameters.hpp>
#include <otrack/io/detail/file_text.hpp>
#include <otrack/io/detail/yaml_text.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

struct ParameterSetting {
  std::string name;   // "pose.max_rms_px"
  std::string value;  // as written: "1.5"
  int line = 0;       // 1-based, 0: unknown
};

namespace detail {

inline void flatten_parameters(const YAML::Node& node, const std::string& prefix, const std::filesystem::path& file,
                               std::vector<ParameterSetting>& out) {
  const int line = node.Mark().is_null() || node.Mark().line < 0 ? 0 : node.Mark().line + 1;
  if (node.IsMap()) {
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) throw FileError(file, prefix, line, "a key must be a name");
      const std::string key = prefix.empty() ? kv.first.Scalar() : prefix + "." + kv.first.Scalar();
      flatten_parameters(kv.second, key, file, out);
    }
  } else if (node.IsScalar()) {
    if (prefix == "pipeline") {  // top level: the pipeline's name, not a parameter
      out.push_back({prefix, node.Scalar(), line});
      return;
    }
    if (prefix.find('.') == std::string::npos)
      throw FileError(file, prefix, line, "expected stage.param (a map of a stage's parameters, or a dotted name)");
    out.push_back({prefix, node.Scalar(), line});
  } else {
    throw FileError(file, prefix, line,
                    node.IsNull() ? "no value" : "expected a value (a number or true/false), got a list");
  }
}

}  // namespace detail

// The settings of a parameter file, in the file's order. Throws FileError.
inline std::vector<ParameterSetting> read_parameter_file(const std::filesystem::path& path) {
  const std::string text = detail::read_file_text(path);
  const YAML::Node root = detail::load_yaml(text, path);
  std::vector<ParameterSetting> out;
  if (root.IsNull()) return out;  // an empty file sets nothing
  if (!root.IsMap()) throw FileError(path, "expected a map of stage.param names to values");
  detail::flatten_parameters(root, {}, path, out);
  return out;
}

// The pipeline a parameter file names (`pipeline: name`), or empty. Throws FileError.
inline std::string pipeline_named_in(const std::filesystem::path& path) {
  for (const ParameterSetting& s : read_parameter_file(path))
    if (s.name == "pipeline") return s.value;
  return {};
}

// Reads a parameter file and sets each value on `pipeline` (anything with
// set_parameter(name, value), such as otrack::Pipeline). Throws FileError.
template <class P>
void apply_parameter_file(P& pipeline, const std::filesystem::path& path) {
  for (const ParameterSetting& s : read_parameter_file(path)) {
    if (s.name == "pipeline") continue;  // chosen before the pipeline was made
    try {
      pipeline.set_parameter(s.name, s.value);
    } catch (const ParameterError& e) {
      throw FileError(path, s.name, s.line, e.what());
    }
  }
}

}  // namespace otrack
