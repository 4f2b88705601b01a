#include "panohead/neck/dds_handler.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <thread>

namespace panohead::neck {

static_assert(static_cast<int>(Result::internal) == static_cast<int>(dds::ResultCode::internal), "Result mirrors dds::ResultCode");
static_assert(static_cast<int>(Mode::estop) == static_cast<int>(dds::Mode::estop), "Mode mirrors dds::Mode");

namespace {

using Clock = std::chrono::steady_clock;

// One settable parameter: name with its unit, range, and whether changing it re-plans the
// trajectories (then only allowed while the head is not moving).
struct ParamDef {
  const char* name;
  double min, max;
  bool replans;
  double (*get)(const ControllerConfig&);
  void (*set)(ControllerConfig&, double);
};

constexpr double kMaxMarginRad = 20.0 * kPi / 180.0;    // = the loader's soft_margin_deg range
constexpr double kMinSpeedRadS = 1.0 * kPi / 180.0;     // = trajectory max_speed_deg_s range
constexpr double kMaxSpeedRadS = 1000.0 * kPi / 180.0;

#define PER_JOINT(prefix, suffix, lo, hi, replans, field)                                                                       \
  ParamDef{prefix "yaw" suffix, lo, hi, replans, [](const ControllerConfig& c) { return c.field[kYaw]; },                     \
           [](ControllerConfig& c, double v) { c.field[kYaw] = v; }},                                                          \
      ParamDef{prefix "pitch" suffix, lo, hi, replans, [](const ControllerConfig& c) { return c.field[kPitch]; },             \
               [](ControllerConfig& c, double v) { c.field[kPitch] = v; }},                                                    \
      ParamDef{prefix "roll" suffix, lo, hi, replans, [](const ControllerConfig& c) { return c.field[kRoll]; },               \
               [](ControllerConfig& c, double v) { c.field[kRoll] = v; }}
#define PER_MOTOR(prefix, suffix, hi, field)                                                                                   \
  ParamDef{prefix "yaw" suffix, 0.0, hi, false, [](const ControllerConfig& c) { return c.pid[kMotorYaw].field; },            \
           [](ControllerConfig& c, double v) { c.pid[kMotorYaw].field = v; }},                                                 \
      ParamDef{prefix "a" suffix, 0.0, hi, false, [](const ControllerConfig& c) { return c.pid[kMotorA].field; },             \
               [](ControllerConfig& c, double v) { c.pid[kMotorA].field = v; }},                                               \
      ParamDef{prefix "b" suffix, 0.0, hi, false, [](const ControllerConfig& c) { return c.pid[kMotorB].field; },             \
               [](ControllerConfig& c, double v) { c.pid[kMotorB].field = v; }}

const ParamDef kParams[] = {
    {"k_roll", -1.0, 1.0, false, [](const ControllerConfig& c) { return c.gaze.k_roll; }, [](ControllerConfig& c, double v) { c.gaze.k_roll = v; }},
    {"disparity_far_rad", 0.0, kPi, false, [](const ControllerConfig& c) { return c.gaze.disparity_far; },
     [](ControllerConfig& c, double v) { c.gaze.disparity_far = v; }},
    {"disparity_near_rad", 0.0, kPi, false, [](const ControllerConfig& c) { return c.gaze.disparity_near; },
     [](ControllerConfig& c, double v) { c.gaze.disparity_near = v; }},
    {"gravity_feedforward_scale", 0.0, 2.0, false, [](const ControllerConfig& c) { return c.gravity.feedforward_scale; },
     [](ControllerConfig& c, double v) { c.gravity.feedforward_scale = v; }},
    {"gaze_deadline_s", 0.01, 10.0, false,
     [](const ControllerConfig& c) { return c.watchdog.gaze_deadline_cycles * c.period_s; },
     [](ControllerConfig& c, double v) { c.watchdog.gaze_deadline_cycles = std::max(1, static_cast<int>(std::lround(v / c.period_s))); }},
    PER_JOINT("soft_margin_", "_rad", 0.0, kMaxMarginRad, true, range.soft_margin_rad),
    {"max_speed_yaw_rad_s", kMinSpeedRadS, kMaxSpeedRadS, true, [](const ControllerConfig& c) { return c.trajectory[kYaw].max_speed_rad_s; },
     [](ControllerConfig& c, double v) { c.trajectory[kYaw].max_speed_rad_s = v; }},
    {"max_speed_pitch_rad_s", kMinSpeedRadS, kMaxSpeedRadS, true,
     [](const ControllerConfig& c) { return c.trajectory[kPitch].max_speed_rad_s; },
     [](ControllerConfig& c, double v) { c.trajectory[kPitch].max_speed_rad_s = v; }},
    {"max_speed_roll_rad_s", kMinSpeedRadS, kMaxSpeedRadS, true,
     [](const ControllerConfig& c) { return c.trajectory[kRoll].max_speed_rad_s; },
     [](ControllerConfig& c, double v) { c.trajectory[kRoll].max_speed_rad_s = v; }},
    PER_MOTOR("kp_", "_v_per_rad", 1e5, kp_v_per_rad),
    PER_MOTOR("ki_", "_v_per_rad_s", 1e6, ki_v_per_rad_s),
    PER_MOTOR("kd_", "_v_s_per_rad", 1e3, kd_v_s_per_rad),
};
#undef PER_JOINT
#undef PER_MOTOR

const ParamDef* find_param(const std::string& name) {
  for (const auto& p : kParams)
    if (name == p.name) return &p;
  return nullptr;
}

dds::Result to_dds(const CommandReply& r) { return {static_cast<dds::ResultCode>(r.code), std::string(r.message.data())}; }

}  // namespace

NeckDdsHandler::NeckDdsHandler(ControlLoop& loop, const ControllerConfig& cfg, int reply_timeout_ms)
    : loop_(loop), cfg_(cfg), reply_timeout_ms_(reply_timeout_ms) {}

bool NeckDdsHandler::drain(std::uint64_t token, ReplyMsg& out) {
  bool found = false;
  ReplyMsg r;
  while (loop_.replies.pop(r)) {
    if (token != 0 && r.token == token) {
      out = r;
      found = true;
    }
  }
  return found;
}

bool NeckDdsHandler::wait_reply(std::uint64_t token, ReplyMsg& out) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(reply_timeout_ms_);
  while (!drain(token, out)) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  return true;
}

