#pragma once
// Finds a calibration board in an image: chessboard corners (findChessboardCorners, then
// cornerSubPix) or ChArUco corners (ArUco markers, then OpenCV's interpolation).
//
// Chessboard corners come back in a fixed order on the physical board, whatever the
// board's rotation in the image, whenever the board allows it (inner corners cols + rows
// odd, e.g. 9x6): corner 0 is the one whose inner square is dark. findChessboardCorners
// itself may start from either end, and a rig needs every camera to number one board the
// same way. ChArUco corners carry their ids and need no such care.

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/calib/board.hpp>
#include <otrack/calib/board_view.hpp>

namespace otrack {

struct BoardDetectionOptions {
  // Chessboard: cornerSubPix search window (the half-size OpenCV's calibration sample uses).
  int subpix_half_window = 11;
  // Chessboard: findChessboardCornersSB (sector-based, sub-pixel by itself) instead.
  bool sector_based = false;
  // Chessboard: findChessboardCorners' CALIB_CB_FAST_CHECK (quick reject of board-less images).
  bool fast_check = true;
  // ChArUco: fewest interpolated corners for a view to count as found.
  int min_charuco_corners = 6;
};

class BoardDetector {
 public:
  explicit BoardDetector(CalibrationBoard board, BoardDetectionOptions options = {})
      : board_(std::move(board)), options_(options) {
    check_board(board_);
    if (const auto* c = std::get_if<CharucoBoard>(&board_)) {
      dictionary_ = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(c->dictionary));
      charuco_ = cv::aruco::CharucoBoard::create(c->squares_x, c->squares_y, static_cast<float>(c->square_mm),
                                                 static_cast<float>(c->marker_mm), dictionary_);
      parameters_ = cv::aruco::DetectorParameters::create();
    }
  }

