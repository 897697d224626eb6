#pragma once
// An axis-aligned box in the image (pixels): what a detector or a box tracker reports, and
// the overlap measure trackers are scored by (intersection over union, PASCAL's).

#include <algorithm>

namespace otrack {

struct Box {
  double x = 0.0, y = 0.0;  // top-left corner, pixels
  double w = 0.0, h = 0.0;  // width, height, pixels

  [[nodiscard]] double area() const { return std::max(0.0, w) * std::max(0.0, h); }
  [[nodiscard]] double cx() const { return x + 0.5 * w; }
  [[nodiscard]] double cy() const { return y + 0.5 * h; }
};

// Area of intersection over area of union; 0 for boxes that do not overlap or are empty.
inline double iou(const Box& a, const Box& b) {
  const double iw = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const double ih = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  if (iw <= 0.0 || ih <= 0.0) return 0.0;
  const double inter = iw * ih, uni = a.area() + b.area() - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

}  // namespace otrack
