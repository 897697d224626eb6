#pragma once
// The definitions behind otrack/io/camera_yaml.hpp: inline in the header-only library, compiled once
// into otrack::compiled otherwise (core/config.hpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/detail/file_text.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

namespace detail::camera_yaml {

// A matrix as the file holds it, row-major; doubles whatever the file's dt.
struct Matrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> values;
  [[nodiscard]] double at(int r, int c) const { return values[static_cast<std::size_t>(r * cols + c)]; }
  [[nodiscard]] bool is_vector(int n) const { return (rows == n && cols == 1) || (rows == 1 && cols == n); }
  [[nodiscard]] std::string shape() const {
    return detail::concat(std::to_string(rows), "x", std::to_string(cols));
  }
};

// The file as text, scanned before OpenCV parses it: cv::FileStorage reports no lines for
// keys, so the scan keeps each top-level key's line for the messages.
struct Source {
  struct Key {
    std::string name;
    int line = 0;
  };
  std::filesystem::path path;
  std::string text;
  std::vector<Key> keys;  // top-level keys in file order (none for a JSON or XML file)
  int lines = 0;

  // The line of the `occurrence`-th (0-based) top-level `key`; "camera_matrix[2]" and
  // "camera_matrix.rows" are reported at camera_matrix's line. 0 if unknown.
  [[nodiscard]] int line_of(std::string_view key, int occurrence = 0) const {
    const std::string_view base = key.substr(0, key.find_first_of("[."));
    for (const Key& k : keys)
      if (k.name == base && occurrence-- == 0) return k.line;
    return 0;
  }
  [[noreturn]] void fail(std::string_view key, std::string_view problem) const {
    throw FileError(path, key, line_of(key), problem);
  }
};

// What OpenCV's parser cannot be trusted with is refused before it sees the file: it
// recurses once per nested '[', '{' or XML element (some ten thousand levels overflow the
// stack), and it loops forever on some damaged base64 (the !!binary data that
// cv::FileStorage::BASE64 writes), so base64 is not read at all. NUL bytes too: a binary
// file, or UTF-16, which OpenCV does not read.
inline constexpr int kMaxNesting = 64;

