#pragma once
// Morphological opening / closing of a mask (the JHU tracker's clean-up step), as a stage.
// Opening removes specks smaller than the element; closing fills small holes. A stage
// between threshold and blobs keeps them unfused: the mask is written, then cleaned.

#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include <otrack/core/concepts.hpp>

namespace otrack {

enum class MorphologyOp { open, close, open_close };

class Morphology {
 public:
  explicit Morphology(MorphologyOp op = MorphologyOp::open, int radius = 1) : op_(op) {
    if (radius < 1) throw std::invalid_argument("otrack::Morphology: radius must be at least 1 pixel");
    element_ = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
  }

  MaskFrame process(const MaskFrame& mask) {
    const cv::Mat in = mask.image.mat();
    switch (op_) {
      case MorphologyOp::open: cv::morphologyEx(in, out_, cv::MORPH_OPEN, element_); break;
      case MorphologyOp::close: cv::morphologyEx(in, out_, cv::MORPH_CLOSE, element_); break;
      case MorphologyOp::open_close:
        cv::morphologyEx(in, tmp_, cv::MORPH_OPEN, element_);
        cv::morphologyEx(tmp_, out_, cv::MORPH_CLOSE, element_);
        break;
    }
    return {ImageView<Mask8>::from(out_), mask.stamp};
  }

 private:
  MorphologyOp op_;
  cv::Mat element_, tmp_, out_;
};
static_assert(StageFor<Morphology, MaskFrame>);
static_assert(!std::is_polymorphic_v<Morphology>);

}  // namespace otrack
