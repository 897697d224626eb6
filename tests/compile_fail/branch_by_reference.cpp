// A branch given by pointer could share mutable state with its owner across threads: refused,
// naming the branch type.
// expect: branch_by_value<Twice\*>
// expect: is a reference or pointer, not a value
#include <otrack/core/branches.hpp>

struct Twice {
  int process(const int& x) const { return 2 * x; }
};

int main() {
  Twice t;
  otrack::BranchArray<Twice*, 2> shared{&t};
  (void)shared;
}
