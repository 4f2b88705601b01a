#include "panohead/neck/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace panohead::neck {

namespace {

constexpr std::uint8_t kAllJoints = 0b111;
// DRIVE_STATUS fault bits that make the controller FAULT (the latched ones plus encoder and
// over-temperature; stall only outside the hard-stop search; CRC/stale are events the drive counts).
constexpr std::uint8_t kFatalDriveBits = 0x01 | 0x02 | 0x04 | 0x20 | 0x80;
constexpr std::uint8_t kStallBit = 0x40;
constexpr int kClearFaultCycles = 10;
constexpr double kVelocityFilterAlpha = 0.1;  // joint speed estimate low-pass (≈16 Hz at 1 kHz)

void put(CommandReply& r, Result code, Mode mode, const char* fmt, ...) __attribute__((format(printf, 4, 5)));
void put(CommandReply& r, Result code, Mode mode, const char* fmt, ...) {
  r.code = code;
  r.mode = mode;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(r.message.data(), r.message.size(), fmt, ap);
  va_end(ap);
}

bool active(Mode m) { return m == Mode::homing || m == Mode::ready || m == Mode::tracking; }

}  // namespace

const char* to_string(Mode m) {
  switch (m) {
    case Mode::disabled: return "DISABLED";
    case Mode::homing: return "HOMING";
    case Mode::ready: return "READY";
    case Mode::tracking: return "TRACKING";
    case Mode::fault: return "FAULT";
    case Mode::estop: return "ESTOP";
  }
  return "?";
}

const char* to_string(Result r) {
  switch (r) {
    case Result::ok: return "OK";
    case Result::rejected_range: return "REJECTED_RANGE";
    case Result::rejected_state: return "REJECTED_STATE";
    case Result::busy: return "BUSY";
    case Result::version_mismatch: return "VERSION_MISMATCH";
    case Result::unknown: return "UNKNOWN";
    case Result::rejected_invalid: return "REJECTED_INVALID";
    case Result::internal: return "INTERNAL";
  }
  return "?";
}

const char* to_string(FaultCode c) {
  switch (c) {
    case FaultCode::feedback_timeout: return "feedback_timeout";
    case FaultCode::e2e_errors: return "e2e_errors";
    case FaultCode::encoder_jump: return "encoder_jump";
    case FaultCode::drive_fault: return "drive_fault";
    case FaultCode::stop_contact: return "stop_contact";
    case FaultCode::hard_limit: return "hard_limit";
    case FaultCode::following_error: return "following_error";
    case FaultCode::homing_failed: return "homing_failed";
    case FaultCode::estop: return "estop";
  }
  return "?";
}

const char* to_string(HoldReason r) {
  switch (r) {
    case HoldReason::none: return "none";
    case HoldReason::stop_request: return "stop request";
    case HoldReason::gaze_deadline: return "gaze stream deadline missed";
    case HoldReason::client_lost: return "owning client's liveliness lost";
    case HoldReason::no_target: return "no target";
  }
  return "?";
}

std::string describe(const FaultRecord& f) {
  char buf[160];
  const char* motor = motor_name(f.index);
  const char* joint = joint_name(f.index);
  switch (f.code) {
    case FaultCode::feedback_timeout:
      std::snprintf(buf, sizeof buf, "drive %s: no feedback for %.0f cycles", motor, f.value);
      break;
    case FaultCode::e2e_errors:
      std::snprintf(buf, sizeof buf, "drive %s: corrupt/stale/lost frames over budget (%.1f)", motor, f.value);
      break;
    case FaultCode::encoder_jump:
      std::snprintf(buf, sizeof buf, "drive %s: encoder counter jumped %.0f counts in one frame", motor, f.value);
      break;
    case FaultCode::drive_fault:
      std::snprintf(buf, sizeof buf, "drive %s: drive reports fault (status bits 0x%02x)", motor, static_cast<unsigned>(f.value));
      break;
    case FaultCode::stop_contact:
      std::snprintf(buf, sizeof buf, "drive %s: stop contact closed", motor);
      break;
    case FaultCode::hard_limit:
      std::snprintf(buf, sizeof buf, "%s: position %.2f deg past its hard range", joint, rad_to_deg(f.value));
      break;
    case FaultCode::following_error:
      std::snprintf(buf, sizeof buf, "motor %s: following error %.2f deg (gear output)", motor, rad_to_deg(f.value));
      break;
    case FaultCode::homing_failed:
      if (f.index == kYaw && f.value > 0)  // value: the flag search travel
        std::snprintf(buf, sizeof buf, "yaw: homing failed (home flag did not change over %.1f deg of travel: flag missing or broken)",
                      rad_to_deg(f.value));
      else
        std::snprintf(buf, sizeof buf, "%s: homing failed (no index/stop within the search travel)", joint);
      break;
    case FaultCode::estop:
      std::snprintf(buf, sizeof buf, "E-stop %s", f.value > 1.5 ? "reported by a drive" : "input active");
      break;
  }
  return buf;
}

