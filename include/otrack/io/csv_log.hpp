#pragma once
// The per-frame CSV log (formats.md): a sink stage that writes one row for every frame,
// tracked or not, so that a run can be audited frame by frame (how often lost, how far off,
// how slow). The columns are a contract; they are fixed:
//
//   frame,timestamp,status,tx,ty,tz,qx,qy,qz,qw,tip_x,tip_y,tip_z,markers,reprojection_px,latency_us
//
// frame = Stamp::sequence; status tracked, lost, or bad_frame (the source could not read the
// frame: a corrupt file, the wrong size; see the source's message); in a lost row the pose, tip and
// reprojection columns are empty (there is no pose to report), `markers` is the count the
// pose carries, and latency_us is the time from the frame's arrival to this row (empty if the
// frame carries no arrival time). Rows are flushed to the file at least once a second.
//
// A rig's log (CsvColumns::rig) has three more columns at the end,
//
//   ...,latency_us,cameras,fre_mm,tip_error_expected_mm
//
// the cameras that saw the markers used, the fiducial registration error and the tip's
// expected error (multiview/rig_spheres.hpp); the last two are empty in a lost row.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/core/concepts.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/io/detail/output_file.hpp>
#include <otrack/io/detail/unit_quaternion.hpp>

namespace otrack {

enum class CsvColumns : std::uint8_t { single_camera, rig };

class CsvLog {
 public:
  static constexpr const char* kHeader =
      "frame,timestamp,status,tx,ty,tz,qx,qy,qz,qw,tip_x,tip_y,tip_z,markers,reprojection_px,latency_us";
  static constexpr const char* kRigColumns = ",cameras,fre_mm,tip_error_expected_mm";

  // Opens (truncates) the file and writes the header; throws FileError if it cannot.
  explicit CsvLog(const std::filesystem::path& path, CsvColumns columns = CsvColumns::single_camera)
      : out_(path), rig_(columns == CsvColumns::rig) {
    std::FILE* f = out_.get(kName);
    out_.check(std::fputs(kHeader, f));
    if (rig_) out_.check(std::fputs(kRigColumns, f));
    out_.check(std::fputc('\n', f));
  }

  // Writes the row of one frame. Throws FileError if the write fails.
  void consume(const ToolPose& pose) {
    // Taken first, so that the latency does not include writing this row.
    const auto now = std::chrono::steady_clock::now();
    std::FILE* f = out_.get(kName);
    const bool tracked = pose.tracked();
    out_.check(std::fprintf(f, "%llu,%.6f,%s,", static_cast<unsigned long long>(pose.stamp.sequence),
                            pose.stamp.timestamp, tracked                      ? "tracked"
                            : pose.stamp.bad_frame ? "bad_frame"
                                                   : "lost"));
    if (tracked) {
      const Eigen::Vector3d t = pose.T_camera_tool.translation();
      const Eigen::Quaterniond q = detail::unit_quaternion(pose.T_camera_tool);
      const Eigen::Vector3d& tip = pose.tip_camera;
      out_.check(std::fprintf(f, "%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%.6f,%.6f,%.6f,%d,%.4f,", t.x(), t.y(), t.z(),
                              q.x(), q.y(), q.z(), q.w(), tip.x(), tip.y(), tip.z(), pose.markers_used,
                              pose.rms_reprojection_px));
    } else {
      out_.check(std::fprintf(f, ",,,,,,,,,,%d,,", pose.markers_used));
    }
    if (pose.stamp.arrival != std::chrono::steady_clock::time_point{}) {
      const auto us = std::chrono::duration_cast<std::chrono::microseconds>(now - pose.stamp.arrival).count();
      out_.check(std::fprintf(f, "%lld", static_cast<long long>(us)));
    }
    if (rig_) {
      if (tracked)
        out_.check(std::fprintf(f, ",%d,%.5f,%.5f", pose.cameras, pose.fre_mm, pose.tip_error_expected_mm));
      else
        out_.check(std::fprintf(f, ",%d,,", pose.cameras));
    }
    out_.check(std::fputc('\n', f));
    out_.after_write(now);
  }

  // Pushes buffered rows to the file (e.g. for a reader following it live).
  void flush() { out_.flush(); }
  // The pipeline's last phase: make everything written visible. Must not throw (it runs
  // while unwinding too); call close() to learn whether the data reached the file.
  void finalize() noexcept { out_.flush_noexcept(); }
  // Flushes and closes; throws FileError if a write failed.
  void close() { out_.close(); }

  [[nodiscard]] const std::filesystem::path& path() const noexcept { return out_.path(); }

 private:
  static constexpr const char* kName = "otrack::CsvLog";
  detail::OutputFile out_;
  bool rig_ = false;
};
static_assert(Sink<CsvLog, ToolPose>);
static_assert(std::is_nothrow_move_constructible_v<CsvLog> && !std::is_copy_constructible_v<CsvLog>);

}  // namespace otrack
