#pragma once
// Closed-loop fixture: the pure Controller against SimDrives (sim_motor's plant model in process),
// lockstep by construction: receive feedback(n) → step → send commands(n+1).
#include <cmath>

#include "panohead/neck/controller.hpp"
#include "panohead/neck/sim_drives.hpp"

namespace panohead::neck::testing {

inline sim::PlantParams plant_params() { return sim::PlantParams::defaults(); }
// Defaults with "parked" pitch/roll homing: the plant starts at zero and homing begins before
// gravity moves it, so tests that are not about homing skip the slow hard-stop search.
inline ControllerConfig fixture_config() {
  ControllerConfig c = ControllerConfig::defaults();
  c.homing.pitch_roll = PitchRollHoming::parked;
  return c;
}

struct Loop {
  explicit Loop(const ControllerConfig& c = fixture_config(), const sim::PlantParams& p = plant_params())
      : ctl(c), drives(p) {}
  ControlOutput cycle() {
    drives.receive(in, n, 0);
    last = ctl.step(in);
    drives.send(last, n);
    ++n;
    return last;
  }
  void run(int cycles) {
    for (int i = 0; i < cycles; ++i) cycle();
  }
  CommandReply command(Command::Kind k) {
    Command c;
    c.kind = k;
    return ctl.handle(c, in.now_ns);
  }
  CommandReply joint(const Vec3& q, double max_velocity = 0.0) {
    Command c;
    c.kind = Command::Kind::joint_target;
    c.joint_rad = q;
    c.max_velocity_rad_s = max_velocity;
    return ctl.handle(c, in.now_ns);
  }
  // Homes and enables; returns false with the mode on failure.
  bool home_and_ready(int max_cycles = 5000) {
    run(5);
    if (command(Command::Kind::home).code != Result::ok) return false;
    for (int i = 0; i < max_cycles && ctl.mode() == Mode::homing; ++i) cycle();
    return ctl.mode() == Mode::ready;
  }
  Vec3 truth() const {
    const auto& s = drives.plant().state();
    return {s.joint[0].angle_rad, s.joint[1].angle_rad, s.joint[2].angle_rad};
  }
  Controller ctl;
  SimDrives drives;
  ControlInput in{};
  ControlOutput last{};
  std::uint64_t n = 0;
};

}  // namespace panohead::neck::testing
