#pragma once
// The pictures of a comparison, as PNG files in one folder:
//
//   process_usage.png   FPS, CPU % and resident memory over time, a line per method
//                       (three panels, as MOTT's Fig. 14)
//   tracking_error.png  tip and rotation error per frame, a line per method (gaps: lost);
//                       only when the input has ground truth
//   stage_latency.png   median time per stage and method, whiskers at p95
//
// Each is also available as an image (process_usage_image, ...) to show or to test.

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <otrack/viz/bar_chart.hpp>
#include <otrack/viz/comparison.hpp>
#include <otrack/viz/line_chart.hpp>
#include <otrack/viz/write_png.hpp>

namespace otrack {

inline cv::Mat process_usage_image(const ComparisonReport& report, int width = kChartWidth) {
  LineChart fps{.title = "frames per second", .x_label = "time [s]", .y_label = "fps"};
  LineChart cpu{.title = "CPU (100 % = one core)", .x_label = "time [s]", .y_label = "%"};
  LineChart rss{.title = "resident memory", .x_label = "time [s]", .y_label = "MiB"};
  for (const MethodRun& m : report.methods) {
    Series f{m.name, {}, {}}, c{m.name, {}, {}}, r{m.name, {}, {}};
    for (const RatePoint& p : m.fps) {
      f.x.push_back(p.time_s);
      f.y.push_back(p.fps);
    }
    double prev_t = -1.0;
    for (const ProcessSample& s : m.performance.samples) {
      // CPU over a sliver of an interval (the run's last sample) is mostly clock-tick noise.
      if (s.time_s - prev_t >= 0.05) {
        c.x.push_back(s.time_s);
        c.y.push_back(s.cpu_percent);
      }
      prev_t = s.time_s;
      r.x.push_back(s.time_s);
      r.y.push_back(s.rss_mib);
    }
    fps.series.push_back(std::move(f));
    cpu.series.push_back(std::move(c));
    rss.series.push_back(std::move(r));
  }
  const cv::Size size(width, kChartHeight);
  return stack_vertically({render_line_chart(fps, size), render_line_chart(cpu, size), render_line_chart(rss, size)});
}

inline bool has_truth(const ComparisonReport& report) {
  for (const MethodRun& m : report.methods)
    if (m.accuracy) return true;
  return false;
}

inline constexpr int kErrorPanelHeight = 200;

// One panel per method, each on its own scale: a baseline off by centimetres must not
// flatten a method that is off by hundredths of a millimetre into the axis.
inline cv::Mat tracking_error_image(const ComparisonReport& report, int width = kChartWidth) {
  std::vector<cv::Mat> panels;
  for (std::size_t k = 0; k < report.methods.size(); ++k) {
    const MethodRun& m = report.methods[k];
    std::string title = "tip error per frame: " + m.name;
    if (m.accuracy)
      title += " (median " + detail::fixed_text(m.accuracy->tip_mm.median, 3) + " mm, p95 " +
               detail::fixed_text(m.accuracy->tip_mm.p95, 3) + " mm; gaps: lost)";
    LineChart tip{.title = title, .x_label = "frame", .y_label = "mm"};
    Series t{m.name, {}, {}};
    for (const FrameScore& s : m.scores) {
      t.x.push_back(static_cast<double>(s.sequence));
      t.y.push_back(s.tip_mm);
    }
    // Its own colour, as in the other plots: empty series before it take the earlier ones.
    for (std::size_t i = 0; i < k; ++i) tip.series.push_back({"", {}, {}});
    tip.series.push_back(std::move(t));
    panels.push_back(render_line_chart(tip, cv::Size(width, kErrorPanelHeight)));
  }
  return stack_vertically(panels);
}

inline cv::Mat stage_latency_image(const ComparisonReport& report, int width = kChartWidth) {
  BarChart chart{.title = "latency per stage: median, whisker at p95", .value_label = "ms per frame"};
  for (std::size_t k = 0; k < report.methods.size(); ++k) {
    const MethodRun& m = report.methods[k];
    chart.groups.push_back(m.name);
    for (const StageTiming& s : m.performance.stages)
      chart.bars.push_back({m.name + " / " + s.name, s.duration_ms.median, s.duration_ms.p95, k});
    chart.bars.push_back({m.name + " / frame (to metrics)", m.performance.latency_ms.median, m.performance.latency_ms.p95, k});
  }
  return render_bar_chart(chart, width);
}

// Writes the plots into `dir` (made if missing) and returns their paths (also kept in
// report.plots).
inline std::vector<std::string> write_comparison_plots(ComparisonReport& report, const std::filesystem::path& dir) {
  std::vector<std::string> written;
  const auto put = [&](const char* name, const cv::Mat& img) {
    const std::filesystem::path path = dir / name;
    write_png(path, img);
    written.push_back(path.string());
  };
  put("process_usage.png", process_usage_image(report));
  if (has_truth(report)) put("tracking_error.png", tracking_error_image(report));
  put("stage_latency.png", stage_latency_image(report));
  report.plots = written;
  return written;
}

}  // namespace otrack
