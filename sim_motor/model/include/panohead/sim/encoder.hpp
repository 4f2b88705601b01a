#pragma once
// Incremental encoder with ×4 decoding in the drive (SPEC §1): 500 lines → 2000 counts per motor
// revolution, a 16-bit wrapping hardware counter that reads 0 at power-up, and an index pulse once
// per motor revolution whose counter value is latched (DRIVE_STATUS index_latch / index_valid).
// Pure: the motor angle is passed in, no I/O.
#include <cstdint>

#include "panohead/sim/params.hpp"

namespace panohead::sim {

class Encoder {
 public:
  Encoder() = default;
  Encoder(const EncoderParams& p, double motor_angle_rad);
  // Follows the motor to `motor_angle_rad` (less than one revolution per call), latching the index.
  void update(double motor_angle_rad);
  // Counts since power-up (unwrapped) including injected count jumps.
  std::int64_t count() const { return count_ + offset_; }
  // The 16-bit hardware counter (wraps at 2^16, two's complement of count()).
  std::uint16_t counter16() const { return static_cast<std::uint16_t>(static_cast<std::uint64_t>(count()) & 0xFFFFu); }
  // Injected lost/extra counts: shifts the counter permanently (as EMI on the A/B lines does).
  void jump(std::int64_t counts) { offset_ += counts; }
  bool index_valid() const { return index_valid_; }
  std::uint16_t index_latch() const { return index_latch_; }
  // Absolute count (floor of angle · cpr / 2π) of a motor angle; the counter is this minus the base.
  std::int64_t absolute_count(double motor_angle_rad) const;

 private:
  EncoderParams p_{};
  double angle_rad_ = 0.0;
  std::int64_t base_ = 0;    // absolute count at power-up
  std::int64_t count_ = 0;   // absolute − base
  std::int64_t offset_ = 0;  // injected jumps
  bool index_valid_ = false;
  std::uint16_t index_latch_ = 0;
};

}  // namespace panohead::sim
