#pragma once
// Calibration refuses rather than guesses: too few views, poses that do not constrain the
// answer, a board the images do not show. Each refusal is a CalibrationError whose message
// says what was wrong and what to do about it.

#include <stdexcept>
#include <string>

namespace otrack {

class CalibrationError : public std::runtime_error {
 public:
  explicit CalibrationError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace otrack