  // Detects the board in a grey or BGR image. Never throws for a board that is not there:
  // the view comes back with found == false.
  [[nodiscard]] BoardView detect(const cv::Mat& image, std::string name = {}) const {
    BoardView view;
    view.name = std::move(name);
    view.image_width = image.cols;
    view.image_height = image.rows;
    if (image.empty()) return view;
    cv::Mat gray;
    if (image.channels() == 1)
      gray = image;
    else
      cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U);
    if (const auto* c = std::get_if<Chessboard>(&board_))
      detect_chessboard(gray, *c, view);
    else
      detect_charuco(gray, view);
    return view;
  }

  [[nodiscard]] const CalibrationBoard& board() const { return board_; }

 private:
  void detect_chessboard(const cv::Mat& gray, const Chessboard& c, BoardView& view) const {
    const cv::Size pattern(c.cols, c.rows);
    std::vector<cv::Point2f> corners;
    bool found = false;
    if (options_.sector_based) {
      found = cv::findChessboardCornersSB(gray, pattern, corners, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE);
    } else {
      int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
      if (options_.fast_check) flags |= cv::CALIB_CB_FAST_CHECK;
      found = cv::findChessboardCorners(gray, pattern, corners, flags);
      if (found) {
        const int w = options_.subpix_half_window;
        cv::cornerSubPix(gray, corners, cv::Size(w, w), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-4));
      }
    }
    if (!found || corners.size() != static_cast<std::size_t>(c.cols * c.rows)) return;
    if ((c.cols + c.rows) % 2 == 1 && first_square_is_light(gray, corners, c.cols)) std::reverse(corners.begin(), corners.end());
    view.found = true;
    view.image_points = std::move(corners);
    for (int id = 0; id < c.cols * c.rows; ++id) {
      view.ids.push_back(id);
      view.object_points.push_back(board_corner(board_, id));
    }
  }

  // Compares the square inside corners 0, 1, cols, cols+1 with the one at the other end:
  // with cols + rows odd they have opposite colours, so the order can be told apart.
  static bool first_square_is_light(const cv::Mat& gray, const std::vector<cv::Point2f>& p, int cols) {
    const std::size_t n = p.size(), w = static_cast<std::size_t>(cols);
    const cv::Point2f first = (p[0] + p[1] + p[w] + p[w + 1]) * 0.25f;
    const cv::Point2f last = (p[n - 1] + p[n - 2] + p[n - 1 - w] + p[n - 2 - w]) * 0.25f;
    const double side = std::min(cv::norm(p[1] - p[0]), cv::norm(p[n - 1] - p[n - 2]));
    const int r = std::max(1, static_cast<int>(side * 0.2));
    return mean_around(gray, first, r) > mean_around(gray, last, r);
  }

  static double mean_around(const cv::Mat& gray, cv::Point2f centre, int r) {
    const int x = static_cast<int>(std::lround(centre.x)), y = static_cast<int>(std::lround(centre.y));
    const cv::Rect box = cv::Rect(x - r, y - r, 2 * r + 1, 2 * r + 1) & cv::Rect(0, 0, gray.cols, gray.rows);
    if (box.area() == 0) return 0.0;
    return cv::mean(gray(box))[0];
  }

  void detect_charuco(const cv::Mat& gray, BoardView& view) const {
    std::vector<std::vector<cv::Point2f>> marker_corners, rejected;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(gray, dictionary_, marker_corners, marker_ids, parameters_, rejected);
    if (marker_ids.empty()) return;
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, charuco_, corners, ids);
    if (static_cast<int>(ids.size()) < std::max(4, options_.min_charuco_corners)) return;
    refine_saddles(gray, marker_corners, corners);
    // Corners on one line give no homography: such a view only misleads calibrateCamera.
    if (cv::aruco::testCharucoCornersCollinear(charuco_, ids)) return;
    view.found = true;
    view.ids = std::move(ids);
    view.image_points = std::move(corners);
    for (int id : view.ids) view.object_points.push_back(charuco_->chessboardCorners[static_cast<std::size_t>(id)]);
  }

  // The ChArUco corners refined again, in the image's own coordinates (pixel centres at
  // integers, as cornerSubPix, projectPoints and calibrateCamera have them). OpenCV 4.5.4 to
  // 4.12 return them shifted by +0.5 px in x and y (opencv_contrib#3024, opencv#25539), which
  // a calibration turns into a principal point half a pixel off, and a rig's poses into a
  // ~1 mrad tilt. cornerSubPix converges to the saddle from either start, so this is
  // right with and without the shift. The window stays clear of the markers: its half-size
  // is 0.7 x the distance to the nearest marker corner less 1 px (so the marker's edges stay
  // outside it; OpenCV's own window, nearer, leaves ~0.1 px of error next to the markers
  // where this leaves ~0.06), at most half the corner spacing, 1 to 10 px.
  static void refine_saddles(const cv::Mat& gray, const std::vector<std::vector<cv::Point2f>>& markers,
                             std::vector<cv::Point2f>& corners) {
    const auto dist = [](cv::Point2f a, cv::Point2f b) { return std::hypot(a.x - b.x, a.y - b.y); };
    for (std::size_t i = 0; i < corners.size(); ++i) {
      float nearest = 1e9f;
      for (const auto& m : markers)
        for (const cv::Point2f& p : m) nearest = std::min(nearest, dist(p, corners[i]) * 0.7071f - 1.0f);
      for (std::size_t j = 0; j < corners.size(); ++j)
        if (j != i) nearest = std::min(nearest, 0.5f * dist(corners[j], corners[i]));
      const int half = std::clamp(static_cast<int>(nearest), 1, 10);
      std::vector<cv::Point2f> one{corners[i]};
      cv::cornerSubPix(gray, one, cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-3));
      corners[i] = one[0];
    }
  }

  CalibrationBoard board_;
  BoardDetectionOptions options_;
  cv::Ptr<cv::aruco::Dictionary> dictionary_;
  cv::Ptr<cv::aruco::CharucoBoard> charuco_;
  cv::Ptr<cv::aruco::DetectorParameters> parameters_;
};

}  // namespace otrack
