#pragma once
// Deterministic randomness for synthetic scenes.
//
// splitmix64, a Box-Muller normal and a tabled discrete Gaussian written out here, because the standard
// distributions (std::normal_distribution, std::uniform_real_distribution) may differ between standard
// libraries: a seed must name the same frames everywhere.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

namespace otrack::detail {

constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// One well-mixed value from two: seeds for independent streams (per camera, per frame).
constexpr std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b) {
  std::uint64_t s = a ^ (b * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull);
  splitmix64(s);
  return splitmix64(s);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() { return splitmix64(state_); }
  // [0, 1)
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// Extra noise samples past one frame's worth: each frame reads the field at its own random
// offset in [0, kNoisePad), so per-frame noise costs one pass of saturating adds, not
// millions of draws.
inline constexpr std::size_t kNoisePad = std::size_t{1} << 16;

// Rounded Gaussian values drawn through a 16-bit table of the exact discrete distribution
// (P(v) = Phi((v + 1/2) / sigma) - Phi((v - 1/2) / sigma), tails past 1/65536 cut): four
// values per generator call, so a 1080p field takes milliseconds, not a second of logs.
inline std::vector<std::int8_t> noise_field(std::size_t frame_bytes, double sigma, std::uint64_t seed) {
  std::vector<std::int8_t> table(65536, 127);
  std::size_t k = 0;
  for (int v = -127; v <= 127 && k < table.size(); ++v) {
    const double cdf = 0.5 * std::erfc(-(v + 0.5) / (sigma * std::numbers::sqrt2));
    const auto end = static_cast<std::size_t>(std::llround(cdf * 65536.0));
    for (; k < end && k < table.size(); ++k) table[k] = static_cast<std::int8_t>(v);
  }
  std::vector<std::int8_t> field(frame_bytes + kNoisePad);
  Rng rng(seed);
  std::uint64_t r = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if ((i & 3) == 0) r = rng.next();
    field[i] = table[static_cast<std::size_t>(r & 0xffff)];
    r >>= 16;
  }
  return field;
}

}  // namespace otrack::detail
