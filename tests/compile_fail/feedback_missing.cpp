// A stage that only works with feedback, and no Predictor after it: the error names the
// stage and says what is missing.
// expect: feedback_provided<WindowedSearch, false>
// expect: needs feedback, but no later stage is a Predictor
#include <optional>

#include <otrack/core/pipeline.hpp>
#include <otrack/core/prediction.hpp>

struct Frames {
  std::optional<otrack::GrayFrame> next() { return std::nullopt; }
};
// Searches around the prediction only: it has no process(frame) without one.
struct WindowedSearch {
  template <otrack::Predictor P>
  int process(const otrack::GrayFrame& f, const P& predictor) {
    return predictor.predict(f.stamp.timestamp) ? 1 : 0;
  }
};
struct Count {
  void consume(const int&) {}
};

int main() {
  auto p = otrack::make_pipeline(Frames{}, WindowedSearch{}, Count{});
  p.run();
}
