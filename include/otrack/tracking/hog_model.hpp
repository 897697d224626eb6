#pragma once
// A learned box detector's model: HOG features (Dalal and Triggs, as OpenCV's
// HOGDescriptor computes them) scored by linear SVMs, the detector PoTE learns from
// annotated boxes for tools without markers. otrack-train-detector writes it
// (tracking/hog_training.hpp), HogBoxDetector reads it (tracking/hog_detector.hpp).
//
// A model is a mixture of components, as PoTE's deformable part models are: each is one
// window with its own SVM, trained on the boxes of one range of aspects. A tool that turns
// changes its box's aspect (the instrument's runs from 2.5 to 1.1), and one window can
// only find the boxes shaped like it.
//
// The file is OpenCV FileStorage YAML:
//
//   otrack_hog_model: 2
//   cell: 8                   # HOG cell side; blocks are 2x2 cells, one cell apart
//   bins: 9
//   components:
//     - window: [128, 64]     # the window this SVM scores, pixels (of the shrunk frame)
//       image_scale: 0.42     # frames are shrunk by this before the window slides
//       min_score: 0.0        # SVM margin above which a window is a detection
//       detector: [...]       # the SVM's weights, one per HOG feature, then its bias
//     - ...
//
// Version 1 files (one component: window, image_scale, min_score and detector at the top
// level) are read as a one-component model.

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>

#include <otrack/io/errors.hpp>

namespace otrack {

struct HogComponent {
  cv::Size window{64, 64};
  double image_scale = 1.0;
  double min_score = 0.0;
  std::vector<float> detector;  // HOGDescriptor::setSVMDetector's layout: weights, then the bias
};

struct HogModel {
  int cell = 8;
  int bins = 9;
  std::vector<HogComponent> components;

  [[nodiscard]] cv::HOGDescriptor descriptor(const HogComponent& c) const {
    return cv::HOGDescriptor(c.window, cv::Size(2 * cell, 2 * cell), cv::Size(cell, cell), cv::Size(cell, cell), bins);
  }
  [[nodiscard]] bool fits_window(cv::Size window) const {
    return cell >= 2 && window.width >= 2 * cell && window.height >= 2 * cell && window.width % cell == 0 &&
           window.height % cell == 0;
  }
  // 0 for a window HOG cannot take (under two cells, or not a whole number of them).
  [[nodiscard]] std::size_t feature_count(const HogComponent& c) const {
    return fits_window(c.window) ? descriptor(c).getDescriptorSize() : 0;
  }
};

// What is wrong with a model, as (key, problem); empty if nothing is. `flat`: the keys of a
// version 1 file (one component, its keys at the top level).
inline std::optional<std::pair<std::string, std::string>> hog_model_problem(const HogModel& m, bool flat = false) {
  using P = std::pair<std::string, std::string>;
  if (m.cell < 2 || m.bins < 2) return P{"cell", "and bins must be at least 2"};
  if (m.components.empty()) return P{"components", "holds none: a model needs at least one window"};
  for (std::size_t i = 0; i < m.components.size(); ++i) {
    const HogComponent& c = m.components[i];
    const std::string at = flat ? std::string{} : "components[" + std::to_string(i) + "].";
    if (!m.fits_window(c.window))
      return P{at + "window", "must be at least two cells (" + std::to_string(2 * m.cell) +
                                  " px) on each side and a whole number of cells"};
    if (!(c.image_scale >= 1e-3 && c.image_scale <= 100.0)) return P{at + "image_scale", "must be between 0.001 and 100"};
    if (!std::isfinite(c.min_score)) return P{at + "min_score", "must be a finite number"};
    if (c.detector.size() != m.feature_count(c) + 1)
      return P{at + "detector", "has " + std::to_string(c.detector.size()) + " numbers; the window, cell and bins need " +
                                    std::to_string(m.feature_count(c) + 1)};
    for (const float v : c.detector)
      if (!std::isfinite(v)) return P{at + "detector", "holds a number that is not finite"};
  }
  return std::nullopt;
}

inline void save_hog_model(const std::filesystem::path& path, const HogModel& m) {
  cv::FileStorage fs(path.string(), cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw FileError(path, "cannot open for writing");
  fs << "otrack_hog_model" << 2;
  fs << "cell" << m.cell << "bins" << m.bins;
  fs << "components" << "[";
  for (const HogComponent& c : m.components) {
    fs << "{";
    fs << "window" << std::vector<int>{c.window.width, c.window.height};
    fs << "image_scale" << c.image_scale << "min_score" << c.min_score;
    fs << "detector" << c.detector;
    fs << "}";
  }
  fs << "]";
}

namespace detail {

inline HogComponent read_hog_component(const cv::FileNode& n, const std::filesystem::path& path, const std::string& at) {
  HogComponent c;
  std::vector<int> window;
  n["window"] >> window;
  if (window.size() != 2) throw FileError(path, at + "window", "expected [width, height]");
  c.window = {window[0], window[1]};
  n["image_scale"] >> c.image_scale;
  n["min_score"] >> c.min_score;
  n["detector"] >> c.detector;
  return c;
}

}  // namespace detail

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
  const int version = static_cast<int>(fs["otrack_hog_model"]);
  if (version != 1 && version != 2)
    throw FileError(path, "otrack_hog_model", "version " + std::to_string(version) + " is not one this otrack reads (1, 2)");
  HogModel m;
  fs["cell"] >> m.cell;
  fs["bins"] >> m.bins;
  if (version == 1) {
    m.components.push_back(detail::read_hog_component(fs.root(), path, ""));
  } else {
    const cv::FileNode list = fs["components"];
    if (!list.isSeq()) throw FileError(path, "components", "expected a list of windows");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = "components[" + std::to_string(i) + "]";
      const cv::FileNode n = list[static_cast<int>(i)];
      if (!n.isMap()) throw FileError(path, at, "expected a map of window, image_scale, min_score and detector");
      m.components.push_back(detail::read_hog_component(n, path, at + "."));
    }
  }
  if (const auto problem = hog_model_problem(m, version == 1)) throw FileError(path, problem->first, problem->second);
  return m;
}

}  // namespace otrack