inline Source scan(const std::filesystem::path& path, std::string text) {
  Source src{path, std::move(text), {}, 0};
  const std::string_view t = src.text;
  const auto key_here = [&] { return src.keys.empty() ? std::string() : src.keys.back().name; };
  const auto is_letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  int flow = 0, elements = 0;  // open '[' and '{'; open XML elements
  // Comments are skipped in YAML only (OpenCV reads XML and JSON too, by their content).
  const std::size_t first = t.find_first_not_of(" \t\r\n");
  const bool yaml = first != std::string_view::npos && t.substr(first).starts_with("%YAML");
  std::size_t first_indent = std::string_view::npos;  // of the first key, in YAML
  int line = 0, first_line = 0;
  for (std::size_t begin = 0; begin < t.size(); ++line) {
    std::size_t end = t.find('\n', begin);
    if (end == std::string_view::npos) end = t.size();
    const std::string_view l = t.substr(begin, end - begin);
    begin = end + 1;
    if (l.find('\0') != std::string_view::npos)
      throw FileError(path, {}, line + 1,
                      "holds a NUL byte: not a text file (OpenCV reads YAML, XML or JSON as ASCII or UTF-8)");
    const std::size_t indent = l.find_first_not_of(" \t\r");
    if (indent == std::string_view::npos || (yaml && l[indent] == '#')) continue;  // blank, or a comment
    // OpenCV's YAML parser loops for ever on a line indented less than an indented first key
    // (" t: 1" then "x---x"), and on "--" inside a line ("---@k: 1", "k--: ]"): both found by
    // fuzzing; a camera file has neither ("---" alone starts a document; numbers have one '-').
    if (yaml && l[indent] != '%' && !l.substr(indent).starts_with("---") && flow == 0) {
      if (first_indent == std::string_view::npos) {
        first_indent = indent;
        first_line = line + 1;
      } else if (indent < first_indent) {
        throw FileError(path, key_here(), line + 1,
                        detail::concat("indented less than the first key (line ", std::to_string(first_line),
                                       "): the file's structure is broken"));
      }
    }
    if (const std::string_view k = detail::yaml_top_level_key(l); !k.empty())
      src.keys.push_back({std::string(k), line + 1});
    const auto has = [&](std::string_view s) { return l.find(s) != std::string_view::npos; };
    if (has("$base64$") || ((has("!") || has("type_id")) && has("binary")))
      throw FileError(path, key_here(), line + 1,
                      "base64 (binary) data is not read: OpenCV's parser can hang on damaged base64; "
                      "write the file without cv::FileStorage::BASE64");
    char quote = '\0';  // inside a YAML string: brackets there are text, '#' no comment
    const bool document_start = l.substr(indent).find_first_not_of("-\r") == std::string_view::npos &&
                                l.size() - indent - (l.back() == '\r' ? 1 : 0) == 3;  // "---" alone
    for (std::size_t i = 0; i < l.size(); ++i) {
      const char c = l[i], next = i + 1 < l.size() ? l[i + 1] : '\0';
      if (yaml) {
        if (quote != '\0') {
          if (c == quote) quote = '\0';
          continue;
        }
        if (c == '"' || c == '\'') {
          quote = c;
          continue;
        }
        if (c == '#' && (i == 0 || l[i - 1] == ' ' || l[i - 1] == '\t')) break;  // a comment
        if (c == '-' && next == '-' && !document_start)
          throw FileError(path, key_here(), line + 1, "'--' inside a line: not a camera file (OpenCV's parser can hang on it)");
      }
      if (c == '[' || c == '{') ++flow;
      if ((c == ']' || c == '}') && flow > 0) --flow;
      if (!yaml && c == '<' && is_letter(next)) ++elements;
      if (((c == '<' && next == '/') || (c == '/' && next == '>')) && elements > 0) --elements;
      if (flow > kMaxNesting || elements > kMaxNesting)
        throw FileError(path, key_here(), line + 1,
                        detail::concat("nested more than ", std::to_string(kMaxNesting),
                                       " levels deep; not a camera file"));
    }
  }
  src.lines = line;
  // OpenCV's XML parser reads past the end of a file cut after an attribute's '=' (and
  // crashes); no camera file ends in '='.
  if (const std::size_t last = t.find_last_not_of(" \t\r\n");
      last != std::string_view::npos && t[last] == '=')
    throw FileError(path, key_here(), src.lines, "the file ends after '=': is it cut short?");
  return src;
}

struct Found {
  cv::FileNode node;
  std::string name;  // the spelling found in the file, for messages
};

// A key under any of its spellings (the first is otrack's, the others OpenCV samples' aliases).
using Names = std::initializer_list<const char*>;

inline Found find(const cv::FileNode& root, Names names) {
  for (const char* name : names) {
    cv::FileNode n = root[name];
    if (!n.isNone()) return {n, name};
  }
  return {cv::FileNode(), *names.begin()};
}

inline Found require(const Source& src, const cv::FileNode& root, Names names) {
  Found f = find(root, names);
  if (!f.node.isNone()) return f;
  std::string problem = "missing";
  if (names.size() > 1) {
    problem += " (also looked for";
    for (auto it = names.begin() + 1; it != names.end(); ++it) problem += detail::concat(" '", *it, "'");
    problem += ")";
  }
  src.fail(*names.begin(), problem);
}

