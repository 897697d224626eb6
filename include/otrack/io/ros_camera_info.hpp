#pragma once
// ROS camera_info YAML: the file ROS's camera_calibration writes and camera_info_manager
// reads, so that a camera calibrated with otrack drops into a ROS system and back.
//
//   image_width: 640
//   image_height: 480
//   camera_name: left
//   camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
//   distortion_model: plumb_bob            # (k1 k2 p1 p2 k3), or rational_polynomial (8)
//   distortion_coefficients: {rows: 1, cols: 5, data: [...]}
//   rectification_matrix: {rows: 3, cols: 3, data: [...]}   # stereo rectification R
//   projection_matrix: {rows: 3, cols: 4, data: [...]}      # P of the rectified image
//
// The coefficients are OpenCV's, in OpenCV's order (ROS uses OpenCV's model). ROS keeps a
// camera's place in a rig in tf, not here: T_camera_rig is neither written nor read.
// Read with yaml-cpp; every problem is a FileError naming the file, the 1-based line and
// the key ("left.yaml:5: key 'camera_matrix.data': a 3x3 matrix needs 9 values, got 8"), and
// keys ROS's parser does not read either are warned about (formats.md, "What a loader refuses").

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <yaml-cpp/yaml.h>

#include <otrack/core/camera.hpp>
#include <otrack/io/detail/file_text.hpp>
#include <otrack/io/detail/yaml_text.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

struct RosCameraInfo {
  std::string camera_name;
  CameraModel camera;
  Eigen::Matrix3d rectification = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 4> projection = Eigen::Matrix<double, 3, 4>::Zero();

  // A monocular camera as ROS describes one: no rectification, P = [K | 0].
  static RosCameraInfo monocular(const CameraModel& camera, std::string name) {
    RosCameraInfo info;
    info.camera_name = std::move(name);
    info.camera = camera;
    info.projection.leftCols<3>() = camera.K();
    return info;
  }
};

namespace detail::ros_camera_info {

struct Matrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> data;
};

class Reader {
 public:
  explicit Reader(std::filesystem::path path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const YAML::Node& at, std::string_view key, std::string_view problem) const {
    throw FileError(path_, key, line_of(at), problem);
  }

  static int line_of(const YAML::Node& n) {
    if (!n.IsDefined()) return 0;
    const YAML::Mark m = n.Mark();
    return m.is_null() || m.line < 0 ? 0 : m.line + 1;  // yaml-cpp counts lines from 0
  }

  static std::string kind(const YAML::Node& n) {
    if (!n.IsDefined() || n.IsNull()) return "nothing";
    if (n.IsScalar()) return detail::concat("'", n.Scalar(), "'");
    if (n.IsSequence()) return detail::concat("a list of ", std::to_string(n.size()));
    return "a map";
  }

  YAML::Node require(const YAML::Node& map, const char* key) const {
    YAML::Node n = map[key];
    if (!n.IsDefined()) fail(map, key, "missing");
    if (n.IsNull()) fail(key_node(map, key), key, "has no value");
    return n;
  }

  // The key itself, for its line (yaml-cpp marks a map value at its first child).
  static YAML::Node key_node(const YAML::Node& map, std::string_view key) {
    for (auto it = map.begin(); it != map.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == key) return it->first;
    return map;
  }

