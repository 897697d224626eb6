// otrack-evaluate: scores an estimated trajectory against ground truth, both TUM files
// (formats.md), the way evo's APE does (poses paired by nearest timestamp, no alignment),
// and fails when bounds given on the command line are broken, so a CI job can guard a
// tracker's accuracy:
//
//   otrack-evaluate --estimate est.tum --truth groundtruth.tum --tip "0 -120 0"
//                   --max-tip-median 0.25 --max-tip-p95 0.6 --json scores.json
//
// Exit codes: 0 passed, 1 a bound broken, 2 bad input. The work is otrack::run_evaluation
// (metrics/evaluate.hpp); this file only reads the command line.

#include <array>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include <otrack/metrics/evaluate.hpp>

int main(int argc, char** argv) {
  CLI::App app{"Compare an estimated TUM trajectory with ground truth (no alignment); "
               "exit 1 if a bound is broken, 2 on bad input."};
  app.set_version_flag("--version", "otrack-evaluate 0.1");
  otrack::EvaluateConfig config;
  std::string estimate, truth, tip, json;
  app.add_option("--estimate,-e", estimate, "estimated trajectory, TUM (T_camera_tool, mm)")->required();
  app.add_option("--truth,-t", truth, "ground-truth trajectory, TUM")->required();
  app.add_option("--max-dt", config.options.association.max_dt,
                 "farthest apart in time two paired poses may be, s")
      ->capture_default_str();
  app.add_option("--offset", config.options.association.offset, "added to every estimate timestamp first, s")
      ->capture_default_str();
  app.add_option("--tip", tip, "tool tip in the tool frame, mm: \"x y z\" (enables tip errors)");
  app.add_option("--min-matched", config.min_matched, "fail if fewer poses are matched");
  app.add_option("--json", json, "write the results as JSON to this file");

  // --max-<error>-<statistic>: one flag per bound, e.g. --max-tip-p95 0.6.
  constexpr std::array kErrors{otrack::ErrorKind::translation, otrack::ErrorKind::rotation, otrack::ErrorKind::tip};
  constexpr std::array kStats{otrack::StatisticKind::mean, otrack::StatisticKind::median, otrack::StatisticKind::p95,
                              otrack::StatisticKind::max, otrack::StatisticKind::rms};
  std::array<double, kErrors.size() * kStats.size()> limits{};
  std::array<CLI::Option*, limits.size()> given{};
  for (std::size_t e = 0; e < kErrors.size(); ++e)
    for (std::size_t s = 0; s < kStats.size(); ++s) {
      const std::size_t i = e * kStats.size() + s;
      const otrack::ErrorBound b{kErrors[e], kStats[s], 0.0};
      given[i] = app.add_option(otrack::bound_flag(b), limits[i],
                                otrack::detail::concat("fail if the ", otrack::to_string(b.error), " error's ",
                                                       otrack::to_string(b.statistic), " exceeds this, ",
                                                       otrack::error_unit(b.error)))
                     ->group("Bounds");
    }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "otrack-evaluate: " << e.what() << "\n(run with --help for the options)\n";
    return otrack::kEvaluateBadInput;
  }

  config.estimate = estimate;
  config.truth = truth;
  config.json = json;
  if (!tip.empty()) {
    std::istringstream in(tip);
    Eigen::Vector3d p;
    std::string rest;
    if (!(in >> p.x() >> p.y() >> p.z()) || (in >> rest)) {
      std::cerr << "otrack-evaluate: --tip needs three numbers \"x y z\" (mm), got \"" << tip << "\"\n";
      return otrack::kEvaluateBadInput;
    }
    config.options.tip_tool = p;
  }
  for (std::size_t e = 0; e < kErrors.size(); ++e)
    for (std::size_t s = 0; s < kStats.size(); ++s) {
      const std::size_t i = e * kStats.size() + s;
      if (given[i]->count() > 0) config.bounds.push_back({kErrors[e], kStats[s], limits[i]});
    }
  return otrack::run_evaluation(config, std::cout, std::cerr);
}
