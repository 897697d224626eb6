#pragma once
// An ArUco marker as a texture on its plane: drawn once with cv::aruco::drawMarker at
// high resolution, with its white quiet zone, and sampled per ray.

#include <algorithm>
#include <cmath>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>

#include <otrack/core/tool.hpp>
#include <otrack/synth/scene.hpp>

namespace otrack::detail {

struct ArucoTexture {
  cv::Mat image;            // CV_8UC1: 0 black .. 255 white, quiet zone included
  double mm_per_px = 1.0;   // texel size on the marker
  double half = 0.0;        // half side of the texture, mm
  double cell_mm = 1.0;     // side of one code cell
  double black_half = 0.0;  // half side of the black square

  // Texel coordinates of marker-frame (u right, v up) millimetres: row 0 is the top edge,
  // at v = +half, so the corners land in OpenCV's detection order.
  [[nodiscard]] double col(double u) const { return (u + half) / mm_per_px - 0.5; }
  [[nodiscard]] double row(double v) const { return (half - v) / mm_per_px - 0.5; }

  // Bilinear, 0 (black) .. 1 (white).
  [[nodiscard]] double sample(double u, double v) const {
    const int n = image.cols;
    const double c = std::clamp(col(u), 0.0, n - 1.0), r = std::clamp(row(v), 0.0, n - 1.0);
    const int c0 = std::min(static_cast<int>(c), n - 2), r0 = std::min(static_cast<int>(r), n - 2);
    const double fc = c - c0, fr = r - r0;
    const std::uint8_t* a = image.ptr<std::uint8_t>(r0) + c0;
    const std::uint8_t* b = image.ptr<std::uint8_t>(r0 + 1) + c0;
    const double top = (1 - fc) * a[0] + fc * a[1];
    const double bottom = (1 - fc) * b[0] + fc * b[1];
    return ((1 - fr) * top + fr * bottom) * (1.0 / 255.0);
  }

  // Nearest texel is white: the class of a sample, used to tell whether a pixel is
  // crossed by a cell edge.
  [[nodiscard]] bool white_at(double u, double v) const {
    const int n = image.cols;
    const int c = std::clamp(static_cast<int>(std::floor(col(u) + 0.5)), 0, n - 1);
    const int r = std::clamp(static_cast<int>(std::floor(row(v) + 0.5)), 0, n - 1);
    return image.ptr<std::uint8_t>(r)[c] > 127;
  }
};

// Which cell of the marker's grid (extended over the quiet zone) holds (u, v): every cell is
// convex and of one colour, so a pixel block whose corners share a cell lies inside it.
inline int aruco_cell(const ArucoTexture& t, double u, double v) {
  const int c = static_cast<int>(std::floor((u + t.black_half) / t.cell_mm)) + 32;
  const int r = static_cast<int>(std::floor((t.black_half - v) / t.cell_mm)) + 32;
  return r * 128 + c;
}

inline ArucoTexture make_aruco_texture(const ArucoMarker& m, double quiet_zone_cells, int px_per_cell = 32) {
  const auto dict = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(m.dictionary));
  const int cells = dict->markerSize + 2;
  cv::Mat marker;
  cv::aruco::drawMarker(dict, m.id, cells * px_per_cell, marker, 1);
  const int pad = static_cast<int>(std::lround(quiet_zone_cells * px_per_cell));
  ArucoTexture tex;
  cv::copyMakeBorder(marker, tex.image, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(255));
  tex.mm_per_px = m.size / (cells * px_per_cell);
  tex.half = 0.5 * tex.image.cols * tex.mm_per_px;
  tex.cell_mm = m.size / cells;
  tex.black_half = 0.5 * m.size;
  return tex;
}

}  // namespace otrack::detail
