#pragma once
// Trajectories in TUM text (formats.md), the format evo reads: a sink stage that writes one
// line per tracked frame, and a reader for such files (ground truth, earlier runs).
//
//   # timestamp tx ty tz qx qy qz qw
//   0.000000 12.500000 -3.000000 300.000000 0.000000000 0.000000000 0.000000000 1.000000000
//
// t and q are T_camera_tool: millimetres, unit quaternion, scalar last. A frame whose tool
// was not tracked has no line: evo then sees a gap, never an invented pose.

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/concepts.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/io/detail/output_file.hpp>
#include <otrack/io/detail/unit_quaternion.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

class TumWriter {
 public:
  // Opens (truncates) the file and writes the header; throws FileError if it cannot.
  explicit TumWriter(const std::filesystem::path& path) : out_(path) {
    out_.check(std::fputs("# timestamp tx ty tz qx qy qz qw\n", out_.get(kName)));
  }

  // Writes a line for a tracked pose; a lost pose writes nothing. Throws FileError if the
  // write fails.
  void consume(const ToolPose& pose) {
    const auto now = std::chrono::steady_clock::now();
    if (!pose.tracked()) {
      out_.after_write(now);  // the lines before a long loss reach the file too
      return;
    }
    std::FILE* f = out_.get(kName);
    const Eigen::Vector3d t = pose.T_camera_tool.translation();
    const Eigen::Quaterniond q = detail::unit_quaternion(pose.T_camera_tool);
    // 6 decimals: microseconds and nanometres; 9 for q: ~1e-9 rad.
    out_.check(std::fprintf(f, "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", pose.stamp.timestamp, t.x(), t.y(),
                            t.z(), q.x(), q.y(), q.z(), q.w()));
    out_.after_write(now);
  }

  // Pushes buffered lines to the file (e.g. for a reader following it live).
  void flush() { out_.flush(); }
  // The pipeline's last phase: make everything written visible. Must not throw (it runs
  // while unwinding too); call close() to learn whether the data reached the file.
  void finalize() noexcept { out_.flush_noexcept(); }
  // Flushes and closes; throws FileError if a write failed.
  void close() { out_.close(); }

  [[nodiscard]] const std::filesystem::path& path() const noexcept { return out_.path(); }

 private:
  static constexpr const char* kName = "otrack::TumWriter";
  detail::OutputFile out_;
};
static_assert(Sink<TumWriter, ToolPose>);
static_assert(std::is_nothrow_move_constructible_v<TumWriter> && !std::is_copy_constructible_v<TumWriter>);

// One line of a TUM file. T maps points from the trajectory's body frame into its reference
// frame (for otrack's own files, T_camera_tool).
struct TumPose {
  double timestamp = 0.0;  // seconds
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
};

// Reads a TUM file: 8 numbers a line separated by spaces or tabs; '#' comments and blank
// lines are skipped. Throws FileError naming file and line of the first malformed line.
inline std::vector<TumPose> read_tum(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "cannot open: no such file");
  if (std::filesystem::is_directory(path, ec)) throw FileError(path, "cannot open: is a directory");
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open for reading");

  std::vector<TumPose> poses;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::string_view rest(line);
    const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
    const auto skip_space = [&] {
      while (!rest.empty() && is_space(rest.front())) rest.remove_prefix(1);
    };
    skip_space();
    if (rest.empty() || rest.front() == '#') continue;

    double v[8];
    int count = 0;
    while (!rest.empty()) {
      std::size_t end = 0;
      while (end < rest.size() && !is_space(rest[end])) ++end;
      std::string_view field = rest.substr(0, end);
      rest.remove_prefix(end);
      skip_space();
      if (count == 8) {
        count = 9;
        break;
      }
      if (!field.empty() && field.front() == '+') field.remove_prefix(1);  // from_chars takes no '+'
      double x = 0.0;
      const auto r = std::from_chars(field.data(), field.data() + field.size(), x);
      if (r.ec != std::errc() || r.ptr != field.data() + field.size() || !std::isfinite(x))
        throw FileError(path, {}, number,
                        detail::concat("field ", std::to_string(count + 1), " ('", field, "') is not a finite number"));
      v[count++] = x;
    }
    if (count != 8)
      throw FileError(path, {}, number,
                      detail::concat("expected 8 numbers 'timestamp tx ty tz qx qy qz qw', got ",
                                     count > 8 ? std::string("more") : std::to_string(count)));
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // file: scalar last; Eigen: w first
    const double norm = q.norm();
    if (norm < 1e-6) throw FileError(path, {}, number, "the quaternion (qx qy qz qw) is zero");
    q.coeffs() /= norm;
    TumPose p;
    p.timestamp = v[0];
    p.T.linear() = q.toRotationMatrix();
    p.T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(p);
  }
  if (in.bad()) throw FileError(path, "read error");
  return poses;
}

}  // namespace otrack
