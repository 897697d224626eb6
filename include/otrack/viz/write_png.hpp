#pragma once
// Writes an image as PNG, making its folder; a failure is an exception that names the file,
// not a silent false from cv::imwrite.

#include <filesystem>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace otrack {

inline void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  if (image.empty()) throw std::runtime_error("otrack::write_png: " + path.string() + ": the image is empty");
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("otrack::write_png: " + path.string() + ": " + e.what());
  }
  if (!ok) throw std::runtime_error("otrack::write_png: " + path.string() + ": cannot write the file");
}

}  // namespace otrack
