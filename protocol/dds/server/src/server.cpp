// DDS server: entities, waitset loop, validation, ownership (see server.hpp).
#include "panohead/dds/server.hpp"

#include <dds/dds.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <numbers>
#include <set>

#include "panohead.h"
#include "panohead/dds/topics.hpp"
#include "panohead/dds/qos_profile.hpp"

namespace panohead::dds {

static_assert(static_cast<int>(ResultCode::ok) == panohead_OK && static_cast<int>(ResultCode::rejected_range) == panohead_REJECTED_RANGE &&
              static_cast<int>(ResultCode::rejected_state) == panohead_REJECTED_STATE && static_cast<int>(ResultCode::busy) == panohead_BUSY &&
              static_cast<int>(ResultCode::version_mismatch) == panohead_VERSION_MISMATCH &&
              static_cast<int>(ResultCode::unknown) == panohead_UNKNOWN &&
              static_cast<int>(ResultCode::rejected_invalid) == panohead_REJECTED_INVALID &&
              static_cast<int>(ResultCode::internal) == panohead_INTERNAL,
              "ResultCode must mirror the IDL");
static_assert(static_cast<int>(Mode::disabled) == panohead_DISABLED && static_cast<int>(Mode::homing) == panohead_HOMING &&
              static_cast<int>(Mode::ready) == panohead_READY && static_cast<int>(Mode::tracking) == panohead_TRACKING &&
              static_cast<int>(Mode::fault) == panohead_FAULT && static_cast<int>(Mode::estop) == panohead_ESTOP,
              "Mode must mirror the IDL");
static_assert(kJoints == panohead_JOINT_COUNT);

std::string to_string(const ClientId& id) {
  char buf[37];
  std::snprintf(buf, sizeof buf, "%02x%02x%02x%02x-%02x%02x-%02x%02x-%02x%02x-%02x%02x%02x%02x%02x%02x", id[0], id[1], id[2],
                id[3], id[4], id[5], id[6], id[7], id[8], id[9], id[10], id[11], id[12], id[13], id[14], id[15]);
  return buf;
}

const char* to_string(ResultCode c) {
  switch (c) {
    case ResultCode::ok: return "OK";
    case ResultCode::rejected_range: return "REJECTED_RANGE";
    case ResultCode::rejected_state: return "REJECTED_STATE";
    case ResultCode::busy: return "BUSY";
    case ResultCode::version_mismatch: return "VERSION_MISMATCH";
    case ResultCode::unknown: return "UNKNOWN";
    case ResultCode::rejected_invalid: return "REJECTED_INVALID";
    case ResultCode::internal: return "INTERNAL";
  }
  return "?";
}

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

namespace {

using Clock = std::chrono::steady_clock;

dds_entity_t check(dds_entity_t rc, const char* what) {
  if (rc < 0) throw ServerError(std::string(what) + " failed: " + dds_strretcode(rc));
  return rc;
}

bool is_motion(std::uint16_t kind) {
  switch (kind) {
    case panohead_REQ_ENABLE:
    case panohead_REQ_HOME:
    case panohead_REQ_RESET_FAULT:
    case panohead_REQ_GAZE_TARGET:
    case panohead_REQ_JOINT_TARGET:
    case panohead_REQ_SET_PARAMETERS: return true;
    default: return false;
  }
}

bool known_kind(std::uint16_t kind) { return kind >= panohead_REQ_ENABLE && kind <= panohead_REQ_RELEASE_CONTROL; }

ClientId id_of(const panohead_ClientId& raw) {
  ClientId id;
  std::memcpy(id.data(), raw, id.size());
  return id;
}

bool nil(const ClientId& id) {
  return std::all_of(id.begin(), id.end(), [](std::uint8_t b) { return b == 0; });
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// Empty string when ok, else the REJECTED_RANGE message.
std::string check_range(const char* field, double v, double lo, double hi, const char* unit) {
  if (!std::isfinite(v)) return std::string(field) + " is not finite";
  if (v < lo || v > hi) return std::string(field) + " = " + fmt(v) + " " + unit + " outside [" + fmt(lo) + ", " + fmt(hi) + "]";
  return {};
}

std::string validate_gaze(const panohead_GazeTarget& g, GazeCommand& out, const char* prefix) {
  const std::string p(prefix);
  constexpr double pi = std::numbers::pi;
  for (auto err : {check_range((p + ".azimuth_rad").c_str(), g.azimuth_rad, -pi, pi, "rad"),
                   check_range((p + ".elevation_rad").c_str(), g.elevation_rad, -pi / 2, pi / 2, "rad"),
                   check_range((p + ".disparity_rad").c_str(), g.disparity_rad, 0.0, pi, "rad"),
                   check_range((p + ".confidence").c_str(), g.confidence, 0.0, 1.0, "")})
    if (!err.empty()) return err;
  if (g.image_stamp_ns < 0) return p + ".image_stamp_ns is negative";
  out = GazeCommand{g.azimuth_rad, g.elevation_rad, g.disparity_rad, g.confidence, g.image_stamp_ns, g.target_id};
  return {};
}

void copy_text(char* dst, std::size_t cap, const std::string& s) {
  const std::size_t n = std::min(s.size(), cap - 1);
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
}

std::string name_of(const panohead_Parameter& p) { return std::string(p.name, strnlen(p.name, sizeof p.name)); }

}  // namespace

struct Server::Impl {
  Impl(const ServerConfig& c, RequestHandler& handler, ServerStats& s) : cfg(c), h(handler), stats(s) {}
  ~Impl() {
    if (participant > 0) dds_delete(participant);  // deletes every child entity
  }