  // yaml-cpp keeps both of two equal keys and lookups see the first: say so instead.
  void refuse_duplicates(const YAML::Node& map, const std::string& prefix) const {
    std::vector<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string name = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
      if (std::find(seen.begin(), seen.end(), name) != seen.end())
        fail(it->first, prefix.empty() ? name : detail::concat(prefix, ".", name),
             "duplicate key: the file gives it twice");
      seen.push_back(name);
    }
  }

  double number(const YAML::Node& n, std::string_view key) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) fail(n, key, detail::concat("expected a number, got ", kind(n)));
    if (!std::isfinite(v)) fail(n, key, detail::concat("expected a finite number, got ", n.Scalar()));
    return v;
  }

  int count(const YAML::Node& n, std::string_view key) const {
    const double v = number(n, key);
    if (v != std::floor(v) || v < 0.0 || v > 1e9)
      fail(n, key, detail::concat("expected a whole number >= 0, got ", n.Scalar()));
    return static_cast<int>(v);
  }

  int positive_int(const YAML::Node& n, std::string_view key) const {
    const int v = count(n, key);
    if (v == 0) fail(n, key, "must be > 0, got 0");
    return v;
  }

  // {rows, cols, data}; `rows`/`cols` < 0 accept any.
  Matrix matrix(const YAML::Node& n, const std::string& key, int rows, int cols) const {
    if (!n.IsMap()) fail(n, key, detail::concat("expected a matrix {rows, cols, data}, got ", kind(n)));
    refuse_duplicates(n, key);
    Matrix m;
    m.rows = count(require_in(n, key, "rows"), key + ".rows");
    m.cols = count(require_in(n, key, "cols"), key + ".cols");
    const std::string shape = detail::concat(std::to_string(m.rows), "x", std::to_string(m.cols));
    if ((rows >= 0 && m.rows != rows) || (cols >= 0 && m.cols != cols))
      fail(n, key, detail::concat("expected a ", rows >= 0 ? std::to_string(rows) : std::string("N"), "x",
                                  cols >= 0 ? std::to_string(cols) : std::string("N"), " matrix, got ", shape));
    const YAML::Node data = require_in(n, key, "data");
    const std::string data_key = key + ".data";
    if (!data.IsSequence()) fail(data, data_key, detail::concat("expected a list of numbers, got ", kind(data)));
    const std::size_t expected = static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.cols);
    if (data.size() != expected)
      fail(data, data_key, detail::concat("a ", shape, " matrix needs ", std::to_string(expected), " values, got ",
                                          std::to_string(data.size())));
    for (std::size_t i = 0; i < expected; ++i)
      m.data.push_back(number(data[i], detail::concat(data_key, "[", std::to_string(i), "]")));
    return m;
  }

 private:
  YAML::Node require_in(const YAML::Node& map, const std::string& prefix, const char* key) const {
    YAML::Node n = map[key];
    if (!n.IsDefined()) fail(map, detail::concat(prefix, ".", key), "missing (is the file cut short?)");
    if (n.IsNull()) fail(key_node(map, key), detail::concat(prefix, ".", key), "has no value (is the file cut short?)");
    return n;
  }

  std::filesystem::path path_;
};

// The keys ROS's camera_calibration_parsers read; any other is ignored by ROS too, so it is
// warned about (binning or an ROI would change what the intrinsics mean).
inline constexpr std::string_view kKeys[] = {"image_width",          "image_height",
                                             "camera_name",          "camera_matrix",
                                             "distortion_model",     "distortion_coefficients",
                                             "rectification_matrix", "projection_matrix"};

// Numbers as the shortest text that reads back exactly (a file written and read again gives
// the same camera).
inline std::string list(const double* v, std::size_t n) {
  std::string s = "[";
  for (std::size_t i = 0; i < n; ++i) s += detail::concat(i == 0 ? "" : ", ", detail::number_text(v[i]));
  return s + "]";
}

inline std::string matrix_text(const char* key, int rows, int cols, const std::vector<double>& data) {
  return detail::concat(key, ":\n  rows: ", std::to_string(rows), "\n  cols: ", std::to_string(cols),
                        "\n  data: ", list(data.data(), data.size()), "\n");
}

// A name as a YAML scalar: plain when that is safe, else double-quoted.
inline std::string scalar(std::string_view name) {
  bool plain = !name.empty();
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '/' ||
                    c == '.' || c == '-';
    plain = plain && ok;
  }
  if (plain && name.front() != '-' && name.front() != '.') return std::string(name);
  std::string s = "\"";
  for (char c : name) {
    if (c == '"' || c == '\\') s += '\\';
    s += c;
  }
  return s + "\"";
}

}  // namespace detail::ros_camera_info

