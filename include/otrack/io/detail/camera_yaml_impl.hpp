#pragma once
// The definitions behind otrack/io/camera_yaml.hpp: inline in the header-only library, compiled once
// into otrack::compiled otherwise (core/config.hpp).

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/io/camera_yaml.hpp>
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

inline Found require(const std::filesystem::path& path, const cv::FileNode& root, Names names) {
  Found f = find(root, names);
  if (!f.node.isNone()) return f;
  std::string problem = "missing";
  if (names.size() > 1) {
    problem += " (also looked for";
    for (auto it = names.begin() + 1; it != names.end(); ++it) problem += detail::concat(" '", *it, "'");
    problem += ")";
  }
  throw FileError(path, *names.begin(), problem);
}

inline const char* kind_text(const cv::FileNode& n) {
  if (n.isString()) return "a string";
  if (n.isInt() || n.isReal()) return "a number";
  if (n.isSeq()) return "a sequence";
  if (n.isMap()) return "a map";
  return "nothing";
}

inline double read_number(const std::filesystem::path& path, const std::string& key, const cv::FileNode& n) {
  if (!n.isInt() && !n.isReal())
    throw FileError(path, key, detail::concat("expected a number, got ", kind_text(n)));
  const double v = n.real();
  if (!std::isfinite(v))
    throw FileError(path, key, detail::concat("expected a finite number, got ", detail::number_text(v)));
  return v;
}

inline int read_positive_int(const std::filesystem::path& path, const Found& f) {
  const double v = read_number(path, f.name, f.node);
  // OpenCV writes ints, but a hand-edited "640." is still a whole number.
  if (v != std::floor(v) || v > 1e9)
    throw FileError(path, f.name,
                    detail::concat("expected a whole number of pixels, got ", detail::number_text(v)));
  if (v <= 0) throw FileError(path, f.name, detail::concat("must be > 0, got ", detail::number_text(v)));
  return static_cast<int>(v);
}

// An !!opencv-matrix (rows, cols, dt, data), or a plain sequence of numbers (read as Nx1).
inline Matrix read_matrix(const std::filesystem::path& path, const Found& f) {
  const cv::FileNode& node = f.node;
  Matrix m;
  cv::FileNode data;
  if (node.isSeq()) {
    data = node;
    m.rows = static_cast<int>(node.size());
    m.cols = 1;
  } else if (node.isMap()) {
    const cv::FileNode rows = node["rows"], cols = node["cols"];
    data = node["data"];
    if (!rows.isInt() || !cols.isInt() || !data.isSeq())
      throw FileError(path, f.name,
                      "expected an !!opencv-matrix with integer rows and cols and a data sequence");
    m.rows = static_cast<int>(rows);
    m.cols = static_cast<int>(cols);
    if (m.rows < 0 || m.cols < 0)
      throw FileError(path, f.name, detail::concat("rows and cols must not be negative, got ", m.shape()));
    const cv::FileNode dt = node["dt"];
    if (!dt.isNone()) {
      // dt is a type letter (u c w s i f d h) with an optional channel count in front ("3d").
      const std::string type = dt.isString() ? dt.string() : std::string();
      const bool letter_only =
          type.size() == 1 && std::string_view("ucwsifdh").find(type[0]) != std::string_view::npos;
      if (!letter_only)
        throw FileError(path, f.name,
                        detail::concat("expected a single-channel matrix (dt one of u c w s i f d), got dt '",
                                       type, "'"));
    }
  } else {
    throw FileError(path, f.name,
                    detail::concat("expected a matrix (!!opencv-matrix), got ", kind_text(node)));
  }
  const std::size_t count = static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.cols);
  if (data.size() != count)
    throw FileError(path, f.name,
                    detail::concat("a ", m.shape(), " matrix needs ", std::to_string(count),
                                   " data values, got ", std::to_string(data.size())));
  m.values.reserve(count);
  for (std::size_t i = 0; i < count; ++i)
    m.values.push_back(
        read_number(path, detail::concat(f.name, "[", std::to_string(i), "]"), data[static_cast<int>(i)]));
  return m;
}

