#pragma once
// Training the learned detector (tracking/hog_model.hpp) from images with annotated boxes:
//
// - the boxes not cut by the image border, sorted by aspect, are split into `components`
//   equal shares, as DPM splits its positives (Felzenszwalb et al.; PoTE's detector): each
//   share trains one window of the model. Shares whose windows come out a cell apart or
//   less (aspects within about an eighth of each other) are one component;
// - per component: positives are its boxes, cropped and resized to its window; negatives
//   are random windows of its boxes' sizes that barely overlap any box (IoU < 0.2); a
//   linear SVM (OpenCV's ml::SVM) on their HOG features, then rounds of hard negatives:
//   what the component finds in the training images that overlaps no box (IoU < 0.3) is
//   added to its negatives and its SVM trained again;
// - a window's aspect is its boxes' median, its short side 64 px (or options.window, which
//   makes one component); frames are scaled so that its smallest boxes (their 5th
//   percentile) fill it (shrunk, as a rule; enlarged at most 4x for boxes smaller than it).
//
// A component's min_score is the lower of its positives' 5th percentile margin and the
// highest margin of any of its negatives under its final SVM (at least 0): above every
// negative it has seen, where that keeps 95 % of its positives.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <random>
#include <span>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ml.hpp>
#include <opencv2/objdetect.hpp>

#include <otrack/core/box.hpp>
#include <otrack/tracking/hog_detector.hpp>
#include <otrack/tracking/hog_model.hpp>