// Reads a ROS camera_info YAML file. Throws FileError. Warnings (unknown keys), worded like a
// FileError, go to `warnings` if given, else to stderr.
inline RosCameraInfo read_ros_camera_info(const std::filesystem::path& path,
                                          std::vector<std::string>* warnings = nullptr) {
  namespace rc = detail::ros_camera_info;
  const YAML::Node root = detail::load_yaml(detail::read_file_text(path), path);
  const rc::Reader r(path);
  if (!root.IsMap()) r.fail(root, {}, "expected a ROS camera_info map (image_width, camera_matrix, ...)");

  RosCameraInfo info;
  try {
    r.refuse_duplicates(root, "");
    const int width = r.positive_int(r.require(root, "image_width"), "image_width");
    const int height = r.positive_int(r.require(root, "image_height"), "image_height");
    if (const YAML::Node name = root["camera_name"]; name.IsDefined() && !name.IsNull()) {
      if (!name.IsScalar()) r.fail(name, "camera_name", detail::concat("expected a name, got ", rc::Reader::kind(name)));
      info.camera_name = name.Scalar();
    }

    const YAML::Node k_node = r.require(root, "camera_matrix");
    const rc::Matrix km = r.matrix(k_node, "camera_matrix", 3, 3);
    const YAML::Node k_key = rc::Reader::key_node(root, "camera_matrix");
    Eigen::Matrix3d K;
    for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = km.data[static_cast<std::size_t>(i)];
    if (K(0, 0) <= 0.0 || K(1, 1) <= 0.0)
      r.fail(k_key, "camera_matrix",
             detail::concat("focal lengths must be > 0, got fx ", detail::number_text(K(0, 0)), ", fy ",
                            detail::number_text(K(1, 1))));
    constexpr double tol = 1e-9;
    if (std::abs(K(1, 0)) > tol || std::abs(K(2, 0)) > tol || std::abs(K(2, 1)) > tol || std::abs(K(2, 2) - 1.0) > tol)
      r.fail(k_key, "camera_matrix", "expected a camera matrix [fx s cx; 0 fy cy; 0 0 1]");
    // The checks load_camera makes (camera_yaml_impl.hpp): det K = fx fy, and where cx, cy lie.
    if (!std::isnormal(K.determinant()))
      r.fail(
          k_key, "camera_matrix",
          detail::concat("singular in double precision (det = ", detail::number_text(K.determinant()), ")"));
    if (K(0, 2) < 0.0 || K(0, 2) > width || K(1, 2) < 0.0 || K(1, 2) > height)
      r.fail(k_key, "camera_matrix",
             detail::concat("principal point (cx ", detail::number_text(K(0, 2)), ", cy ",
                            detail::number_text(K(1, 2)), ") lies outside the ", std::to_string(width), "x",
                            std::to_string(height), " image (image_width, image_height)"));

    // Required, as ROS's own parser requires it: without, a file cut short would load as a
    // camera without distortion.
    std::vector<double> dist;
    const YAML::Node d_node = r.require(root, "distortion_coefficients");
    {
      const rc::Matrix dm = r.matrix(d_node, "distortion_coefficients", -1, -1);
      if (dm.rows != 1 && dm.cols != 1 && !dm.data.empty())
        r.fail(d_node, "distortion_coefficients",
               detail::concat("expected a 1xN vector, got ", std::to_string(dm.rows), "x", std::to_string(dm.cols)));
      dist = dm.data;
    }
    // ROS leaves the model out only in old files, which are plumb_bob.
    std::string model = dist.size() == 8 ? "rational_polynomial" : "plumb_bob";
    const YAML::Node m_node = root["distortion_model"];
    if (m_node.IsDefined() && !m_node.IsNull()) {
      if (!m_node.IsScalar()) r.fail(m_node, "distortion_model", detail::concat("expected a name, got ", rc::Reader::kind(m_node)));
      model = m_node.Scalar();
    }
    if (model == "plumb_bob") {
      if (!dist.empty() && dist.size() != 4 && dist.size() != 5)
        r.fail(d_node, "distortion_coefficients",
               detail::concat("plumb_bob has 5 coefficients (k1 k2 p1 p2 k3), got ",
                              std::to_string(dist.size())));
    } else if (model == "rational_polynomial") {
      if (!dist.empty() && dist.size() != 5 && dist.size() != 8 && dist.size() != 12 && dist.size() != 14)
        r.fail(d_node, "distortion_coefficients",
               detail::concat("rational_polynomial has 8 coefficients (k1 k2 p1 p2 k3 k4 k5 k6), got ",
                              std::to_string(dist.size())));
    } else if (model == "equidistant" || model == "fisheye") {
      r.fail(m_node, "distortion_model",
             detail::concat("the ", model, " (fisheye) model is not supported; otrack uses OpenCV's pinhole model"));
    } else {
      r.fail(m_node, "distortion_model", detail::concat("unsupported model '", model, "'; expected plumb_bob or rational_polynomial"));
    }

    info.camera.set_image_size(width, height);
    info.camera.set_camera_matrix(K);
    info.camera.set_distortion(dist.data(), dist.size());

    if (const YAML::Node n = root["rectification_matrix"]; n.IsDefined() && !n.IsNull()) {
      const rc::Matrix m = r.matrix(n, "rectification_matrix", 3, 3);
      const YAML::Node key = rc::Reader::key_node(root, "rectification_matrix");
      for (int i = 0; i < 9; ++i) info.rectification(i / 3, i % 3) = m.data[static_cast<std::size_t>(i)];
      // The rotation of a rectified stereo camera; 1e-3 allows for rounded digits.
      const Eigen::Matrix3d& R = info.rectification;
      const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
      if (!(off <= 1e-3) || !(R.determinant() > 0.0))
        r.fail(key, "rectification_matrix",
               detail::concat("not a rotation matrix (|R^T R - I| = ", detail::number_text(off),
                              ", det = ", detail::number_text(R.determinant()), ")"));
    }
    if (const YAML::Node n = root["projection_matrix"]; n.IsDefined() && !n.IsNull()) {
      const rc::Matrix m = r.matrix(n, "projection_matrix", 3, 4);
      const YAML::Node key = rc::Reader::key_node(root, "projection_matrix");
      for (int i = 0; i < 12; ++i) info.projection(i / 4, i % 4) = m.data[static_cast<std::size_t>(i)];
      const auto& P = info.projection;
      if (!(P(0, 0) > 0.0) || !(P(1, 1) > 0.0) || std::abs(P(1, 0)) > tol || std::abs(P(2, 2) - 1.0) > tol ||
          std::abs(P(2, 0)) > tol || std::abs(P(2, 1)) > tol || std::abs(P(2, 3)) > tol)
        r.fail(key, "projection_matrix", "expected [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0] with fx', fy' > 0");
    } else {
      info.projection.leftCols<3>() = K;
    }
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
      if (std::find(std::begin(rc::kKeys), std::end(rc::kKeys), key) == std::end(rc::kKeys))
        detail::warn(warnings, path, key, rc::Reader::line_of(it->first),
                     "unknown key, ignored (ROS camera_info has image_width, image_height, camera_name, "
                     "camera_matrix, distortion_model, distortion_coefficients, rectification_matrix, "
                     "projection_matrix)");
    }
  } catch (const FileError&) {
    throw;
  } catch (const YAML::Exception& e) {
    throw FileError(path, {}, e.mark.is_null() ? 0 : e.mark.line + 1, detail::concat("cannot read: ", e.msg));
  } catch (const std::exception& e) {
    throw FileError(path, detail::concat("cannot read: ", e.what()));
  }
  return info;
}