inline Eigen::Matrix3d read_camera_matrix(const std::filesystem::path& path, const Found& f) {
  const Matrix m = read_matrix(path, f);
  if (m.rows != 3 || m.cols != 3)
    throw FileError(path, f.name, detail::concat("expected a 3x3 matrix, got ", m.shape()));
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K(r, c) = m.at(r, c);
  if (K(0, 0) <= 0.0 || K(1, 1) <= 0.0)
    throw FileError(path, f.name,
                    detail::concat("focal lengths must be > 0, got fx ", detail::number_text(K(0, 0)),
                                   ", fy ", detail::number_text(K(1, 1))));
  // CameraModel (like OpenCV) reads K as [fx s cx; 0 fy cy; 0 0 1]; anything else would be
  // silently misread.
  constexpr double tol = 1e-9;
  if (std::abs(K(1, 0)) > tol || std::abs(K(2, 0)) > tol || std::abs(K(2, 1)) > tol ||
      std::abs(K(2, 2) - 1.0) > tol)
    throw FileError(path, f.name, "expected a camera matrix [fx s cx; 0 fy cy; 0 0 1]");
  return K;
}

inline Matrix read_distortion(const std::filesystem::path& path, const Found& f) {
  Matrix m = read_matrix(path, f);
  const int n = m.rows * m.cols;
  const bool vector = m.rows == 1 || m.cols == 1;
  if (!vector || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14))
    throw FileError(
        path, f.name,
        detail::concat("expected 4, 5, 8, 12 or 14 coefficients as a 1xN or Nx1 matrix, got ", m.shape()));
  return m;
}

inline Eigen::Matrix3d read_rotation(const std::filesystem::path& path, const Found& f) {
  const Matrix m = read_matrix(path, f);
  if (m.is_vector(3)) {
    // A Rodrigues vector, as cv::stereoCalibrate's rvec: axis * angle (rad).
    return so3_exp(Eigen::Vector3d(m.values[0], m.values[1], m.values[2]));
  }
  if (m.rows != 3 || m.cols != 3)
    throw FileError(
        path, f.name,
        detail::concat("expected a 3x3 rotation matrix or a 3x1 rotation vector, got ", m.shape()));
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = m.at(r, c);
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  // Hand-typed matrices carry a few digits; more than 1e-3 off is not a rotation at all.
  if (off > 1e-3 || det <= 0.0)
    throw FileError(path, f.name,
                    detail::concat("not a rotation matrix (|R^T R - I| = ", detail::number_text(off),
                                   ", det = ", detail::number_text(det), ")"));
  if (off > 1e-9) {
    // Rounded digits: use the nearest rotation, so that T_camera_rig stays an isometry.
    R = nearest_rotation(R);
  }
  return R;
}

inline Eigen::Vector3d read_translation(const std::filesystem::path& path, const Found& f) {
  const Matrix m = read_matrix(path, f);
  if (!m.is_vector(3))
    throw FileError(path, f.name, detail::concat("expected a 3x1 translation (mm), got ", m.shape()));
  return {m.values[0], m.values[1], m.values[2]};
}

// Files that describe a camera model CameraModel cannot represent are refused, not misread:
// a fisheye camera's 4 coefficients would otherwise pass as (k1, k2, p1, p2).
inline void check_model(const std::filesystem::path& path, const cv::FileNode& root) {
  const cv::FileNode fisheye = root["fisheye_model"];
  if (!fisheye.isNone() && (fisheye.isInt() || fisheye.isReal()) && fisheye.real() != 0.0)
    throw FileError(
        path, "fisheye_model",
        "the fisheye model is not supported; otrack uses OpenCV's pinhole model (cv::calibrateCamera)");
  const cv::FileNode model = root["distortion_model"];
  if (!model.isNone()) {
    const std::string name = model.isString() ? model.string() : std::string();
    if (name != "plumb_bob" && name != "rational_polynomial")
      throw FileError(path, "distortion_model",
                      detail::concat("unsupported model '", name,
                                     "'; expected plumb_bob or rational_polynomial (OpenCV's)"));
  }
}