void NeckDdsHandler::wait_snapshot_after(std::uint64_t cycle) const {
  const auto deadline = Clock::now() + std::chrono::milliseconds(reply_timeout_ms_);
  LoopSnapshot s{};
  while ((!loop_.snapshot.read(s) || s.cycles <= cycle) && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::microseconds(100));
}

CommandReply NeckDdsHandler::submit(const Command& c) {
  std::lock_guard lock(mu_);
  CommandReply fail;
  fail.code = Result::internal;
  const std::uint64_t token = next_token_++;
  loop_.awaited.store(token);
  if (!loop_.requests.push({token, c})) {
    loop_.claim(token);
    std::snprintf(fail.message.data(), fail.message.size(), "control loop request queue full");
    return fail;
  }
  ReplyMsg rep;
  if (!wait_reply(token, rep) && (loop_.claim(token) || !wait_reply(token, rep))) {
    // Cancelled before the loop took it: nothing was applied. (Had the loop claimed it first, its
    // reply follows in the same cycle: waited for above.)
    std::snprintf(fail.message.data(), fail.message.size(), "control loop did not answer within %d ms; not applied", reply_timeout_ms_);
    return fail;
  }
  wait_snapshot_after(rep.cycle);
  return rep.reply;
}

dds::Result NeckDdsHandler::run(const Command& c) { return to_dds(submit(c)); }

void NeckDdsHandler::push_unanswered(const Command& c) {
  std::lock_guard lock(mu_);
  ReplyMsg ignore;
  drain(0, ignore);
  if (!loop_.requests.push({0, c})) ++dropped_stream_;
}

dds::Limits NeckDdsHandler::limits() const {
  std::lock_guard lock(mu_);
  dds::Limits l;
  for (int j = 0; j < kJoints; ++j) {
    l.joint_min_rad[j] = cfg_.range.min_rad[j];
    l.joint_max_rad[j] = cfg_.range.max_rad[j];
  }
  l.max_velocity_rad_s = 10.0;  // = Controller::handle's max_velocity_rad_s range
  return l;
}

dds::Mode NeckDdsHandler::mode() const {
  LoopSnapshot s{};
  return loop_.snapshot.read(s) ? static_cast<dds::Mode>(s.tel.mode) : dds::Mode::disabled;
}

namespace {
Command kind(Command::Kind k) {
  Command c;
  c.kind = k;
  return c;
}
}  // namespace

dds::Result NeckDdsHandler::enable() { return run(kind(Command::Kind::enable)); }
dds::Result NeckDdsHandler::disable() { return run(kind(Command::Kind::disable)); }
dds::Result NeckDdsHandler::home() { return run(kind(Command::Kind::home)); }
dds::Result NeckDdsHandler::reset_fault() { return run(kind(Command::Kind::reset_fault)); }
dds::Result NeckDdsHandler::stop() { return run(kind(Command::Kind::stop)); }

dds::Result NeckDdsHandler::gaze_target(const dds::GazeCommand& g) {
  Command c = kind(Command::Kind::gaze_target);
  c.azimuth_rad = g.azimuth_rad;
  c.elevation_rad = g.elevation_rad;
  c.disparity_rad = g.disparity_rad;
  return run(c);
}

