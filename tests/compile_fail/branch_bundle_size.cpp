// Two branches handed a bundle of three parts: the error says the bundle does not fit.
// expect: the bundle has not one part per branch
#include <tuple>

#include <otrack/core/branches.hpp>

struct Twice {
  int process(const int& x) const { return 2 * x; }
};

int main() {
  otrack::Branches<Twice, Twice> two{Twice{}, Twice{}};
  (void)two.process(std::tuple<int, int, int>{1, 2, 3});
}
