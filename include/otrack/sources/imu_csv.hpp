#pragma once
// Inertial samples from a file (formats.md, "IMU samples"): one line per sample,
//
//   timestamp,gx,gy,gz,ax,ay,az
//   0.000000,0.0012,-0.0301,0.0107,0.0512,-9.7420,0.8731
//
// seconds on the camera's clock; rad/s; m/s^2 with gravity included (what an
// accelerometer reads: about +9.81 up when the sensor lies still); all in the IMU's own
// axes. A header line is optional. Timestamps must increase; a malformed line is a
// FileError naming the file and the line, so that a run never integrates half a file.

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <otrack/io/errors.hpp>

namespace otrack {

struct ImuSample {
  double timestamp = 0.0;                          // s, the camera's clock
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();  // rad/s, IMU axes
  Eigen::Vector3d accel = Eigen::Vector3d::Zero(); // m/s^2, specific force (gravity included)
};

inline std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "cannot open: no such file");
  if (std::filesystem::is_directory(path, ec)) throw FileError(path, "cannot open: is a directory");
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open for reading");
  std::vector<ImuSample> samples;
  std::string line;
  int number = 0;
  static constexpr const char* kColumns = "timestamp,gx,gy,gz,ax,ay,az";
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string_view rest(line);
    while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
    if (rest.empty() || rest.front() == '#') continue;
    if (number == 1 && rest.substr(0, 9) == "timestamp") continue;  // the header
    double v[7];
    int count = 0;
    for (;;) {
      const std::size_t comma = rest.find(',');
      std::string_view field = rest.substr(0, comma);
      while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
      while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
      if (count == 7)
        throw FileError(path, {}, number, detail::concat("more than 7 fields; expected ", kColumns));
      if (!field.empty() && field.front() == '+') field.remove_prefix(1);
      double x = 0.0;
      const auto r = std::from_chars(field.data(), field.data() + field.size(), x);
      if (r.ec != std::errc() || r.ptr != field.data() + field.size() || !std::isfinite(x))
        throw FileError(path, {}, number,
                        detail::concat("field ", std::to_string(count + 1), " ('", field,
                                       "') is not a finite number; expected ", kColumns));
      v[count++] = x;
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    if (count != 7)
      throw FileError(path, {}, number,
                      detail::concat("expected 7 fields ", kColumns, ", got ", std::to_string(count)));
    if (!samples.empty() && !(v[0] > samples.back().timestamp))
      throw FileError(path, {}, number,
                      detail::concat("timestamp ", std::to_string(v[0]), " does not increase (the line before has ",
                                     std::to_string(samples.back().timestamp), ")"));
    samples.push_back({v[0], {v[1], v[2], v[3]}, {v[4], v[5], v[6]}});
  }
  if (in.bad()) throw FileError(path, "read error");
  if (samples.empty()) throw FileError(path, detail::concat("holds no samples; expected lines ", kColumns));
  return samples;
}

inline void write_imu_csv(const std::filesystem::path& path, const std::vector<ImuSample>& samples) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw FileError(path, "cannot open for writing");
  bool ok = std::fputs("timestamp,gx,gy,gz,ax,ay,az\n", f) >= 0;
  for (const ImuSample& s : samples)
    ok = ok && std::fprintf(f, "%.6f,%.9f,%.9f,%.9f,%.7f,%.7f,%.7f\n", s.timestamp, s.gyro.x(), s.gyro.y(),
                            s.gyro.z(), s.accel.x(), s.accel.y(), s.accel.z()) > 0;
  ok = std::fclose(f) == 0 && ok;
  if (!ok) throw FileError(path, "write error");
}

// A recording's samples in order, one next() at a time, as a sensor hands them out.
class ImuReplay {
 public:
  explicit ImuReplay(std::vector<ImuSample> samples) : samples_(std::move(samples)) {}
  explicit ImuReplay(const std::filesystem::path& path) : ImuReplay(read_imu_csv(path)) {}

  std::optional<ImuSample> next() {
    if (next_ >= samples_.size()) return std::nullopt;
    return samples_[next_++];
  }
  // The next sample's time without taking it; nullopt at the end.
  [[nodiscard]] std::optional<double> peek_time() const {
    if (next_ >= samples_.size()) return std::nullopt;
    return samples_[next_].timestamp;
  }
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  [[nodiscard]] const std::vector<ImuSample>& samples() const { return samples_; }

 private:
  std::vector<ImuSample> samples_;
  std::size_t next_ = 0;
};

}  // namespace otrack
