#pragma once
// Faults the test bench can inject (Modbus holding registers, docs/sim_motor_registers.md) and the
// ground truth it can read. Plain trivially-copyable structs, exchanged between the Modbus thread
// and the plant thread by copy under a short lock outside the plant step (snapshot.hpp).
#include <array>
#include <cstdint>

#include "panohead/sim/params.hpp"

namespace panohead::sim {

enum class EncoderBreak : std::uint8_t {
  none = 0,
  reported = 1,  // counter frozen, the drive detects the lost line signal (fault bit 5)
  silent = 2,    // counter frozen, nothing reported: the controller must notice by itself
};

struct NodeInjection {
  bool stall = false;                    // rotor jammed
  EncoderBreak encoder_break = EncoderBreak::none;
  std::uint32_t count_jump_serial = 0;   // a change applies count_jump_counts once
  std::int32_t count_jump_counts = 0;    // permanent encoder offset added per jump (lost counts)
  std::uint16_t glitch_permille = 0;     // per feedback frame: report count + glitch_counts once
  std::int16_t glitch_counts = 0;
  std::uint16_t drop_permille = 0;       // per transmitted frame: not sent
  std::uint16_t corrupt_permille = 0;    // one payload bit flipped after the CRC (receiver: bad CRC)
  std::uint16_t repeat_permille = 0;     // sent twice (second copy is stale: same counter)
  std::uint16_t delay_permille = 0;      // held back delay_steps periods (arrives out of order)
  std::uint16_t delay_steps = 0;         // [1, 64]
  bool silent = false;                   // bus-off: sends and receives nothing
};

struct Injection {
  std::array<NodeInjection, kMotorCount> node{};
  double supply_sag_v = 0.0;
  bool estop_line = false;               // hardware E-stop line of the test bench
  bool brake_release = false;            // manual release lever of the holding brakes (head free while unpowered)
};

struct MotorTruth {
  double angle_rad = 0, speed_rad_s = 0, current_a = 0, applied_v = 0, gear_torque_nm = 0;
  std::int64_t encoder_count = 0;        // true unwrapped count (before injected frame faults)
  std::uint16_t reported_counter = 0;    // last DRIVE_FB encoder_count sent
  std::uint8_t drive_state = 0;          // DriveStateCode
  std::uint8_t faults = 0;               // fault_bit, live
  bool stop_pos = false, stop_neg = false;
  bool brake_engaged = false;            // holding brake fitted, drive unpowered, lever not pulled
  std::uint32_t frames_sent = 0, commands_ok = 0, crc_errors = 0, stale_commands = 0, timeouts = 0;
};

struct Truth {
  std::int64_t step = 0;
  std::int64_t time_ns = 0;
  bool lockstep = false;
  std::array<double, kJointCount> joint_angle_rad{}, joint_speed_rad_s{};  // yaw, pitch, roll
  std::array<MotorTruth, kMotorCount> motor{};                           // yaw, A, B
  std::array<bool, kJointCount> stop_max{}, stop_min{};
  double bus_voltage_v = 0;
  bool estop_active = false;
  std::uint32_t overruns = 0;            // real-time mode: missed deadlines
  double max_wake_latency_us = 0;        // real-time mode: worst wake-up lateness so far
  std::uint32_t sync_gaps = 0;           // lockstep: SYNC step numbers that skipped
  std::uint32_t tx_errors = 0;           // frames the bus refused (lost), all nodes
};

}  // namespace panohead::sim
