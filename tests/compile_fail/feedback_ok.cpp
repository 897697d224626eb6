// The control for feedback_missing: the same stage with a Predictor after it compiles, and
// the pipeline hands that stage to it.
// expect-success
#include <optional>

#include <otrack/core/pipeline.hpp>
#include <otrack/core/prediction.hpp>

struct Frames {
  std::optional<otrack::GrayFrame> next() { return std::nullopt; }
};
struct WindowedSearch {
  template <otrack::Predictor P>
  int process(const otrack::GrayFrame& f, const P& predictor) {
    return predictor.predict(f.stamp.timestamp) ? 1 : 0;
  }
};
struct Remember {
  int process(const int& n) { return n; }
  [[nodiscard]] std::optional<otrack::PosePrediction> predict(double) const { return std::nullopt; }
};

int main() {
  auto p = otrack::make_pipeline(Frames{}, WindowedSearch{}, Remember{});
  p.run();
}