ControllerConfig ControllerConfig::defaults() {
  ControllerConfig c;
  c.gears.gear_ratio = {60.0, 138.0, 138.0};
  for (int m = 0; m < kMotors; ++m) {
    PidGains& g = c.pid[m];
    g.kp_v_per_rad = m == kMotorYaw ? 250.0 : 250.0;
    g.ki_v_per_rad_s = m == kMotorYaw ? 2500.0 : 2500.0;
    g.kd_v_s_per_rad = m == kMotorYaw ? 2.5 : 2.5;
    g.d_cutoff_hz = 150.0;
    g.output_limit_v = 24.0;
    g.integral_limit_v = 6.0;
    g.kaw_per_s = 50.0;
  }
  c.motor[kMotorYaw].inertia_out_kg_m2 = 0.019;
  c.trajectory[kYaw] = {3.0, 20.0, 300.0, 0.0, 0.0};
  c.trajectory[kPitch] = {2.0, 15.0, 250.0, 0.0, 0.0};
  c.trajectory[kRoll] = {2.0, 15.0, 250.0, 0.0, 0.0};
  return c;
}

std::string validate(const ControllerConfig& c) {
  if (!(std::isfinite(c.period_s) && c.period_s >= 1e-4 && c.period_s <= 1e-2)) return "period must be in [100, 10000] us";
  if (auto e = validate(c.gears); !e.empty()) return "gears: " + e;
  if (auto e = validate(c.range); !e.empty()) return "limits: " + e;
  for (int m = 0; m < kMotors; ++m) {
    if (auto e = validate(c.pid[m], c.period_s); !e.empty()) return std::string("pid.") + motor_name(m) + ": " + e;
    const MotorModel& mm = c.motor[m];
    if (!(std::isfinite(mm.resistance_ohm) && mm.resistance_ohm > 0 && std::isfinite(mm.torque_constant_nm_per_a) &&
          mm.torque_constant_nm_per_a > 0 && std::isfinite(mm.back_emf_v_s_per_rad) && mm.back_emf_v_s_per_rad >= 0 &&
          std::isfinite(mm.inertia_out_kg_m2) && mm.inertia_out_kg_m2 >= 0))
      return std::string("motor.") + motor_name(m) + ": resistance and torque constant must be > 0, back-EMF and inertia >= 0";
    if (!(std::isfinite(mm.current_limit_a) && mm.current_limit_a > 0 && mm.current_limit_a <= 12.75))
      return std::string("motor.") + motor_name(m) + ": current limit must be in (0, 12.75] A";
  }
  for (int j = 0; j < kJoints; ++j) {
    AxisLimits l = c.trajectory[j];
    l.min_rad = c.range.soft_min(j);
    l.max_rad = c.range.soft_max(j);
    if (auto e = validate(l, c.trajectory_omega_rad_s, c.period_s); !e.empty()) return std::string("trajectory.") + joint_name(j) + ": " + e;
  }
  if (auto e = validate(c.gaze); !e.empty()) return "gaze: " + e;
  const GravityModel& g = c.gravity;
  if (!(std::isfinite(g.head_mass_kg) && g.head_mass_kg >= 0 && std::isfinite(g.com_forward_m) && std::isfinite(g.com_up_m) &&
        std::isfinite(g.g_m_s2) && std::isfinite(g.feedforward_scale) && g.feedforward_scale >= 0 && g.feedforward_scale <= 2))
    return "gravity: mass >= 0, finite centre of mass, feed-forward scale in [0, 2]";
  const HomingConfig& h = c.homing;
  if (!(std::isfinite(h.speed_rad_s) && h.speed_rad_s > 0 && h.speed_rad_s <= 1.0)) return "homing: speed must be in (0, 1] rad/s";
  if (!(std::isfinite(h.yaw_flag_edge_rad) && std::fabs(h.yaw_flag_edge_rad) < c.range.max_rad[kYaw]))
    return "homing: yaw flag edge must lie inside the yaw range";
  if (!(std::isfinite(h.yaw_flag_search_rad) && h.yaw_flag_search_rad > 0)) return "homing: yaw flag search travel must be > 0";
  if (!(std::isfinite(h.yaw_search_rad) && h.yaw_search_rad > 2.0 * kPi / c.gears.gear_ratio[kMotorYaw]))
    return "homing: yaw search travel must exceed one motor revolution";
  if (!(std::isfinite(h.current_limit_a) && h.current_limit_a > 0 && h.current_limit_a <= 12.75)) return "homing: current limit in (0, 12.75] A";
  if (!(std::isfinite(h.stall_speed_rad_s) && h.stall_speed_rad_s > 0) || h.stall_cycles < 1) return "homing: stall detection must be > 0";
  if (!(std::isfinite(h.search_travel_rad) && h.search_travel_rad > 0)) return "homing: search travel must be > 0";
  const WatchdogConfig& w = c.watchdog;
  if (w.feedback_timeout_cycles < 1 || w.feedback_timeout_cycles > 100) return "watchdog: feedback timeout must be 1..100 cycles";
  if (w.gaze_deadline_cycles < 1) return "watchdog: gaze deadline must be >= 1 cycle";
  if (!(std::isfinite(w.e2e_budget_frames) && w.e2e_budget_frames >= 1 && std::isfinite(w.e2e_leak_per_cycle) && w.e2e_leak_per_cycle >= 0))
    return "watchdog: E2E budget >= 1 frame, leak >= 0";
  if (w.max_encoder_jump_counts < 1 || w.max_encoder_jump_counts > 32767) return "watchdog: encoder jump limit must be 1..32767 counts";
  if (!(std::isfinite(w.max_following_error_rad) && w.max_following_error_rad > 0)) return "watchdog: following error limit must be > 0";
  return {};
}

