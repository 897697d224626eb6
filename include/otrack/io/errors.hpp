#pragma once
// The one error that otrack's file readers and writers throw.
//
// A user who hands otrack a wrong file needs to be told which file, where in it and what
// is wrong, in one line they can act on, e.g.
//   "camera.yaml: key 'camera_matrix': expected a 3x3 matrix, got 3x1"
//   "pointer.yaml:7: key 'markers.radius': must be > 0, got -10"
// so every FileError message is built the same way from those three parts.

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace otrack {

class FileError : public std::runtime_error {
 public:
  // `line` is 1-based; 0 means "no line" (e.g. cv::FileStorage does not report one).
  FileError(std::filesystem::path path, std::string_view key, int line, std::string_view problem)
      : std::runtime_error(compose(path, key, line, problem)),
        path_(std::move(path)),
        key_(key),
        line_(line) {}
  FileError(std::filesystem::path path, std::string_view key, std::string_view problem)
      : FileError(std::move(path), key, 0, problem) {}
  // A problem with the file as a whole (cannot open, cannot parse, ...).
  FileError(std::filesystem::path path, std::string_view problem)
      : FileError(std::move(path), std::string_view{}, 0, problem) {}

  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  // The key the problem is about ("markers.points[2]"), empty if it is not about one.
  [[nodiscard]] const std::string& key() const noexcept { return key_; }
  // 1-based line of the problem, 0 if unknown.
  [[nodiscard]] int line() const noexcept { return line_; }

 private:
  static std::string compose(const std::filesystem::path& path, std::string_view key, int line,
                             std::string_view problem) {
    // "file:line: key 'k': problem", the shape compilers use, so editors can jump to it.
    std::string m = path.string();
    if (line > 0) {
      m += ':';
      m += std::to_string(line);
    }
    m += ": ";
    if (!key.empty()) {
      m += "key '";
      m += key;
      m += "': ";
    }
    m += problem;
    return m;
  }

  std::filesystem::path path_;
  std::string key_;
  int line_ = 0;
};

namespace detail {
// Joins the parts of a message by appending. (Not "text" + std::string: GCC 12 warns
// falsely, -Wrestrict, about the insert that operator+ does for a temporary right side.)
template <class... Parts>
std::string concat(const Parts&... parts) {
  std::string s;
  (s.append(std::string_view(parts)), ...);
  return s;
}

// A double as the shortest text that reads back to it ("0.1", "-10", "1e-300"), for messages.
inline std::string number_text(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// Something a reader tolerates but the user should hear of (a key it does not know), worded
// like a FileError: kept in `warnings` when the caller collects them, else printed on stderr.
inline void warn(std::vector<std::string>* warnings, const std::filesystem::path& path, std::string_view key,
                 int line, std::string_view problem) {
  const FileError as_error(path, key, line, problem);
  if (warnings != nullptr)
    warnings->emplace_back(as_error.what());
  else
    std::fprintf(stderr, "otrack: warning: %s\n", as_error.what());
}

// Levenshtein distance, for "did you mean" hints on misspelt keys.
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The top-level key a line of block-style YAML starts ("image_width: 640" -> "image_width"):
// the text before its ':' (all of it when there is none: a key cut short), or empty for an
// indented line, a comment, a list item or a directive.
inline std::string_view yaml_top_level_key(std::string_view line) {
  if (line.empty() || std::string_view(" \t\r#-%[]{}'\"<.").find(line[0]) != std::string_view::npos)
    return {};
  std::string_view k = line.substr(0, line.find(':'));
  while (!k.empty() && (k.back() == ' ' || k.back() == '\t' || k.back() == '\r')) k.remove_suffix(1);
  return k;
}

// The top-level key whose entry holds 1-based `line` of a block-style YAML text, empty if
// none: parsers say where they stopped by line only, and a user looks for the key.
inline std::string yaml_key_at_line(std::string_view text, int line) {
  std::string_view key;
  int n = 1;
  for (std::size_t begin = 0; begin <= text.size() && n <= line; ++n) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    if (const std::string_view k = yaml_top_level_key(text.substr(begin, end - begin)); !k.empty()) key = k;
    begin = end + 1;
  }
  return std::string(key);
}
}  // namespace detail

}  // namespace otrack
