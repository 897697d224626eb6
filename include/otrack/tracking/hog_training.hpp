#pragma once
// Training the learned detector (tracking/hog_model.hpp) from images with annotated boxes:
//
// - positives: every box not cut by the image border, cropped and resized to the window;
// - negatives: random windows of the boxes' sizes that barely overlap any box (IoU < 0.2);
// - a linear SVM (OpenCV's ml::SVM) on their HOG features, then rounds of hard negatives:
//   what the detector finds in the training images that overlaps no box (IoU < 0.3) is
//   added to the negatives and the SVM trained again;
// - the window's aspect is the boxes' median, its short side 64 px (or options.window);
//   frames are scaled so that the smallest boxes (their 5th percentile) fill the window
//   (shrunk, as a rule; enlarged at most 4x for boxes smaller than the window).
//
// The model's min_score is the lower of the training positives' 5th percentile margin and
// the highest margin of any training negative under the final SVM (at least 0): above every
// negative it has seen, where that keeps 95 % of the positives.

#include <algorithm>
#include <cmath>
#include <cstddef>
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
  cv::Size window{0, 0};       // 0: from the boxes (aspect), 64 px on the short side
  int cell = 8;
  int negatives_per_image = 20;
  int hard_negative_rounds = 2;
  int hard_negatives_per_image = 10;
  double svm_c = 0.1;
  unsigned seed = 1;
};

struct HogTrainReport {
  std::size_t positives = 0, negatives = 0, hard_negatives = 0;
  double positive_score_p05 = 0.0;   // margins of the training positives, 5th percentile
  double negative_score_max = 0.0;   // the highest margin of a training negative (final SVM)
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

}  // namespace detail

inline HogModel train_hog_detector(std::span<const HogTrainingImage> images, HogTrainOptions options = {},
                                   HogTrainReport* report = nullptr) {
  std::vector<double> aspects, widths;
  for (const HogTrainingImage& im : images)
    for (const Box& b : im.boxes)
      if (detail::inside_image(b, im.image.size(), 2.0)) {
        aspects.push_back(b.w / b.h);
        widths.push_back(b.w);
      }
  if (aspects.size() < 5)
    throw std::invalid_argument("otrack::train_hog_detector: fewer than 5 boxes inside their images (" +
                                std::to_string(aspects.size()) + ")");
  HogModel model;
  model.cell = options.cell;
  if (options.window.width > 0 && options.window.height > 0) {
    model.window = options.window;
  } else {
    const double aspect = detail::percentile(aspects, 0.5);
    const auto round_to_cell = [&](double v) { return std::max(2, static_cast<int>(std::lround(v / model.cell))) * model.cell; };
    const int side = round_to_cell(64.0);
    model.window = aspect >= 1.0 ? cv::Size(round_to_cell(side * aspect), side) : cv::Size(side, round_to_cell(side / aspect));
  }
  if (model.cell < 2 || model.window.width < 2 * model.cell || model.window.height < 2 * model.cell ||
      model.window.width % model.cell != 0 || model.window.height % model.cell != 0)
    throw std::invalid_argument("otrack::train_hog_detector: the window (" + std::to_string(model.window.width) + "x" +
                                std::to_string(model.window.height) + ") must be at least two cells of " +
                                std::to_string(model.cell) + " px on each side and a whole number of cells");
  model.image_scale = std::min(4.0, model.window.width / detail::percentile(widths, 0.05));
  cv::HOGDescriptor hog = model.descriptor();
  const int features = static_cast<int>(hog.getDescriptorSize());

  cv::Mat samples(0, features, CV_32F);
  std::vector<int> labels;
  std::vector<float> descriptor;
  cv::Mat patch;
  const auto add = [&](const cv::Mat& grey, const Box& b, int label) {
    const cv::Rect r = box_pixels(b, grey.size());
    if (r.width < 4 || r.height < 4) return false;
    cv::resize(grey(r), patch, model.window, 0, 0, cv::INTER_AREA);
    hog.compute(patch, descriptor);
    samples.push_back(cv::Mat(1, features, CV_32F, descriptor.data()));
    labels.push_back(label);
    return true;
  };

  std::mt19937 rng(options.seed);
  std::vector<cv::Mat> greys;
  HogTrainReport r;
  for (const HogTrainingImage& im : images) {
    greys.push_back(detail::grey_of(im.image));
    const cv::Mat& grey = greys.back();
    for (const Box& b : im.boxes)
      if (detail::inside_image(b, grey.size(), 2.0) && add(grey, b, 1)) ++r.positives;
    std::uniform_int_distribution<std::size_t> pick(0, widths.size() - 1);
    for (int n = 0, tries = 0; n < options.negatives_per_image && tries < 50 * options.negatives_per_image; ++tries) {
      const double w = widths[pick(rng)] * std::uniform_real_distribution<double>(0.7, 1.4)(rng);
      const double h = w * model.window.height / model.window.width;
      if (w >= grey.cols || h >= grey.rows) continue;
      const Box c{std::uniform_real_distribution<double>(0.0, grey.cols - w)(rng),
                  std::uniform_real_distribution<double>(0.0, grey.rows - h)(rng), w, h};
      if (std::any_of(im.boxes.begin(), im.boxes.end(), [&](const Box& b) { return iou(b, c) >= 0.2; })) continue;
      if (!add(grey, c, -1)) continue;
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
    model.detector.assign(sv.ptr<float>(), sv.ptr<float>() + features);
    model.detector.push_back(static_cast<float>(-rho));
    double mean_pos = 0.0;
    int n_pos = 0;
    for (int i = 0; i < samples.rows; ++i)
      if (labels[static_cast<std::size_t>(i)] == 1) {
        mean_pos += samples.row(i).dot(cv::Mat(1, features, CV_32F, model.detector.data())) + model.detector.back();
        ++n_pos;
      }
    if (n_pos > 0 && mean_pos < 0.0)
      for (float& v : model.detector) v = -v;
  };
  train();

  const auto margins_of = [&](int label) {
    std::vector<double> m;
    const cv::Mat w(1, features, CV_32F, model.detector.data());
    for (int i = 0; i < samples.rows; ++i)
      if (labels[static_cast<std::size_t>(i)] == label) m.push_back(samples.row(i).dot(w) + model.detector.back());
    return m;
  };
  for (int round = 0; round < options.hard_negative_rounds; ++round) {
    model.min_score = 0.0;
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
  r.positive_score_p05 = detail::percentile(margins_of(1), 0.05);
  const std::vector<double> negatives = margins_of(-1);
  r.negative_score_max = *std::max_element(negatives.begin(), negatives.end());
  model.min_score = std::max(0.0, std::min(r.positive_score_p05, r.negative_score_max));
  if (report) *report = r;
  return model;
}

}  // namespace otrack