// OpenCV's YAML parser reports "file(line): reason" in cv::Exception::func.
inline FileError parse_error(const std::filesystem::path& path, const cv::Exception& e) {
  const std::string_view where = e.func;
  const auto close = where.find("): ");
  if (close != std::string_view::npos) {
    const auto open = where.rfind('(', close);
    if (open != std::string_view::npos && open + 1 < close) {
      int line = 0;
      bool digits = true;
      for (char c : where.substr(open + 1, close - open - 1)) {
        if (c < '0' || c > '9') {
          digits = false;
          break;
        }
        line = line * 10 + (c - '0');
      }
      if (digits)
        return FileError(
            path, {}, line,
            detail::concat("cannot parse as OpenCV FileStorage YAML: ", where.substr(close + 3)));
    }
  }
  std::string problem = detail::concat("cannot read as OpenCV FileStorage: ", e.err);
  if (e.err.find("Input file is invalid") != std::string::npos)
    problem += " (an OpenCV FileStorage YAML file starts with '%YAML:1.0')";
  return FileError(path, problem);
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

// Reads a camera from an OpenCV FileStorage YAML file. Throws FileError.
OTRACK_INLINE CameraModel load_camera(const std::filesystem::path& path) {
  namespace cy = detail::camera_yaml;
  // Checked first: OpenCV would log to stderr and then fail with a message that names no cause.
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "cannot open: no such file");
  if (std::filesystem::is_directory(path, ec)) throw FileError(path, "cannot open: is a directory");
  if (std::filesystem::is_regular_file(path, ec) && std::filesystem::file_size(path, ec) == 0)
    throw FileError(path, "cannot read: the file is empty");

  cv::FileStorage fs;
  try {
    if (!fs.open(path.string(), cv::FileStorage::READ)) throw FileError(path, "cannot open for reading");
  } catch (const cv::Exception& e) {
    throw cy::parse_error(path, e);
  }

  CameraModel camera;
  try {
    const cv::FileNode root = fs.root();
    if (!root.isMap()) throw FileError(path, "expected a map of keys at the top level");
    cy::check_model(path, root);

    const int width = cy::read_positive_int(path, cy::require(path, root, {"image_width"}));
    const int height = cy::read_positive_int(path, cy::require(path, root, {"image_height"}));
    const Eigen::Matrix3d K =
        cy::read_camera_matrix(path, cy::require(path, root, {"camera_matrix", "cameraMatrix"}));
    const cy::Matrix dist = cy::read_distortion(
        path, cy::require(path, root, {"distortion_coefficients", "distCoeffs", "dist_coeffs"}));

    const cy::Found rotation = cy::find(root, {"rotation"});
    const cy::Found translation = cy::find(root, {"translation"});
    // Half a rig pose is a broken file, not a camera at the rig origin.
    if (rotation.node.isNone() != translation.node.isNone()) {
      const char* missing = rotation.node.isNone() ? "rotation" : "translation";
      const char* given = rotation.node.isNone() ? "translation" : "rotation";
      throw FileError(path, missing,
                      detail::concat("missing, but '", given, "' is given (a rig pose needs both)"));
    }
    Eigen::Isometry3d T_camera_rig = Eigen::Isometry3d::Identity();
    if (!rotation.node.isNone()) {
      T_camera_rig.linear() = cy::read_rotation(path, rotation);
      T_camera_rig.translation() = cy::read_translation(path, translation);
    }

    camera.set_image_size(width, height);
    camera.set_camera_matrix(K);
    camera.set_distortion(dist.values.data(), dist.values.size());
    camera.set_T_camera_rig(T_camera_rig);
  } catch (const cv::Exception& e) {
    throw FileError(path, detail::concat("cannot read: OpenCV: ", e.err));
  }
  return camera;
}

// Writes a camera as OpenCV FileStorage YAML (full double precision, so load_camera gives
// back exactly this camera). Throws FileError.
OTRACK_INLINE void save_camera(const std::filesystem::path& path, const CameraModel& camera) {
  namespace cy = detail::camera_yaml;
  // A file that load_camera would refuse is not written.
  const Eigen::Matrix3d& K = camera.K();
  if (camera.width() <= 0 || camera.height() <= 0 || !K.allFinite() || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0))
    throw FileError(
        path, detail::concat("cannot write: not a valid camera (image ", std::to_string(camera.width()), "x",
                             std::to_string(camera.height()), ", fx ", detail::number_text(K(0, 0)), ", fy ",
                             detail::number_text(K(1, 1)), ")"));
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
