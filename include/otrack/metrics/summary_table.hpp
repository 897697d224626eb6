#pragma once
// The metric summaries as plain-text tables with aligned columns, for a terminal or a log.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <otrack/metrics/accuracy.hpp>
#include <otrack/metrics/detail/text_table.hpp>
#include <otrack/metrics/performance.hpp>
#include <otrack/metrics/statistics.hpp>
#include <otrack/metrics/trajectory_errors.hpp>

namespace otrack {

namespace detail {

inline std::vector<std::string> stats_row(std::string name, const SampleStats& s, int decimals) {
  return {std::move(name),
          std::to_string(s.count),
          fixed_text(s.mean, decimals),
          fixed_text(s.median, decimals),
          fixed_text(s.p95, decimals),
          fixed_text(s.max, decimals),
          fixed_text(s.rms, decimals)};
}

inline TextTable stats_table(std::string title) {
  return TextTable({std::move(title), "count", "mean", "median", "p95", "max", "rms"});
}

inline std::string count_text(std::uint64_t n) { return std::to_string(n); }

inline std::string percent_text(double share) {
  return std::isnan(share) ? std::string("-") : concat(fixed_text(100.0 * share, 1), " %");
}

// "name ......... value" lines: names padded to one width.
inline std::string key_values(const std::vector<std::pair<std::string, std::string>>& rows) {
  std::size_t w = 0;
  for (const auto& r : rows) w = std::max(w, r.first.size());
  std::string out;
  for (const auto& r : rows) {
    out += r.first;
    out.append(w + 2 - r.first.size(), ' ');
    out += r.second;
    out += '\n';
  }
  return out;
}

}  // namespace detail

inline std::string format_table(const AccuracySummary& a) {
  using namespace detail;
  TextTable t = stats_table("accuracy");
  t.add(stats_row("translation [mm]", a.translation_mm, 4));
  t.add(stats_row("rotation [deg]", a.rotation_deg, 4));
  t.add(stats_row("tip [mm]", a.tip_mm, 4));
  t.add(stats_row("reprojection [px]", a.reprojection_px, 3));
  std::string out = t.str();
  out += '\n';
  const std::string jitter =
      a.jitter.frames == 0
          ? std::string("- (no still segment with tracked frames)")
          : concat(fixed_text(a.jitter.tip_std_mm, 4), " mm (worst segment ", fixed_text(a.jitter.worst_segment_mm, 4),
                   " mm; ", std::to_string(a.jitter.segments), " still segments, ", std::to_string(a.jitter.frames),
                   " frames)");
  out += key_values({
      {"frames", concat(count_text(a.frames), " (", count_text(a.frames_with_truth), " with truth, ",
                        count_text(a.tracked), " tracked)")},
      {"fully visible", count_text(a.visible_frames)},
      {"detection rate", concat(percent_text(a.detection_rate), " (", count_text(a.detected), " tracked)")},
      {"correct rate", concat(percent_text(a.correct_rate), " (", count_text(a.correct), " within bounds)")},
      {"false poses", concat(count_text(a.false_poses), " (", count_text(a.false_far), " beyond ",
                             general_text(a.options.false_translation_mm), " mm / ", general_text(a.options.false_rotation_deg),
                             " deg, ", count_text(a.false_unseen), " while unseen)")},
      {"partly visible", a.partial_poses == 0
                             ? concat(count_text(a.partial_frames), " (no pose)")
                             : concat(count_text(a.partial_frames), " (", count_text(a.partial_poses), " tracked, worst tip ",
                                      fixed_text(a.partial_worst_tip_mm, 3), " mm)")},
      {"unseen", concat(count_text(a.unseen_frames), " (", count_text(a.unseen_lost), " reported lost)")},
      {"jitter (tip std)", jitter},
  });
  if (a.tracked_without_truth > 0)
    out += key_values({{"unscored", concat(count_text(a.tracked_without_truth), " tracked frames without truth")}});
  return out;
}

inline std::string format_table(const PerformanceSummary& p) {
  using namespace detail;
  std::string out = key_values({
      {"frames", concat(count_text(p.frames), " in ", fixed_text(p.seconds, 3), " s")},
      {"fps", fixed_text(p.fps, 1)},
      {"cpu", concat(fixed_text(p.cpu_percent, 1), " % of one core (", std::to_string(p.cpu_cores),
                     " cores; samples median ", fixed_text(p.cpu_percent_samples.median, 1), " %, max ",
                     fixed_text(p.cpu_percent_samples.max, 1), " %)")},
      {"peak rss", concat(fixed_text(p.peak_rss_mib, 1), " MiB (", std::to_string(p.samples.size()), " samples)")},
  });
  out += '\n';
  TextTable t = stats_table("latency [ms]");
  t.add(stats_row("frame (arrival to sink)", p.latency_ms, 3));
  for (const StageTiming& s : p.stages) t.add(stats_row(concat("  ", s.name.empty() ? "(stage)" : s.name), s.duration_ms, 3));
  out += t.str();
  return out;
}

inline std::string format_table(const TrajectoryErrors& e) {
  using namespace detail;
  std::string out = key_values({
      {"estimate poses", count_text(e.estimate_poses)},
      {"truth poses", count_text(e.truth_poses)},
      {"matched", concat(count_text(e.matched), " (max dt ", general_text(e.options.association.max_dt), " s",
                         e.options.association.offset != 0.0
                             ? concat(", offset ", general_text(e.options.association.offset), " s")
                             : std::string(),
                         ")")},
  });
  out += '\n';
  TextTable t = stats_table("error");
  t.add(stats_row("translation [mm]", e.translation_mm, 4));
  t.add(stats_row("rotation [deg]", e.rotation_deg, 4));
  if (e.options.tip_tool) t.add(stats_row("tip [mm]", e.tip_mm, 4));
  out += t.str();
  return out;
}

}  // namespace otrack