// A map's keys once each: cv::FileStorage keeps both of two equal keys and reads the first.
inline void refuse_duplicates(const Source& src, const cv::FileNode& map, const std::string& prefix) {
  const std::vector<std::string> keys = map.keys();
  for (std::size_t i = 0; i < keys.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (keys[i] == keys[j]) {
        const std::string key = prefix.empty() ? keys[i] : detail::concat(prefix, ".", keys[i]);
        throw FileError(src.path, key, prefix.empty() ? src.line_of(key, 1) : src.line_of(key),
                        "duplicate key: the file gives it twice");
      }
}

inline const char* kind_text(const cv::FileNode& n) {
  // OpenCV reads an empty value at the end of the file as "...", its end-of-document mark.
  if (n.isString() && n.string() == "...") return "nothing (the file ends there: is it cut short?)";
  if (n.isString()) return n.string().empty() ? "nothing" : "a string";
  if (n.isInt() || n.isReal()) return "a number";
  if (n.isSeq()) return "a sequence";
  if (n.isMap()) return "a map";
  return "nothing";
}

inline std::string value_text(double v) {
  return std::isnan(v) ? std::string("NaN") : detail::number_text(v);
}

inline double read_number(const Source& src, const std::string& key, const cv::FileNode& n) {
  if (!n.isInt() && !n.isReal()) src.fail(key, detail::concat("expected a number, got ", kind_text(n)));
  const double v = n.real();
  if (!std::isfinite(v)) src.fail(key, detail::concat("expected a finite number, got ", value_text(v)));
  return v;
}

inline int read_positive_int(const Source& src, const Found& f) {
  const double v = read_number(src, f.name, f.node);
  // OpenCV writes ints, but a hand-edited "640." is still a whole number.
  if (v != std::floor(v) || v > 1e9)
    src.fail(f.name, detail::concat("expected a whole number of pixels, got ", detail::number_text(v)));
  if (v <= 0) src.fail(f.name, detail::concat("must be > 0, got ", detail::number_text(v)));
  return static_cast<int>(v);
}

// An !!opencv-matrix (rows, cols, dt, data), or a plain sequence of numbers (read as Nx1).
inline Matrix read_matrix(const Source& src, const Found& f) {
  const cv::FileNode& node = f.node;
  Matrix m;
  cv::FileNode data;
  if (node.isSeq()) {
    data = node;
    m.rows = static_cast<int>(node.size());
    m.cols = 1;
  } else if (node.isMap()) {
    refuse_duplicates(src, node, f.name);
    // A matrix cut short (a truncated file) lacks its last parts: say which.
    for (const char* part : {"rows", "cols", "data"})
      if (node[part].isNone())
        src.fail(detail::concat(f.name, ".", part),
                 "missing (an !!opencv-matrix has rows, cols, dt and data; is the file cut short?)");
    const cv::FileNode rows = node["rows"], cols = node["cols"];
    data = node["data"];
    if (!rows.isInt())
      src.fail(f.name + ".rows", detail::concat("expected a whole number, got ", kind_text(rows)));
    if (!cols.isInt())
      src.fail(f.name + ".cols", detail::concat("expected a whole number, got ", kind_text(cols)));
    if (!data.isSeq())
      src.fail(f.name + ".data", detail::concat("expected a sequence of numbers, got ", kind_text(data)));
    m.rows = static_cast<int>(rows);
    m.cols = static_cast<int>(cols);
    if (m.rows < 0 || m.cols < 0)
      src.fail(f.name, detail::concat("rows and cols must not be negative, got ", m.shape()));
    const cv::FileNode dt = node["dt"];
    if (!dt.isNone()) {
      // dt is a type letter (u c w s i f d h) with an optional channel count in front ("3d").
      const std::string type = dt.isString() ? dt.string() : std::string();
      const bool letter_only =
          type.size() == 1 && std::string_view("ucwsifdh").find(type[0]) != std::string_view::npos;
      if (!letter_only)
        src.fail(f.name,
                 detail::concat("expected a single-channel matrix (dt one of u c w s i f d), got dt '", type,
                                "'"));
    }
  } else {
    src.fail(f.name, detail::concat("expected a matrix (!!opencv-matrix), got ", kind_text(node)));
  }
  const std::size_t count = static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.cols);
  if (data.size() != count)
    src.fail(f.name, detail::concat("a ", m.shape(), " matrix needs ", std::to_string(count),
                                    " data values, got ", std::to_string(data.size())));
  m.values.reserve(count);
  for (std::size_t i = 0; i < count; ++i)
    m.values.push_back(
        read_number(src, detail::concat(f.name, "[", std::to_string(i), "]"), data[static_cast<int>(i)]));
  return m;
}