  ServerConfig cfg;
  RequestHandler& h;
  ServerStats& stats;
  dds_entity_t participant = 0, r_req = 0, w_rep = 0, r_gaze = 0, w_js = 0, w_status = 0, ws = 0, guard = 0;
  std::atomic<bool> stopping{false};

  mutable std::mutex owner_mutex;  // guards `owner` for Server::owner() from other threads
  std::optional<ClientId> owner;
  dds_instance_handle_t owner_writer = 0;      // publication handle of the owner's request writer
  dds_instance_handle_t owner_gaze_instance = 0;
  bool gaze_active = false;
  std::uint64_t js_seq = 0;
  std::uint32_t rejected_stream = 0;
  bool status_dirty = true;
  Mode published_mode = Mode::disabled;  // what the last status said (publish_status_if_changed)
  bool published_homed = false;
  std::size_t published_faults = 0;

  void create() {
    const QosProfiles profiles = QosProfiles::from_file(cfg.qos_file.empty() ? default_qos_file() : cfg.qos_file);
    participant = check(dds_create_participant(cfg.domain_id, nullptr, nullptr), "dds_create_participant");
    const Topics t = create_topics(participant, profiles, check);
    r_req = check(dds_create_reader(participant, t.request.entity, t.request.qos.get(), nullptr), "dds_create_reader(request)");
    w_rep = check(dds_create_writer(participant, t.reply.entity, t.reply.qos.get(), nullptr), "dds_create_writer(reply)");
    r_gaze = check(dds_create_reader(participant, t.gaze.entity, t.gaze.qos.get(), nullptr), "dds_create_reader(gaze)");
    w_js = check(dds_create_writer(participant, t.joint_state.entity, t.joint_state.qos.get(), nullptr), "dds_create_writer(joint_state)");
    w_status = check(dds_create_writer(participant, t.status.entity, t.status.qos.get(), nullptr), "dds_create_writer(status)");

    ws = check(dds_create_waitset(participant), "dds_create_waitset");
    guard = check(dds_create_guardcondition(participant), "dds_create_guardcondition");
    const dds_entity_t rc_req = check(dds_create_readcondition(r_req, DDS_ANY_STATE), "dds_create_readcondition(request)");
    const dds_entity_t rc_gaze = check(dds_create_readcondition(r_gaze, DDS_ANY_STATE), "dds_create_readcondition(gaze)");
    check(dds_set_status_mask(r_req, DDS_LIVELINESS_CHANGED_STATUS), "dds_set_status_mask(request)");
    check(dds_set_status_mask(r_gaze, DDS_REQUESTED_DEADLINE_MISSED_STATUS), "dds_set_status_mask(gaze)");
    for (dds_entity_t e : {rc_req, rc_gaze, r_req, r_gaze, guard})
      check(dds_waitset_attach(ws, e, static_cast<dds_attach_t>(e)), "dds_waitset_attach");
  }