Controller::Controller(const ControllerConfig& c) : cfg_(c), kin_(c.gears) {
  for (auto& u : unwrap_) u = CounterUnwrap(c.watchdog.max_encoder_jump_counts);
  apply_config(c);
}

void Controller::apply_config(const ControllerConfig& c) {
  const bool first = !configured_;
  const ControllerConfig old = cfg_;
  cfg_ = c;
  configured_ = true;
  kin_ = Kinematics(c.gears);
  for (int j = 0; j < kJoints; ++j) {
    AxisLimits l = c.trajectory[j];
    l.min_rad = c.range.soft_min(j);
    l.max_rad = c.range.soft_max(j);
    // Re-planning stops the set-point where it is: only when the limits of this joint changed
    // (a gain or gaze-mapping change must not disturb a motion).
    const AxisLimits& o = old.trajectory[j];
    const bool same = !first && o.max_speed_rad_s == l.max_speed_rad_s && o.max_accel_rad_s2 == l.max_accel_rad_s2 &&
                      o.max_jerk_rad_s3 == l.max_jerk_rad_s3 && old.range.soft_min(j) == l.min_rad &&
                      old.range.soft_max(j) == l.max_rad && old.trajectory_omega_rad_s == c.trajectory_omega_rad_s &&
                      old.period_s == c.period_s;
    if (same) continue;
    const AxisState keep = traj_[j].state();
    const double target = traj_[j].target();
    traj_[j].configure(l, c.trajectory_omega_rad_s, c.period_s);
    traj_[j].reset(keep.p_rad);
    traj_[j].set_target(target);
  }
}

Vec3 Controller::measured_joints() const {
  const Vec3 phi = kin_.counts_to_motor({unwrap_[0].position(), unwrap_[1].position(), unwrap_[2].position()});
  Vec3 q = Kinematics::motor_to_joint(phi);
  for (int j = 0; j < kJoints; ++j) q[j] += joint_offset_rad_[j];
  return q;
}

void Controller::fault(FaultCode code, int index, double value, std::int64_t now_ns) {
  if (mode_ == Mode::estop && code != FaultCode::estop) return;
  // Keep the first record of each (code, index): the status says what happened first.
  bool known = false;
  for (int i = 0; i < tel_.fault_count; ++i) known |= tel_.faults[i].code == code && tel_.faults[i].index == index;
  if (!known && tel_.fault_count < static_cast<int>(tel_.faults.size()))
    tel_.faults[tel_.fault_count++] = {code, static_cast<std::int8_t>(index), value, now_ns};
  if (code == FaultCode::encoder_jump || code == FaultCode::feedback_timeout) homed_ = 0;  // position continuity lost
  enter(code == FaultCode::estop ? Mode::estop : Mode::fault);
}

