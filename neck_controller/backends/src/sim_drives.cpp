#include "panohead/neck/sim_drives.hpp"

namespace panohead::neck {

SimDrives::SimDrives(const sim::PlantParams& p) : plant_(p) {
  for (int m = 0; m < kMotors; ++m) {
    enc_[m] = sim::Encoder(p.encoder, plant_.state().motor[m].angle_rad);
    logic_[m] = sim::DriveLogic(p.drive, p.supply);
  }
}

void SimDrives::set_estop_line(bool active) {
  estop_ = active;
  for (auto& l : logic_) l.set_estop(active);
}

void SimDrives::send(const ControlOutput& out, std::uint64_t /*cycle*/) {
  for (int m = 0; m < kMotors; ++m) {
    logic_[m].on_command(out.enable[m], out.voltage_v[m], out.clear_fault, now_ns_);
    logic_[m].on_config(sim::BridgeMode::voltage, out.current_limit_a[m] > 0 ? out.current_limit_a[m] : 2.0);
  }
}

void SimDrives::receive(ControlInput& in, std::uint64_t cycle, int /*timeout_us*/) {
  const double period_s = plant_.period_s();
  for (int m = 0; m < kMotors; ++m) inputs_.bridge[m] = logic_[m].begin_period(now_ns_, plant_.state().bus_voltage_v);
  plant_.step(inputs_);
  now_ns_ = plant_.state().time_ns;
  const auto& s = plant_.state();
  in.now_ns = now_ns_;
  in.estop = estop_;
  for (int m = 0; m < kMotors; ++m) {
    logic_[m].end_period(s.motor[m].current_a, s.motor[m].speed_rad_s, period_s);
    enc_[m].update(s.motor[m].angle_rad);
    DriveInput& d = in.drive[m];
    d = DriveInput{};
    d.feedback = !drop_[m];
    d.encoder_count = enc_[m].counter16();
    d.state = static_cast<std::uint8_t>(logic_[m].state());
    // Stop contacts as sim_motor's nodes report them: those blocking the motor's direction
    // (yaw: none, its stop_pos carries the home flag; A = pitch + roll; B = pitch − roll).
    if (m == kMotorYaw) {
      d.stop_pos = plant_.yaw_home_flag_closed();
    } else if (m == kMotorA) {
      d.stop_pos = s.stop_max[sim::kJointPitch] || s.stop_max[sim::kJointRoll];
      d.stop_neg = s.stop_min[sim::kJointPitch] || s.stop_min[sim::kJointRoll];
    } else if (m == kMotorB) {
      d.stop_pos = s.stop_max[sim::kJointPitch] || s.stop_min[sim::kJointRoll];
      d.stop_neg = s.stop_min[sim::kJointPitch] || s.stop_max[sim::kJointRoll];
    }
    d.bad_frames = static_cast<std::uint16_t>(corrupt_[m]);
    if (status_period_cycles > 0 && static_cast<int>(cycle % static_cast<std::uint64_t>(status_period_cycles)) == m + 1) {
      d.status = true;
      d.index_valid = enc_[m].index_valid();
      d.index_latch = enc_[m].index_latch();
      d.current_a = s.motor[m].current_a;
      d.faults = logic_[m].take_status_faults();
    }
  }
}

}  // namespace panohead::neck
