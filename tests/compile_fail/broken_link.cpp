// A grey-image source feeding a BGR thresholder: the link between them is broken.
// expect: link<GraySource, otrack::HsvThreshold, otrack::Frame<otrack::Gray8> >
// expect: broken link: stage Next cannot take the output of stage Prev
#include <optional>

#include <otrack/core/pipeline.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

struct GraySource {
  std::optional<otrack::GrayFrame> next() { return std::nullopt; }
};

int main() {
  auto p = otrack::make_pipeline(GraySource{}, otrack::HsvThreshold{{}});
  (void)p;
}
