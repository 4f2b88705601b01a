#pragma once
// The neck controller's pure core (SPEC §4, issue #5): one call of step() per control period turns
// the drives' feedback into drive commands. It owns the state machine, homing, watchdogs, the
// three trajectories (joint space) and the three PID loops (motor space). No I/O, no allocation,
// no clock: time is the cycle count (lockstep: step n; real time: cycles of the nominal period)
// and `now_ns` only stamps records.
//
// Modes (IDL panohead::Mode): DISABLED → HOMING → READY ↔ TRACKING; any → FAULT or ESTOP.
//   enable: DISABLED → READY (unhomed: holds in place, targets refused);  home: DISABLED/READY → HOMING → READY;
//   disable: any but ESTOP/FAULT → DISABLED;  stop: TRACKING → READY, decelerating to hold;
//   reset_fault: FAULT → DISABLED once no fault cause is present; ESTOP → DISABLED once released.
// Safety reactions (SPEC §4, §7):
//   gaze stream deadline missed / owning client's liveliness lost → decelerate to hold (READY);
//   drive feedback missing for feedback_timeout_cycles, E2E error budget exceeded, encoder jump,
//   drive fault, stop contact, position past the hard range, following error → outputs off, FAULT
//   (in the same cycle the cause is detected);
//   E-stop input or a drive in E-stop → outputs off, ESTOP.
#include <array>
#include <cstdint>
#include <string>

#include "panohead/neck/gaze.hpp"
#include "panohead/neck/kinematics.hpp"
#include "panohead/neck/limits.hpp"
#include "panohead/neck/pid.hpp"
#include "panohead/neck/trajectory.hpp"

namespace panohead::neck {

enum class Mode : std::uint8_t { disabled, homing, ready, tracking, fault, estop };  // = IDL Mode
const char* to_string(Mode m);

// = IDL ResultCode.
enum class Result : std::uint8_t { ok, rejected_range, rejected_state, busy, version_mismatch, unknown, rejected_invalid, internal };
const char* to_string(Result r);

enum class FaultCode : std::uint8_t {
  feedback_timeout = 1,  // index: motor
  e2e_errors,            // index: motor; value: bad frames in the budget window
  encoder_jump,          // index: motor
  drive_fault,           // index: motor; value: DRIVE_STATUS fault bits
  stop_contact,          // index: motor whose DRIVE_FB reports it
  hard_limit,            // index: joint; value: measured angle (rad)
  following_error,       // index: motor; value: error (rad)
  homing_failed,         // index: joint
  estop,                 // value: 1 input, 2 drive reported E-stop
};
const char* to_string(FaultCode c);

struct FaultRecord {
  FaultCode code = FaultCode::feedback_timeout;
  std::int8_t index = -1;
  double value = 0.0;
  std::int64_t since_ns = 0;
};
// Human-readable description ("motor A: no feedback for 3 cycles"): for the status topic (not RT).
std::string describe(const FaultRecord& f);

enum class HoldReason : std::uint8_t { none, stop_request, gaze_deadline, client_lost, no_target };
const char* to_string(HoldReason r);

enum class PitchRollHoming : std::uint8_t { parked, hard_stop };

struct MotorModel {           // feed-forward model of one motor + gearbox
  double resistance_ohm = 2.32;
  double torque_constant_nm_per_a = 0.0234;
  double back_emf_v_s_per_rad = 0.0234;  // motor side
  double inertia_out_kg_m2 = 0.0266;     // rotor·N² + load share, at the gear output (acceleration FF)
  double current_limit_a = 2.0;          // drive current limit in normal operation
};

struct GravityModel {         // head centre of mass in the head frame (docs/frames.md)
  double head_mass_kg = 1.5;
  double com_forward_m = 0.02;
  double com_up_m = 0.05;
  double g_m_s2 = 9.81;
  double feedforward_scale = 1.0;  // 0 disables gravity feed-forward
};

struct HomingConfig {
  double speed_rad_s = 0.3;               // search ramp speed (joint side)
  // Yaw has no stops and its index repeats every motor revolution (360°/ratio of yaw), so a
  // half-range home flag (closed while yaw > edge; the yaw drive's stop_pos bit) is searched first:
  // its edge gives zero to well within half a motor revolution, then the nearest index refines it.
  double yaw_flag_edge_rad = 0.0;         // yaw angle of the flag edge
  double yaw_flag_search_rad = 1.75;      // give up the flag search after this travel (100°: ≥ 90° + |edge|, bounds a stuck flag's excursion)
  double yaw_search_rad = 0.16;           // give up the index search after this travel
  std::int64_t yaw_index_count = 0;       // absolute count (mod counts_per_rev) of the index pulse
  // hard_stop: an unpowered head falls onto its pitch stop under gravity, so "parked" (power-on
  // position = zero) only suits a head held in a fixture.
  PitchRollHoming pitch_roll = PitchRollHoming::hard_stop;
  double current_limit_a = 0.6;           // drive current limit during the hard-stop search
  double stall_speed_rad_s = 0.01;        // at the stop: speed below this ...
  int stall_cycles = 100;                 // ... for this many cycles
  double search_travel_rad = 1.6;         // give up a stop search after this travel
};

struct WatchdogConfig {
  int feedback_timeout_cycles = 3;        // SPEC §7
  int gaze_deadline_cycles = 500;         // 500 ms at 1 kHz
  double e2e_budget_frames = 10.0;        // bad frames (corrupt/stale/lost) tolerated ...
  double e2e_leak_per_cycle = 0.01;       // ... leaking at this rate (1 per 100 cycles)
  int max_encoder_jump_counts = 16384;    // per feedback frame
  double max_following_error_rad = 0.2;   // |set-point − measured| at the gear output
};

struct ControllerConfig {
  double period_s = 1e-3;
  GearConfig gears{};
  JointRange range{};
  std::array<PidGains, kMotors> pid{};
  std::array<MotorModel, kMotors> motor{};
  bool velocity_feedforward = true;       // Ke·N·φ̇_ref
  bool acceleration_feedforward = true;   // R/(Kt·N) · J_out · φ̈_ref
  GravityModel gravity{};
  std::array<AxisLimits, kJoints> trajectory{};  // min/max overwritten with the soft limits
  double trajectory_omega_rad_s = 40.0;
  GazeConfig gaze{};
  HomingConfig homing{};
  WatchdogConfig watchdog{};

