#pragma once
// Where the tool works: its distance from the camera. One value per method, handed to
// every stage that needs it (blob bounds, the coarse grid, the pose stages' plausibility
// check), so that a user sets it once.

#include <stdexcept>
#include <string>

namespace otrack {

struct WorkingRange {
  double min_mm = 100.0;  // nearest distance of the tool (its markers) from the camera
  double max_mm = 2000.0;

  // Throws std::invalid_argument unless 0 < min_mm < max_mm.
  void check() const {
    if (!(min_mm > 0.0 && min_mm < max_mm))
      throw std::invalid_argument("otrack::WorkingRange: expected 0 < min_mm < max_mm, got " + std::to_string(min_mm) +
                                  " and " + std::to_string(max_mm));
  }
};

}  // namespace otrack