inline Eigen::Matrix3d read_camera_matrix(const Source& src, const Found& f, int width, int height) {
  const Matrix m = read_matrix(src, f);
  if (m.rows != 3 || m.cols != 3) src.fail(f.name, detail::concat("expected a 3x3 matrix, got ", m.shape()));
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K(r, c) = m.at(r, c);
  if (K(0, 0) <= 0.0 || K(1, 1) <= 0.0)
    src.fail(f.name, detail::concat("focal lengths must be > 0, got fx ", detail::number_text(K(0, 0)),
                                    ", fy ", detail::number_text(K(1, 1))));
  // CameraModel (like OpenCV) reads K as [fx s cx; 0 fy cy; 0 0 1]; anything else would be
  // silently misread.
  constexpr double tol = 1e-9;
  if (std::abs(K(1, 0)) > tol || std::abs(K(2, 0)) > tol || std::abs(K(2, 1)) > tol ||
      std::abs(K(2, 2) - 1.0) > tol)
    src.fail(f.name, "expected a camera matrix [fx s cx; 0 fy cy; 0 0 1]");
  // det K = fx fy: zero (or infinite) in double precision when the focal lengths are absurd.
  const double det = K.determinant();
  if (!std::isnormal(det))
    src.fail(f.name,
             detail::concat("singular in double precision (det = ", detail::number_text(det), ", fx ",
                            detail::number_text(K(0, 0)), ", fy ", detail::number_text(K(1, 1)), ")"));
  // A principal point off the image is a matrix for another image size (or cx, cy swapped).
  const double cx = K(0, 2), cy = K(1, 2);
  if (cx < 0.0 || cx > width || cy < 0.0 || cy > height)
    src.fail(f.name, detail::concat("principal point (cx ", detail::number_text(cx), ", cy ",
                                    detail::number_text(cy), ") lies outside the ", std::to_string(width),
                                    "x", std::to_string(height), " image (image_width, image_height)"));
  return K;
}

inline Matrix read_distortion(const Source& src, const Found& f) {
  Matrix m = read_matrix(src, f);
  const int n = m.rows * m.cols;
  const bool vector = m.rows == 1 || m.cols == 1;
  if (!vector || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14))
    src.fail(f.name, detail::concat("expected 4, 5, 8, 12 or 14 coefficients as a 1xN or Nx1 matrix, got ",
                                    m.shape()));
  return m;
}

inline Eigen::Matrix3d read_rotation(const Source& src, const Found& f) {
  const Matrix m = read_matrix(src, f);
  if (m.is_vector(3)) {
    // A Rodrigues vector, as cv::stereoCalibrate's rvec: axis * angle (rad).
    return so3_exp(Eigen::Vector3d(m.values[0], m.values[1], m.values[2]));
  }
  if (m.rows != 3 || m.cols != 3)
    src.fail(f.name,
             detail::concat("expected a 3x3 rotation matrix or a 3x1 rotation vector, got ", m.shape()));
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = m.at(r, c);
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  // Hand-typed matrices carry a few digits; more than 1e-3 off is not a rotation at all.
  if (!(off <= 1e-3) || !(det > 0.0))
    src.fail(f.name, detail::concat("not a rotation matrix (|R^T R - I| = ", value_text(off),
                                    ", det = ", value_text(det), ")"));
  if (off > 1e-9) {
    // Rounded digits: use the nearest rotation, so that T_camera_rig stays an isometry.
    R = nearest_rotation(R);
  }
  return R;
}

inline Eigen::Vector3d read_translation(const Source& src, const Found& f) {
  const Matrix m = read_matrix(src, f);
  if (!m.is_vector(3)) src.fail(f.name, detail::concat("expected a 3x1 translation (mm), got ", m.shape()));
  return {m.values[0], m.values[1], m.values[2]};
}

