#include "panohead/sim/encoder.hpp"

#include <cmath>
#include <numbers>

namespace panohead::sim {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}

Encoder::Encoder(const EncoderParams& p, double motor_angle_rad) : p_(p), angle_rad_(motor_angle_rad) {
  base_ = absolute_count(motor_angle_rad);
}

std::int64_t Encoder::absolute_count(double motor_angle_rad) const {
  return static_cast<std::int64_t>(std::floor(motor_angle_rad * p_.counts_per_rev() / kTwoPi));
}

void Encoder::update(double motor_angle_rad) {
  // Index pulses sit at index_angle + 2πk; a crossing happened when the revolution number changed.
  const double k_old = std::floor((angle_rad_ - p_.index_angle_rad) / kTwoPi);
  const double k_new = std::floor((motor_angle_rad - p_.index_angle_rad) / kTwoPi);
  count_ = absolute_count(motor_angle_rad) - base_;
  if (k_new != k_old) {
    const double k = std::max(k_old, k_new);  // the pulse between the two revolutions
    const std::int64_t at = absolute_count(p_.index_angle_rad + kTwoPi * k) - base_ + offset_;
    index_latch_ = static_cast<std::uint16_t>(static_cast<std::uint64_t>(at) & 0xFFFFu);
    index_valid_ = true;
  }
  angle_rad_ = motor_angle_rad;
}

}  // namespace panohead::sim
