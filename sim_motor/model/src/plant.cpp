#include "panohead/sim/plant.hpp"

#include <algorithm>
#include <cmath>

#include "panohead/sim/differential.hpp"

namespace panohead::sim {

double bridge_voltage(const BridgeCommand& c, double bus_v, double nominal_v) {
  if (!c.output_on) return 0.0;
  if (c.mode == BridgeMode::duty) {
    const double duty = std::clamp(c.command_v / nominal_v, -1.0, 1.0);
    return duty * bus_v;
  }
  return std::clamp(c.command_v, -bus_v, bus_v);
}

double current_step(const MotorParams& m, double current_a, double speed_rad_s, double bridge_v, double bus_v,
                    double limit_a, double decay, double* applied_v) {
  const double emf = m.back_emf_v_s_per_rad * speed_rad_s;
  auto after = [&](double v) { return (v - emf) / m.resistance_ohm * (1.0 - decay) + current_a * decay; };
  double v = bridge_v;
  double i1 = after(v);
  if (std::abs(i1) > limit_a) {
    // Cycle-by-cycle limit: the voltage that lands exactly on the limit (the update is affine in v).
    const double target = std::copysign(limit_a, i1);
    v = std::clamp(emf + m.resistance_ohm * (target - current_a * decay) / (1.0 - decay), -bus_v, bus_v);
    i1 = after(v);
  }
  if (applied_v) *applied_v = v;
  return i1;
}

void motor_mech_step(const MotorParams& m, MotorState& s, double load_nm, double h_s, bool locked, double brake_nm) {
  if (locked) {
    s.speed_rad_s = 0.0;
    return;
  }
  const double j = m.rotor_inertia_kg_m2;
  const double damp = 1.0 + h_s * m.viscous_nm_s_per_rad / j;
  const double w_free = (s.speed_rad_s + h_s * (m.torque_constant_nm_per_a * s.current_a - load_nm) / j) / damp;
  const double dw_coulomb = h_s * (m.coulomb_nm + brake_nm) / j / damp;
  // Coulomb friction can stop the shaft but never reverse it (implicit stick/slip).
  s.speed_rad_s = std::abs(w_free) <= dw_coulomb ? 0.0 : w_free - std::copysign(dw_coulomb, w_free);
  s.angle_rad += h_s * s.speed_rad_s;
}

GravityTorque gravity_torque(const GravityParams& g, double pitch_rad, double roll_rad) {
  const double mg = g.head_mass_kg * g.g_m_s2;
  const double cp = std::cos(pitch_rad), sp = std::sin(pitch_rad);
  return {-mg * (g.com_forward_m * cp - g.com_up_m * sp * std::cos(roll_rad)),
          mg * g.com_up_m * cp * std::sin(roll_rad)};
}

Plant::Plant(const PlantParams& p) : p_(p) {
  h_ = p_.period_us * 1e-6 / p_.substeps;
  for (int i = 0; i < kMotorCount; ++i)
    decay_[i] = std::exp(-h_ * p_.motor[i].resistance_ohm / p_.motor[i].inductance_h);
  reset();
}

void Plant::reset() {
  s_ = PlantState{};
  s_.bus_voltage_v = p_.supply.nominal_v;
  for (int j = 0; j < kJointCount; ++j) s_.joint[j].angle_rad = p_.initial_joint_rad[j];
  const auto a = gear_input_angles_rad();
  for (int i = 0; i < kMotorCount; ++i) s_.motor[i].angle_rad = a[i] * p_.motor[i].gear_ratio;
}

bool Plant::yaw_home_flag_closed() const {
  return p_.yaw_home_flag.fitted && s_.joint[kJointYaw].angle_rad > p_.yaw_home_flag.edge_rad;
}

std::array<double, kMotorCount> Plant::gear_input_angles_rad() const {
  const auto ab = differential::outputs_from_joints({s_.joint[kJointPitch].angle_rad, s_.joint[kJointRoll].angle_rad});
  return {s_.joint[kJointYaw].angle_rad, ab.a, ab.b};
}

double Plant::bus_voltage_v(double sag_v) const {
  double total_current = 0.0;
  for (const auto& m : s_.motor) total_current += std::abs(m.current_a);
  return std::max(0.0, p_.supply.nominal_v - sag_v - p_.supply.source_resistance_ohm * total_current);
}

void Plant::step(const PlantInputs& in) {
  for (int sub = 0; sub < p_.substeps; ++sub) {
    const double bus_v = bus_voltage_v(in.supply_sag_v);
    s_.bus_voltage_v = bus_v;

    // 1. Gear torques from the present positions.
    const auto ab = differential::outputs_from_joints({s_.joint[kJointPitch].angle_rad, s_.joint[kJointRoll].angle_rad});
    const auto abd = differential::outputs_from_joints({s_.joint[kJointPitch].speed_rad_s, s_.joint[kJointRoll].speed_rad_s});
    const std::array<double, kMotorCount> a{s_.joint[kJointYaw].angle_rad, ab.a, ab.b};
    const std::array<double, kMotorCount> ad{s_.joint[kJointYaw].speed_rad_s, abd.a, abd.b};
    for (int i = 0; i < kMotorCount; ++i) {
      const auto& m = p_.motor[i];
      const double delta = s_.motor[i].angle_rad / m.gear_ratio - a[i];
      const double half = m.backlash_rad / 2.0;
      double tau = 0.0;
      if (delta > half || delta < -half) {
        const double dz = delta > half ? delta - half : delta + half;
        const double rate = s_.motor[i].speed_rad_s / m.gear_ratio - ad[i];
        tau = m.gear_stiffness_nm_per_rad * dz + m.gear_damping_nm_s_per_rad * rate;
        // A gear tooth pushes, it never pulls: damping may not reverse the contact force.
        if (tau * dz < 0) tau = 0.0;
      }
      s_.gear_torque_nm[i] = tau;
    }

    // 2./3. Drives and motors.
    for (int i = 0; i < kMotorCount; ++i) {
      const auto& m = p_.motor[i];
      auto& ms = s_.motor[i];
      const auto& bc = in.bridge[i];
      s_.brake_engaged[i] = m.brake_holding_nm > 0.0 && !bc.output_on && !in.brakes_released_by_hand;
      if (!bc.output_on) {
        ms.current_a = 0.0;  // bridge open: no current path (back-EMF below the bus voltage)
        ms.applied_v = 0.0;
      } else {
        const double v = bridge_voltage(bc, bus_v, p_.supply.nominal_v);
        ms.current_a = current_step(m, ms.current_a, ms.speed_rad_s, v, bus_v, std::max(0.0, bc.current_limit_a),
                                    decay_[i], &ms.applied_v);
      }
      motor_mech_step(m, ms, s_.gear_torque_nm[i] / m.gear_ratio, h_, in.rotor_locked[i],
                      s_.brake_engaged[i] ? m.brake_holding_nm : 0.0);
    }

    // 4. Joints: gear torques through the differential, gravity, stops, bearing friction.
    const auto t_pr = differential::joint_torques_from_outputs({s_.gear_torque_nm[kMotorA], s_.gear_torque_nm[kMotorB]});
    const auto grav = gravity_torque(p_.gravity, s_.joint[kJointPitch].angle_rad, s_.joint[kJointRoll].angle_rad);
    const std::array<double, kJointCount> tau_drive{s_.gear_torque_nm[kYaw], t_pr.pitch + grav.pitch_nm,
                                                    t_pr.roll + grav.roll_nm};
    for (int j = 0; j < kJointCount; ++j) {
      const auto& jp = p_.joint[j];
      auto& js = s_.joint[j];
      double tau = tau_drive[j] - jp.viscous_nm_s_per_rad * js.speed_rad_s;
      s_.stop_max[j] = s_.stop_min[j] = false;
      if (jp.has_stops) {
        if (js.angle_rad > jp.stop_max_rad) {
          s_.stop_max[j] = true;
          tau += std::min(0.0, -p_.stop.stiffness_nm_per_rad * (js.angle_rad - jp.stop_max_rad) -
                                   p_.stop.damping_nm_s_per_rad * js.speed_rad_s);
        } else if (js.angle_rad < jp.stop_min_rad) {
          s_.stop_min[j] = true;
          tau += std::max(0.0, -p_.stop.stiffness_nm_per_rad * (js.angle_rad - jp.stop_min_rad) -
                                   p_.stop.damping_nm_s_per_rad * js.speed_rad_s);
        }
      }
      js.speed_rad_s += h_ * tau / jp.inertia_kg_m2;
      js.angle_rad += h_ * js.speed_rad_s;
    }
  }
  ++s_.step;
  s_.time_ns = s_.step * static_cast<std::int64_t>(p_.period_us) * 1000;
}

}  // namespace panohead::sim
