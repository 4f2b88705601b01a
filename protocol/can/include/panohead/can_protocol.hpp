#pragma once
// panohead CAN protocol: typed encode/decode of every frame of protocol/can/panohead.dbc
// (contract: docs/can_bus_design.md) to and from panohead::can::Frame, in physical SI units, plus
// the E2E protection (CRC-8/SAE-J1850 + 4-bit rolling counter, as AUTOSAR E2E profile 1).
//
// The bit layout is NOT written here: encode/decode call the C pack/unpack code that cantools
// generates from the DBC at build time (build/<dir>/generated/can/panohead_can.{h,c}); this layer
// adds units, enums, range checks and E2E. Everything is noexcept, allocation-free and usable in
// the real-time loop.
//
// Sender side (controller, one DRIVE_CMD per period):
//   proto::DriveCmd cmd;  cmd.counter = tx_counter;  tx_counter = proto::next_counter(tx_counter);
//   cmd.enable = {true, true, true};  cmd.voltage_v = {1.5, -0.3, 0.0};
//   can::Frame f;  if (proto::encode(cmd, f) == proto::Result::ok) bus.send(f);
//   // encode fills the CRC; it refuses (out_of_range) NaN or |voltage| > 24 V instead of clamping:
//   // saturate in the controller, never in the wire layer.
// Receiver side (one E2eChecker per received frame id):
//   proto::E2eChecker fb_check[3];
//   proto::DriveFeedback fb;
//   if (proto::decode(frame, fb) == proto::Result::ok) {          // id, dlc, CRC, ranges checked
//     auto e2e = fb_check[proto::drive_index(fb.node)].check(frame);  // counter: ok/repeated/jump
//     if (e2e.counter == proto::CounterStatus::repeated) { /* stale: ignore the frame */ }
//   }
//
// Drive index: 0 = yaw (node 1, YAW), 1 = motor A (node 2, MOTA), 2 = motor B (node 3, MOTB).
#include <array>
#include <cstdint>
#include <span>

#include "panohead/can/can_bus.hpp"

