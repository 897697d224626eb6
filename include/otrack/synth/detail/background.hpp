#pragma once
// The static part of a synthetic frame: a background with clutter, prepared once.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/core/tool.hpp>
#include <otrack/synth/detail/random.hpp>
#include <otrack/synth/scene.hpp>

namespace otrack::detail {

// Smooth value noise in three octaves around a mid grey, with a faint tint: enough
// structure that a detector cannot rely on a flat background, and far from any saturated
// marker colour.
inline cv::Mat textured_background(int width, int height, std::uint64_t seed) {
  Rng rng(seed);
  // Built at half size and enlarged: the texture is smooth, and a quarter of the pixels
  // keeps construction fast.
  const int w = std::max(2, width / 2), h = std::max(2, height / 2);
  cv::Mat acc(h, w, CV_32FC3, cv::Scalar::all(95.0));
  struct Octave {
    int cell;  // half-size pixels between random nodes
    double luma, tint;
  };
  for (const Octave& o : {Octave{80, 40.0, 8.0}, Octave{20, 14.0, 3.0}, Octave{6, 5.0, 1.5}}) {
    cv::Mat grid(h / o.cell + 3, w / o.cell + 3, CV_32FC3);
    for (int y = 0; y < grid.rows; ++y)
      for (int x = 0; x < grid.cols; ++x) {
        const double l = rng.uniform(-o.luma, o.luma);
        auto& px = grid.at<cv::Vec3f>(y, x);
        for (int c = 0; c < 3; ++c) px[c] = static_cast<float>(l + rng.uniform(-o.tint, o.tint));
      }
    cv::Mat up;
    cv::resize(grid, up, cv::Size(w, h), 0.0, 0.0, cv::INTER_CUBIC);
    acc += up;
  }
  cv::Mat small, out;
  acc.convertTo(small, CV_8UC3);
  cv::resize(small, out, cv::Size(width, height), 0.0, 0.0, cv::INTER_LINEAR);
  return out;
}

inline cv::Mat load_background(const std::string& path, int width, int height) {
  cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) throw std::invalid_argument("otrack synth: cannot read background image '" + path + "'");
  if (img.cols != width || img.rows != height) {
    cv::Mat resized;
    cv::resize(img, resized, cv::Size(width, height), 0.0, 0.0, cv::INTER_AREA);
    img = resized;
  }
  return img;
}

// Pixels inside an HSV range, wrap-around hues (low H > high H) included.
inline cv::Mat in_hsv_range(const cv::Mat& hsv, const HsvRange& r) {
  cv::Mat mask;
  if (r.low[0] <= r.high[0]) {
    cv::inRange(hsv, cv::Scalar(r.low[0], r.low[1], r.low[2]), cv::Scalar(r.high[0], r.high[1], r.high[2]),
                mask);
  } else {
    cv::Mat a, b;
    cv::inRange(hsv, cv::Scalar(r.low[0], r.low[1], r.low[2]), cv::Scalar(179, r.high[1], r.high[2]), a);
    cv::inRange(hsv, cv::Scalar(0, r.low[1], r.low[2]), cv::Scalar(r.high[0], r.high[1], r.high[2]), b);
    mask = a | b;
  }
  return mask;
}

// Greys out background pixels that a tool's colour threshold would take for a marker:
// only the distractors, drawn afterwards, are meant to be in the marker colour.
inline void remove_marker_colours(cv::Mat& bgr, const std::vector<Tool>& tools) {
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  for (const Tool& t : tools)
    if (t.kind == MarkerKind::spheres)
      for (const HsvRange& c : sphere_colors(t.spheres).colors) bgr.setTo(cv::Scalar::all(95), in_hsv_range(hsv, c));
}

// Scale of the keep-out mask against the image (coarse is enough, and cheap to draw).
inline constexpr int kKeepOutScale = 4;

// Draws the distractors where the keep-out mask (1/kKeepOutScale of the image) is clear.
// A distractor that finds no room after a few hundred tries is left out.
inline void draw_distractors(cv::Mat& bgr, const Distractors& d, cv::Mat& keep_out, const cv::Scalar& colour,
                             std::uint64_t seed) {
  Rng rng(seed);
  const double h = bgr.rows;
  // outer: how much bigger than (len, wid) the drawing is (a rim).
  const auto place = [&](double len, double wid, double outer, const auto& draw) {
    for (int attempt = 0; attempt < 300; ++attempt) {
      const cv::RotatedRect rr(cv::Point2f(static_cast<float>(rng.uniform(0.0, bgr.cols)),
                                           static_cast<float>(rng.uniform(0.0, bgr.rows))),
                               cv::Size2f(static_cast<float>(len), static_cast<float>(wid)),
                               static_cast<float>(rng.uniform(0.0, 180.0)));
      const cv::Rect box =
          cv::RotatedRect(rr.center, rr.size * static_cast<float>(outer), rr.angle).boundingRect();
      const cv::Rect padded(box.x - 8, box.y - 8, box.width + 16, box.height + 16);
      if ((padded & cv::Rect(0, 0, bgr.cols, bgr.rows)) != padded) continue;
      const cv::Rect small(padded.x / kKeepOutScale, padded.y / kKeepOutScale,
                           padded.width / kKeepOutScale + 1, padded.height / kKeepOutScale + 1);
      const cv::Rect clipped = small & cv::Rect(0, 0, keep_out.cols, keep_out.rows);
      if (cv::countNonZero(keep_out(clipped)) > 0) continue;
      draw(rr);
      keep_out(clipped).setTo(255);
      return;
    }
  };
  const auto fill = [&](const cv::RotatedRect& rr, double scale, const cv::Scalar& c) {
    cv::Point2f p[4];
    cv::RotatedRect(rr.center, rr.size * static_cast<float>(scale), rr.angle).points(p);
    constexpr int kShift = 4;  // sub-pixel corners
    cv::Point q[4];
    for (int i = 0; i < 4; ++i)
      q[i] = cv::Point(cvRound(p[i].x * (1 << kShift)), cvRound(p[i].y * (1 << kShift)));
    cv::fillConvexPoly(bgr, q, 4, c, cv::LINE_AA, kShift);
  };
  for (int i = 0; i < d.color_bars; ++i)
    place(h * rng.uniform(0.12, 0.22), h * rng.uniform(0.010, 0.018), 1.0,
          [&](const cv::RotatedRect& rr) { fill(rr, 1.0, colour); });
  for (int i = 0; i < d.color_squares; ++i) {
    const double side = h * rng.uniform(0.12, 0.18);
    place(side, side, 1.0, [&](const cv::RotatedRect& rr) { fill(rr, 1.0, colour); });
  }
  for (int i = 0; i < d.black_squares; ++i) {
    const double side = h * rng.uniform(0.06, 0.12);
    const bool hollow = (i % 2) == 1;
    place(side, side, 1.4, [&](const cv::RotatedRect& rr) {
      fill(rr, 1.4, cv::Scalar::all(235));
      fill(rr, 1.0, cv::Scalar::all(20));
      if (hollow) fill(rr, 0.55, cv::Scalar::all(235));
    });
  }
}

}  // namespace otrack::detail