  // Reasonable defaults for the simulated neck of sim_motor (config/neck_controller.yaml).
  static ControllerConfig defaults();
};

// Returns "" or the first problem, naming the part (e.g. "pid.A: kp_v_per_rad must be ...").
std::string validate(const ControllerConfig& c);

// One drive's inputs for this cycle (already decoded and E2E-checked by the backend).
struct DriveInput {
  bool feedback = false;                 // a usable DRIVE_FB arrived for this cycle
  std::uint16_t encoder_count = 0;
  std::uint8_t state = 0;                // 0 disabled, 1 enabled, 2 fault, 3 estop
  bool stop_pos = false, stop_neg = false;
  std::uint16_t bad_frames = 0;          // corrupt / stale / lost frames of this drive this cycle
  bool status = false;                   // a new DRIVE_STATUS arrived this cycle
  bool index_valid = false;
  std::uint16_t index_latch = 0;
  double current_a = 0.0;
  std::uint8_t faults = 0;
};

struct ControlInput {
  std::int64_t now_ns = 0;
  std::array<DriveInput, kMotors> drive{};
  bool estop = false;                    // E-stop line or CAN ESTOP frame active
};

struct ControlOutput {
  std::array<bool, kMotors> enable{};
  Vec3 voltage_v{};
  bool clear_fault = false;
  Vec3 current_limit_a{};
};

// Requests the controller handles itself (ownership, version and parameters live in the server).
struct Command {
  enum class Kind : std::uint8_t { enable, disable, home, reset_fault, stop, gaze_target, joint_target, stream_gaze,
                                    stream_no_target, stream_deadline, client_lost };
  Kind kind = Kind::stop;
  Vec3 joint_rad{};                      // joint_target
  double max_velocity_rad_s = 0.0;       // joint_target: 0 = configured
  double azimuth_rad = 0.0, elevation_rad = 0.0, disparity_rad = 0.0;  // gaze
};

struct CommandReply {
  Result code = Result::ok;
  Mode mode = Mode::disabled;
  std::array<char, 160> message{};       // NUL-terminated; fixed size: no allocation in the RT loop
};

// Snapshot for the joint-state and status topics.
struct Telemetry {
  std::int64_t now_ns = 0;
  std::uint64_t cycle = 0;
  Mode mode = Mode::disabled;
  bool homed = false;
  HoldReason hold = HoldReason::none;
  Vec3 position_rad{}, velocity_rad_s{}, setpoint_rad{}, target_rad{};
  std::array<std::uint8_t, kJoints> limit_flags{};
  Vec3 voltage_v{}, current_a{};
  std::array<std::int64_t, kMotors> encoder_count{};
  std::array<FaultRecord, 8> faults{};
  int fault_count = 0;
  std::uint32_t rejected_stream_samples = 0;
};

class Controller {
 public:
  explicit Controller(const ControllerConfig& c);  // c must pass validate()
  // Replaces gains/limits at a cycle boundary (c must pass validate()); keeps mode and position.
  // A joint whose trajectory limits or soft limits change is re-planned from rest at its current
  // set-point (callers change those only while the head is not moving); other changes keep motions.
  void apply_config(const ControllerConfig& c);

