#pragma once
// Annotated boxes: the CSV a learned detector is trained from (otrack-train-detector) and
// the synthetic scenes write as their box truth (boxes.csv):
//
//   image,x,y,w,h
//   frames/frame_00000.png,812.40,301.75,196.20,161.10
//
// One row per box (an image may have several rows, or none: images listed nowhere are not
// read). x, y: the top-left corner; w, h: the size; pixels, finite. `image` is relative to
// the CSV's folder unless absolute. Errors name the file, the line and what is wrong.

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <otrack/core/box.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

struct AnnotatedBox {
  std::filesystem::path image;  // resolved against the CSV's folder
  Box box;
};

inline std::vector<AnnotatedBox> read_box_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open the box file");
  std::vector<AnnotatedBox> rows;
  std::string line;
  int number = 0;
  const std::filesystem::path folder = path.parent_path();
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (number == 1 && line.rfind("image,", 0) == 0) continue;  // the header
    const std::size_t comma = line.find(',');
    if (comma == std::string::npos || comma == 0)
      throw FileError(path, "", number, "expected image,x,y,w,h, got '" + line + "'");
    AnnotatedBox row;
    const std::filesystem::path image = line.substr(0, comma);
    row.image = image.is_absolute() ? image : folder / image;
    double v[4];
    const char* p = line.c_str() + comma + 1;
    for (int i = 0; i < 4; ++i) {
      while (*p == ' ') ++p;
      char* end = nullptr;
      v[i] = std::strtod(p, &end);
      while (end != p && *end == ' ') ++end;
      if (end == p || !std::isfinite(v[i]) || (i < 3 && *end != ',') || (i == 3 && *end != '\0'))
        throw FileError(path, "", number, "expected four finite numbers x,y,w,h after the image, got '" + line + "'");
      p = end + 1;
    }
    if (!(v[2] > 0.0) || !(v[3] > 0.0) || !(v[0] >= 0.0) || !(v[1] >= 0.0))
      throw FileError(path, "", number, "a box needs x, y >= 0 and w, h > 0, got '" + line + "'");
    row.box = Box{v[0], v[1], v[2], v[3]};
    rows.push_back(std::move(row));
  }
  return rows;
}

// The frame an annotated image is: the last number in its file name (frame_00012.png: 12;
// a video's frames.avi#12: 12), as the scenes and numbered recordings name them. Empty if
// the name holds no number.
inline std::optional<std::uint64_t> frame_number_of(const std::filesystem::path& image) {
  const std::string name = image.filename().string();
  const std::size_t hash = name.rfind('#');
  const std::string stem = hash != std::string::npos ? name.substr(hash + 1) : image.stem().string();
  const std::size_t end = stem.find_last_of("0123456789");
  if (end == std::string::npos) return std::nullopt;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (end - begin + 1 > 18) return std::nullopt;  // not a frame number (and would overflow)
  return std::stoull(stem.substr(begin, end - begin + 1));
}

}  // namespace otrack