void Controller::enter(Mode m) {
  if (m != Mode::tracking) streaming_ = false;
  if (!active(m)) hold_ = HoldReason::none;
  if (!active(mode_) && active(m)) {
    // Bumpless start: trajectories at rest at the measured position, PIDs re-armed.
    rebase_trajectories();
    const Vec3 phi = kin_.counts_to_motor({unwrap_[0].position(), unwrap_[1].position(), unwrap_[2].position()});
    for (int k = 0; k < kMotors; ++k) pid_reset(pid_[k], phi[k]);
  }
  mode_ = m;
}

void Controller::rebase_trajectories() {
  const Vec3 q = measured_joints();
  for (int j = 0; j < kJoints; ++j) traj_[j].reset(q[j]);
}

void Controller::start_hold(HoldReason why) {
  for (auto& t : traj_) t.hold();
  hold_ = why;
  streaming_ = false;
  if (mode_ == Mode::tracking) mode_ = Mode::ready;
}

bool Controller::fault_cause_present() const {
  for (int m = 0; m < kMotors; ++m) {
    if (missed_[m] >= cfg_.watchdog.feedback_timeout_cycles) return true;
    if (e2e_level_[m] > cfg_.watchdog.e2e_budget_frames) return true;
    if (drive_in_fault_[m]) return true;
  }
  return estop_input_;
}

void Controller::set_joint_targets(const Vec3& q, double max_velocity) {
  for (int j = 0; j < kJoints; ++j) traj_[j].set_target(q[j], max_velocity);
  hold_ = HoldReason::none;
}

CommandReply Controller::handle(const Command& cmd, std::int64_t now_ns) {
  (void)now_ns;
  CommandReply r;
  using K = Command::Kind;
  switch (cmd.kind) {
    case K::enable:
      if (mode_ == Mode::ready || mode_ == Mode::tracking) {
        put(r, Result::ok, mode_, "already enabled");
      } else if (mode_ != Mode::disabled) {
        put(r, Result::rejected_state, mode_, "enable needs DISABLED (mode %s)", to_string(mode_));
      } else if (fault_cause_present() || cycle_ == 0) {
        put(r, Result::rejected_state, mode_, "drives not all reporting (feedback missing or errors)");
      } else {
        // Unhomed READY only holds where the head is (protocol: ENABLE then HOME); targets wait for homing.
        enter(Mode::ready);
        put(r, Result::ok, mode_, homed() ? "enabled" : "enabled, holding; not homed: send home");
      }
      break;
    case K::disable:
      if (mode_ == Mode::estop || mode_ == Mode::fault) {
        put(r, Result::rejected_state, mode_, "outputs already off (mode %s): reset first", to_string(mode_));
      } else {
        enter(Mode::disabled);
        put(r, Result::ok, mode_, "disabled, outputs off");
      }
      break;
    case K::home:
      if (mode_ != Mode::disabled && mode_ != Mode::ready) {
        put(r, Result::rejected_state, mode_, "home needs DISABLED or READY (mode %s)", to_string(mode_));
      } else if (fault_cause_present() || cycle_ == 0) {
        put(r, Result::rejected_state, mode_, "drives not all reporting (feedback missing or errors)");
      } else {
        enter(Mode::homing);
        homed_ = 0;
        phase_ = HomingPhase::yaw_flag;
        search_ref_ = measured_joints();
        search_start_rad_ = search_ref_[kYaw];
        flag_read_ = false;
        yaw_search_dir_ = 1.0;
        status_seen_ = false;
        stall_count_ = 0;
        put(r, Result::ok, mode_, "homing: yaw flag search");
      }
      break;
    case K::reset_fault:
      if (mode_ != Mode::fault && mode_ != Mode::estop) {
        put(r, Result::rejected_state, mode_, "nothing to reset (mode %s)", to_string(mode_));
        break;
      }
      clear_fault_cycles_ = kClearFaultCycles;
      if (fault_cause_present()) {
        put(r, Result::rejected_state, mode_, "fault cause still present (%s)",
            estop_input_ ? "E-stop active" : "drive feedback missing, over its error budget, or a drive in fault (clear_fault sent: retry)");
      } else {
        tel_.fault_count = 0;
        enter(Mode::disabled);
        put(r, Result::ok, mode_, "reset: DISABLED%s", homed() ? "" : ", homing needed");
      }
      break;
    case K::stop:
      if (mode_ == Mode::tracking || mode_ == Mode::ready) {
        start_hold(HoldReason::stop_request);
        put(r, Result::ok, mode_, "decelerating to hold");
      } else {
        put(r, Result::ok, mode_, "not moving (mode %s)", to_string(mode_));
      }
      break;
    case K::joint_target:
    case K::gaze_target:
    case K::stream_gaze: {
      Vec3 q{};
      if (cmd.kind == K::joint_target) {
        if (!all_finite(cmd.joint_rad) || !std::isfinite(cmd.max_velocity_rad_s)) {
          put(r, Result::rejected_range, mode_, "joint target: NaN or infinite value");
          break;
        }
        if (cmd.max_velocity_rad_s < 0.0 || cmd.max_velocity_rad_s > 10.0) {
          put(r, Result::rejected_range, mode_, "joint target: max_velocity_rad_s %.3g outside [0, 10]", cmd.max_velocity_rad_s);
          break;
        }
        Vec3 clamped{};
        bool any = false;
        if (check_joint_target(cfg_.range, cmd.joint_rad, clamped, any) != TargetCheck::ok) {
          put(r, Result::rejected_range, mode_, "joint target outside the joint ranges (yaw ±%.0f°, pitch ±%.0f°, roll ±%.0f°)",
              rad_to_deg(cfg_.range.max_rad[kYaw]), rad_to_deg(cfg_.range.max_rad[kPitch]), rad_to_deg(cfg_.range.max_rad[kRoll]));
          break;
        }
        q = clamped;
      } else {
        if (!gaze_input_valid(cmd.azimuth_rad, cmd.elevation_rad, cmd.disparity_rad) || cmd.disparity_rad > kPi) {
          if (cmd.kind == K::stream_gaze) ++tel_.rejected_stream_samples;
          put(r, Result::rejected_range, mode_,
              "gaze target: azimuth must be in [-pi, pi], elevation in [-pi/2, pi/2], disparity in [0, pi], all finite");
          break;
        }
        q = clamp_to_soft(cfg_.range, gaze_to_joints(cfg_.gaze, cmd.azimuth_rad, cmd.elevation_rad, cmd.disparity_rad));
      }
      if (mode_ != Mode::ready && mode_ != Mode::tracking) {
        if (cmd.kind == K::stream_gaze) ++tel_.rejected_stream_samples;
        put(r, Result::rejected_state, mode_, "targets need READY or TRACKING (mode %s)", to_string(mode_));
        break;
      }
      if (!homed()) {
        if (cmd.kind == K::stream_gaze) ++tel_.rejected_stream_samples;
        put(r, Result::rejected_state, mode_, "not homed: send home first");
        break;
      }
      set_joint_targets(q, cmd.kind == K::joint_target ? cmd.max_velocity_rad_s : 0.0);
      mode_ = Mode::tracking;
      streaming_ = cmd.kind == K::stream_gaze;
      gaze_age_cycles_ = 0;
      put(r, Result::ok, mode_, "target yaw %.3f° pitch %.3f° roll %.3f°", rad_to_deg(q[kYaw]), rad_to_deg(q[kPitch]),
          rad_to_deg(q[kRoll]));
      break;
    }
    case K::stream_no_target:
      if (mode_ == Mode::tracking) start_hold(HoldReason::no_target);
      put(r, Result::ok, mode_, "no target: holding");
      break;
    case K::stream_deadline:
      if (mode_ == Mode::tracking && streaming_) start_hold(HoldReason::gaze_deadline);
      put(r, Result::ok, mode_, "gaze stream deadline missed: holding");
      break;
    case K::client_lost:
      if (mode_ == Mode::tracking) start_hold(HoldReason::client_lost);
      put(r, Result::ok, mode_, "client lost: holding");
      break;
  }
  return r;
}