  void set_owner(std::optional<ClientId> o, dds_instance_handle_t writer) {
    std::lock_guard lock(owner_mutex);
    owner = o;
    owner_writer = writer;
    if (!o) {
      owner_gaze_instance = 0;
      gaze_active = false;
    }
    status_dirty = true;
  }

  void reply(const panohead_Request& rq, const Result& r, const std::vector<Parameter>* params = nullptr) {
    panohead_Reply rep{};
    std::memcpy(rep.client_id, rq.header.client_id, sizeof rep.client_id);
    rep.sequence_number = rq.header.sequence_number;
    rep.request_kind = rq.kind;
    rep.code = static_cast<panohead_ResultCode>(r.code);
    copy_text(rep.message, sizeof rep.message, r.message);
    rep.server_version_major = panohead_PROTOCOL_VERSION_MAJOR;
    rep.server_version_minor = panohead_PROTOCOL_VERSION_MINOR;
    rep.mode = static_cast<panohead_Mode>(h.mode());
    std::vector<panohead_Parameter> buf;
    if (params) {
      for (const auto& p : *params) {
        if (buf.size() == panohead_MAX_PARAMETERS) break;
        panohead_Parameter w{};
        copy_text(w.name, sizeof w.name, p.name);
        w.value = p.value;
        w.min = p.min;
        w.max = p.max;
        buf.push_back(w);
      }
    }
    rep.parameters._buffer = buf.data();
    rep.parameters._length = rep.parameters._maximum = static_cast<std::uint32_t>(buf.size());
    rep.parameters._release = false;
    check(dds_write(w_rep, &rep), "dds_write(reply)");
    ++stats.replies;
    if (r.code != ResultCode::ok) ++stats.rejected;
    status_dirty = true;
  }

  Result handle_parameters(const panohead_Request& rq, std::vector<Parameter>& out) {
    const std::vector<Parameter> all = h.parameters();
    auto find = [&](const std::string& n) -> const Parameter* {
      for (const auto& p : all)
        if (p.name == n) return &p;
      return nullptr;
    };
    std::set<std::string> seen;
    std::vector<Parameter> asked;
    for (std::uint32_t i = 0; i < rq.parameters._length; ++i) {
      const panohead_Parameter& p = rq.parameters._buffer[i];
      const std::string n = name_of(p);
      const Parameter* known = find(n);
      if (!known) return {ResultCode::rejected_invalid, "unknown parameter '" + n + "'"};
      if (!seen.insert(n).second) return {ResultCode::rejected_invalid, "parameter '" + n + "' given twice"};
      asked.push_back(Parameter{n, p.value, known->min, known->max});
    }
    if (rq.kind == panohead_REQ_GET_PARAMETERS) {
      if (asked.empty()) {
        out = all;
      } else {
        for (const auto& a : asked) out.push_back(*find(a.name));
      }
      return Result::ok();
    }
    if (asked.empty()) return {ResultCode::rejected_invalid, "SET_PARAMETERS with no parameters"};
    for (const auto& a : asked)
      if (auto err = check_range(("parameter " + a.name).c_str(), a.value, a.min, a.max, ""); !err.empty())
        return {ResultCode::rejected_range, err};
    Result r = h.set_parameters(asked);
    if (r.code == ResultCode::ok) {
      const std::vector<Parameter> after = h.parameters();
      for (const auto& a : asked)
        for (const auto& p : after)
          if (p.name == a.name) out.push_back(p);
    }
    return r;
  }

