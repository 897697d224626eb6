// Only otrack's core: a pipeline of a user's own source and stage.
#include <optional>

#include <otrack/core.hpp>

struct Frames {
  std::optional<otrack::GrayFrame> next() { return std::nullopt; }
};
struct Width {
  int process(const otrack::GrayFrame& f) const { return f.image.width(); }
};

int main() {
  auto p = otrack::make_pipeline(Frames{}, Width{});
  p.run([](int) {});
}
