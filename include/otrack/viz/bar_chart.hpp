#pragma once
// A horizontal bar chart as an image: one labelled bar per row, coloured by its group (the
// method it belongs to), with an optional whisker (e.g. the p95 beside a median). Rows
// read top to bottom in the order given, so a method's stages stay together.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/viz/detail/chart_axes.hpp>

namespace otrack {

struct Bar {
  std::string label{};
  double value = 0.0;
  double whisker = std::numeric_limits<double>::quiet_NaN();  // NaN: none
  std::size_t group = 0;  // index into BarChart::groups (the colour)
};

struct BarChart {
  std::string title{};
  std::string value_label{};
  std::vector<std::string> groups{};  // legend, one colour each
  std::vector<Bar> bars{};
};

inline constexpr int kBarRowHeight = 26;

// The chart at `width`; its height follows from the number of bars.
inline cv::Mat render_bar_chart(const BarChart& chart, int width = 960) {
  int label_w = 60;
  for (const Bar& b : chart.bars) label_w = std::max(label_w, detail::text_size(b.label).width);
  label_w = std::min(label_w + 16, width / 2);
  const int rows = std::max<int>(1, static_cast<int>(chart.bars.size()));
  const int height = 56 + rows * kBarRowHeight + 48;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));

  double hi = 0.0;
  for (const Bar& b : chart.bars) {
    if (std::isfinite(b.value)) hi = std::max(hi, b.value);
    if (std::isfinite(b.whisker)) hi = std::max(hi, b.whisker);
  }
  detail::PlotArea area;
  area.x = detail::nice_ticks(0.0, hi > 0.0 ? hi : 1.0, 6);
  area.y = {0.0, static_cast<double>(rows), 1.0, {}};  // rows, no grid lines
  area.rect = cv::Rect(label_w, 56, std::max(10, width - label_w - 60), rows * kBarRowHeight);
  detail::draw_axes(img, area, chart.title, chart.value_label, "");

  for (std::size_t i = 0; i < chart.bars.size(); ++i) {
    const Bar& b = chart.bars[i];
    const int y0 = area.rect.y + static_cast<int>(i) * kBarRowHeight;
    const cv::Scalar color = detail::series_color(b.group);
    detail::put_text(img, b.label, {area.rect.x - 8 - detail::text_size(b.label).width, y0 + 18});
    if (!std::isfinite(b.value)) {
      detail::put_text(img, "-", {area.rect.x + 6, y0 + 18});
      continue;
    }
    const int x1 = static_cast<int>(std::lround(area.px(b.value)));
    cv::rectangle(img, cv::Rect(area.rect.x + 1, y0 + 5, std::max(1, x1 - area.rect.x), kBarRowHeight - 10), color,
                  cv::FILLED);
    int text_x = x1 + 6;
    if (std::isfinite(b.whisker)) {
      const int xw = static_cast<int>(std::lround(area.px(b.whisker)));
      const int ym = y0 + kBarRowHeight / 2;
      cv::line(img, {x1, ym}, {xw, ym}, detail::kChartInk, 1);
      cv::line(img, {xw, ym - 5}, {xw, ym + 5}, detail::kChartInk, 1);
      text_x = std::max(text_x, xw + 6);
    }
    detail::put_text(img, detail::tick_text(b.value, b.value >= 10 ? 1.0 : b.value >= 1 ? 0.01 : 0.001),
                     {text_x, y0 + 18});
  }
  detail::draw_legend(img, area.rect, chart.groups);
  if (chart.bars.empty()) detail::put_text(img, "(no data)", {area.rect.x + 10, area.rect.y + 18});
  return img;
}

}  // namespace otrack
