#pragma once
// Logic of one motor drive (the part of a real drive's firmware the controller can observe):
// enable, voltage/duty mode, current limit, latched faults with clear, the command timeout
// (SPEC §7: 10 ms default), undervoltage and overcurrent trips, stall detection, E-stop.
// Pure state machine: time is passed in (ns; in lockstep it is step × period, so timeouts count
// steps), no I/O, no allocation.
//
// Fault classes (bits as DRIVE_STATUS faults, docs/can_bus_design.md):
//   latched (output off, state fault until clear_fault and the cause gone): overcurrent,
//     undervoltage, command timeout;
//   event (reported in the next DRIVE_STATUS, then cleared; no effect on the output): command
//     CRC error, stale command;
//   condition (reported while present; no effect on the output): encoder fault, stall.
#include <cstdint>

#include "panohead/sim/params.hpp"
#include "panohead/sim/plant.hpp"

namespace panohead::sim {

namespace fault_bit {
inline constexpr std::uint8_t overcurrent = 1u << 0, undervoltage = 1u << 1, command_timeout = 1u << 2,
                              command_crc = 1u << 3, stale_command = 1u << 4, encoder = 1u << 5,
                              stall = 1u << 6, overtemperature = 1u << 7;
inline constexpr std::uint8_t latched_mask = overcurrent | undervoltage | command_timeout;
}  // namespace fault_bit

enum class DriveStateCode : std::uint8_t { disabled = 0, enabled = 1, fault = 2, estop = 3 };

class DriveLogic {
 public:
  DriveLogic() = default;
  explicit DriveLogic(const DriveParams& p, const SupplyParams& s) : p_(p), supply_(s), limit_a_(p.default_current_limit_a) {}

  // A valid (CRC ok, not stale) DRIVE_CMD for this drive received at now_ns.
  void on_command(bool enable, double command_v, bool clear_fault, std::int64_t now_ns);
  void on_config(BridgeMode mode, double current_limit_a) {
    mode_ = mode;
    limit_a_ = current_limit_a;
  }
  void on_bad_crc() { events_ |= fault_bit::command_crc; ++crc_errors_; }
  void on_stale() { events_ |= fault_bit::stale_command; ++stale_commands_; }
  // E-stop line / ESTOP frame: while active the output is off (state estop); after release the
  // drive stays disabled until it has seen enable = 0 once (re-arm, like an STO input).
  void set_estop(bool active);
  void set_encoder_fault(bool present) { encoder_fault_ = present; }

  // Before integrating the period starting at now_ns: checks the timeout and the supply; returns
  // what the bridge does during the period.
  BridgeCommand begin_period(std::int64_t now_ns, double bus_v);
  // After the period: overcurrent trip and stall detection from the plant state.
  void end_period(double current_a, double speed_rad_s, double period_s);

  DriveStateCode state() const;
  // Bits for the next DRIVE_STATUS; take_status_faults() also clears the event bits.
  std::uint8_t faults() const;
  std::uint8_t take_status_faults();
  std::uint32_t crc_errors() const { return crc_errors_; }
  std::uint32_t stale_commands() const { return stale_commands_; }
  std::uint32_t timeouts() const { return timeouts_; }
  BridgeMode mode() const { return mode_; }
  double current_limit_a() const { return limit_a_; }
  double command_v() const { return command_v_; }

 private:
  DriveParams p_{};
  SupplyParams supply_{};
  BridgeMode mode_ = BridgeMode::voltage;
  double limit_a_ = 2.0;
  bool enable_ = false;
  double command_v_ = 0.0;
  bool seen_command_ = false;
  std::int64_t last_command_ns_ = 0;
  std::uint8_t latched_ = 0;
  std::uint8_t events_ = 0;
  bool encoder_fault_ = false;
  bool stalled_ = false;
  double stall_time_s_ = 0.0;
  bool estop_ = false;
  bool rearm_needed_ = false;
  bool undervoltage_now_ = false;
  std::uint32_t crc_errors_ = 0, stale_commands_ = 0, timeouts_ = 0;
};

}  // namespace panohead::sim
