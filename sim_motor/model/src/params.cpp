#include "panohead/sim/params.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace panohead::sim {

namespace {
constexpr double deg(double d) { return d * std::numbers::pi / 180.0; }
}  // namespace

PlantParams PlantParams::defaults() {
  PlantParams p;
  // Pitch/roll motors A, B: 138:1 so that 360° / (2000 · 138) = 0.0013° per count (SPEC §1).
  p.motor[kMotorA] = MotorParams{};
  p.motor[kMotorB] = MotorParams{};
  // Yaw: less reduction and a looser gearbox (SPEC §1: "less power and gearing").
  p.motor[kYaw].gear_ratio = 60.0;
  p.motor[kYaw].backlash_rad = deg(0.3);
  p.joint[kJointYaw] = JointParams{0.015, 0.01, false, 0.0, 0.0};
  p.joint[kJointPitch] = JointParams{0.012, 0.01, true, deg(-40.0), deg(40.0)};
  p.joint[kJointRoll] = JointParams{0.010, 0.01, true, deg(-30.0), deg(30.0)};
  return p;
}

std::string validate(const PlantParams& p) {
  std::ostringstream e;
  for (int i = 0; i < kMotorCount; ++i) {
    const auto& m = p.motor[i];
    if (!(m.resistance_ohm > 0 && m.inductance_h > 0 && m.rotor_inertia_kg_m2 > 0 && m.gear_ratio > 0 &&
          m.torque_constant_nm_per_a > 0 && m.back_emf_v_s_per_rad > 0)) {
      e << "motor " << i << ": R, L, Kt, Ke, J and gear ratio must be positive";
      return e.str();
    }
    if (!(m.brake_holding_nm >= 0)) {
      e << "motor " << i << ": brake holding torque must be >= 0";
      return e.str();
    }
    if (m.backlash_rad < 0 || m.gear_stiffness_nm_per_rad <= 0 || m.gear_damping_nm_s_per_rad < 0) {
      e << "motor " << i << ": backlash ≥ 0, gear stiffness > 0, damping ≥ 0 required";
      return e.str();
    }
  }
  for (int j = 0; j < kJointCount; ++j) {
    const auto& jp = p.joint[j];
    if (!(jp.inertia_kg_m2 > 0)) return "joint inertia must be positive";
    if (jp.has_stops && !(jp.stop_min_rad < 0 && jp.stop_max_rad > 0)) return "joint stops must bracket 0";
    if (jp.has_stops && !(p.initial_joint_rad[j] > jp.stop_min_rad && p.initial_joint_rad[j] < jp.stop_max_rad))
      return "initial joint angle must lie between the stops";
  }
  if (p.substeps < 1 || p.period_us < 1) return "period and substeps must be positive";
  if (p.supply.undervoltage_v >= p.supply.nominal_v) return "supply.undervoltage_v must be below supply.nominal_v";
  if (p.drive.overcurrent_a <= p.drive.default_current_limit_a)
    return "drive.overcurrent_a must exceed drive.default_current_limit_a";
  // Explicit parts of the integrator (gear, stops, joint damping) need ω·h well below 2; demand a
  // margin of 0.5 so a config that would ring or diverge is refused at load time.
  const double h = p.period_us * 1e-6 / p.substeps;
  for (int i = 0; i < kMotorCount; ++i) {
    const auto& m = p.motor[i];
    const double j_motor_out = m.rotor_inertia_kg_m2 * m.gear_ratio * m.gear_ratio;
    const double j_load = i == kYaw ? p.joint[kJointYaw].inertia_kg_m2
                                    : std::min(p.joint[kJointPitch].inertia_kg_m2, p.joint[kJointRoll].inertia_kg_m2) / 2.0;
    const double w_gear = std::sqrt(m.gear_stiffness_nm_per_rad * (1.0 / j_motor_out + 1.0 / j_load));
    if (w_gear * h > 0.5) {
      e << "motor " << i << ": gear mode " << w_gear << " rad/s is too stiff for the sub-step " << h
        << " s (ω·h = " << w_gear * h << " > 0.5): raise plant.substeps or lower the gear stiffness";
      return e.str();
    }
  }
  for (int j = 0; j < kJointCount; ++j) {
    if (!p.joint[j].has_stops) continue;
    const double w_stop = std::sqrt(p.stop.stiffness_nm_per_rad / p.joint[j].inertia_kg_m2);
    if (w_stop * h > 0.5) {
      e << "joint " << j << ": stop contact mode " << w_stop << " rad/s too stiff for the sub-step " << h
        << " s: raise plant.substeps or lower stops.stiffness_nm_per_rad";
      return e.str();
    }
  }
  return "";
}

}  // namespace panohead::sim
