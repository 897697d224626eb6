#pragma once
// The one error that otrack's file readers and writers throw.
//
// A user who hands otrack a wrong file needs to be told which file, where in it and what
// is wrong, in one line they can act on, e.g.
//   "camera.yaml: key 'camera_matrix': expected a 3x3 matrix, got 3x1"
//   "pointer.yaml:7: key 'markers.radius': must be > 0, got -10"
// so every FileError message is built the same way from those three parts.

#include <charconv>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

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
}  // namespace detail

}  // namespace otrack