// Files that describe a camera model CameraModel cannot represent are refused, not misread:
// a fisheye camera's 4 coefficients would otherwise pass as (k1, k2, p1, p2).
inline void check_model(const Source& src, const cv::FileNode& root) {
  const cv::FileNode fisheye = root["fisheye_model"];
  if (!fisheye.isNone()) {
    if (!fisheye.isInt() && !fisheye.isReal())
      src.fail("fisheye_model", detail::concat("expected 0 or 1, got ", kind_text(fisheye)));
    if (fisheye.real() != 0.0)
      src.fail(
          "fisheye_model",
          "the fisheye model is not supported; otrack uses OpenCV's pinhole model (cv::calibrateCamera)");
  }
  const cv::FileNode model = root["distortion_model"];
  if (!model.isNone()) {
    const std::string name = model.isString() ? model.string() : std::string();
    if (name != "plumb_bob" && name != "rational_polynomial")
      src.fail("distortion_model", detail::concat("unsupported model '", name,
                                                  "'; expected plumb_bob or rational_polynomial (OpenCV's)"));
  }
}

// The top-level keys load_camera reads ...
inline constexpr std::string_view kReadKeys[] = {
    "image_width", "image_height", "camera_matrix", "cameraMatrix",  "distortion_coefficients", "distCoeffs",
    "dist_coeffs", "rotation",     "translation",   "fisheye_model", "distortion_model"};
// ... and those that calibration programs write beside them, which it may ignore quietly:
// otrack's save_calibration, OpenCV's calibration sample (samples/cpp/calibration.cpp), its
// tutorial version (camera_calibration.cpp) and the aruco samples.
inline constexpr std::string_view kWrittenKeys[] = {"nframes",
                                                    "board_width",
                                                    "board_height",
                                                    "square_size",
                                                    "marker_size",
                                                    "dictionary",
                                                    "aspectRatio",
                                                    "flags",
                                                    "avg_reprojection_error",
                                                    "per_view_reprojection_errors",
                                                    "extrinsic_parameters",
                                                    "views",
                                                    "rejected_views",
                                                    "calibration_time",
                                                    "image_points",
                                                    "grid_points",
                                                    "nr_of_frames",
                                                    "fix_aspect_ratio",
                                                    "info"};

// Any other key is someone else's, or a misspelt one of ours ("rotaton" would leave the
// camera at the rig origin): not an error, since other programs add keys, but not silent.
inline void warn_unknown_keys(const Source& src, const cv::FileNode& root,
                              std::vector<std::string>* warnings) {
  for (const std::string& key : root.keys()) {
    bool known = false;
    for (std::string_view k : kReadKeys) known = known || k == key;
    for (std::string_view k : kWrittenKeys) known = known || k == key;
    if (known) continue;
    std::string_view closest;
    std::size_t best = 3;  // suggest only keys within two edits
    for (std::string_view k : kReadKeys)
      if (const std::size_t d = detail::edit_distance(key, k); d < best) {
        best = d;
        closest = k;
      }
    detail::warn(warnings, src.path, key, src.line_of(key),
                 closest.empty()
                     ? "unknown key, ignored (otrack reads image_width, image_height, camera_matrix, "
                       "distortion_coefficients, rotation, translation)"
                     : detail::concat("unknown key, ignored; did you mean '", closest, "'?"));
  }
}

// 1-based line `n` of `text`, without its newline.
inline std::string_view line_text(std::string_view text, int n) {
  std::size_t begin = 0;
  for (int i = 1; i < n && begin != std::string_view::npos; ++i) {
    begin = text.find('\n', begin);
    if (begin != std::string_view::npos) ++begin;
  }
  if (begin == std::string_view::npos || begin > text.size()) return {};
  return text.substr(begin, text.find('\n', begin) - begin);
}

