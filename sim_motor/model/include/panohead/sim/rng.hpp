#pragma once
// Small deterministic random stream (splitmix64) for encoder noise and fault injection: same seed,
// same sequence on every machine, so lockstep runs with faults stay reproducible. No allocation.
#include <cmath>
#include <cstdint>
#include <numbers>

namespace panohead::sim {

class Rng {
 public:
  Rng() = default;
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // True with probability permille / 1000.
  bool chance_permille(unsigned permille) { return permille > 0 && next() % 1000u < permille; }
  // Standard normal (Box–Muller; one value per call keeps the stream simple).
  double normal() {
    const double u1 = 1.0 - uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * uniform());
  }

 private:
  std::uint64_t state_ = 1;
};

}  // namespace panohead::sim
