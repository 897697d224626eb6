#pragma once
// One image's worth of board corners: what a detector found and what the calibrations use.
// Views also come from elsewhere (a synthetic rig, another detector), so they are plain data.

#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace otrack {

struct BoardView {
  std::string name;  // image file or label, for progress and for naming rejected views
  int image_width = 0;
  int image_height = 0;
  bool found = false;                      // the board was detected (enough corners)
  std::vector<int> ids;                    // corner id on the board, one per point
  std::vector<cv::Point2f> image_points;   // pixels (pixel centres at integers, as OpenCV)
  std::vector<cv::Point3f> object_points;  // board frame, mm

  [[nodiscard]] std::size_t size() const { return image_points.size(); }
};

}  // namespace otrack
