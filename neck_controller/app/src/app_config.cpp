#include "panohead/neck/app_config.hpp"

#include <cmath>
#include <cstdio>

#include "panohead/config.hpp"

namespace panohead::neck {

namespace {

using config::Section;

void read_pid(const Section& s, PidGains& g, const PidGains& d) {
  g.kp_v_per_rad = s.number("kp_v_per_rad", 0.0, 1e5, d.kp_v_per_rad);
  g.ki_v_per_rad_s = s.number("ki_v_per_rad_s", 0.0, 1e6, d.ki_v_per_rad_s);
  g.kd_v_s_per_rad = s.number("kd_v_s_per_rad", 0.0, 1e3, d.kd_v_s_per_rad);
  g.d_cutoff_hz = s.number("d_cutoff_hz", 1.0, 5000.0, d.d_cutoff_hz);
  g.output_limit_v = s.number("output_limit_v", 0.1, 24.0, d.output_limit_v);
  g.integral_limit_v = s.number("integral_limit_v", 0.0, 24.0, d.integral_limit_v);
  g.kaw_per_s = s.number("kaw_per_s", 0.0, 1e4, d.kaw_per_s);
}

void read_motor(const Section& s, MotorModel& m, const MotorModel& d) {
  m.resistance_ohm = s.number("resistance_ohm", 0.01, 100.0, d.resistance_ohm);
  m.torque_constant_nm_per_a = s.number("torque_constant_nm_per_a", 1e-4, 10.0, d.torque_constant_nm_per_a);
  m.back_emf_v_s_per_rad = s.number("back_emf_v_s_per_rad", 0.0, 10.0, d.back_emf_v_s_per_rad);
  m.inertia_out_kg_m2 = s.number("inertia_out_kg_m2", 0.0, 10.0, d.inertia_out_kg_m2);
  m.current_limit_a = s.number("current_limit_a", 0.05, 12.75, d.current_limit_a);
}

void read_axis(const Section& s, AxisLimits& l, const AxisLimits& d) {
  l.max_speed_rad_s = deg_to_rad(s.number("max_speed_deg_s", 1.0, 1000.0, rad_to_deg(d.max_speed_rad_s)));
  l.max_accel_rad_s2 = deg_to_rad(s.number("max_accel_deg_s2", 1.0, 1e5, rad_to_deg(d.max_accel_rad_s2)));
  l.max_jerk_rad_s3 = deg_to_rad(s.number("max_jerk_deg_s3", 1.0, 1e7, rad_to_deg(d.max_jerk_rad_s3)));
}

const char* const kMotorKeys[] = {"yaw", "a", "b"};
const char* const kJointKeys[] = {"yaw", "pitch", "roll"};

NeckConfig load(config::Reader& reader) {
  const ControllerConfig d = ControllerConfig::defaults();
  NeckConfig nc;
  nc.controller = d;
  ControllerConfig& c = nc.controller;
  AppConfig& a = nc.app;
  const Section root = reader.root();

  const Section control = root.section("control");
  a.period_us = static_cast<int>(control.integer("period_us", 100, 10000, 1000));
  a.lockstep = control.text("clock", std::string("realtime"), {"realtime", "lockstep"}) == "lockstep";
  a.rt_priority = static_cast<int>(control.integer("rt_priority", 1, 99, 80));
  a.cpu = static_cast<int>(control.integer("cpu", -1, 1023, -1));
  a.lockstep_timeout_ms = static_cast<int>(control.integer("lockstep_timeout_ms", 1, 60000, 1000));
  c.period_s = a.period_us * 1e-6;

  a.can_interface = root.section("can").text("interface", std::string("vcan0"));
  const Section gpio = root.section("gpio");
  a.estop_gpio_chip = gpio.text("estop_chip", std::string(""));
  a.estop_gpio_line = static_cast<int>(gpio.integer("estop_line", 0, 1023, 0));
  a.estop_active_low = gpio.boolean("estop_active_low", true);
  const Section dds = root.section("dds");
  a.dds_domain_id = static_cast<int>(dds.integer("domain_id", 0, 232, 0));
  a.joint_state_rate_hz = static_cast<int>(dds.integer("joint_state_rate_hz", 100, 1000, 100));

  const Section limits = root.section("limits");
  const auto margin = limits.numbers("soft_margin_deg", 3, 0.0, 20.0, std::vector<double>{2.0, 2.0, 2.0});
  c.range.max_rad[kYaw] = deg_to_rad(limits.number("yaw_range_deg", 10.0, 90.0, 90.0));
  c.range.min_rad[kYaw] = -c.range.max_rad[kYaw];
  for (int j = 0; j < kJoints; ++j) c.range.soft_margin_rad[j] = deg_to_rad(margin[j]);
  c.range.hard_limit_tolerance_rad = deg_to_rad(limits.number("hard_limit_tolerance_deg", 0.0, 5.0, 0.5));

  const Section gears = root.section("gears");
  c.gears.counts_per_rev = static_cast<int>(gears.integer("counts_per_rev", 4, 1 << 20, 2000));
  const auto ratio = gears.numbers("ratio", 3, 1.0, 1000.0, std::vector<double>{60.0, 138.0, 138.0});
  for (int m = 0; m < kMotors; ++m) c.gears.gear_ratio[m] = ratio[m];

  const Section motors = root.section("motors");
  const Section pid = root.section("pid");
  for (int m = 0; m < kMotors; ++m) {
    read_motor(motors.section(kMotorKeys[m]), c.motor[m], d.motor[m]);
    read_pid(pid.section(kMotorKeys[m]), c.pid[m], d.pid[m]);
  }
  const Section ff = root.section("feedforward");
  c.velocity_feedforward = ff.boolean("velocity", true);
  c.acceleration_feedforward = ff.boolean("acceleration", true);
  const Section grav = root.section("gravity");
  c.gravity.head_mass_kg = grav.number("head_mass_kg", 0.0, 20.0, d.gravity.head_mass_kg);
  c.gravity.com_forward_m = grav.number("com_forward_m", -0.5, 0.5, d.gravity.com_forward_m);
  c.gravity.com_up_m = grav.number("com_up_m", -0.5, 0.5, d.gravity.com_up_m);
  c.gravity.feedforward_scale = grav.number("feedforward_scale", 0.0, 2.0, d.gravity.feedforward_scale);

  const Section traj = root.section("trajectory");
  c.trajectory_omega_rad_s = traj.number("bandwidth_rad_s", 1.0, 1000.0, d.trajectory_omega_rad_s);
  for (int j = 0; j < kJoints; ++j) read_axis(traj.section(kJointKeys[j]), c.trajectory[j], d.trajectory[j]);

  const Section gaze = root.section("gaze");
  c.gaze.k_roll = gaze.number("k_roll", -1.0, 1.0, 0.3);
  c.gaze.disparity_far = gaze.number("disparity_far_rad", 0.0, 3.14159, 0.05);
  c.gaze.disparity_near = gaze.number("disparity_near_rad", 0.0, 3.14159, 0.3);

  const Section home = root.section("homing");
  c.homing.speed_rad_s = deg_to_rad(home.number("speed_deg_s", 0.1, 57.0, rad_to_deg(d.homing.speed_rad_s)));
  const double flag_edge_deg = home.number("yaw_flag_edge_deg", -80.0, 80.0, rad_to_deg(d.homing.yaw_flag_edge_rad));
  const double flag_search_deg = home.number("yaw_flag_search_deg", 1.0, 400.0, rad_to_deg(d.homing.yaw_flag_search_rad));
  // The flag search heads for the edge from wherever yaw was at power-on (it has no stop; ±90° is the
  // widest yaw range): from the far end that is 90° + |edge| of travel, so a shorter search would
  // fault homing_failed on a head that is only far from its flag's edge.
  constexpr double kYawStartMaxDeg = 90.0;
  if (flag_search_deg < kYawStartMaxDeg + std::fabs(flag_edge_deg)) {
    char reason[200];
    std::snprintf(reason, sizeof reason,
                  "must be >= 90 + |homing.yaw_flag_edge_deg| = %g deg (the search heads for the edge from anywhere in "
                  "+-90 deg of yaw), got %g",
                  kYawStartMaxDeg + std::fabs(flag_edge_deg), flag_search_deg);
    home.fail("yaw_flag_search_deg", reason);
  }
  c.homing.yaw_flag_edge_rad = deg_to_rad(flag_edge_deg);
  c.homing.yaw_flag_search_rad = deg_to_rad(flag_search_deg);
  c.homing.yaw_search_rad = deg_to_rad(home.number("yaw_search_deg", 0.1, 360.0, rad_to_deg(d.homing.yaw_search_rad)));
  c.homing.yaw_index_count = home.integer("yaw_index_count", 0, 1 << 20, 0);
  c.homing.pitch_roll =
      home.text("pitch_roll", std::string("parked"), {"parked", "hard_stop"}) == "hard_stop" ? PitchRollHoming::hard_stop : PitchRollHoming::parked;
  c.homing.current_limit_a = home.number("current_limit_a", 0.05, 12.75, d.homing.current_limit_a);
  c.homing.stall_speed_rad_s = deg_to_rad(home.number("stall_speed_deg_s", 0.01, 10.0, rad_to_deg(d.homing.stall_speed_rad_s)));
  const double stall_ms = home.number("stall_time_ms", 1.0, 5000.0, 100.0);
  c.homing.stall_cycles = std::max(1, static_cast<int>(std::lround(stall_ms * 1000.0 / a.period_us)));
  c.homing.search_travel_rad = deg_to_rad(home.number("search_travel_deg", 1.0, 360.0, rad_to_deg(d.homing.search_travel_rad)));

  const Section wd = root.section("watchdog");
  c.watchdog.feedback_timeout_cycles = static_cast<int>(wd.integer("feedback_timeout_periods", 1, 100, 3));
  const double gaze_ms = wd.number("gaze_deadline_ms", 10.0, 10000.0, 500.0);
  c.watchdog.gaze_deadline_cycles = std::max(1, static_cast<int>(std::lround(gaze_ms * 1000.0 / a.period_us)));
  a.liveliness_lease_ms = static_cast<int>(wd.integer("liveliness_lease_ms", 10, 60000, 1000));
  c.watchdog.e2e_budget_frames = wd.number("e2e_budget_frames", 1.0, 1000.0, 10.0);
  c.watchdog.e2e_leak_per_cycle = wd.number("e2e_leak_per_s", 0.0, 1e4, 10.0) * c.period_s;
  c.watchdog.max_encoder_jump_counts = static_cast<int>(wd.integer("max_encoder_jump_counts", 1, 32767, 16384));
  c.watchdog.max_following_error_rad = deg_to_rad(wd.number("max_following_error_deg", 0.1, 90.0, 11.5));

  reader.finish();
  if (const std::string e = validate(c); !e.empty()) {
    std::string part = e.substr(0, e.find_first_of(".:"));
    if (part.find(' ') != std::string::npos) part = "control";
    root.fail(part, e);
  }
  return nc;
}

}  // namespace

NeckConfig load_config_file(const std::string& path) {
  auto reader = config::Reader::from_file(path);
  return load(reader);
}

NeckConfig load_config_text(const std::string& yaml, const std::string& name) {
  auto reader = config::Reader::from_string(yaml, name);
  return load(reader);
}

}  // namespace panohead::neck
