#include "panohead/sim/sim_config.hpp"

#include <numbers>

#include "panohead/config.hpp"

namespace panohead::sim {

namespace {

using config::Reader;
using config::Section;
constexpr double kDeg = std::numbers::pi / 180.0;

MotorParams read_motor(const Section& s, const MotorParams& d) {
  MotorParams m;
  m.resistance_ohm = s.number("resistance_ohm", 0.01, 1000, d.resistance_ohm);
  m.inductance_h = s.number("inductance_mh", 0.001, 100, d.inductance_h * 1e3) * 1e-3;
  m.torque_constant_nm_per_a = s.number("torque_constant_nm_per_a", 1e-4, 10, d.torque_constant_nm_per_a);
  m.back_emf_v_s_per_rad = s.number("back_emf_v_s_per_rad", 1e-4, 10, d.back_emf_v_s_per_rad);
  m.rotor_inertia_kg_m2 = s.number("rotor_inertia_g_cm2", 0.01, 1e5, d.rotor_inertia_kg_m2 * 1e7) * 1e-7;
  m.viscous_nm_s_per_rad = s.number("viscous_nm_s_per_rad", 0, 1, d.viscous_nm_s_per_rad);
  m.coulomb_nm = s.number("coulomb_mnm", 0, 1000, d.coulomb_nm * 1e3) * 1e-3;
  m.gear_ratio = s.number("gear_ratio", 1, 10000, d.gear_ratio);
  m.backlash_rad = s.number("backlash_deg", 0, 5, d.backlash_rad / kDeg) * kDeg;
  m.gear_stiffness_nm_per_rad = s.number("gear_stiffness_nm_per_rad", 10, 1e6, d.gear_stiffness_nm_per_rad);
  m.gear_damping_nm_s_per_rad = s.number("gear_damping_nm_s_per_rad", 0, 1e4, d.gear_damping_nm_s_per_rad);
  m.brake_holding_nm = s.number("brake_holding_mnm", 0, 1000, d.brake_holding_nm * 1e3) * 1e-3;
  return m;
}

void read_joint(const Section& s, JointParams& j, double& initial_rad) {
  j.inertia_kg_m2 = s.number("inertia_kg_m2", 1e-5, 10, j.inertia_kg_m2);
  j.viscous_nm_s_per_rad = s.number("viscous_nm_s_per_rad", 0, 100, j.viscous_nm_s_per_rad);
  if (j.has_stops) {
    const double stop = s.number("stop_deg", 1, 90, j.stop_max_rad / kDeg) * kDeg;
    j.stop_min_rad = -stop;
    j.stop_max_rad = stop;
    initial_rad = s.number("initial_deg", -90, 90, 0.0) * kDeg;
    if (!(initial_rad > j.stop_min_rad && initial_rad < j.stop_max_rad))
      s.fail("initial_deg", "must lie strictly between the stops ±" + std::to_string(stop / kDeg) + "°");
  } else {
    initial_rad = s.number("initial_deg", -180, 180, 0.0) * kDeg;
  }
}

SimConfig load(Reader& r, const std::string& name) {
  SimConfig c;
  auto& p = c.plant;
  const auto root = r.root();
  const auto plant = root.section("plant");
  p.period_us = static_cast<int>(plant.integer("period_us", 100, 10000, p.period_us));
  p.substeps = static_cast<int>(plant.integer("substeps", 1, 1000, p.substeps));
  p.seed = static_cast<std::uint64_t>(plant.integer("seed", 0, 2147483647, 1));

  const auto supply = root.section("supply");
  p.supply.nominal_v = supply.number("nominal_v", 6, 48, p.supply.nominal_v);
  p.supply.source_resistance_ohm = supply.number("source_resistance_ohm", 0, 10, p.supply.source_resistance_ohm);
  p.supply.undervoltage_v = supply.number("undervoltage_v", 0, 47, p.supply.undervoltage_v);
  if (p.supply.undervoltage_v >= p.supply.nominal_v) supply.fail("undervoltage_v", "must be below supply.nominal_v");

  const auto drive = root.section("drive");
  p.drive.default_current_limit_a = drive.number("default_current_limit_a", 0, 12.75, p.drive.default_current_limit_a);
  p.drive.overcurrent_a = drive.number("overcurrent_a", 0.1, 50, p.drive.overcurrent_a);
  if (p.drive.overcurrent_a <= p.drive.default_current_limit_a)
    drive.fail("overcurrent_a", "must exceed drive.default_current_limit_a");
  p.drive.command_timeout_s = drive.number("command_timeout_ms", 1, 1000, 10.0) * 1e-3;
  p.drive.stall_current_fraction = drive.number("stall_current_fraction", 0.1, 1, p.drive.stall_current_fraction);
  p.drive.stall_speed_rad_s = drive.number("stall_speed_rad_s", 0, 100, p.drive.stall_speed_rad_s);
  p.drive.stall_time_s = drive.number("stall_time_ms", 1, 10000, 200.0) * 1e-3;

  const auto pr = read_motor(root.section("pitch_roll_motor"), p.motor[kMotorA]);
  p.motor[kMotorA] = pr;
  p.motor[kMotorB] = pr;
  p.motor[kYaw] = read_motor(root.section("yaw_motor"), p.motor[kYaw]);

  const auto joints = root.section("joints");
  const auto yaw = joints.section("yaw");
  read_joint(yaw, p.joint[kJointYaw], p.initial_joint_rad[kJointYaw]);
  p.yaw_home_flag.fitted = yaw.boolean("home_flag", true);
  p.yaw_home_flag.edge_rad = yaw.number("home_flag_edge_deg", -90, 90, 0.0) * kDeg;
  read_joint(joints.section("pitch"), p.joint[kJointPitch], p.initial_joint_rad[kJointPitch]);
  read_joint(joints.section("roll"), p.joint[kJointRoll], p.initial_joint_rad[kJointRoll]);

  const auto stops = root.section("stops");
  p.stop.stiffness_nm_per_rad = stops.number("stiffness_nm_per_rad", 100, 1e7, p.stop.stiffness_nm_per_rad);
  p.stop.damping_nm_s_per_rad = stops.number("damping_nm_s_per_rad", 0, 1e5, p.stop.damping_nm_s_per_rad);

  const auto g = root.section("gravity");
  p.gravity.head_mass_kg = g.number("head_mass_kg", 0, 20, p.gravity.head_mass_kg);
  p.gravity.com_forward_m = g.number("com_forward_m", -0.5, 0.5, p.gravity.com_forward_m);
  p.gravity.com_up_m = g.number("com_up_m", -0.5, 0.5, p.gravity.com_up_m);
  p.gravity.g_m_s2 = g.number("g_m_s2", 0, 20, p.gravity.g_m_s2);

  const auto enc = root.section("encoder");
  p.encoder.lines_per_rev = static_cast<int>(enc.integer("lines_per_rev", 1, 100000, p.encoder.lines_per_rev));
  const double index_deg = enc.number("index_deg", 0, 360, 0.0);
  if (index_deg >= 360.0) enc.fail("index_deg", "must be in [0, 360)");
  p.encoder.index_angle_rad = index_deg * kDeg;
  p.encoder.noise_counts = enc.number("noise_counts", 0, 100, p.encoder.noise_counts);

  const auto rt = root.section("realtime");
  c.realtime.priority = static_cast<int>(rt.integer("priority", 0, 99, 0));
  c.realtime.lock_memory = rt.boolean("lock_memory", false);
  r.finish();

  if (const auto problem = validate(p); !problem.empty()) {
    throw config::ConfigError(name + ": inconsistent parameters: " + problem);
  }
  return c;
}

}  // namespace

SimConfig load_sim_config_file(const std::string& path) {
  auto r = Reader::from_file(path);
  return load(r, path);
}

SimConfig load_sim_config_text(const std::string& yaml_text, const std::string& name) {
  auto r = Reader::from_string(yaml_text, name);
  return load(r, name);
}

}  // namespace panohead::sim
