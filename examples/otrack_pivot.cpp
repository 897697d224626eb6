// otrack-pivot: the tip of a tool from a recording of it pivoting about its tip.
//
//   otrack-track ... --tum pivot.tum      # record while rocking the tool in a divot
//   otrack-pivot --tum pivot.tum
//
// Prints the tip in the tool frame (the `tip:` line of the tool file), the pivot point in the
// camera frame, the RMS residual (how far the tip moved while it should have stood still)
// and how much the poses rotated. Refuses (exit code 3) when they rotated too little to pin
// the tip down.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <otrack/calib/pivot.hpp>
#include <otrack/io/tum_writer.hpp>

int main(int argc, char** argv) {
  CLI::App app{"otrack-pivot: tool tip calibration from poses pivoting about the tip"};
  std::string tum;
  bool no_reject = false;
  otrack::PivotOptions options;
  app.add_option("--tum", tum, "poses T_camera_tool (TUM: timestamp tx ty tz qx qy qz qw, mm)")->required()->check(CLI::ExistingFile);
  app.add_option("--min-spread", options.min_rotation_spread_deg,
                 "refuse below this rotation spread, deg (default 15; 0 accepts anything)");
  app.add_option("--outlier-factor", options.outlier_factor, "drop poses above this x the median residual (default 3)");
  app.add_option("--outlier-floor", options.outlier_floor_mm, "... and above this residual in mm (default 0.1)");
  app.add_flag("--no-reject", no_reject, "use every pose (no outlier rejection)");
  CLI11_PARSE(app, argc, argv);
  options.reject_outliers = !no_reject;

  try {
    const std::vector<otrack::TumPose> trajectory = otrack::read_tum(tum);
    std::vector<Eigen::Isometry3d> poses;
    for (const auto& p : trajectory) poses.push_back(p.T);
    std::printf("%s: %zu poses\n", tum.c_str(), poses.size());

    otrack::PivotResult r;
    try {
      r = otrack::pivot_calibrate(poses, options);
    } catch (const otrack::CalibrationError& e) {
      std::fprintf(stderr, "otrack-pivot: %s\n", e.what());
      return 3;
    }
    std::printf("tip (tool frame):     [%.3f, %.3f, %.3f] mm\n", r.tip_tool.x(), r.tip_tool.y(), r.tip_tool.z());
    std::printf("pivot (camera frame): [%.3f, %.3f, %.3f] mm\n", r.pivot_ref.x(), r.pivot_ref.y(), r.pivot_ref.z());
    std::printf("RMS residual %.3f mm (max %.3f mm) over %zu poses; rotation spread %.1f deg\n", r.rms_mm,
                r.max_residual_mm, r.used_poses, r.rotation_spread_deg);
    if (!r.rejected.empty()) {
      std::printf("rejected %zu poses as outliers, at t =", r.rejected.size());
      for (std::size_t i = 0; i < r.rejected.size() && i < 20; ++i)
        std::printf(" %.3f (%.2f mm)", trajectory[r.rejected[i]].timestamp, r.residuals_mm[r.rejected[i]]);
      std::printf("%s\n", r.rejected.size() > 20 ? " ..." : "");
    }
    std::printf("for the tool file:\ntip: [%.3f, %.3f, %.3f]\n", r.tip_tool.x(), r.tip_tool.y(), r.tip_tool.z());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-pivot: %s\n", e.what());
    return 2;
  }
  return 0;
}
