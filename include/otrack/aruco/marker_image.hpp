#pragma once
// Printable ArUco markers: a marker, a tool's markers or a board, at a given DPI, each with
// its white quiet zone (the detector needs white around the black square).

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>

#include <otrack/core/tool.hpp>
#include <otrack/io/aruco_dictionary.hpp>

namespace otrack {

// Pixels for a length in millimetres at `dpi` dots per inch.
inline int mm_to_px(double mm, double dpi) { return static_cast<int>(std::lround(mm * dpi / 25.4)); }

// One marker: the black square `size_mm` wide, inside a white rim `quiet_zone_mm` wide.
// At the printer's true DPI the black square prints at size_mm (to within a dot).
inline cv::Mat marker_image(const std::string& dictionary, int id, double size_mm, double dpi, double quiet_zone_mm) {
  const int dict_id = aruco_dictionary_id(dictionary);
  if (id < 0 || id >= aruco_dictionary_size(dict_id))
    throw std::invalid_argument("otrack::marker_image: id " + std::to_string(id) + " is not in " + dictionary);
  const auto dict = cv::aruco::getPredefinedDictionary(dict_id);
  const int side = mm_to_px(size_mm, dpi);
  if (side < dict->markerSize + 2)
    throw std::invalid_argument("otrack::marker_image: " + std::to_string(size_mm) + " mm at " + std::to_string(dpi) +
                                " dpi is too small for " + dictionary);
  cv::Mat black;
  cv::aruco::drawMarker(dict, id, side, black, 1);
  const int pad = std::max(0, mm_to_px(quiet_zone_mm, dpi));
  cv::Mat out;
  cv::copyMakeBorder(black, out, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(255));
  return out;
}

inline cv::Mat marker_image(const ArucoMarker& m, double dpi, double quiet_zone_mm) {
  return marker_image(m.dictionary, m.id, m.size, dpi, quiet_zone_mm);
}

// A tool's markers side by side on one white sheet, `gap_mm` apart (cut them out and glue
// each where its T_tool_marker says).
inline cv::Mat tool_sheet(const Tool& tool, double dpi, double quiet_zone_mm, double gap_mm = 10.0) {
  if (tool.kind != MarkerKind::aruco || tool.aruco.empty())
    throw std::invalid_argument("otrack::tool_sheet: tool '" + tool.name + "' carries no ArUco marker");
  int width = 0, height = 0;
  const int gap = mm_to_px(gap_mm, dpi);
  std::vector<cv::Mat> parts;
  for (const ArucoMarker& m : tool.aruco) {
    parts.push_back(marker_image(m, dpi, quiet_zone_mm));
    width += parts.back().cols + (parts.size() > 1 ? gap : 0);
    height = std::max(height, parts.back().rows);
  }
  cv::Mat sheet(height, width, CV_8UC1, cv::Scalar(255));
  int x = 0;
  for (const cv::Mat& p : parts) {
    p.copyTo(sheet(cv::Rect(x, 0, p.cols, p.rows)));
    x += p.cols + gap;
  }
  return sheet;
}

// A rows x cols grid of consecutive ids from first_id, `gap_mm` of white between markers
// and `quiet_zone_mm` around the whole board.
inline cv::Mat board_image(const std::string& dictionary, int first_id, int rows, int cols, double size_mm,
                           double gap_mm, double dpi, double quiet_zone_mm) {
  if (rows < 1 || cols < 1) throw std::invalid_argument("otrack::board_image: rows and cols must be at least 1");
  const int side = mm_to_px(size_mm, dpi), gap = mm_to_px(gap_mm, dpi), pad = mm_to_px(quiet_zone_mm, dpi);
  cv::Mat board(2 * pad + rows * side + (rows - 1) * gap, 2 * pad + cols * side + (cols - 1) * gap, CV_8UC1,
                cv::Scalar(255));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const cv::Mat m = marker_image(dictionary, first_id + r * cols + c, size_mm, dpi, 0.0);
      m.copyTo(board(cv::Rect(pad + c * (side + gap), pad + r * (side + gap), m.cols, m.rows)));
    }
  return board;
}

}  // namespace otrack