  Result dispatch(const panohead_Request& rq, const dds_sample_info_t& info, std::vector<Parameter>& params) {
    const ClientId client = id_of(rq.header.client_id);
    if (nil(client)) return {ResultCode::rejected_invalid, "client_id is nil (all zero); choose a UUID"};
    if (std::memcmp(rq.client_id, rq.header.client_id, sizeof rq.client_id) != 0)
      return {ResultCode::rejected_invalid, "client_id differs from header.client_id"};
    if (rq.header.version_major != panohead_PROTOCOL_VERSION_MAJOR)
      return {ResultCode::version_mismatch, "server speaks protocol " + std::to_string(panohead_PROTOCOL_VERSION_MAJOR) + "." +
                                                std::to_string(panohead_PROTOCOL_VERSION_MINOR) + ", request is " +
                                                std::to_string(rq.header.version_major) + "." + std::to_string(rq.header.version_minor)};
    if (!known_kind(rq.kind)) return {ResultCode::unknown, "unknown request kind " + std::to_string(rq.kind)};

    std::optional<ClientId> cur;
    {
      std::lock_guard lock(owner_mutex);
      cur = owner;
    }
    if (is_motion(rq.kind) && cur != client) {
      if (cur) return {ResultCode::busy, "control is owned by client " + to_string(*cur)};
      return Result::state("no client owns control: send TAKE_CONTROL first");
    }

    switch (rq.kind) {
      case panohead_REQ_TAKE_CONTROL:
        if (cur && *cur != client) return {ResultCode::busy, "control is owned by client " + to_string(*cur)};
        if (!cur) {
          set_owner(client, info.publication_handle);
          h.on_control_taken(client);
        }
        return Result::ok("control taken by " + to_string(client));
      case panohead_REQ_RELEASE_CONTROL:
        if (cur != client) return Result::state("this client does not own control");
        set_owner(std::nullopt, 0);
        h.on_control_released(client);
        return Result::ok("control released");
      case panohead_REQ_ENABLE: return h.enable();
      case panohead_REQ_DISABLE: return h.disable();
      case panohead_REQ_HOME: return h.home();
      case panohead_REQ_RESET_FAULT: return h.reset_fault();
      case panohead_REQ_STOP: return h.stop();
      case panohead_REQ_GAZE_TARGET: {
        GazeCommand g;
        if (auto err = validate_gaze(rq.gaze, g, "gaze"); !err.empty()) return {ResultCode::rejected_range, err};
        return h.gaze_target(g);
      }
      case panohead_REQ_JOINT_TARGET: {
        const Limits lim = h.limits();
        static const char* names[kJoints] = {"joint.position_rad[0] (yaw)", "joint.position_rad[1] (pitch)", "joint.position_rad[2] (roll)"};
        JointCommand j;
        for (int i = 0; i < kJoints; ++i) {
          const auto k = static_cast<std::size_t>(i);
          if (auto err = check_range(names[i], rq.joint.position_rad[i], lim.joint_min_rad[k], lim.joint_max_rad[k], "rad"); !err.empty())
            return {ResultCode::rejected_range, err};
          j.position_rad[k] = rq.joint.position_rad[i];
        }
        if (auto err = check_range("joint.max_velocity_rad_s", rq.joint.max_velocity_rad_s, 0.0, lim.max_velocity_rad_s, "rad/s"); !err.empty())
          return {ResultCode::rejected_range, err};
        j.max_velocity_rad_s = rq.joint.max_velocity_rad_s;
        return h.joint_target(j);
      }
      case panohead_REQ_GET_PARAMETERS:
      case panohead_REQ_SET_PARAMETERS: return handle_parameters(rq, params);
      default: break;
    }
    return {ResultCode::unknown, "unknown request kind " + std::to_string(rq.kind)};
  }