Vec3 Controller::feedforward_v(const Vec3& motor_vel, const Vec3& motor_acc, const Vec3& q) const {
  Vec3 ff{};
  for (int m = 0; m < kMotors; ++m) {
    const MotorModel& mm = cfg_.motor[m];
    const double n = cfg_.gears.gear_ratio[m];
    if (cfg_.velocity_feedforward) ff[m] += mm.back_emf_v_s_per_rad * n * motor_vel[m];
    if (cfg_.acceleration_feedforward) ff[m] += mm.resistance_ohm / (mm.torque_constant_nm_per_a * n) * mm.inertia_out_kg_m2 * motor_acc[m];
  }
  const GravityModel& g = cfg_.gravity;
  if (g.feedforward_scale > 0.0) {
    const double mg = g.head_mass_kg * g.g_m_s2;
    const double p = q[kPitch], r = q[kRoll];
    // Holding torque = −gravity torque (sim_motor's GravityParams model).
    const Vec3 hold{0.0, mg * (g.com_forward_m * std::cos(p) - g.com_up_m * std::sin(p) * std::cos(r)),
                    -mg * g.com_up_m * std::cos(p) * std::sin(r)};
    const Vec3 out = Kinematics::joint_torque_to_motor(hold);
    for (int m = kMotorA; m <= kMotorB; ++m) {
      const MotorModel& mm = cfg_.motor[m];
      ff[m] += g.feedforward_scale * mm.resistance_ohm / (mm.torque_constant_nm_per_a * cfg_.gears.gear_ratio[m]) * out[m];
    }
  }
  return ff;
}

