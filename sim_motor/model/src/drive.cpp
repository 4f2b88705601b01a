#include "panohead/sim/drive.hpp"

#include <cmath>

namespace panohead::sim {

void DriveLogic::on_command(bool enable, double command_v, bool clear_fault, std::int64_t now_ns) {
  enable_ = enable;
  command_v_ = command_v;
  seen_command_ = true;
  last_command_ns_ = now_ns;
  if (!enable) rearm_needed_ = false;
  if (clear_fault) {
    // A cause still present re-latches at once (undervoltage in begin_period).
    latched_ = 0;
  }
}

void DriveLogic::set_estop(bool active) {
  if (active && !estop_) rearm_needed_ = true;
  estop_ = active;
}

BridgeCommand DriveLogic::begin_period(std::int64_t now_ns, double bus_v) {
  // The timer starts with the first command: a drive nobody has talked to is simply disabled.
  if (seen_command_ && now_ns - last_command_ns_ >= static_cast<std::int64_t>(std::llround(p_.command_timeout_s * 1e9))) {
    if (!(latched_ & fault_bit::command_timeout)) ++timeouts_;
    latched_ |= fault_bit::command_timeout;
    enable_ = false;  // a new command must re-enable explicitly
  }
  undervoltage_now_ = bus_v < supply_.undervoltage_v;
  if (undervoltage_now_) latched_ |= fault_bit::undervoltage;
  BridgeCommand c;
  c.output_on = state() == DriveStateCode::enabled;
  c.mode = mode_;
  c.command_v = command_v_;
  c.current_limit_a = limit_a_;
  return c;
}

void DriveLogic::end_period(double current_a, double speed_rad_s, double period_s) {
  if (std::abs(current_a) > p_.overcurrent_a) latched_ |= fault_bit::overcurrent;
  const bool at_limit = state() == DriveStateCode::enabled && limit_a_ > 0 &&
                        std::abs(current_a) >= p_.stall_current_fraction * limit_a_;
  if (at_limit && std::abs(speed_rad_s) < p_.stall_speed_rad_s) {
    stall_time_s_ += period_s;
  } else {
    stall_time_s_ = 0.0;
  }
  stalled_ = stall_time_s_ >= p_.stall_time_s;
}

DriveStateCode DriveLogic::state() const {
  if (estop_) return DriveStateCode::estop;
  if (latched_) return DriveStateCode::fault;
  if (enable_ && !rearm_needed_) return DriveStateCode::enabled;
  return DriveStateCode::disabled;
}

std::uint8_t DriveLogic::faults() const {
  std::uint8_t f = latched_ | events_;
  if (encoder_fault_) f |= fault_bit::encoder;
  if (stalled_) f |= fault_bit::stall;
  return f;
}

std::uint8_t DriveLogic::take_status_faults() {
  const std::uint8_t f = faults();
  events_ = 0;
  return f;
}

}  // namespace panohead::sim
