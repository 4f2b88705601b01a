#pragma once
// Simulated drives: sim_motor's plant, encoders and drive logic run in-process, one period per
// exchange (lockstep by construction). For closed-loop unit tests of the controller (the same
// plant model the sim_motor binary serves over CAN), with fault injection.
#include <array>
#include <cstdint>

#include "panohead/neck/drive_interface.hpp"
#include "panohead/sim/drive.hpp"
#include "panohead/sim/encoder.hpp"
#include "panohead/sim/plant.hpp"

namespace panohead::neck {

class SimDrives final : public DriveInterface {
 public:
  explicit SimDrives(const sim::PlantParams& p);
  void send(const ControlOutput& out, std::uint64_t cycle) override;
  void receive(ControlInput& in, std::uint64_t cycle, int timeout_us) override;
  std::string_view name() const override { return "sim"; }

  const sim::Plant& plant() const { return plant_; }
  // Fault injection.
  void drop_feedback(int motor, bool drop) { drop_[motor] = drop; }
  void corrupt_feedback(int motor, int bad_frames_per_cycle) { corrupt_[motor] = bad_frames_per_cycle; }
  void encoder_jump(int motor, std::int64_t counts) { enc_[motor].jump(counts); }
  void lock_rotor(int motor, bool locked) { inputs_.rotor_locked[motor] = locked; }
  void set_estop_line(bool active);
  // Every DRIVE_STATUS period (100 cycles) the status of each drive is reported.
  int status_period_cycles = 100;

 private:
  sim::Plant plant_;
  std::array<sim::Encoder, 3> enc_{};
  std::array<sim::DriveLogic, 3> logic_{};
  sim::PlantInputs inputs_{};
  std::array<bool, 3> drop_{};
  std::array<int, 3> corrupt_{};
  bool estop_ = false;
  std::int64_t now_ns_ = 0;
};

}  // namespace panohead::neck
