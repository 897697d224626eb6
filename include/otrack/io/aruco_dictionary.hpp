#pragma once
// The names of OpenCV's predefined ArUco dictionaries, as tool files spell them.
//
// Tool files name a dictionary by its cv::aruco enumerator ("DICT_4X4_50"), so that a
// user can copy the name from OpenCV's documentation; this maps it to the enum value and
// knows how many markers each dictionary holds (to check a marker id without loading the
// dictionary).

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

#include <opencv2/aruco/dictionary.hpp>

#include <otrack/io/errors.hpp>  // detail::concat

namespace otrack {

struct ArucoDictionaryInfo {
  std::string_view name;  // the cv::aruco enumerator's name
  int id;                 // cv::aruco::PREDEFINED_DICTIONARY_NAME value
  int size;               // number of markers: valid ids are 0 .. size-1
};

inline constexpr std::array<ArucoDictionaryInfo, 21> kArucoDictionaries{{
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50, 50},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100, 100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250, 250},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000, 1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50, 50},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100, 100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250, 250},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000, 1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50, 50},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100, 100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250, 250},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000, 1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50, 50},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100, 100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250, 250},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000, 1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL, 1024},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5, 30},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9, 35},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10, 2320},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11, 587},
}};

// The entry for a dictionary name, or nullptr if OpenCV has no such predefined dictionary.
constexpr const ArucoDictionaryInfo* find_aruco_dictionary(std::string_view name) {
  for (const auto& d : kArucoDictionaries)
    if (d.name == name) return &d;
  return nullptr;
}

// "DICT_4X4_50, DICT_4X4_100, ...": for error messages that tell the user what to write.
inline std::string aruco_dictionary_names() {
  std::string names;
  for (const auto& d : kArucoDictionaries) {
    if (!names.empty()) names += ", ";
    names += d.name;
  }
  return names;
}

// cv::aruco::PREDEFINED_DICTIONARY_NAME value of a dictionary name ("DICT_4X4_50" -> 0).
// Throws std::invalid_argument naming the valid names.
inline int aruco_dictionary_id(std::string_view name) {
  if (const auto* d = find_aruco_dictionary(name)) return d->id;
  throw std::invalid_argument(
      detail::concat("unknown ArUco dictionary '", name, "'; expected one of ", aruco_dictionary_names()));
}

// Number of markers in a predefined dictionary (by enum value), 0 if there is none.
constexpr int aruco_dictionary_size(int id) {
  for (const auto& d : kArucoDictionaries)
    if (d.id == id) return d.size;
  return 0;
}

}  // namespace otrack
