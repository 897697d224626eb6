#pragma once
// The core of the otrack-evaluate program, as a function that tests can call: read an
// estimated and a ground-truth TUM trajectory, pair and compare them, print the statistics,
// check the bounds, optionally write JSON; the result is the program's exit code.
//
//   0  every bound holds (or none was given)
//   1  a bound is broken: each broken bound is named, with its flag, value and limit
//   2  bad input: a file missing or malformed (the message names file and line), or
//      options that contradict each other

#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <otrack/io/errors.hpp>
#include <otrack/io/tum_writer.hpp>
#include <otrack/metrics/summary_json.hpp>
#include <otrack/metrics/summary_table.hpp>
#include <otrack/metrics/trajectory_errors.hpp>

namespace otrack {

inline constexpr int kEvaluatePassed = 0;
inline constexpr int kEvaluateBoundsBroken = 1;
inline constexpr int kEvaluateBadInput = 2;

struct EvaluateConfig {
  std::filesystem::path estimate;  // TUM file
  std::filesystem::path truth;     // TUM file
  TrajectoryOptions options;       // max dt, offset, tip
  std::vector<ErrorBound> bounds;
  std::size_t min_matched = 0;     // fewer matched poses than this is a broken bound too
  std::filesystem::path json;      // write the results here (empty: do not)
};

// Runs an evaluation; prints the table to `out` and problems to `err`.
inline int run_evaluation(const EvaluateConfig& config, std::ostream& out, std::ostream& err) {
  constexpr const char* kName = "otrack-evaluate: ";
  for (const ErrorBound& b : config.bounds)
    if (b.error == ErrorKind::tip && !config.options.tip_tool) {
      err << kName << bound_flag(b) << " needs the tool tip: give --tip \"x y z\" (tool frame, mm)\n";
      return kEvaluateBadInput;
    }
  if (!(config.options.association.max_dt >= 0.0)) {
    err << kName << "--max-dt must be >= 0, got " << config.options.association.max_dt << '\n';
    return kEvaluateBadInput;
  }

  std::vector<TumPose> estimate, truth;
  try {
    estimate = read_tum(config.estimate);
    truth = read_tum(config.truth);
  } catch (const FileError& e) {
    err << kName << e.what() << '\n';
    return kEvaluateBadInput;
  }

  const TrajectoryErrors errors = compare_trajectories(estimate, truth, config.options);
  const std::vector<BoundCheck> checks = check_bounds(errors, config.bounds);
  bool passed = true;
  for (const BoundCheck& c : checks) passed = passed && !c.broken;
  const bool enough = errors.matched >= config.min_matched;
  passed = passed && enough;

  out << "estimate: " << config.estimate.string() << "\ntruth:    " << config.truth.string() << "\n\n";
  out << format_table(errors);
  if (!checks.empty() || config.min_matched > 0) {
    out << '\n';
    for (const BoundCheck& c : checks) out << (c.broken ? "FAIL  " : "ok    ") << c.message << '\n';
    if (config.min_matched > 0)
      out << (enough ? "ok    " : "FAIL  ") << "matched = " << errors.matched << (enough ? " >= " : " < ")
          << config.min_matched << " (--min-matched)\n";
  }

  if (!config.json.empty()) {
    nlohmann::json j = errors;
    j["estimate"] = config.estimate.string();
    j["truth"] = config.truth.string();
    j["bounds"] = checks;
    j["min_matched"] = config.min_matched;
    j["passed"] = passed;
    std::ofstream f(config.json);
    f << j.dump(2) << '\n';
    f.close();
    if (!f) {
      err << kName << FileError(config.json, "cannot write the JSON results").what() << '\n';
      return kEvaluateBadInput;
    }
  }

  if (!passed) {
    for (const BoundCheck& c : checks)
      if (c.broken) err << kName << "bound broken: " << c.message << '\n';
    if (!enough)
      err << kName << "bound broken: matched = " << errors.matched << " < " << config.min_matched
          << " (--min-matched)\n";
    return kEvaluateBoundsBroken;
  }
  return kEvaluatePassed;
}

}  // namespace otrack
