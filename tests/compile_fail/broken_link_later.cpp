// The third link is the broken one: the error names that pair and no other.
// expect: link<Widths, Names, int>
// expect: broken link
// forbid: link<Frames, Widths
#include <optional>
#include <string>

#include <otrack/core/pipeline.hpp>

struct Frames {
  std::optional<otrack::GrayFrame> next() { return std::nullopt; }
};
struct Widths {
  int process(const otrack::GrayFrame& f) { return f.image.width(); }
};
struct Names {
  std::string process(const std::string& s) { return s; }
};

int main() {
  otrack::Pipeline<Frames, Widths, Names> p{Frames{}, Widths{}, Names{}};
  (void)p;
}
