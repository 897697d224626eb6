// Stages are plain value types: a virtual member is refused.
// expect: not_polymorphic<Virtual>
// expect: stage S is polymorphic
#include <optional>

#include <otrack/core/pipeline.hpp>

struct Frames {
  std::optional<otrack::GrayFrame> next() { return std::nullopt; }
};
struct Virtual {
  virtual ~Virtual() = default;
  virtual int process(const otrack::GrayFrame& f) { return f.image.width(); }
};

int main() {
  otrack::Pipeline<Frames, Virtual> p{Frames{}, Virtual{}};
  (void)p;
}