void Controller::homing_step(const ControlInput& in, std::int64_t now_ns) {
  const double dt = cfg_.period_s;
  const HomingConfig& h = cfg_.homing;
  const Vec3 q = measured_joints();
  const auto& yaw = in.drive[kMotorYaw];
  switch (phase_) {
    case HomingPhase::yaw_flag: {
      if (!yaw.feedback) break;  // no fresh flag reading: hold the ramp
      const bool closed = yaw.stop_pos;
      if (!flag_read_) {
        flag_read_ = true;
        flag_at_start_ = closed;
        yaw_search_dir_ = closed ? -1.0 : 1.0;  // closed: yaw is past the edge
        break;
      }
      if (closed != flag_at_start_) {
        // At the edge: coarse zero (within gear play plus one cycle's travel), well inside the
        // ±half motor revolution the index step below needs to pick the right revolution.
        const double shift = h.yaw_flag_edge_rad - q[kYaw];
        joint_offset_rad_[kYaw] += shift;
        search_ref_[kYaw] += shift;
        search_start_rad_ = search_ref_[kYaw];
        yaw_search_dir_ = 1.0;
        status_seen_ = false;
        phase_ = HomingPhase::yaw_index;
        break;
      }
      search_ref_[kYaw] += yaw_search_dir_ * h.speed_rad_s * dt;
      if (std::fabs(search_ref_[kYaw] - search_start_rad_) > h.yaw_flag_search_rad)
        fault(FaultCode::homing_failed, kYaw, h.yaw_flag_search_rad, now_ns);
      break;
    }
    case HomingPhase::yaw_index: {
      if (yaw.status && !status_seen_) {
        status_seen_ = true;
        index_seen_at_start_ = yaw.index_valid;
        index_latch_at_start_ = yaw.index_latch;
        break;
      }
      if (status_seen_ && yaw.status && yaw.index_valid && (!index_seen_at_start_ || yaw.index_latch != index_latch_at_start_)) {
        // Index: absolute count ≡ yaw_index_count (mod cpr). The flag edge's coarse zero lies within
        // half a motor revolution of the true one, which picks the revolution: the offset nearest it.
        const std::int64_t cpr = cfg_.gears.counts_per_rev;
        const std::int64_t c_idx = unwrap_[kMotorYaw].unwrap_nearby(yaw.index_latch);
        const std::int64_t coarse = std::llround(joint_offset_rad_[kYaw] / kin_.rad_per_count(kMotorYaw));
        std::int64_t to_index = (h.yaw_index_count - c_idx - coarse) % cpr;
        if (to_index > cpr / 2) to_index -= cpr;
        if (to_index <= -cpr / 2) to_index += cpr;
        const std::int64_t base = coarse + to_index;
        const double new_offset = static_cast<double>(base) * kin_.rad_per_count(kMotorYaw);
        search_ref_[kYaw] += new_offset - joint_offset_rad_[kYaw];
        joint_offset_rad_[kYaw] = new_offset;
        homed_ |= 1u << kYaw;
        search_ref_[kYaw] = measured_joints()[kYaw];
        if (h.pitch_roll == PitchRollHoming::parked) {
          homed_ |= (1u << kPitch) | (1u << kRoll);
          phase_ = HomingPhase::go_zero;
          rebase_trajectories();
          set_joint_targets({0.0, 0.0, 0.0}, 0.0);
        } else {
          phase_ = HomingPhase::pitch_stop;
          search_start_rad_ = q[kPitch];
          stall_count_ = 0;
        }
        break;
      }
      search_ref_[kYaw] += h.speed_rad_s * dt;
      if (std::fabs(search_ref_[kYaw] - search_start_rad_) > h.yaw_search_rad) fault(FaultCode::homing_failed, kYaw, 0.0, now_ns);
      break;
    }
    case HomingPhase::pitch_stop:
    case HomingPhase::roll_stop: {
      const int j = phase_ == HomingPhase::pitch_stop ? kPitch : kRoll;
      search_ref_[j] += h.speed_rad_s * dt;
      const bool pushing = search_ref_[j] - q[j] > 5.0 * h.stall_speed_rad_s;
      stall_count_ = (pushing && std::fabs(velocity_[j]) < h.stall_speed_rad_s) ? stall_count_ + 1 : 0;
      if (stall_count_ >= h.stall_cycles) {
        joint_offset_rad_[j] += cfg_.range.max_rad[j] - q[j];  // at the positive stop
        homed_ |= 1u << j;
        search_ref_[j] = measured_joints()[j];
        // Drop what the integrators charged while pushing at the reduced current limit, so the
        // full limit restored next does not drive the head back into the stop.
        const Vec3 phi = kin_.counts_to_motor({unwrap_[0].position(), unwrap_[1].position(), unwrap_[2].position()});
        for (int k = 0; k < kMotors; ++k) pid_reset(pid_[k], phi[k]);
        if (j == kPitch) {
          phase_ = HomingPhase::roll_stop;
          search_start_rad_ = measured_joints()[kRoll];
          stall_count_ = 0;
        } else {
          phase_ = HomingPhase::go_zero;
          rebase_trajectories();
          set_joint_targets({0.0, 0.0, 0.0}, 0.0);
        }
      } else if (search_ref_[j] - search_start_rad_ > h.search_travel_rad) {
        fault(FaultCode::homing_failed, j, 0.0, now_ns);
      }
      break;
    }
    case HomingPhase::go_zero: {
      bool done = true;
      for (const auto& t : traj_) done &= t.at_rest() && t.state().p_rad == t.target();
      if (done) mode_ = Mode::ready;
      break;
    }
  }
}