namespace otrack {

struct HogTrainingImage {
  cv::Mat image;           // BGR or grey
  std::vector<Box> boxes;  // every box of the tool in it (none: negatives only)
};

struct HogTrainOptions {
  cv::Size window{0, 0};       // 0: from the boxes (aspect), 64 px on the short side; set, one component
  int components = 0;          // windows, for equal shares of the boxes by aspect; 0: 3, or 1 with a fixed window
  int cell = 8;
  int negatives_per_image = 20;  // per component
  int hard_negative_rounds = 2;
  int hard_negatives_per_image = 10;
  double svm_c = 0.1;
  unsigned seed = 1;
};

struct HogComponentReport {
  double aspect_min = 0.0, aspect_max = 0.0;  // of its training boxes (w / h)
  std::size_t positives = 0, negatives = 0, hard_negatives = 0;
  double positive_score_p05 = 0.0;   // margins of its training positives, 5th percentile
  double negative_score_max = 0.0;   // the highest margin of one of its negatives (final SVM)
};

struct HogTrainReport {
  std::size_t positives = 0, negatives = 0, hard_negatives = 0;  // over all components
  std::vector<HogComponentReport> components;
};

namespace detail {

inline cv::Mat grey_of(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return g;
}

inline bool inside_image(const Box& b, const cv::Size& size, double margin) {
  return b.x >= margin && b.y >= margin && b.x + b.w <= size.width - margin && b.y + b.h <= size.height - margin;
}

inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}


struct HogPositive {
  std::size_t image;
  Box box;
  double aspect;
};

// One component: its SVM trained on its positives, against random and hard negatives.
inline HogComponent train_hog_component(const HogModel& mixture, cv::Size window, std::span<const HogPositive> positives,
                                        std::span<const HogTrainingImage> images, std::span<const cv::Mat> greys,
                                        const HogTrainOptions& options, std::mt19937& rng, HogComponentReport& r) {
  HogModel model{mixture.cell, mixture.bins, std::vector<HogComponent>(1)};
  HogComponent& c = model.components.front();
  c.window = window;
  std::vector<double> widths;
  for (const HogPositive& p : positives) widths.push_back(p.box.w);
  r.aspect_min = positives.front().aspect;
  r.aspect_max = positives.back().aspect;
  c.image_scale = std::min(4.0, c.window.width / percentile(widths, 0.05));
  cv::HOGDescriptor hog = model.descriptor(c);
  const int features = static_cast<int>(hog.getDescriptorSize());

  cv::Mat samples(0, features, CV_32F);
  std::vector<int> labels;
  std::vector<float> descriptor;
  cv::Mat patch;
  const auto add = [&](const cv::Mat& grey, const Box& b, int label) {
    const cv::Rect px = box_pixels(b, grey.size());
    if (px.width < 4 || px.height < 4) return false;
    cv::resize(grey(px), patch, c.window, 0, 0, cv::INTER_AREA);
    hog.compute(patch, descriptor);
    samples.push_back(cv::Mat(1, features, CV_32F, descriptor.data()));
    labels.push_back(label);
    return true;
  };

  for (const HogPositive& p : positives)
    if (add(greys[p.image], p.box, 1)) ++r.positives;
  std::uniform_int_distribution<std::size_t> pick(0, widths.size() - 1);
  for (std::size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& grey = greys[i];
    for (int n = 0, tries = 0; n < options.negatives_per_image && tries < 50 * options.negatives_per_image; ++tries) {
      const double w = widths[pick(rng)] * std::uniform_real_distribution<double>(0.7, 1.4)(rng);
      const double h = w * c.window.height / c.window.width;
      if (w >= grey.cols || h >= grey.rows) continue;
      const Box b{std::uniform_real_distribution<double>(0.0, grey.cols - w)(rng),
                  std::uniform_real_distribution<double>(0.0, grey.rows - h)(rng), w, h};
      if (std::any_of(images[i].boxes.begin(), images[i].boxes.end(), [&](const Box& t) { return iou(t, b) >= 0.2; }))
        continue;
      if (!add(grey, b, -1)) continue;
      ++r.negatives;
      ++n;
    }
  }
  if (r.negatives == 0) throw std::invalid_argument("otrack::train_hog_detector: no room for a negative in any image");
  if (r.positives < 5) throw std::invalid_argument("otrack::train_hog_detector: fewer than 5 boxes of at least 4 px");

  const auto train = [&] {
    cv::Ptr<cv::ml::SVM> svm = cv::ml::SVM::create();
    svm->setType(cv::ml::SVM::C_SVC);
    svm->setKernel(cv::ml::SVM::LINEAR);
    svm->setC(options.svm_c);
    svm->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, 10000, 1e-6));
    svm->train(samples, cv::ml::ROW_SAMPLE, cv::Mat(labels, true));
    // A linear SVM keeps one compressed support vector w; its decision is w.x - rho, with
    // a sign that depends on the order OpenCV met the labels in: the detector is flipped
    // if the positives score below 0 on average, so that tools always score above it.
    const cv::Mat sv = svm->getSupportVectors();
    cv::Mat alpha, index;
    const double rho = svm->getDecisionFunction(0, alpha, index);
    c.detector.assign(sv.ptr<float>(), sv.ptr<float>() + features);
    c.detector.push_back(static_cast<float>(-rho));
    double mean_pos = 0.0;
    int n_pos = 0;
    for (int i = 0; i < samples.rows; ++i)
      if (labels[static_cast<std::size_t>(i)] == 1) {
        mean_pos += samples.row(i).dot(cv::Mat(1, features, CV_32F, c.detector.data())) + c.detector.back();
        ++n_pos;
      }
    if (n_pos > 0 && mean_pos < 0.0)
      for (float& v : c.detector) v = -v;
  };
  train();

  const auto margins_of = [&](int label) {
    std::vector<double> m;
    const cv::Mat w(1, features, CV_32F, c.detector.data());
    for (int i = 0; i < samples.rows; ++i)
      if (labels[static_cast<std::size_t>(i)] == label) m.push_back(samples.row(i).dot(w) + c.detector.back());
    return m;
  };
  for (int round = 0; round < options.hard_negative_rounds; ++round) {
    c.min_score = 0.0;
    HogDetector detector(model, HogDetectOptions{.min_score = 0.0});
    std::size_t added = 0;
    for (std::size_t i = 0; i < images.size(); ++i) {
      int n = 0;
      for (const ScoredBox& d : detector.detect(greys[i])) {
        if (n >= options.hard_negatives_per_image) break;
        if (std::any_of(images[i].boxes.begin(), images[i].boxes.end(), [&](const Box& b) { return iou(b, d.box) >= 0.3; }))
          continue;
        if (!add(greys[i], d.box, -1)) continue;
        ++n;
        ++added;
      }
    }
    r.hard_negatives += added;
    if (added == 0) break;
    train();
  }
  r.positive_score_p05 = percentile(margins_of(1), 0.05);
  const std::vector<double> negatives = margins_of(-1);
  r.negative_score_max = *std::max_element(negatives.begin(), negatives.end());
  c.min_score = std::max(0.0, std::min(r.positive_score_p05, r.negative_score_max));
  return c;
}

}  // namespace detail

