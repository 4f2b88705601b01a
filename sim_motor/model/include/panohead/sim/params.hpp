#pragma once
// Parameters of the simulated neck (SPEC §1, §6): motors, gearboxes, joints, gravity, drives and
// encoders. Plain structs in SI units; loaded and range-checked from config/sim_motor.yaml by
// sim_config.hpp, checked again for physical consistency by validate().
#include <array>
#include <cstdint>
#include <string>

namespace panohead::sim {

// Drive/motor index, as on the CAN bus (protocol: drive index 0 yaw, 1 motor A, 2 motor B).
inline constexpr int kYaw = 0, kMotorA = 1, kMotorB = 2, kMotorCount = 3;
// Joint index.
inline constexpr int kJointYaw = 0, kJointPitch = 1, kJointRoll = 2, kJointCount = 3;

// Brushed DC motor with its gearbox. Electrical: L di/dt = V − R i − Ke ω_m.
// Mechanical (motor side): J ω̇_m = Kt i − B ω_m − τ_c sgn(ω_m) − τ_gear / N, with τ_c raised by
// the holding brake's torque while the brake is engaged (a brake is a dry-friction clutch).
struct MotorParams {
  double resistance_ohm = 2.32;
  double inductance_h = 0.24e-3;
  double torque_constant_nm_per_a = 0.0234;
  double back_emf_v_s_per_rad = 0.0234;   // equals Kt in SI units for an ideal machine
  double rotor_inertia_kg_m2 = 1.08e-6;   // rotor + gearbox input stage
  double viscous_nm_s_per_rad = 2.0e-7;   // motor-side viscous friction
  double coulomb_nm = 0.5e-3;             // motor-side Coulomb friction
  double gear_ratio = 138.0;              // motor turns per gear output turn
  double backlash_rad = 0.0017;           // total dead band at the gear output (joint side)
  double gear_stiffness_nm_per_rad = 3000.0;   // output-side torsional stiffness when engaged
  double gear_damping_nm_s_per_rad = 3.0;      // output-side damping when engaged
  // Spring-applied (power-off) holding brake on the motor shaft: engaged while the drive's bridge
  // is off, released while it is powered. 0: no brake fitted (the shaft coasts when unpowered).
  double brake_holding_nm = 0.0;
};

// Joint-side (load) parameters. Stops are joint-side spring–dampers; yaw has none.
struct JointParams {
  double inertia_kg_m2 = 0.012;          // head inertia about this joint axis
  double viscous_nm_s_per_rad = 0.01;    // bearing friction
  bool has_stops = true;
  double stop_min_rad = -0.6981317;      // -40°
  double stop_max_rad = 0.6981317;       // +40°
};

// Half-range home flag on the yaw output (the yaw joint has no stops, and its encoder index repeats
// every motor revolution = 360°/ratio of yaw): a switch closed while yaw > edge_rad, open otherwise.
struct HomeFlagParams {
  bool fitted = true;
  double edge_rad = 0.0;
};

struct StopParams {
  double stiffness_nm_per_rad = 2.0e4;
  double damping_nm_s_per_rad = 20.0;
};

// Head centre of mass in the head frame H (docs/frames.md): com_forward along +x, com_up along +z.
// Potential U = m g (x_c sin p + z_c cos p cos r)  (pitch p, roll r; yaw does not change height):
//   τ_pitch = −∂U/∂p = −m g (x_c cos p − z_c sin p cos r),   τ_roll = −∂U/∂r = m g z_c cos p sin r.
struct GravityParams {
  double head_mass_kg = 1.5;
  double com_forward_m = 0.02;
  double com_up_m = 0.05;
  double g_m_s2 = 9.81;
};

struct SupplyParams {
  double nominal_v = 24.0;
  double source_resistance_ohm = 0.0;  // load-dependent sag: V_bus = V_nom − sag − R_src Σ|i|
  double undervoltage_v = 18.0;        // below: drive fault (undervoltage), output off
};

struct DriveParams {
  double default_current_limit_a = 2.0;   // until a DRIVE_CONFIG arrives
  double overcurrent_a = 8.0;             // hardware trip (latched fault)
  double command_timeout_s = 0.010;       // SPEC §7: 10 ms without a valid DRIVE_CMD → off + fault
  double stall_current_fraction = 0.9;    // stall reported when |i| ≥ fraction × limit ...
  double stall_speed_rad_s = 1.0;         // ... and |ω_m| below this ...
  double stall_time_s = 0.2;              // ... for this long (reported, not latched: homing needs it)
};

struct EncoderParams {
  int lines_per_rev = 500;           // ×4 decoding → 2000 counts per motor revolution
  double index_angle_rad = 0.0;      // motor angle (mod 2π) of the index pulse
  double noise_counts = 0.0;         // std dev of additive read noise (0 = exact)
  int counts_per_rev() const { return 4 * lines_per_rev; }
};

struct PlantParams {
  std::array<MotorParams, kMotorCount> motor{};
  std::array<JointParams, kJointCount> joint{};
  StopParams stop{};
  GravityParams gravity{};
  SupplyParams supply{};
  DriveParams drive{};
  EncoderParams encoder{};
  HomeFlagParams yaw_home_flag{};
  std::array<double, kJointCount> initial_joint_rad{};  // yaw, pitch, roll at t = 0 (backlash centred)
  int period_us = 1000;
  int substeps = 20;
  std::uint64_t seed = 1;  // encoder noise and fault-injection random streams

  // Default neck: RE 25-class motors, pitch/roll 138:1 (0.0013°/count), yaw 60:1 with more backlash.
  static PlantParams defaults();
};

// Physical consistency checks the YAML ranges cannot express; returns "" or the first problem.
std::string validate(const PlantParams& p);

}  // namespace panohead::sim