// OpenCV's YAML parser reports "file(line): reason" in cv::Exception::func.
inline FileError parse_error(const Source& src, const cv::Exception& e) {
  const std::string_view where = e.func;
  const auto close = where.find("): ");
  if (close != std::string_view::npos) {
    const auto open = where.rfind('(', close);
    if (open != std::string_view::npos && open + 1 < close && close - open < 10) {
      int line = 0;
      bool digits = true;
      for (char c : where.substr(open + 1, close - open - 1)) {
        if (c < '0' || c > '9') {
          digits = false;
          break;
        }
        line = line * 10 + (c - '0');
      }
      if (digits) {
        const std::string_view reason = where.substr(close + 3);
        // "key:" with no value, then the next key: OpenCV stops at the next key's line.
        for (std::size_t i = src.keys.size(); i-- > 1;)
          if (src.keys[i].line == line) {
            const std::string_view before = line_text(src.text, src.keys[i - 1].line);
            const std::string_view value = before.substr(std::min(before.find(':') + 1, before.size()));
            if (src.keys[i - 1].line == line - 1 &&
                value.find_first_not_of(" \t\r") == std::string_view::npos)
              return FileError(src.path, src.keys[i - 1].name, line - 1,
                               detail::concat("has no value (OpenCV: ", reason, ")"));
          }
        std::string problem = detail::concat("cannot parse as OpenCV FileStorage YAML: ", reason);
        if (line >= src.lines) problem += " (at the end of the file: is it cut short?)";
        return FileError(src.path, detail::yaml_key_at_line(src.text, line), line, problem);
      }
    }
  }
  std::string problem = detail::concat("cannot read as OpenCV FileStorage: ", e.err);
  if (e.err.find("Input file is invalid") != std::string::npos ||
      e.err.find("Unsupported file storage format") != std::string::npos)
    problem += " (an OpenCV FileStorage YAML file starts with '%YAML:1.0')";
  return FileError(src.path, problem);
}

inline bool is_identity(const Eigen::Isometry3d& T) { return T.matrix() == Eigen::Matrix4d::Identity(); }

OTRACK_INLINE cv::FileStorage open_for_writing(const std::filesystem::path& path) {
  std::error_code ec;
  const auto dir = path.parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw FileError(path, detail::concat("cannot write: the directory ", dir.string(), " does not exist"));
  cv::FileStorage fs(path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!fs.isOpened()) throw FileError(path, "cannot open for writing");
  return fs;
}

OTRACK_INLINE void write_intrinsics(cv::FileStorage& fs, const CameraModel& camera) {
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = camera.K()(r, c);
  fs << "camera_matrix" << K;
  const int n = camera.distortion_count() == 0 ? 5 : static_cast<int>(camera.distortion_count());
  cv::Mat dist(n, 1, CV_64F);
  for (int i = 0; i < n; ++i) dist.at<double>(i) = camera.distortion()[static_cast<std::size_t>(i)];
  fs << "distortion_coefficients" << dist;
}

OTRACK_INLINE void write_rig_pose(cv::FileStorage& fs, const CameraModel& camera) {
  if (is_identity(camera.T_camera_rig())) return;
  fs.writeComment("T_camera_rig: maps rig points into this camera (mm)");
  cv::Mat R(3, 3, CV_64F), t(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = camera.T_camera_rig().linear()(r, c);
    t.at<double>(r) = camera.T_camera_rig().translation()(r);
  }
  fs << "rotation" << R << "translation" << t;
}

}  // namespace detail::camera_yaml