inline HogModel train_hog_detector(std::span<const HogTrainingImage> images, HogTrainOptions options = {},
                                   HogTrainReport* report = nullptr) {
  if (options.cell < 2)
    throw std::invalid_argument("otrack::train_hog_detector: the cell must be at least 2 px (" + std::to_string(options.cell) + ")");
  if (options.components < 0)
    throw std::invalid_argument("otrack::train_hog_detector: components must be at least 1 (0: the default)");
  const bool fixed_window = options.window.width > 0 && options.window.height > 0;
  if (options.components == 0) options.components = fixed_window ? 1 : 3;
  if (fixed_window && options.components > 1)
    throw std::invalid_argument("otrack::train_hog_detector: a fixed window makes one component (components is " +
                                std::to_string(options.components) + ")");
  std::vector<detail::HogPositive> positives;
  for (std::size_t i = 0; i < images.size(); ++i)
    for (const Box& b : images[i].boxes)
      if (detail::inside_image(b, images[i].image.size(), 2.0)) positives.push_back({i, b, b.w / b.h});
  if (positives.size() < 5)
    throw std::invalid_argument("otrack::train_hog_detector: fewer than 5 boxes inside their images (" +
                                std::to_string(positives.size()) + ")");
  HogModel model;
  model.cell = options.cell;
  const auto round_to_cell = [&](double v) { return std::max(2, static_cast<int>(std::lround(v / model.cell))) * model.cell; };
  const auto window_of = [&](double aspect) {
    if (fixed_window) return options.window;
    const int side = round_to_cell(64.0);
    return aspect >= 1.0 ? cv::Size(round_to_cell(side * aspect), side) : cv::Size(side, round_to_cell(side / aspect));
  };
  if (fixed_window && !model.fits_window(options.window))
    throw std::invalid_argument("otrack::train_hog_detector: the window (" + std::to_string(options.window.width) + "x" +
                                std::to_string(options.window.height) + ") must be at least two cells of " +
                                std::to_string(model.cell) + " px on each side and a whole number of cells");

  // Equal shares of the boxes by aspect, each of at least 5 (fewer shares than asked for if
  // need be), then one component per window.
  std::stable_sort(positives.begin(), positives.end(),
                   [](const detail::HogPositive& a, const detail::HogPositive& b) { return a.aspect < b.aspect; });
  const std::size_t shares = std::min<std::size_t>(static_cast<std::size_t>(options.components), positives.size() / 5);
  std::vector<std::pair<std::size_t, std::size_t>> ranges;  // [begin, end) of positives
  std::vector<cv::Size> windows, firsts;  // a component's window, and that of its first share
  const auto median_window = [&](std::size_t begin, std::size_t end) {
    return window_of(positives[begin + (end - begin) / 2].aspect);  // the median (the upper of two)
  };
  for (std::size_t k = 0; k < shares; ++k) {
    const std::size_t begin = positives.size() * k / shares, end = positives.size() * (k + 1) / shares;
    const cv::Size w = median_window(begin, end);
    // Windows a cell apart or less score nearly the same shapes (aspects within about an
    // eighth): one component, its window from the merged boxes, at half the detection cost.
    // (Compared with the component's first share, so that merges do not chain.)
    if (!firsts.empty() && std::abs(firsts.back().width - w.width) <= model.cell &&
        std::abs(firsts.back().height - w.height) <= model.cell) {
      ranges.back().second = end;
      windows.back() = median_window(ranges.back().first, end);
    } else {
      ranges.emplace_back(begin, end);
      windows.push_back(w);
      firsts.push_back(w);
    }
  }

  std::vector<cv::Mat> greys;
  for (const HogTrainingImage& im : images) greys.push_back(detail::grey_of(im.image));
  std::mt19937 rng(options.seed);
  HogTrainReport r;
  for (std::size_t k = 0; k < ranges.size(); ++k) {
    const std::span<const detail::HogPositive> share(positives.data() + ranges[k].first, ranges[k].second - ranges[k].first);
    HogComponentReport cr;
    model.components.push_back(detail::train_hog_component(model, windows[k], share, images, greys, options, rng, cr));
    r.positives += cr.positives;
    r.negatives += cr.negatives;
    r.hard_negatives += cr.hard_negatives;
    r.components.push_back(cr);
  }
  if (report) *report = r;
  return model;
}

}  // namespace otrack
