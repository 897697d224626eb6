// A thresholder must return a mask; the concept error names the requirement.
// expect: concept otrack::Thresholder
// expect: process.frame.+ does not satisfy return-type-requirement
#include <otrack/core/concepts.hpp>

struct ReturnsInt {
  int process(const otrack::BgrFrame&) { return 0; }
};
static_assert(otrack::Thresholder<ReturnsInt, otrack::Bgr8>);

int main() {}