// Reads a camera from an OpenCV FileStorage YAML file. Throws FileError; warns about keys
// it does not know.
OTRACK_INLINE CameraModel load_camera(const std::filesystem::path& path, std::vector<std::string>* warnings) {
  namespace cy = detail::camera_yaml;
  // Read and scanned first: OpenCV would log to stderr and then fail with a message that
  // names no cause (or crash, or hang: scan()).
  const cy::Source src = cy::scan(path, detail::read_file_text(path));
  if (src.text.empty()) throw FileError(path, "cannot read: the file is empty");

  // OpenCV's parser throws cv::Exception on malformed text, and std::exception too (a
  // std::length_error on some broken tags): each becomes a FileError naming the file.
  cv::FileStorage fs;
  try {
    // The text scan() checked, not the file again (read twice, it could have changed between).
    if (!fs.open(src.text, cv::FileStorage::READ | cv::FileStorage::MEMORY))
      throw FileError(path, "cannot open for reading");
  } catch (const FileError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw cy::parse_error(src, e);
  } catch (const std::exception& e) {
    throw FileError(path, detail::concat("cannot parse as OpenCV FileStorage YAML (", e.what(), ")"));
  }

  CameraModel camera;
  try {
    const cv::FileNode root = fs.root();
    if (root.isNone() || (root.isMap() && root.empty()))
      throw FileError(path, "holds no keys after the %YAML header: is the file cut short?");
    if (!root.isMap()) throw FileError(path, "expected a map of keys at the top level");
    cy::refuse_duplicates(src, root, "");
    cy::check_model(src, root);

    const int width = cy::read_positive_int(src, cy::require(src, root, {"image_width"}));
    const int height = cy::read_positive_int(src, cy::require(src, root, {"image_height"}));
    const Eigen::Matrix3d K =
        cy::read_camera_matrix(src, cy::require(src, root, {"camera_matrix", "cameraMatrix"}), width, height);
    const cy::Matrix dist = cy::read_distortion(
        src, cy::require(src, root, {"distortion_coefficients", "distCoeffs", "dist_coeffs"}));

    const cy::Found rotation = cy::find(root, {"rotation"});
    const cy::Found translation = cy::find(root, {"translation"});
    // Half a rig pose is a broken file, not a camera at the rig origin.
    if (rotation.node.isNone() != translation.node.isNone()) {
      const char* missing = rotation.node.isNone() ? "rotation" : "translation";
      const char* given = rotation.node.isNone() ? "translation" : "rotation";
      src.fail(missing, detail::concat("missing, but '", given, "' is given (a rig pose needs both)"));
    }
    Eigen::Isometry3d T_camera_rig = Eigen::Isometry3d::Identity();
    if (!rotation.node.isNone()) {
      T_camera_rig.linear() = cy::read_rotation(src, rotation);
      T_camera_rig.translation() = cy::read_translation(src, translation);
    }

    camera.set_image_size(width, height);
    camera.set_camera_matrix(K);
    camera.set_distortion(dist.values.data(), dist.values.size());
    camera.set_T_camera_rig(T_camera_rig);
    cy::warn_unknown_keys(src, root, warnings);
  } catch (const FileError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw FileError(path, detail::concat("cannot read: OpenCV: ", e.err));
  } catch (const std::exception& e) {
    throw FileError(path, detail::concat("cannot read: ", e.what()));
  }
  return camera;
}

// Writes a camera as OpenCV FileStorage YAML (full double precision, so load_camera gives
// back exactly this camera). Throws FileError.
OTRACK_INLINE void save_camera(const std::filesystem::path& path, const CameraModel& camera) {
  namespace cy = detail::camera_yaml;
  // A file that load_camera would refuse is not written.
  const Eigen::Matrix3d& K = camera.K();
  if (camera.width() <= 0 || camera.height() <= 0 || !K.allFinite() || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0) ||
      !std::isnormal(K.determinant()) || K(0, 2) < 0.0 || K(0, 2) > camera.width() || K(1, 2) < 0.0 ||
      K(1, 2) > camera.height())
    throw FileError(
        path, detail::concat("cannot write: not a valid camera (image ", std::to_string(camera.width()), "x",
                             std::to_string(camera.height()), ", fx ", detail::number_text(K(0, 0)), ", fy ",
                             detail::number_text(K(1, 1)), ", cx ", detail::number_text(K(0, 2)), ", cy ",
                             detail::number_text(K(1, 2)), ")"));
  for (double d : camera.distortion())
    if (!std::isfinite(d)) throw FileError(path, "cannot write: a distortion coefficient is not finite");
  if (!camera.T_camera_rig().matrix().allFinite())
    throw FileError(path, "cannot write: T_camera_rig is not finite");

  try {
    cv::FileStorage fs = cy::open_for_writing(path);
    fs.writeComment("otrack camera: OpenCV pinhole model; lengths in mm");
    fs << "image_width" << camera.width();
    fs << "image_height" << camera.height();
    cy::write_intrinsics(fs, camera);
    cy::write_rig_pose(fs, camera);
    fs.release();
  } catch (const cv::Exception& e) {
    throw FileError(path, detail::concat("cannot write: OpenCV: ", e.err));
  }
}

}  // namespace otrack