// The camera of a ROS camera_info file. Throws FileError.
inline CameraModel load_ros_camera_info(const std::filesystem::path& path,
                                        std::vector<std::string>* warnings = nullptr) {
  return read_ros_camera_info(path, warnings).camera;
}

// Writes a ROS camera_info YAML file. Throws FileError, also for a camera ROS cannot describe
// (OpenCV's thin-prism or tilt coefficients).
inline void save_ros_camera_info(const std::filesystem::path& path, const RosCameraInfo& info) {
  namespace rc = detail::ros_camera_info;
  const CameraModel& cam = info.camera;
  const Eigen::Matrix3d& K = cam.K();
  if (cam.width() <= 0 || cam.height() <= 0 || !K.allFinite() || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0))
    throw FileError(path, detail::concat("cannot write: not a valid camera (image ", std::to_string(cam.width()), "x",
                                         std::to_string(cam.height()), ", fx ", detail::number_text(K(0, 0)), ")"));
  if (!info.rectification.allFinite() || !info.projection.allFinite())
    throw FileError(path, "cannot write: the rectification or projection matrix is not finite");
  std::size_t n = cam.distortion_count();
  const auto& d = cam.distortion();
  for (double c : d)
    if (!std::isfinite(c)) throw FileError(path, "cannot write: a distortion coefficient is not finite");
  for (std::size_t i = 8; i < CameraModel::kMaxDistortion; ++i)
    if (d[i] != 0.0)
      throw FileError(path, "distortion_coefficients",
                      "cannot write: ROS camera_info has no model for OpenCV's thin-prism / tilt coefficients (s1.., tau)");
  const bool rational = n > 5 && (d[5] != 0.0 || d[6] != 0.0 || d[7] != 0.0 || n == 8);
  n = rational ? 8 : 5;  // plumb_bob always has 5 (k3 = 0 for a 4-coefficient camera)

  std::vector<double> k(9), r(9), p(12);
  for (int i = 0; i < 9; ++i) {
    k[static_cast<std::size_t>(i)] = K(i / 3, i % 3);
    r[static_cast<std::size_t>(i)] = info.rectification(i / 3, i % 3);
  }
  for (int i = 0; i < 12; ++i) p[static_cast<std::size_t>(i)] = info.projection(i / 4, i % 4);
  std::string text = detail::concat("image_width: ", std::to_string(cam.width()), "\nimage_height: ",
                                    std::to_string(cam.height()), "\ncamera_name: ",
                                    rc::scalar(info.camera_name.empty() ? std::string_view("camera") : info.camera_name), "\n");
  text += rc::matrix_text("camera_matrix", 3, 3, k);
  text += detail::concat("distortion_model: ", rational ? "rational_polynomial" : "plumb_bob", "\n");
  text += rc::matrix_text("distortion_coefficients", 1, static_cast<int>(n), std::vector<double>(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(n)));
  text += rc::matrix_text("rectification_matrix", 3, 3, r);
  text += rc::matrix_text("projection_matrix", 3, 4, p);

  std::error_code ec;
  const auto dir = path.parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    throw FileError(path, detail::concat("cannot write: the directory ", dir.string(), " does not exist"));
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw FileError(path, "cannot open for writing");
  out << text;
  out.close();
  if (!out) throw FileError(path, "cannot write: write failed");
}

// A monocular camera (R = I, P = [K | 0]) under `camera_name`.
inline void save_ros_camera_info(const std::filesystem::path& path, const CameraModel& camera,
                                 std::string camera_name = "camera") {
  save_ros_camera_info(path, RosCameraInfo::monocular(camera, std::move(camera_name)));
}

}  // namespace otrack
