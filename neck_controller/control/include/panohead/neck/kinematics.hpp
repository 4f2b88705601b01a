#pragma once
// Encoder counts → motor angle → gear output → joint angles, and back (SPEC §1, docs/frames.md).
//
//   motor shaft angle  θm = counts · 2π / counts_per_rev          (×4 decoding: 2000 counts/rev)
//   gear output angle  φ  = θm / N                                (N: gear ratio, per motor)
//   yaw = φyaw;  pitch = (φA + φB)/2;  roll = (φA − φB)/2          (the differential)
//   inverse: φA = pitch + roll,  φB = pitch − roll
// "Motor angle" below always means the gear output φ (radians at the joint side), the quantity
// the three PID loops control.
#include <cstdint>
#include <string>

#include "panohead/neck/types.hpp"

namespace panohead::neck {

struct GearConfig {
  int counts_per_rev = 2000;     // ×4 quadrature counts per motor revolution
  Vec3 gear_ratio{60.0, 138.0, 138.0};  // motor turns per output turn (yaw, A, B)
};

// Returns "" or the first problem (ratio not finite or ≤ 0, counts_per_rev ≤ 0).
std::string validate(const GearConfig& g);

class Kinematics {
 public:
  explicit Kinematics(const GearConfig& g);
  // Gear output angle per count of motor m (radians).
  double rad_per_count(int motor) const { return rad_per_count_[motor]; }
  Vec3 counts_to_motor(const std::array<std::int64_t, 3>& counts) const;
  // Nearest count to a gear output angle (rounding, no overflow check: |φ| ≪ 2^53 counts).
  std::int64_t motor_to_counts(int motor, double angle_rad) const;

  // The differential and its inverse (exact inverses of each other up to rounding).
  static constexpr Vec3 motor_to_joint(const Vec3& m) { return {m[0], 0.5 * (m[1] + m[2]), 0.5 * (m[1] - m[2])}; }
  static constexpr Vec3 joint_to_motor(const Vec3& j) { return {j[0], j[1] + j[2], j[1] - j[2]}; }
  // Joint torques (yaw, pitch, roll) → gear output torques: τA = (τp + τr)/2, τB = (τp − τr)/2.
  static constexpr Vec3 joint_torque_to_motor(const Vec3& t) { return {t[0], 0.5 * (t[1] + t[2]), 0.5 * (t[1] - t[2])}; }

 private:
  Vec3 rad_per_count_{};
};

// 16-bit hardware counter → 64-bit position. The step between two readings is taken modulo 2^16
// in [−32768, 32767], so wrap-around in either direction is continuous; a step larger than
// max_jump_counts in one reading is physically impossible at the feedback rate and is reported as
// an encoder fault (position left unchanged).
class CounterUnwrap {
 public:
  enum class Result : std::uint8_t { first, ok, jump };
  explicit CounterUnwrap(int max_jump_counts = 16384) : max_jump_(max_jump_counts) {}
  Result update(std::uint16_t raw);
  // Re-arms: the next reading is taken as `position` (keeps the continuity across a reset).
  void reset(std::int64_t position = 0);
  bool primed() const { return primed_; }
  std::int64_t position() const { return position_; }
  std::uint16_t last_raw() const { return last_; }
  // Unwraps another raw reading of the same counter (e.g. an index latch) to the 64-bit position
  // nearest the current one.
  std::int64_t unwrap_nearby(std::uint16_t raw) const {
    return position_ + static_cast<std::int16_t>(static_cast<std::uint16_t>(raw - last_));
  }

 private:
  int max_jump_;
  bool primed_ = false;
  std::uint16_t last_ = 0;
  std::int64_t position_ = 0;
  std::int64_t base_ = 0;
};

}  // namespace panohead::neck