  CommandReply handle(const Command& cmd, std::int64_t now_ns);
  ControlOutput step(const ControlInput& in);

  Mode mode() const { return mode_; }
  bool homed() const { return homed_ == 0b111; }
  const Telemetry& telemetry() const { return tel_; }
  const ControllerConfig& config() const { return cfg_; }

 private:
  enum class HomingPhase : std::uint8_t { yaw_flag, yaw_index, pitch_stop, roll_stop, go_zero };
  void fault(FaultCode code, int index, double value, std::int64_t now_ns);
  void enter(Mode m);
  void start_hold(HoldReason why);
  // Homing drives pitch or roll onto its stop: contacts and stall are expected there, not faults.
  bool searching_stops() const {
    return mode_ == Mode::homing && (phase_ == HomingPhase::pitch_stop || phase_ == HomingPhase::roll_stop);
  }
  void outputs_off(ControlOutput& out);
  bool fault_cause_present() const;
  void set_joint_targets(const Vec3& q, double max_velocity);
  Vec3 measured_joints() const;
  void homing_step(const ControlInput& in, std::int64_t now_ns);
  void rebase_trajectories();
  Vec3 feedforward_v(const Vec3& motor_vel, const Vec3& motor_acc, const Vec3& q) const;

  ControllerConfig cfg_;
  bool configured_ = false;
  Kinematics kin_;
  std::array<CounterUnwrap, kMotors> unwrap_;
  std::array<AxisTrajectory, kJoints> traj_{};
  std::array<PidState, kMotors> pid_{};
  Vec3 joint_offset_rad_{};        // q = motor_to_joint(φ_counts) + offset
  Vec3 prev_q_{};
  Vec3 velocity_{};
  Mode mode_ = Mode::disabled;
  std::uint8_t homed_ = 0;         // bit per joint
  HoldReason hold_ = HoldReason::none;
  bool streaming_ = false;
  int gaze_age_cycles_ = 0;
  std::array<int, kMotors> missed_{};
  std::array<double, kMotors> e2e_level_{};
  std::array<std::uint8_t, kMotors> drive_faults_{};
  std::array<bool, kMotors> stop_contact_{};
  std::array<bool, kMotors> drive_in_fault_{};  // DRIVE_FB state = fault
  bool estop_input_ = false;
  bool encoder_jumped_ = false;
  int clear_fault_cycles_ = 0;
  std::uint64_t cycle_ = 0;
  // Homing
  HomingPhase phase_ = HomingPhase::yaw_flag;
  bool flag_read_ = false;         // the yaw flag's state at the start of its search is known
  bool flag_at_start_ = false;
  double yaw_search_dir_ = 1.0;    // +1 / −1: direction of the yaw ramp
  double search_start_rad_ = 0.0, search_ref_rad_ = 0.0;
  int stall_count_ = 0;
  bool index_seen_at_start_ = false;
  std::uint16_t index_latch_at_start_ = 0;
  bool status_seen_ = false;
  Vec3 search_ref_{};              // joint set-point during the direct ramps
  Telemetry tel_{};
};

}  // namespace panohead::neck