ControlOutput Controller::step(const ControlInput& in) {
  ++cycle_;
  const double dt = cfg_.period_s;
  const WatchdogConfig& w = cfg_.watchdog;
  ControlOutput out{};

  // 1. Feedback: unwrap, E2E budget, drive states.
  estop_input_ = in.estop;
  bool drive_estop = false;
  for (int m = 0; m < kMotors; ++m) {
    const DriveInput& d = in.drive[m];
    if (d.feedback) {
      missed_[m] = 0;
      const std::uint16_t before = unwrap_[m].last_raw();
      if (unwrap_[m].update(d.encoder_count) == CounterUnwrap::Result::jump) {
        encoder_jumped_ = true;
        fault(FaultCode::encoder_jump, m, static_cast<std::int16_t>(static_cast<std::uint16_t>(d.encoder_count - before)), in.now_ns);
        unwrap_[m].reset(unwrap_[m].position());  // re-arm at the new reading
        unwrap_[m].update(d.encoder_count);
      }
      // The yaw drive has no stops: its stop_pos bit is the home flag (docs/can_bus_design.md).
      const bool contact = d.stop_neg || (d.stop_pos && m != kMotorYaw);
      const bool searching = searching_stops() && m != kMotorYaw;
      if (contact && !stop_contact_[m] && active(mode_) && !searching) fault(FaultCode::stop_contact, m, 0.0, in.now_ns);
      stop_contact_[m] = contact;
      if (d.state == 3) drive_estop = true;
      drive_in_fault_[m] = d.state == 2;
      if (drive_in_fault_[m] && mode_ != Mode::fault) fault(FaultCode::drive_fault, m, drive_faults_[m], in.now_ns);
    } else {
      ++missed_[m];
      if (missed_[m] >= w.feedback_timeout_cycles && active(mode_)) fault(FaultCode::feedback_timeout, m, missed_[m], in.now_ns);
    }
    // The bucket saturates one frame above its budget: however long a burst lasts, the cause is
    // gone (reset allowed) one frame's leak time (1 / leak) after the link is clean again.
    e2e_level_[m] = std::clamp(e2e_level_[m] + d.bad_frames - w.e2e_leak_per_cycle, 0.0, w.e2e_budget_frames + 1.0);
    if (e2e_level_[m] > w.e2e_budget_frames && mode_ != Mode::fault) fault(FaultCode::e2e_errors, m, e2e_level_[m], in.now_ns);
    if (d.status) {
      drive_faults_[m] = d.faults;
      tel_.current_a[m] = d.current_a;
      std::uint8_t fatal = kFatalDriveBits;
      const bool searching = searching_stops();
      if (!searching) fatal |= kStallBit;
      if ((d.faults & fatal) && active(mode_)) fault(FaultCode::drive_fault, m, d.faults, in.now_ns);
    }
  }
  if ((estop_input_ || drive_estop) && mode_ != Mode::estop) fault(FaultCode::estop, -1, drive_estop ? 2.0 : 1.0, in.now_ns);

  // 2. Positions and speed estimate.
  const Vec3 q = measured_joints();
  for (int j = 0; j < kJoints; ++j) {
    const double raw = cycle_ > 1 ? (q[j] - prev_q_[j]) / dt : 0.0;
    velocity_[j] += kVelocityFilterAlpha * (raw - velocity_[j]);
  }
  prev_q_ = q;
  if (homed() && active(mode_)) {
    const int j = past_hard_limit(cfg_.range, q);
    if (j >= 0) fault(FaultCode::hard_limit, j, q[j], in.now_ns);
  }

  // 3. Mode logic and watchdogs.
  if (mode_ == Mode::homing) homing_step(in, in.now_ns);
  if (mode_ == Mode::tracking && streaming_ && ++gaze_age_cycles_ > w.gaze_deadline_cycles) start_hold(HoldReason::gaze_deadline);

  // 4. Set-points and PID.
  Vec3 q_ref{}, q_ref_vel{}, q_ref_acc{};
  const bool direct = mode_ == Mode::homing && phase_ != HomingPhase::go_zero;
  if (active(mode_)) {
    for (int j = 0; j < kJoints; ++j) {
      if (direct) {
        q_ref[j] = search_ref_[j];
        const bool yaw_ramp = (phase_ == HomingPhase::yaw_flag || phase_ == HomingPhase::yaw_index) && j == kYaw;
        const bool ramping = yaw_ramp || (phase_ == HomingPhase::pitch_stop && j == kPitch) || (phase_ == HomingPhase::roll_stop && j == kRoll);
        q_ref_vel[j] = ramping ? (yaw_ramp ? yaw_search_dir_ : 1.0) * cfg_.homing.speed_rad_s : 0.0;
      } else {
        traj_[j].step();
        q_ref[j] = traj_[j].state().p_rad;
        q_ref_vel[j] = traj_[j].state().v_rad_s;
        q_ref_acc[j] = traj_[j].state().a_rad_s2;
      }
    }
    Vec3 rel{};
    for (int j = 0; j < kJoints; ++j) rel[j] = q_ref[j] - joint_offset_rad_[j];
    const Vec3 phi_ref = Kinematics::joint_to_motor(rel);
    const Vec3 phi_vel = Kinematics::joint_to_motor(q_ref_vel);
    const Vec3 phi = kin_.counts_to_motor({unwrap_[0].position(), unwrap_[1].position(), unwrap_[2].position()});
    const Vec3 ff = feedforward_v(phi_vel, Kinematics::joint_to_motor(q_ref_acc), q_ref);
    const bool stop_search = searching_stops();
    for (int m = 0; m < kMotors; ++m) {
      out.voltage_v[m] = pid_update(cfg_.pid[m], pid_[m], phi_ref[m], phi_vel[m], phi[m], ff[m], dt);
      out.enable[m] = true;
      out.current_limit_a[m] = (stop_search && m != kMotorYaw) ? cfg_.homing.current_limit_a : cfg_.motor[m].current_limit_a;
      if (!stop_search && std::fabs(phi_ref[m] - phi[m]) > w.max_following_error_rad)
        fault(FaultCode::following_error, m, phi_ref[m] - phi[m], in.now_ns);
    }
  }
  if (!active(mode_)) {
    outputs_off(out);
    rebase_trajectories();
  }
  if (clear_fault_cycles_ > 0) {
    --clear_fault_cycles_;
    out.clear_fault = true;
  }

  // 5. Telemetry.
  tel_.now_ns = in.now_ns;
  tel_.cycle = cycle_;
  tel_.mode = mode_;
  tel_.homed = homed();
  tel_.hold = hold_;
  tel_.position_rad = q;
  tel_.velocity_rad_s = velocity_;
  tel_.voltage_v = out.voltage_v;
  for (int j = 0; j < kJoints; ++j) {
    tel_.setpoint_rad[j] = active(mode_) ? q_ref[j] : q[j];
    tel_.target_rad[j] = traj_[j].target();
    std::uint8_t flags = 0;
    if (traj_[j].target() <= cfg_.range.soft_min(j)) flags |= 1;
    if (traj_[j].target() >= cfg_.range.soft_max(j)) flags |= 2;
    if (q[j] < cfg_.range.min_rad[j]) flags |= 4;
    if (q[j] > cfg_.range.max_rad[j]) flags |= 8;
    tel_.limit_flags[j] = flags;
  }
  for (int m = 0; m < kMotors; ++m) tel_.encoder_count[m] = unwrap_[m].position();
  return out;
}

void Controller::outputs_off(ControlOutput& out) {
  out.enable = {false, false, false};
  out.voltage_v = {0.0, 0.0, 0.0};
  for (int m = 0; m < kMotors; ++m) out.current_limit_a[m] = cfg_.motor[m].current_limit_a;
}

}  // namespace panohead::neck