  void take_requests() {
    constexpr int kMax = 16;
    void* samples[kMax] = {};
    dds_sample_info_t infos[kMax];
    for (;;) {
      const dds_return_t n = dds_take(r_req, samples, infos, kMax, kMax);
      check(n, "dds_take(request)");
      if (n == 0) return;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;  // dispose/unregister notifications
        ++stats.requests;
        const auto& rq = *static_cast<const panohead_Request*>(samples[i]);
        std::vector<Parameter> params;
        Result r;
        try {
          r = dispatch(rq, infos[i], params);
        } catch (const std::exception& e) {  // a handler bug must still produce a reply
          r = {ResultCode::internal, std::string("handler failed: ") + e.what()};
        }
        const bool with_params = rq.kind == panohead_REQ_GET_PARAMETERS || rq.kind == panohead_REQ_SET_PARAMETERS;
        reply(rq, r, with_params ? &params : nullptr);
      }
      check(dds_return_loan(r_req, samples, n), "dds_return_loan(request)");
    }
  }

  void take_gaze() {
    constexpr int kMax = 8;
    void* samples[kMax] = {};
    dds_sample_info_t infos[kMax];
    for (;;) {
      const dds_return_t n = dds_take(r_gaze, samples, infos, kMax, kMax);
      check(n, "dds_take(gaze)");
      if (n == 0) return;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        ++stats.stream_samples;
        const auto& s = *static_cast<const panohead_GazeStream*>(samples[i]);
        std::optional<ClientId> cur;
        {
          std::lock_guard lock(owner_mutex);
          cur = owner;
        }
        GazeCommand g;
        const bool ok = cur && *cur == id_of(s.header.client_id) && std::memcmp(s.client_id, s.header.client_id, 16) == 0 &&
                        s.header.version_major == panohead_PROTOCOL_VERSION_MAJOR &&
                        (!s.has_target || validate_gaze(s.target, g, "target").empty());
        if (!ok) {
          ++rejected_stream;
          ++stats.rejected_stream_samples;
          status_dirty = true;
          continue;
        }
        owner_gaze_instance = infos[i].instance_handle;
        gaze_active = true;
        h.gaze_stream(s.has_target ? std::optional<GazeCommand>(g) : std::nullopt);
      }
      check(dds_return_loan(r_gaze, samples, n), "dds_return_loan(gaze)");
    }
  }

  void check_deadline() {
    dds_requested_deadline_missed_status_t st{};
    check(dds_get_requested_deadline_missed_status(r_gaze, &st), "dds_get_requested_deadline_missed_status");
    if (st.total_count_change > 0 && gaze_active && st.last_instance_handle == owner_gaze_instance) {
      gaze_active = false;  // notify once; the next owner sample re-arms
      ++stats.deadline_missed;
      h.gaze_stream_deadline_missed();
    }
  }

  void check_owner_liveliness() {
    dds_liveliness_changed_status_t st{};
    check(dds_get_liveliness_changed_status(r_req, &st), "dds_get_liveliness_changed_status");
    std::optional<ClientId> cur;
    dds_instance_handle_t writer;
    {
      std::lock_guard lock(owner_mutex);
      cur = owner;
      writer = owner_writer;
    }
    if (!cur) return;
    bool lost = st.not_alive_count_change > 0 && st.last_publication_handle == writer;
    if (!lost) {
      dds_instance_handle_t handles[64];
      const dds_return_t n = check(dds_get_matched_publications(r_req, handles, 64), "dds_get_matched_publications");
      lost = std::find(handles, handles + std::min<dds_return_t>(n, 64), writer) == handles + std::min<dds_return_t>(n, 64);
      if (n > 64) lost = false;  // cannot tell from a truncated list; liveliness status still catches it
    }
    if (lost) {
      set_owner(std::nullopt, 0);
      ++stats.owner_lost;
      h.on_owner_lost(*cur);
    }
  }

  void publish_joint_state() {
    const JointStateSample s = h.joint_state();
    panohead_JointState m{};
    m.stamp_ns = s.stamp_ns;
    m.sequence_number = ++js_seq;
    for (int i = 0; i < kJoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      m.joints[i] = panohead_JointSample{s.joints[k].position_rad, s.joints[k].velocity_rad_s, s.joints[k].target_rad, s.joints[k].limit_flags};
      m.motors[i] = panohead_MotorSample{s.motors[k].current_a, s.motors[k].voltage_v, s.motors[k].encoder_count};
    }
    check(dds_write(w_js, &m), "dds_write(joint_state)");
    ++stats.joint_states;
  }