dds::Result NeckDdsHandler::joint_target(const dds::JointCommand& j) {
  Command c = kind(Command::Kind::joint_target);
  for (int i = 0; i < kJoints; ++i) c.joint_rad[i] = j.position_rad[i];
  c.max_velocity_rad_s = j.max_velocity_rad_s;
  return run(c);
}

void NeckDdsHandler::gaze_stream(const std::optional<dds::GazeCommand>& g) {
  Command c = kind(g ? Command::Kind::stream_gaze : Command::Kind::stream_no_target);
  if (g) {
    c.azimuth_rad = g->azimuth_rad;
    c.elevation_rad = g->elevation_rad;
    c.disparity_rad = g->disparity_rad;
  }
  push_unanswered(c);
}

void NeckDdsHandler::gaze_stream_deadline_missed() { push_unanswered(kind(Command::Kind::stream_deadline)); }
void NeckDdsHandler::on_owner_lost(const dds::ClientId&) { push_unanswered(kind(Command::Kind::client_lost)); }

std::vector<dds::Parameter> NeckDdsHandler::parameters() const {
  std::lock_guard lock(mu_);
  std::vector<dds::Parameter> out;
  out.reserve(std::size(kParams));
  for (const auto& p : kParams) out.push_back({p.name, p.get(cfg_), p.min, p.max});
  return out;
}

dds::Result NeckDdsHandler::set_parameters(std::span<const dds::Parameter> values) {
  std::lock_guard lock(mu_);
  ControllerConfig next = cfg_;
  bool replans = false;
  for (const auto& v : values) {
    const ParamDef* p = find_param(v.name);
    if (!p) return {dds::ResultCode::rejected_invalid, "unknown parameter " + v.name};  // the server checks this first
    replans |= p->replans && p->get(cfg_) != v.value;
    p->set(next, v.value);
  }
  if (const std::string e = validate(next); !e.empty()) return {dds::ResultCode::rejected_range, "parameters rejected, nothing changed: " + e};
  if (replans) {
    LoopSnapshot s{};
    const bool have = loop_.snapshot.read(s);
    const Mode m = have ? s.tel.mode : Mode::disabled;
    double speed = 0.0;
    for (double v : s.tel.velocity_rad_s) speed = std::max(speed, std::fabs(v));
    if (m == Mode::tracking || m == Mode::homing || speed > 0.01)
      return dds::Result::state(std::string("soft margins and speed limits change only while the head is at rest (mode ") + to_string(m) +
                                "): send stop and wait");
  }
  ReplyMsg ignore;
  drain(0, ignore);
  const std::uint64_t token = next_token_++;
  loop_.awaited.store(token);
  if (!loop_.configs.push({token, next})) {
    loop_.claim(token);
    return {dds::ResultCode::internal, "control loop config queue full"};
  }
  ReplyMsg rep;
  if (!wait_reply(token, rep) && (loop_.claim(token) || !wait_reply(token, rep)))
    return {dds::ResultCode::internal,
            "control loop did not apply the parameters within " + std::to_string(reply_timeout_ms_) + " ms; not applied"};
  cfg_ = next;
  wait_snapshot_after(rep.cycle);
  return dds::Result::ok("applied");
}

dds::JointStateSample NeckDdsHandler::joint_state() {
  {
    std::lock_guard lock(mu_);
    ReplyMsg ignore;
    drain(0, ignore);  // stream replies nobody waits for
  }
  LoopSnapshot s{};
  dds::JointStateSample out;
  if (!loop_.snapshot.read(s)) return out;
  const Telemetry& t = s.tel;
  out.stamp_ns = t.now_ns;
  for (int j = 0; j < kJoints; ++j) {
    out.joints[j] = {t.position_rad[j], t.velocity_rad_s[j], t.target_rad[j], t.limit_flags[j]};
    out.motors[j] = {t.current_a[j], t.voltage_v[j], t.encoder_count[j]};
  }
  return out;
}

dds::StatusSample NeckDdsHandler::status() {
  LoopSnapshot s{};
  dds::StatusSample out;
  if (!loop_.snapshot.read(s)) return out;
  const Telemetry& t = s.tel;
  out.stamp_ns = t.now_ns;
  out.mode = static_cast<dds::Mode>(t.mode);
  out.homed = t.homed;
  for (int i = 0; i < t.fault_count; ++i)
    out.faults.push_back({static_cast<std::uint32_t>(t.faults[i].code), describe(t.faults[i]), t.faults[i].since_ns});
  out.loop_cycles = s.cycles;
  out.loop_overruns = s.overruns;
  return out;
}

}  // namespace panohead::neck
