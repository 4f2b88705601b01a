#pragma once
// The three drive nodes (YAW = node 1, MOTA = 2, MOTB = 3) of the simulated neck on one CAN bus,
// speaking protocol/can (docs/can_bus_design.md) through panohead_can_protocol, around one Plant.
//
//   on_frame(): DRIVE_CMD (CRC/stale checked per node → DriveLogic), DRIVE_CONFIG_n, ESTOP, SYNC.
//   step():     one plant period with the last valid commands, then DRIVE_FB_n for every node and,
//               when step % (100 ms / period) == n, DRIVE_STATUS_n and HEARTBEAT_n.
// Stop contacts per drive: the stop that blocks the motor's positive / negative direction
// (yaw: none; A drives pitch + roll: pos = pitch max or roll max; B drives pitch − roll:
// pos = pitch max or roll min).
// Injected frame faults (drop, corrupt, repeat, delay, silent) act on the frames a node sends;
// a silent node (bus-off) also receives nothing. All random choices come from per-node seeded
// streams, so a lockstep run with the same inputs is bit-identical.
// Time: now_ns is passed in (lockstep: step × period; real time: CLOCK_MONOTONIC). No allocation.
#include <array>
#include <cstdint>

#include "panohead/can/can_bus.hpp"
#include "panohead/can_protocol.hpp"
#include "panohead/sim/drive.hpp"
#include "panohead/sim/encoder.hpp"
#include "panohead/sim/injection.hpp"
#include "panohead/sim/plant.hpp"
#include "panohead/sim/rng.hpp"

namespace panohead::sim {

struct StopContact {
  bool positive = false;
  bool negative = false;
};
// The stop contacts a drive reports: those blocking its motor's positive / negative direction.
// The yaw drive (no stops) reports its output's home flag as positive (Plant::yaw_home_flag_closed).
StopContact stop_contact(const Plant& plant, int motor);

class NeckNodes {
 public:
  NeckNodes(const PlantParams& p, can::Bus& bus, bool lockstep);
  // Boot-up heartbeats (CANopen NMT state 0) of every node.
  void start();
  // Handles one received frame; returns true for a SYNC (in lockstep the caller then calls step()).
  bool on_frame(const can::Frame& f, std::int64_t now_ns);
  // Integrates one period starting at now_ns with the last valid commands and sends the feedback:
  // integrate() then send_step_frames() (the runner publishes the truth in between, so a test that
  // has seen a step's feedback reads that step's truth).
  void step(std::int64_t now_ns);
  void integrate(std::int64_t now_ns);
  void send_step_frames();
  void set_injection(const Injection& inj) { inj_ = inj; }
  const Injection& injection() const { return inj_; }
  void fill_truth(Truth& t) const;
  std::int64_t steps() const { return plant_.state().step; }
  std::int64_t period_ns() const { return period_ns_; }
  const Plant& plant() const { return plant_; }
  const DriveLogic& drive(int i) const { return drive_[i]; }
  std::uint32_t tx_errors() const { return tx_errors_; }

 private:
  struct Delayed {
    can::Frame frame{};
    std::int64_t due_step = 0;
    bool used = false;
  };
  static constexpr int kDelaySlots = 64;

  void transmit(int node, const can::Frame& f);
  void send_raw(int node, const can::Frame& f);
  bool send_with_retry(const can::Frame& f);
  void send_estop(bool active);
  std::uint16_t reported_count(int node);

  PlantParams p_;
  can::Bus& bus_;
  bool lockstep_;
  std::int64_t period_ns_;
  std::int64_t slow_every_steps_;
  Plant plant_;
  std::array<DriveLogic, kMotorCount> drive_{};
  std::array<Encoder, kMotorCount> encoder_{};
  std::array<Rng, kMotorCount> rng_{};
  std::array<can::proto::E2eChecker, kMotorCount> cmd_check_{}, cfg_check_{};
  std::array<std::uint8_t, kMotorCount> fb_counter_{}, status_counter_{};
  std::array<std::uint16_t, kMotorCount> frozen_count_{}, last_reported_{};
  std::array<bool, kMotorCount> broken_{};
  std::array<std::uint32_t, kMotorCount> jump_serial_seen_{}, frames_sent_{}, commands_ok_{};
  std::array<std::array<Delayed, kDelaySlots>, kMotorCount> delayed_{};
  Injection inj_{};
  bool bus_estop_ = false;
  bool line_estop_sent_ = false;
  std::int64_t line_estop_since_step_ = 0;
  std::uint8_t estop_counter_ = 0;
  std::int64_t schedule_step_ = 0;  // lockstep: the SYNC's step number; real time: own step count
  bool have_sync_ = false;
  std::uint16_t last_sync_ = 0;
  std::uint32_t sync_gaps_ = 0;
  std::uint32_t tx_errors_ = 0;
};

}  // namespace panohead::sim
