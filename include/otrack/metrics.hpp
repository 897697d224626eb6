#pragma once
// Metric estimators: accuracy against ground truth, computational cost (FPS, latency per
// frame and per stage, CPU and memory), trajectory comparison with bounds, and summaries as
// tables and JSON. The JSON and evaluate headers need nlohmann/json; they are included here
// when it is available.

#include <otrack/metrics/accuracy.hpp>
#include <otrack/metrics/box_metrics.hpp>
#include <otrack/metrics/performance.hpp>
#include <otrack/metrics/pose_error.hpp>
#include <otrack/metrics/process_usage.hpp>
#include <otrack/metrics/statistics.hpp>
#include <otrack/metrics/summary_table.hpp>
#include <otrack/metrics/timed.hpp>
#include <otrack/metrics/trajectory_errors.hpp>
#include <otrack/metrics/truth.hpp>

#if __has_include(<nlohmann/json.hpp>)
#include <otrack/metrics/evaluate.hpp>
#include <otrack/metrics/summary_json.hpp>
#endif
