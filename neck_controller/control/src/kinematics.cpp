#include "panohead/neck/kinematics.hpp"

#include <cmath>

namespace panohead::neck {

const char* joint_name(int joint) {
  static constexpr const char* names[] = {"yaw", "pitch", "roll"};
  return joint >= 0 && joint < kJoints ? names[joint] : "?";
}

const char* motor_name(int motor) {
  static constexpr const char* names[] = {"yaw", "A", "B"};
  return motor >= 0 && motor < kMotors ? names[motor] : "?";
}

std::string validate(const GearConfig& g) {
  if (g.counts_per_rev <= 0) return "counts_per_rev must be > 0";
  for (int m = 0; m < kMotors; ++m) {
    if (!std::isfinite(g.gear_ratio[m]) || g.gear_ratio[m] <= 0.0)
      return std::string("gear ratio of motor ") + motor_name(m) + " must be finite and > 0";
  }
  return {};
}

Kinematics::Kinematics(const GearConfig& g) {
  for (int m = 0; m < kMotors; ++m) rad_per_count_[m] = 2.0 * kPi / (g.counts_per_rev * g.gear_ratio[m]);
}

Vec3 Kinematics::counts_to_motor(const std::array<std::int64_t, 3>& counts) const {
  return {static_cast<double>(counts[0]) * rad_per_count_[0], static_cast<double>(counts[1]) * rad_per_count_[1],
          static_cast<double>(counts[2]) * rad_per_count_[2]};
}

std::int64_t Kinematics::motor_to_counts(int motor, double angle_rad) const {
  return static_cast<std::int64_t>(std::llround(angle_rad / rad_per_count_[motor]));
}

CounterUnwrap::Result CounterUnwrap::update(std::uint16_t raw) {
  if (!primed_) {
    primed_ = true;
    last_ = raw;
    position_ = base_;
    return Result::first;
  }
  const auto delta = static_cast<std::int16_t>(static_cast<std::uint16_t>(raw - last_));
  if (delta > max_jump_ || delta < -max_jump_) return Result::jump;
  last_ = raw;
  position_ += delta;
  return Result::ok;
}

void CounterUnwrap::reset(std::int64_t position) {
  primed_ = false;
  base_ = position;
  position_ = position;
}

}  // namespace panohead::neck
