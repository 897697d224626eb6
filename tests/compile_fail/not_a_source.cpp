// A pipeline must start with a source.
// expect: first_is_source<Widths>
// expect: the first stage S is not a Source
#include <otrack/core/pipeline.hpp>

struct Widths {
  int process(const otrack::GrayFrame& f) { return f.image.width(); }
};

int main() {
  otrack::Pipeline<Widths> p{Widths{}};
  (void)p;
}