namespace panohead::can::proto {

inline constexpr int kDriveCount = 3;
inline constexpr std::uint32_t kBitrateDefault_bps = 1'000'000;

enum class Node : std::uint8_t { ctrl = 0, yaw = 1, mota = 2, motb = 3 };
constexpr int drive_index(Node n) { return static_cast<int>(n) - 1; }  // yaw 0, A 1, B 2
constexpr Node drive_node(int index) { return static_cast<Node>(index + 1); }
constexpr bool is_drive(Node n) { return n == Node::yaw || n == Node::mota || n == Node::motb; }

// 11-bit identifiers (lower id = higher priority). Per-node frames: base + node number.
namespace id {
inline constexpr std::uint32_t estop = 0x000;
inline constexpr std::uint32_t sync = 0x080;
inline constexpr std::uint32_t drive_cmd = 0x100;
inline constexpr std::uint32_t drive_config_base = 0x110;  // + node 1..3
inline constexpr std::uint32_t drive_fb_base = 0x180;      // + node 1..3
inline constexpr std::uint32_t drive_status_base = 0x200;  // + node 1..3
inline constexpr std::uint32_t heartbeat_base = 0x700;     // + node 0..3 (0 = CTRL)
constexpr std::uint32_t drive_config(Node n) { return drive_config_base + static_cast<std::uint32_t>(n); }
constexpr std::uint32_t drive_fb(Node n) { return drive_fb_base + static_cast<std::uint32_t>(n); }
constexpr std::uint32_t drive_status(Node n) { return drive_status_base + static_cast<std::uint32_t>(n); }
constexpr std::uint32_t heartbeat(Node n) { return heartbeat_base + static_cast<std::uint32_t>(n); }
}  // namespace id

// Cycle times from the DBC's GenMsgCycleTime (ESTOP: while active, plus at once on change).
namespace cycle_ms {
inline constexpr int estop = 100, sync = 1, drive_cmd = 1, drive_config = 100, drive_fb = 1,
                     drive_status = 100, heartbeat = 100;
}

enum class Kind : std::uint8_t { estop, sync, drive_cmd, drive_config, drive_fb, drive_status, heartbeat, unknown };
// Classifies a standard-id frame; `node` receives the node of per-node frames (ctrl otherwise).
Kind kind_of(std::uint32_t frame_id, Node* node = nullptr) noexcept;
// Whether frames of this kind carry CRC + counter (all but SYNC and HEARTBEAT).
constexpr bool e2e_protected(Kind k) { return k != Kind::sync && k != Kind::heartbeat && k != Kind::unknown; }

enum class Result : std::uint8_t {
  ok,
  not_data_frame,  // error, RTR or extended-id frame
  wrong_id,        // not the frame this decoder reads (or invalid node for encode)
  wrong_dlc,       // data length differs from the DBC
  bad_crc,         // E2E CRC mismatch: corrupt frame, do not use
  out_of_range,    // a field outside its DBC range (decode) or NaN/out-of-range value (encode)
};
const char* to_string(Result r) noexcept;

// ---- messages (physical units) ----
enum class EstopSource : std::uint8_t { none = 0, gpio = 1, operator_request = 2, controller = 3, test_bench = 4 };
struct Estop {                        // 0x000, dlc 2
  std::uint8_t counter = 0;           // 0..15
  bool active = false;
  EstopSource source = EstopSource::none;
};

struct Sync {                         // 0x080, dlc 2, no E2E
  std::uint16_t step = 0;             // lockstep step n mod 2^16
};

struct DriveCmd {                     // 0x100, dlc 7, one frame for the three drives
  std::uint8_t counter = 0;           // 0..15
  std::array<bool, kDriveCount> enable{};        // by drive index
  bool clear_fault = false;
  std::array<double, kDriveCount> voltage_v{};   // by drive index; [-24, 24] V, 0.012 V steps (rounded)
};

enum class DriveMode : std::uint8_t { voltage = 0, duty = 1 };
struct DriveConfig {                  // 0x111..0x113, dlc 3
  Node node = Node::yaw;
  std::uint8_t counter = 0;
  DriveMode mode = DriveMode::voltage;
  double current_limit_a = 0.0;       // [0, 12.75] A, 0.05 A steps
};

enum class DriveState : std::uint8_t { disabled = 0, enabled = 1, fault = 2, estop = 3 };
struct DriveFeedback {                // 0x181..0x183, dlc 4, one per SYNC
  Node node = Node::yaw;
  std::uint8_t counter = 0;
  DriveState state = DriveState::disabled;
  bool stop_pos = false;              // positive stop contact closed
  bool stop_neg = false;
  std::uint16_t encoder_count = 0;    // x4 quadrature counter, wraps at 2^16 (unwrap in the receiver)
};

// DriveStatus::faults bits.
namespace fault {
inline constexpr std::uint8_t overcurrent = 1u << 0, undervoltage = 1u << 1, command_timeout = 1u << 2,
                              command_crc = 1u << 3, stale_command = 1u << 4, encoder = 1u << 5,
                              stall = 1u << 6, overtemperature = 1u << 7;
}
struct DriveStatus {                  // 0x201..0x203, dlc 8, every 100 ms
  Node node = Node::yaw;
  std::uint8_t counter = 0;
  bool index_valid = false;
  double current_a = 0.0;             // [-32.768, 32.767] A, 1 mA steps
  std::uint16_t index_latch = 0;      // counter value at the last index pulse
  double supply_voltage_v = 0.0;      // [0, 51] V, 0.2 V steps
  std::uint8_t faults = 0;            // fault:: bits
};

enum class NmtState : std::uint8_t { boot_up = 0, stopped = 4, operational = 5, pre_operational = 127 };
struct Heartbeat {                    // 0x700..0x703, dlc 1, no E2E
  Node node = Node::ctrl;
  NmtState state = NmtState::boot_up;
};

// encode: writes id, dlc, data (CRC included) into `out` only when the result is ok.
Result encode(const Estop& m, Frame& out) noexcept;
Result encode(const Sync& m, Frame& out) noexcept;
Result encode(const DriveCmd& m, Frame& out) noexcept;
Result encode(const DriveConfig& m, Frame& out) noexcept;
Result encode(const DriveFeedback& m, Frame& out) noexcept;
Result encode(const DriveStatus& m, Frame& out) noexcept;
Result encode(const Heartbeat& m, Frame& out) noexcept;

// decode: checks frame type, id (per-node decoders accept any of their nodes and set `node`),
// dlc, CRC and field ranges, in that order; `out` is written only when the result is ok.
Result decode(const Frame& f, Estop& out) noexcept;
Result decode(const Frame& f, Sync& out) noexcept;
Result decode(const Frame& f, DriveCmd& out) noexcept;
Result decode(const Frame& f, DriveConfig& out) noexcept;
Result decode(const Frame& f, DriveFeedback& out) noexcept;
Result decode(const Frame& f, DriveStatus& out) noexcept;
Result decode(const Frame& f, Heartbeat& out) noexcept;

// ---- E2E ----
// CRC-8/SAE-J1850: poly 0x1D, init 0xFF, xorout 0xFF, no reflection (check("123456789") = 0x4B).
std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> bytes) noexcept;
// E2E CRC of a frame: CRC-8/SAE-J1850 over [id & 0xFF, id >> 8, data[1] .. data[dlc-1]].
std::uint8_t e2e_crc(std::uint32_t frame_id, std::span<const std::uint8_t> data) noexcept;
inline std::uint8_t e2e_counter(const Frame& f) { return static_cast<std::uint8_t>(f.data[1] & 0x0Fu); }
constexpr std::uint8_t next_counter(std::uint8_t c) { return static_cast<std::uint8_t>((c + 1u) & 0x0Fu); }

enum class CounterStatus : std::uint8_t {
  first,     // first frame seen since construction/reset: accepted, no history to compare
  ok,        // previous + 1
  repeated,  // same counter as the previous frame: stale (sender stuck or frame replayed)
  jump,      // previous + 2..15: frames were lost (lost_frames says how many)
};
const char* to_string(CounterStatus s) noexcept;

struct E2eStatus {
  bool crc_ok = false;
  CounterStatus counter = CounterStatus::first;  // meaningful only when crc_ok
  std::uint8_t lost_frames = 0;                   // jump: number of missing frames (1..14)
  bool usable() const { return crc_ok && counter != CounterStatus::repeated; }
};

// Receiver-side E2E check of ONE stream (one frame id). A frame with a bad CRC does not advance the
// counter history; counters count since construction or reset().
class E2eChecker {
 public:
  E2eStatus check(const Frame& f) noexcept;
  void reset() noexcept { has_last_ = false; }
  std::uint32_t crc_errors() const { return crc_errors_; }
  std::uint32_t repeated() const { return repeated_; }
  std::uint32_t jumps() const { return jumps_; }
  std::uint32_t lost_frames() const { return lost_frames_; }

 private:
  bool has_last_ = false;
  std::uint8_t last_counter_ = 0;
  std::uint32_t crc_errors_ = 0, repeated_ = 0, jumps_ = 0, lost_frames_ = 0;
};

}  // namespace panohead::can::proto
