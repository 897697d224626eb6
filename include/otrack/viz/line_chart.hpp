#pragma once
// A line chart as an image: several series over a shared x axis (time, frame number), each
// in its own colour with a legend. A NaN y value is a gap (a lost frame is not zero error).
//
//   otrack::LineChart chart{.title = "tip error", .x_label = "frame", .y_label = "mm"};
//   chart.series.push_back({"fused", xs, ys});
//   otrack::write_png("error.png", otrack::render_line_chart(chart));

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/viz/detail/chart_axes.hpp>

namespace otrack {

struct Series {
  std::string name{};
  std::vector<double> x{}, y{};  // same length; NaN y: no value there
};

struct LineChart {
  std::string title{};
  std::string x_label{};
  std::string y_label{};
  std::vector<Series> series{};
  std::optional<double> y_min = 0.0;  // start the y axis here (none: from the data)
  bool markers = false;               // a dot at every point (for short series)
};

inline constexpr int kChartWidth = 960;
inline constexpr int kChartHeight = 320;

// The chart on a white canvas of `size`. With no finite point, the axes and a note.
inline cv::Mat render_line_chart(const LineChart& chart, cv::Size size = {kChartWidth, kChartHeight}) {
  cv::Mat img(size, CV_8UC3, cv::Scalar(255, 255, 255));
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double x_lo = kInf, x_hi = -kInf, y_lo = kInf, y_hi = -kInf;
  for (const Series& s : chart.series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
    }
  const bool any = x_lo <= x_hi;
  if (!any) {
    x_lo = y_lo = 0.0;
    x_hi = y_hi = 1.0;
  }
  if (chart.y_min) y_lo = std::min(*chart.y_min, y_lo);

  detail::PlotArea area;
  area.x = detail::nice_ticks(x_lo, x_hi, 8);
  area.y = detail::nice_ticks(y_lo, y_hi, 4);
  area.rect = cv::Rect(70, 56, std::max(10, size.width - 70 - 24), std::max(10, size.height - 56 - 44));
  detail::draw_axes(img, area, chart.title, chart.x_label, chart.y_label);

  std::vector<std::string> names;
  cv::Mat plot = img(area.rect);  // lines clipped to the plot area
  const cv::Point offset = area.rect.tl();
  for (std::size_t k = 0; k < chart.series.size(); ++k) {
    const Series& s = chart.series[k];
    names.push_back(s.name);
    const cv::Scalar color = detail::series_color(k);
    std::vector<cv::Point> run;  // a stretch of finite points, drawn as one polyline
    const auto flush = [&] {
      if (run.size() >= 2) cv::polylines(plot, run, false, color, 2, cv::LINE_AA);
      else if (run.size() == 1) cv::circle(plot, run[0], 2, color, cv::FILLED, cv::LINE_AA);
      run.clear();
    };
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        flush();
        continue;
      }
      const cv::Point p = area.point(s.x[i], s.y[i]) - offset;
      run.push_back(p);
      if (chart.markers) cv::circle(plot, p, 3, color, cv::FILLED, cv::LINE_AA);
    }
    flush();
  }
  detail::draw_legend(img, area.rect, names);
  if (!any) detail::put_text(img, "(no data)", {area.rect.x + 10, area.rect.y + 24});
  return img;
}

// Charts one above the other, as one image (MOTT's Fig. 14: FPS, CPU and memory panels).
inline cv::Mat stack_vertically(const std::vector<cv::Mat>& panels) {
  cv::Mat out;
  if (panels.empty()) return out;
  cv::vconcat(panels, out);
  return out;
}

}  // namespace otrack