  void publish_status() { publish_status(h.status()); }

  // A change of mode, homing or faults is published with the next joint state (10 ms by default),
  // not at the next status period (100 ms): a client learns of a hold, a fault or an E-stop as
  // soon as of the motion, and the sample's stamp is the controller time it was seen at.
  void publish_status_if_changed() {
    StatusSample s = h.status();
    if (s.mode != published_mode || s.homed != published_homed || s.faults.size() != published_faults) publish_status(s);
  }

  void publish_status(const StatusSample& s) {
    panohead_Status m{};
    m.stamp_ns = s.stamp_ns;
    m.mode = static_cast<panohead_Mode>(s.mode);
    m.homed = s.homed;
    std::array<panohead_FaultEntry, panohead_MAX_FAULTS> faults{};
    std::uint32_t nf = 0;
    for (const auto& f : s.faults) {
      if (nf == panohead_MAX_FAULTS) break;
      faults[nf].code = f.code;
      copy_text(faults[nf].text, sizeof faults[nf].text, f.text);
      faults[nf].since_ns = f.since_ns;
      ++nf;
    }
    m.faults._buffer = faults.data();
    m.faults._length = m.faults._maximum = nf;
    m.faults._release = false;
    m.loop_cycles = s.loop_cycles;
    m.loop_overruns = s.loop_overruns;
    m.rejected_stream_samples = rejected_stream;
    m.protocol_version_major = panohead_PROTOCOL_VERSION_MAJOR;
    m.protocol_version_minor = panohead_PROTOCOL_VERSION_MINOR;
    copy_text(m.software_version, sizeof m.software_version, cfg.software_version);
    {
      std::lock_guard lock(owner_mutex);
      m.has_owner = owner.has_value();
      if (owner) std::memcpy(m.owner_id, owner->data(), 16);
    }
    check(dds_write(w_status, &m), "dds_write(status)");
    ++stats.statuses;
    status_dirty = false;
    published_mode = s.mode, published_homed = s.homed, published_faults = s.faults.size();
  }

  void spin() {
    auto next_js = Clock::now();
    auto next_status = Clock::now();
    dds_attach_t triggered[8];
    while (!stopping.load()) {
      const auto now = Clock::now();
      if (now >= next_js) {
        publish_joint_state();
        next_js += std::chrono::nanoseconds(cfg.joint_state_period_ns);
        if (next_js < now) next_js = now + std::chrono::nanoseconds(cfg.joint_state_period_ns);  // fell behind: no burst
        if (!status_dirty) publish_status_if_changed();
      }
      if (status_dirty || now >= next_status) {
        publish_status();
        next_status = now + std::chrono::nanoseconds(cfg.status_period_ns);
      }
      const auto wake = std::min(next_js, next_status);
      const auto timeout_ns = std::max<std::int64_t>(0, std::chrono::duration_cast<std::chrono::nanoseconds>(wake - Clock::now()).count());
      check(dds_waitset_wait(ws, triggered, 8, timeout_ns), "dds_waitset_wait");
      take_requests();
      take_gaze();
      check_deadline();
      check_owner_liveliness();
    }
  }
};

Server::Server(const ServerConfig& config, RequestHandler& handler) : impl_(std::make_unique<Impl>(config, handler, stats_)) {
  if (config.joint_state_period_ns <= 0 || config.status_period_ns <= 0) throw ServerError("publication periods must be > 0");
  if (config.domain_id > 232) throw ServerError("domain_id " + std::to_string(config.domain_id) + " outside [0, 232]");
  try {
    impl_->create();
  } catch (const QosError& e) {
    throw ServerError(e.what());
  }
}

Server::~Server() = default;

void Server::spin() { impl_->spin(); }

void Server::stop() {
  impl_->stopping.store(true);
  if (impl_->guard > 0) dds_set_guardcondition(impl_->guard, true);
}

std::optional<ClientId> Server::owner() const {
  std::lock_guard lock(impl_->owner_mutex);
  return impl_->owner;
}

}  // namespace panohead::dds
