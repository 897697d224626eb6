#pragma once
// A learned box detector's model: HOG features (Dalal and Triggs, as OpenCV's
// HOGDescriptor computes them) scored by a linear SVM, the detector PoTE learns from
// annotated boxes for tools without markers. otrack-train-detector writes it
// (tracking/hog_training.hpp), HogBoxDetector reads it (tracking/hog_detector.hpp).
//
// The file is OpenCV FileStorage YAML:
//
//   otrack_hog_model: 1
//   window: [64, 64]        # the window the SVM scores, pixels (of the shrunk frame)
//   cell: 8                 # HOG cell side; blocks are 2x2 cells, one cell apart
//   bins: 9
//   image_scale: 0.42       # frames are shrunk by this before the window slides
//   min_score: 0.0          # SVM margin above which a window is a detection
//   detector: [...]         # the SVM's weights, one per HOG feature, then its bias

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>

#include <otrack/io/errors.hpp>

namespace otrack {

struct HogModel {
  cv::Size window{64, 64};
  int cell = 8;
  int bins = 9;
  double image_scale = 1.0;
  double min_score = 0.0;
  std::vector<float> detector;  // HOGDescriptor::setSVMDetector's layout: weights, then the bias

  [[nodiscard]] cv::HOGDescriptor descriptor() const {
    return cv::HOGDescriptor(window, cv::Size(2 * cell, 2 * cell), cv::Size(cell, cell), cv::Size(cell, cell), bins);
  }
  // 0 for a window under two cells (HOG's block), which no model has (hog_model_problem).
  [[nodiscard]] std::size_t feature_count() const {
    if (cell < 2 || window.width < 2 * cell || window.height < 2 * cell || window.width % cell != 0 ||
        window.height % cell != 0)
      return 0;
    return descriptor().getDescriptorSize();
  }
};

// What is wrong with a model, as (key, problem); empty if nothing is.
inline std::optional<std::pair<std::string, std::string>> hog_model_problem(const HogModel& m) {
  using P = std::pair<std::string, std::string>;
  if (m.cell < 2 || m.bins < 2) return P{"cell", "and bins must be at least 2"};
  if (m.window.width < 2 * m.cell || m.window.height < 2 * m.cell || m.window.width % m.cell != 0 ||
      m.window.height % m.cell != 0)
    return P{"window", "must be at least two cells (" + std::to_string(2 * m.cell) + " px) on each side and a whole number of cells"};
  if (!(m.image_scale >= 1e-3 && m.image_scale <= 100.0)) return P{"image_scale", "must be between 0.001 and 100"};
  if (!std::isfinite(m.min_score)) return P{"min_score", "must be a finite number"};
  if (m.detector.size() != m.feature_count() + 1)
    return P{"detector", "has " + std::to_string(m.detector.size()) + " numbers; the window, cell and bins need " +
                             std::to_string(m.feature_count() + 1)};
  for (const float v : m.detector)
    if (!std::isfinite(v)) return P{"detector", "holds a number that is not finite"};
  return std::nullopt;
}

inline void save_hog_model(const std::filesystem::path& path, const HogModel& m) {
  cv::FileStorage fs(path.string(), cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw FileError(path, "cannot open for writing");
  fs << "otrack_hog_model" << 1;
  fs << "window" << std::vector<int>{m.window.width, m.window.height};
  fs << "cell" << m.cell << "bins" << m.bins << "image_scale" << m.image_scale << "min_score" << m.min_score;
  fs << "detector" << m.detector;
}

inline HogModel load_hog_model(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw FileError(path, "no such file");
  cv::FileStorage fs;
  try {
    fs.open(path.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw FileError(path, std::string("not a model file OpenCV can read: ") + e.err);
  }
  if (!fs.isOpened()) throw FileError(path, "cannot open");
  if (fs["otrack_hog_model"].empty()) throw FileError(path, "otrack_hog_model", "missing: not an otrack HOG model");
  HogModel m;
  std::vector<int> window;
  fs["window"] >> window;
  if (window.size() != 2) throw FileError(path, "window", "expected [width, height]");
  m.window = {window[0], window[1]};
  fs["cell"] >> m.cell;
  fs["bins"] >> m.bins;
  fs["image_scale"] >> m.image_scale;
  fs["min_score"] >> m.min_score;
  fs["detector"] >> m.detector;
  if (const auto problem = hog_model_problem(m)) throw FileError(path, problem->first, problem->second);
  return m;
}

}  // namespace otrack
