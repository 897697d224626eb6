#pragma once
// What every chart shares: a white canvas, a plot area with "nice" ticks (1, 2, 5 x 10^n),
// a title, axis labels and a legend, drawn with OpenCV's own primitives (no plotting
// library: the PNGs must come out the same on a headless machine as on a desktop).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace otrack::detail {

inline constexpr int kChartFont = cv::FONT_HERSHEY_SIMPLEX;
inline constexpr double kChartFontScale = 0.45;
inline const cv::Scalar kChartInk{40, 40, 40};
inline const cv::Scalar kChartGrid{225, 225, 225};

// Colour-blind-safe colours (Okabe-Ito), BGR.
inline cv::Scalar series_color(std::size_t i) {
  static const std::array<cv::Scalar, 7> colors{cv::Scalar(178, 114, 0),  cv::Scalar(0, 94, 213),
                                                cv::Scalar(115, 158, 0),  cv::Scalar(167, 121, 204),
                                                cv::Scalar(0, 159, 230),  cv::Scalar(233, 180, 86),
                                                cv::Scalar(66, 228, 240)};
  return colors[i % colors.size()];
}

inline void put_text(cv::Mat& img, const std::string& text, cv::Point at, double scale = kChartFontScale,
                     const cv::Scalar& color = kChartInk, int thickness = 1) {
  cv::putText(img, text, at, kChartFont, scale, color, thickness, cv::LINE_AA);
}

inline cv::Size text_size(const std::string& text, double scale = kChartFontScale, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(text, kChartFont, scale, thickness, &baseline);
}

// A tick label: as few decimals as the step needs.
inline std::string tick_text(double v, double step) {
  const int decimals = step >= 1.0 ? 0 : std::min(6, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < 1e-12 * step ? 0.0 : v);
  return buf;
}

struct Ticks {
  double lo = 0.0, hi = 1.0, step = 0.2;  // lo and hi rounded out to whole steps
  std::vector<double> values;
};

// About `target` ticks spanning [lo, hi], on a 1-2-5 step.
inline Ticks nice_ticks(double lo, double hi, int target = 5) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    lo = 0.0;
    hi = 1.0;
  }
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo < 1e-12) {
    const double pad = std::abs(lo) > 1e-12 ? 0.1 * std::abs(lo) : 1.0;
    lo -= pad;
    hi += pad;
  }
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
  Ticks t;
  t.step = step;
  t.lo = std::floor(lo / step + 1e-9) * step;
  t.hi = std::ceil(hi / step - 1e-9) * step;
  for (double v = t.lo; v <= t.hi + 0.5 * step; v += step) t.values.push_back(v);
  return t;
}

// A plot area and the data ranges it shows: data -> pixel.
struct PlotArea {
  cv::Rect rect;
  Ticks x, y;
  [[nodiscard]] double px(double v) const {
    return rect.x + (v - x.lo) / (x.hi - x.lo) * rect.width;
  }
  [[nodiscard]] double py(double v) const {
    return rect.y + rect.height - (v - y.lo) / (y.hi - y.lo) * rect.height;
  }
  [[nodiscard]] cv::Point point(double vx, double vy) const {
    return {static_cast<int>(std::lround(px(vx))), static_cast<int>(std::lround(py(vy)))};
  }
};

// Title, grid, ticks and axis labels around `area` (its rect set by the caller).
inline void draw_axes(cv::Mat& img, const PlotArea& area, const std::string& title, const std::string& x_label,
                      const std::string& y_label) {
  const cv::Rect& r = area.rect;
  for (const double v : area.y.values) {
    const int y = area.point(area.x.lo, v).y;
    cv::line(img, {r.x, y}, {r.x + r.width, y}, kChartGrid, 1);
    const std::string t = tick_text(v, area.y.step);
    put_text(img, t, {r.x - 6 - text_size(t).width, y + 5});
  }
  for (const double v : area.x.values) {
    const int x = area.point(v, area.y.lo).x;
    cv::line(img, {x, r.y}, {x, r.y + r.height}, kChartGrid, 1);
    const std::string t = tick_text(v, area.x.step);
    put_text(img, t, {x - text_size(t).width / 2, r.y + r.height + 18});
  }
  cv::rectangle(img, r, kChartInk, 1);
  put_text(img, title, {r.x, r.y - 32}, 0.6, kChartInk, 1);
  if (!x_label.empty()) put_text(img, x_label, {r.x + r.width - text_size(x_label).width, r.y + r.height + 36});
  if (!y_label.empty()) {
    // Upright text beside the axis would need rotation: the label goes above the ticks.
    put_text(img, y_label, {std::max(2, r.x - 50), r.y - 10});
  }
}

// One legend entry per name, in a row at the top right of the plot area.
inline void draw_legend(cv::Mat& img, const cv::Rect& area, const std::vector<std::string>& names) {
  int x = area.x + area.width;
  for (std::size_t i = names.size(); i-- > 0;) {
    if (names[i].empty()) continue;  // a placeholder that keeps the colours in step
    const int w = text_size(names[i]).width;
    x -= w + 28;
    const int y = area.y - 10;
    cv::rectangle(img, cv::Rect(x, y - 9, 16, 9), series_color(i), cv::FILLED);
    put_text(img, names[i], {x + 20, y});
  }
}

}  // namespace otrack::detail
