#pragma once
// The metric summaries as JSON (nlohmann::json), for dashboards and regression tracking:
//
//   nlohmann::json j = accuracy.summary();   // found by argument-dependent lookup
//
// Lengths in mm, angles in degrees, times in s (latencies in ms), memory in MiB; a
// statistic with no value is null.

#include <cmath>

#include <nlohmann/json.hpp>

#include <otrack/metrics/accuracy.hpp>
#include <otrack/metrics/performance.hpp>
#include <otrack/metrics/statistics.hpp>
#include <otrack/metrics/timed.hpp>
#include <otrack/metrics/trajectory_errors.hpp>

namespace otrack {

namespace detail {
// A number, or null where there is none (NaN): what a JSON reader can tell apart.
inline nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace detail

inline void to_json(nlohmann::json& j, const SampleStats& s) {
  using detail::json_number;
  j = {{"count", s.count},
       {"mean", json_number(s.mean)},
       {"median", json_number(s.median)},
       {"p95", json_number(s.p95)},
       {"max", json_number(s.max)},
       {"rms", json_number(s.rms)},
       {"min", json_number(s.min)},
       {"stddev", json_number(s.stddev)}};
}

inline void to_json(nlohmann::json& j, const JitterSummary& s) {
  j = {{"segments", s.segments}, {"frames", s.frames}, {"tip_std_mm", detail::json_number(s.tip_std_mm)},
       {"worst_segment_mm", detail::json_number(s.worst_segment_mm)}};
}

inline void to_json(nlohmann::json& j, const AccuracySummary& a) {
  j = {{"frames", a.frames},
       {"frames_with_truth", a.frames_with_truth},
       {"tracked", a.tracked},
       {"tracked_without_truth", a.tracked_without_truth},
       {"translation_mm", a.translation_mm},
       {"rotation_deg", a.rotation_deg},
       {"tip_mm", a.tip_mm},
       {"reprojection_px", a.reprojection_px},
       {"visible_frames", a.visible_frames},
       {"detected", a.detected},
       {"correct", a.correct},
       {"detection_rate", detail::json_number(a.detection_rate)},
       {"correct_rate", detail::json_number(a.correct_rate)},
       {"partial_frames", a.partial_frames},
       {"partial_poses", a.partial_poses},
       {"partial_worst_tip_mm", detail::json_number(a.partial_worst_tip_mm)},
       {"unseen_frames", a.unseen_frames},
       {"unseen_lost", a.unseen_lost},
       {"false_poses", a.false_poses},
       {"false_unseen", a.false_unseen},
       {"false_far", a.false_far},
       {"jitter", a.jitter},
       {"bounds",
        {{"tool", a.options.tool},
         {"false_translation_mm", a.options.false_translation_mm},
         {"false_rotation_deg", a.options.false_rotation_deg},
         {"still_tolerance_mm", a.options.still_tolerance_mm}}}};
}

inline void to_json(nlohmann::json& j, const StageTiming& s) { j = {{"name", s.name}, {"duration_ms", s.duration_ms}}; }

inline void to_json(nlohmann::json& j, const ProcessSample& s) {
  j = {{"time_s", s.time_s},
       {"cpu_percent", detail::json_number(s.cpu_percent)},
       {"rss_mib", detail::json_number(s.rss_mib)}};
}

inline void to_json(nlohmann::json& j, const PerformanceSummary& p) {
  j = {{"frames", p.frames},
       {"seconds", p.seconds},
       {"fps", detail::json_number(p.fps)},
       {"latency_ms", p.latency_ms},
       {"stages", p.stages},
       {"cpu_percent", detail::json_number(p.cpu_percent)},
       {"cpu_cores", p.cpu_cores},
       {"cpu_percent_samples", p.cpu_percent_samples},
       {"peak_rss_mib", detail::json_number(p.peak_rss_mib)},
       {"samples", p.samples}};
}

inline void to_json(nlohmann::json& j, const TrajectoryErrors& e) {
  j = {{"estimate_poses", e.estimate_poses},
       {"truth_poses", e.truth_poses},
       {"matched", e.matched},
       {"max_dt_s", e.options.association.max_dt},
       {"offset_s", e.options.association.offset},
       {"dt_s", e.dt_s},
       {"translation_mm", e.translation_mm},
       {"rotation_deg", e.rotation_deg},
       {"tip_mm", e.tip_mm}};
  if (e.options.tip_tool) {
    const Eigen::Vector3d& t = *e.options.tip_tool;
    j["tip_tool_mm"] = {t.x(), t.y(), t.z()};
  } else {
    j["tip_tool_mm"] = nullptr;
  }
}

inline void to_json(nlohmann::json& j, const BoundCheck& c) {
  j = {{"flag", bound_flag(c.bound)},
       {"error", std::string(to_string(c.bound.error))},
       {"statistic", std::string(to_string(c.bound.statistic))},
       {"limit", c.bound.limit},
       {"value", detail::json_number(c.value)},
       {"broken", c.broken},
       {"message", c.message}};
}

}  // namespace otrack
