// otrack-train-detector: a learned box detector (HOG features, linear SVM) from images
// with annotated boxes, for tools without markers (PoTE's detector).
//
//   otrack-make-scene --preset spheres --background photo.jpg --out scene/   # or your own photos
//   otrack-train-detector --boxes scene/boxes.csv [more/boxes.csv ...] --out detector.yaml
//
// The box file is `image,x,y,w,h` (docs/formats.md), images relative to it. Prints what it
// trained on and how the model scores its own training boxes; the model file is read back
// by otrack::load_hog_model and the HogBoxDetector stage.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#pragma GCC diagnostic ignored "-Wnull-dereference"  // CLI11 under GCC 12 (see otrack_track.cpp)
#include <CLI/CLI.hpp>

#include <opencv2/imgcodecs.hpp>

#include <otrack/io/box_csv.hpp>
#include <otrack/io/errors.hpp>
#include <otrack/tracking/hog_detector.hpp>
#include <otrack/tracking/hog_model.hpp>
#include <otrack/tracking/hog_training.hpp>

int main(int argc, char** argv) {
  CLI::App app{"otrack-train-detector: a HOG + linear SVM box detector from annotated images"};
  std::vector<std::string> boxes;
  std::string out;
  std::vector<int> window;
  otrack::HogTrainOptions options;
  app.add_option("--boxes", boxes, "annotated boxes, CSV image,x,y,w,h (images relative to the file); several files train one model")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out, "the model file to write (YAML)")->required();
  app.add_option("--window", window,
                 "one window for all the boxes, width height in pixels (default: each component's boxes' aspect, 64 on the "
                 "short side)")
      ->expected(2);
  app.add_option("--components", options.components,
                 "windows, each for an equal share of the boxes sorted by aspect (default 3; 1 with --window)")
      ->check(CLI::Range(1, 8));
  app.add_option("--cell", options.cell, "HOG cell side, px (default 8)")->check(CLI::Range(2, 64));
  app.add_option("--negatives", options.negatives_per_image, "random negatives per image (default 20)")->check(CLI::Range(0, 1000));
  app.add_option("--hard-rounds", options.hard_negative_rounds, "rounds of hard negatives (default 2)")->check(CLI::Range(0, 10));
  app.add_option("--c", options.svm_c, "the SVM's C (default 0.1)")->check(CLI::PositiveNumber);
  app.add_option("--seed", options.seed, "for the random negatives (default 1)");
  CLI11_PARSE(app, argc, argv);
  if (window.size() == 2) {
    if (window[0] < 2 * options.cell || window[1] < 2 * options.cell || window[0] % options.cell != 0 ||
        window[1] % options.cell != 0) {
      std::fprintf(stderr, "otrack-train-detector: --window needs sides of at least two cells (%d px) that the cell divides\n",
                   2 * options.cell);
      return 2;
    }
    options.window = {window[0], window[1]};
    if (options.components > 1) {
      std::fprintf(stderr, "otrack-train-detector: --window gives one window; it does not go with --components %d\n",
                   options.components);
      return 2;
    }
  }

  try {
    // One training image per image file, with every box any of the box files gives it: an
    // image listed twice with part of its boxes each would take the others for background.
    std::map<std::string, std::pair<std::vector<otrack::Box>, std::string>> by_image;  // boxes, a file listing it
    std::size_t listed = 0;
    for (const std::string& file : boxes) {
      const std::vector<otrack::AnnotatedBox> rows = otrack::read_box_csv(file);
      listed += rows.size();
      for (const auto& r : rows) {
        auto& [list, listed_in] = by_image[std::filesystem::weakly_canonical(r.image).string()];
        list.push_back(r.box);
        listed_in = file;
      }
      std::printf("%s: %zu boxes\n", file.c_str(), rows.size());
    }
    std::vector<otrack::HogTrainingImage> images;
    for (const auto& [path, entry] : by_image) {
      otrack::HogTrainingImage im;
      im.image = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (im.image.empty()) throw otrack::FileError(path, "cannot read this image (listed in " + entry.second + ")");
      im.boxes = entry.first;
      images.push_back(std::move(im));
    }
    std::printf("%zu boxes in %zu images\n", listed, images.size());
    otrack::HogTrainReport report;
    const otrack::HogModel model = otrack::train_hog_detector(images, options, &report);
    otrack::save_hog_model(out, model);

    // How the model finds its own training boxes (an upper bound on what to expect elsewhere).
    otrack::HogDetector detector(model);
    std::size_t found = 0, extra = 0, total = 0;
    for (const auto& im : images) {
      const auto detections = detector.detect(im.image);
      for (const otrack::Box& b : im.boxes) {
        ++total;
        for (const auto& d : detections)
          if (otrack::iou(d.box, b) > 0.5) {
            ++found;
            break;
          }
      }
      for (const auto& d : detections) {
        bool near = false;
        for (const otrack::Box& b : im.boxes) near = near || otrack::iou(d.box, b) > 0.5;
        if (!near) ++extra;
      }
    }
    std::printf("trained on %zu positives, %zu negatives, %zu hard negatives; %zu component%s\n", report.positives,
                report.negatives, report.hard_negatives, model.components.size(), model.components.size() == 1 ? "" : "s");
    for (std::size_t k = 0; k < model.components.size(); ++k) {
      const otrack::HogComponent& c = model.components[k];
      const otrack::HogComponentReport& cr = report.components[k];
      std::printf("  window %dx%d for aspects %.2f-%.2f: %zu positives, %zu + %zu negatives, frames shrunk by %.3f, min score "
                  "%.3f (positives' 5th percentile %.3f, highest negative %.3f)\n",
                  c.window.width, c.window.height, cr.aspect_min, cr.aspect_max, cr.positives, cr.negatives,
                  cr.hard_negatives, c.image_scale, c.min_score, cr.positive_score_p05, cr.negative_score_max);
    }
    std::printf("on its own training images: %zu of %zu boxes found (IoU > 0.5), %zu other detections\n", found, total,
                extra);
    std::printf("wrote %s\n", out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-train-detector: %s\n", e.what());
    return 1;
  }
  return 0;
}
