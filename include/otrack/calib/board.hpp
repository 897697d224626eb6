#pragma once
// Calibration boards: what is printed, in millimetres.
//
// A chessboard is described by its inner corners (OpenCV's pattern size: the 9x6 board of
// OpenCV's samples has 10x7 squares); a ChArUco board by its squares, as
// cv::aruco::CharucoBoard::create takes them. Board frame: origin at the first corner,
// x along a row, y down the columns, z into the board (OpenCV's convention).

#include <string>
#include <variant>

#include <opencv2/core.hpp>

#include <otrack/calib/calibration_error.hpp>
#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

struct Chessboard {
  int cols = 9;             // inner corners along a row
  int rows = 6;             // inner corners along a column
  double square_mm = 25.0;  // side of one square
};

struct CharucoBoard {
  int squares_x = 5;
  int squares_y = 7;
  double square_mm = 40.0;
  double marker_mm = 20.0;                 // side of the black marker square
  std::string dictionary = "DICT_6X6_250";  // a cv::aruco predefined dictionary name
};

using CalibrationBoard = std::variant<Chessboard, CharucoBoard>;

// Throws CalibrationError if the board cannot exist (or cannot be detected: a square
// chessboard has no orientation, a ChArUco board needs markers from its dictionary).
inline void check_board(const CalibrationBoard& board) {
  if (const auto* c = std::get_if<Chessboard>(&board)) {
    if (c->cols < 2 || c->rows < 2)
      throw CalibrationError(detail::concat("chessboard: needs at least 2x2 inner corners, got ", std::to_string(c->cols),
                                            "x", std::to_string(c->rows)));
    if (!(c->square_mm > 0.0))
      throw CalibrationError(detail::concat("chessboard: square size must be > 0 mm, got ", detail::number_text(c->square_mm)));
    return;
  }
  const auto& b = std::get<CharucoBoard>(board);
  if (b.squares_x < 2 || b.squares_y < 2)
    throw CalibrationError(detail::concat("charuco: needs at least 2x2 squares, got ", std::to_string(b.squares_x), "x",
                                          std::to_string(b.squares_y)));
  if (!(b.square_mm > 0.0) || !(b.marker_mm > 0.0) || b.marker_mm >= b.square_mm)
    throw CalibrationError(detail::concat("charuco: needs 0 < marker < square, got square ", detail::number_text(b.square_mm),
                                          " mm, marker ", detail::number_text(b.marker_mm), " mm"));
  const ArucoDictionaryInfo* dict = find_aruco_dictionary(b.dictionary);
  if (dict == nullptr)
    throw CalibrationError(detail::concat("charuco: unknown dictionary '", b.dictionary, "'; expected one of ",
                                          aruco_dictionary_names()));
  // One marker in every other square.
  const int markers = (b.squares_x * b.squares_y) / 2;
  if (markers > dict->size)
    throw CalibrationError(detail::concat("charuco: a ", std::to_string(b.squares_x), "x", std::to_string(b.squares_y),
                                          " board needs ", std::to_string(markers), " markers, ", b.dictionary, " has ",
                                          std::to_string(dict->size)));
}

// Number of corners a full view of the board shows (chessboard corners / ChArUco corners).
inline int board_corner_count(const CalibrationBoard& board) {
  if (const auto* c = std::get_if<Chessboard>(&board)) return c->cols * c->rows;
  const auto& b = std::get<CharucoBoard>(board);
  return (b.squares_x - 1) * (b.squares_y - 1);
}

// The corner with id `id` in the board frame (mm). Chessboard ids run row by row; ChArUco
// ids are OpenCV's (also row by row over the inner corners).
inline cv::Point3f board_corner(const CalibrationBoard& board, int id) {
  if (const auto* c = std::get_if<Chessboard>(&board)) {
    const auto s = static_cast<float>(c->square_mm);
    return {static_cast<float>(id % c->cols) * s, static_cast<float>(id / c->cols) * s, 0.0f};
  }
  // Matches cv::aruco::CharucoBoard::create (OpenCV 4.6): corner (x, y) of the inner grid
  // is at ((x + 1) * square, (y + 1) * square).
  const auto& b = std::get<CharucoBoard>(board);
  const auto s = static_cast<float>(b.square_mm);
  const int inner = b.squares_x - 1;
  return {static_cast<float>(id % inner + 1) * s, static_cast<float>(id / inner + 1) * s, 0.0f};
}

// "chessboard 9x6 inner corners, 25 mm squares": for progress lines and files.
inline std::string describe(const CalibrationBoard& board) {
  if (const auto* c = std::get_if<Chessboard>(&board))
    return detail::concat("chessboard ", std::to_string(c->cols), "x", std::to_string(c->rows), " inner corners, ",
                          detail::number_text(c->square_mm), " mm squares");
  const auto& b = std::get<CharucoBoard>(board);
  return detail::concat("charuco ", std::to_string(b.squares_x), "x", std::to_string(b.squares_y), " squares, ",
                        detail::number_text(b.square_mm), " mm squares, ", detail::number_text(b.marker_mm),
                        " mm markers, ", b.dictionary);
}

}  // namespace otrack
