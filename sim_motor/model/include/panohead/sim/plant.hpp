#pragma once
// The physically modelled neck (SPEC §1, §6): three brushed DC motors with their drives' H-bridges,
// compliant gearboxes with backlash, the pitch/roll differential, head inertia, gravity and
// joint-side end stops. Pure: no I/O, no allocation, time passed in as the fixed period.
//
// Integration per period (period_us / substeps = h):
//   1. gear torque τg = k·dz(δ) + c·δ̇ when |δ| > backlash/2 (else 0), δ = θm/N − a_joint, with
//      a_joint = yaw (yaw motor), pitch ± roll (motors A/B, differential.hpp);
//   2. current: exact solution of L di/dt = V − R i − Ke ω over h with ω held (unconditionally
//      stable for any L/R), V from the bridge (voltage or duty mode), clipped by the current limit;
//   3. motor speed: semi-implicit in viscous friction, Coulomb friction (plus an engaged holding
//      brake's torque) as an implicit stick/slip step (never reverses the speed), then θm += h ω
//      (symplectic Euler);
//   4. joints: J q̈ = τ_gears + τ_gravity + τ_stop − b q̇, symplectic Euler.
#include <array>
#include <cstdint>

#include "panohead/sim/params.hpp"

namespace panohead::sim {

enum class BridgeMode : std::uint8_t { voltage = 0, duty = 1 };

// What one drive's power stage does during a period.
struct BridgeCommand {
  bool output_on = false;                 // off: bridge open, the motor coasts (current 0)
  BridgeMode mode = BridgeMode::voltage;  // voltage: V = cmd (supply-compensated); duty: V = cmd/24 V · V_bus
  double command_v = 0.0;                 // [−24, 24] V
  double current_limit_a = 2.0;           // cycle-by-cycle limit (the bridge chops the voltage)
};

struct PlantInputs {
  std::array<BridgeCommand, kMotorCount> bridge{};
  std::array<bool, kMotorCount> rotor_locked{};  // injected stall: the motor shaft is jammed
  bool brakes_released_by_hand = false;          // test bench: the brakes' manual release lever
  double supply_sag_v = 0.0;                     // injected drop of the supply voltage
};

struct MotorState {
  double current_a = 0.0;
  double angle_rad = 0.0;   // motor shaft, unbounded
  double speed_rad_s = 0.0;
  double applied_v = 0.0;   // bridge output of the last sub-step
};

struct JointState {
  double angle_rad = 0.0;
  double speed_rad_s = 0.0;
};

struct PlantState {
  std::array<MotorState, kMotorCount> motor{};
  std::array<JointState, kJointCount> joint{};
  std::array<double, kMotorCount> gear_torque_nm{};  // at the gear outputs, acting on the load
  std::array<bool, kMotorCount> brake_engaged{};     // holding brake fitted, bridge off, not released by hand
  std::array<bool, kJointCount> stop_max{};          // in contact with the positive stop
  std::array<bool, kJointCount> stop_min{};
  double bus_voltage_v = 24.0;
  std::int64_t step = 0;                             // periods integrated
  std::int64_t time_ns = 0;                          // step × period
};

// The exact current update (item 2 above) for one motor over h: returns the new current and
// writes the applied bridge voltage. decay = exp(−h R / L), precomputed.
double current_step(const MotorParams& m, double current_a, double speed_rad_s, double bridge_v, double bus_v,
                    double limit_a, double decay, double* applied_v);

// The bridge output voltage before current limiting: voltage mode clamps the command to ±V_bus;
// duty mode applies duty = cmd / 24 V (clamped to ±1) to the bus.
double bridge_voltage(const BridgeCommand& c, double bus_v, double nominal_v);

// One motor's mechanical sub-step (item 3): load_nm is the gear reaction on the motor shaft;
// brake_nm is the holding torque of an engaged brake (0: released or none), added to the shaft's
// Coulomb friction: it holds the shaft while the net torque stays below it, and slips above.
void motor_mech_step(const MotorParams& m, MotorState& s, double load_nm, double h_s, bool locked, double brake_nm = 0.0);

// Gravity torques on pitch and roll (see GravityParams).
struct GravityTorque {
  double pitch_nm = 0.0;
  double roll_nm = 0.0;
};
GravityTorque gravity_torque(const GravityParams& g, double pitch_rad, double roll_rad);

class Plant {
 public:
  // p must pass validate(); the plant starts at rest at p.initial_joint_rad, gears centred.
  explicit Plant(const PlantParams& p);
  void reset();
  // Integrates exactly one period.
  void step(const PlantInputs& in);
  const PlantState& state() const { return s_; }
  // Supply at the drives: nominal − sag − source resistance × Σ|i| (the value the next sub-step uses).
  double bus_voltage_v(double sag_v) const;
  const PlantParams& params() const { return p_; }
  double period_s() const { return h_ * p_.substeps; }
  // Joint-side angle each gear output drives (yaw, pitch+roll, pitch−roll).
  std::array<double, kMotorCount> gear_input_angles_rad() const;
  // Yaw home flag state (HomeFlagParams): closed while the true yaw is past the edge; false if not fitted.
  bool yaw_home_flag_closed() const;

 private:
  PlantParams p_;
  PlantState s_{};
  double h_ = 0.0;
  std::array<double, kMotorCount> decay_{};
};

}  // namespace panohead::sim
