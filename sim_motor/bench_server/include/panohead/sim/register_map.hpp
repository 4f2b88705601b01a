#pragma once
// Modbus TCP register map of the sim_motor test bench (documented in docs/sim_motor_registers.md;
// `sim_motor --print-registers` prints it as JSON, which hil.testbench checks itself against).
// 32-bit values take two registers, high word first (big-endian words, "ABCD"); 64-bit values
// take four. float32 is IEEE 754.
#include <cstdint>

namespace panohead::sim::regs {

inline constexpr std::uint16_t kMapVersion = 2;  // 2: brake_release (holding) and m_brake (input) added

// ---- input registers (function 4, read-only): ground truth ----
namespace in {
inline constexpr int map_version = 0;        // u16
inline constexpr int clock_mode = 1;         // u16: 0 realtime, 1 lockstep
inline constexpr int step = 2;               // u64 (4 regs): periods integrated
inline constexpr int time_ns = 6;            // u64 (4 regs): step × period
inline constexpr int joint_angle = 10;       // 3 × f32 rad: yaw, pitch, roll
inline constexpr int joint_speed = 16;       // 3 × f32 rad/s
inline constexpr int joint_contacts = 22;    // u16 bits: 0 pitch max, 1 pitch min, 2 roll max, 3 roll min
inline constexpr int estop_active = 23;      // u16 0/1: line or ESTOP frame
inline constexpr int bus_voltage = 24;       // f32 V
inline constexpr int overruns = 26;          // u32: real-time missed deadlines
inline constexpr int max_wake_latency = 28;  // f32 µs: real-time worst wake-up lateness
inline constexpr int sync_gaps = 30;         // u32: lockstep SYNC steps skipped
inline constexpr int tx_errors = 32;         // u32: frames the CAN bus refused (lost), all nodes
inline constexpr int motor_base = 40;        // per motor (0 yaw, 1 A, 2 B): base + stride·i
inline constexpr int motor_stride = 24;
// offsets inside a motor block
inline constexpr int m_angle = 0;            // f32 rad, motor shaft
inline constexpr int m_speed = 2;            // f32 rad/s
inline constexpr int m_current = 4;          // f32 A
inline constexpr int m_applied_v = 6;        // f32 V, bridge output
inline constexpr int m_gear_torque = 8;      // f32 N·m at the gear output
inline constexpr int m_encoder_count = 10;   // i32 true counts since start (incl. injected jumps)
inline constexpr int m_reported = 12;        // u16 last DRIVE_FB encoder_count
inline constexpr int m_state = 13;           // u16 0 disabled, 1 enabled, 2 fault, 3 estop
inline constexpr int m_faults = 14;          // u16 DRIVE_STATUS fault bits, live
inline constexpr int m_stops = 15;           // u16 bits: 0 stop_pos, 1 stop_neg
inline constexpr int m_frames_sent = 16;     // u16 (wraps)
inline constexpr int m_commands_ok = 17;     // u16 (wraps)
inline constexpr int m_crc_errors = 18;      // u16 (wraps)
inline constexpr int m_stale = 19;           // u16 (wraps)
inline constexpr int m_timeouts = 20;        // u16 (wraps)
inline constexpr int m_brake = 21;           // u16 1: holding brake engaged
inline constexpr int count = motor_base + 3 * motor_stride;  // 112
}  // namespace in

// ---- holding registers (functions 3, 6, 16): fault injection ----
namespace hold {
inline constexpr int node_base = 0;          // per node (0 yaw, 1 A, 2 B): base + stride·i
inline constexpr int node_stride = 20;
inline constexpr int n_stall = 0;            // 0/1 rotor jammed
inline constexpr int n_encoder_break = 1;    // 0 none, 1 broken + reported, 2 broken silently
inline constexpr int n_count_jump = 2;       // i16: write ≠ 0 → counter jumps once by this; reads 0
inline constexpr int n_glitch_permille = 3;  // 0..1000 per DRIVE_FB
inline constexpr int n_glitch_counts = 4;    // i16 transient offset of a glitched frame
inline constexpr int n_drop_permille = 5;    // 0..1000 per sent frame
inline constexpr int n_corrupt_permille = 6; // 0..1000
inline constexpr int n_repeat_permille = 7;  // 0..1000
inline constexpr int n_delay_permille = 8;   // 0..1000
inline constexpr int n_delay_steps = 9;      // 0..64 periods
inline constexpr int n_silent = 10;          // 0/1 bus-off
inline constexpr int supply_sag_mv = 60;     // 0..nominal (mV)
inline constexpr int estop_line = 61;        // 0/1
inline constexpr int clear_all = 62;         // write 1: every injection back to 0; reads 0
inline constexpr int brake_release = 63;     // 0/1 manual release lever of the holding brakes
inline constexpr int count = 64;
}  // namespace hold

}  // namespace panohead::sim::regs
