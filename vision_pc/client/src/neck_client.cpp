// DDS client of the neck controller (see neck_client.hpp). Generated C types from panohead.idl,
// QoS from qos.xml (panohead_dds_qos), one waitset over the reply, joint-state and status readers.
#include "panohead/vision/neck_client.hpp"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <vector>

#include <dds/dds.h>

#include "panohead.h"
#include "panohead/dds/topics.hpp"
#include "panohead/dds/qos_profile.hpp"

namespace panohead::vision {
namespace {

dds_entity_t check(dds_entity_t rc, const char* what) {
  if (rc < 0) throw ClientError(std::string(what) + " failed: " + dds_strretcode(rc));
  return rc;
}

const char* mode_name(int m) {
  static const char* const names[] = {"DISABLED", "HOMING", "READY", "TRACKING", "FAULT", "ESTOP"};
  return m >= 0 && m < 6 ? names[m] : "UNKNOWN_MODE";
}
const char* code_name(int c) {
  static const char* const names[] = {"OK", "REJECTED_RANGE", "REJECTED_STATE", "BUSY", "VERSION_MISMATCH", "UNKNOWN", "REJECTED_INVALID", "INTERNAL"};
  return c >= 0 && c < 8 ? names[c] : "UNKNOWN_CODE";
}
const char* kind_name(unsigned k) {
  switch (k) {
    case panohead_REQ_ENABLE: return "ENABLE";
    case panohead_REQ_HOME: return "HOME";
    case panohead_REQ_RESET_FAULT: return "RESET_FAULT";
    case panohead_REQ_TAKE_CONTROL: return "TAKE_CONTROL";
    case panohead_REQ_RELEASE_CONTROL: return "RELEASE_CONTROL";
    default: return "REQUEST";
  }
}

std::string id_text(const std::uint8_t* id) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < 16; ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) s += '-';
    s += hex[id[i] >> 4];
    s += hex[id[i] & 15];
  }
  return s;
}

std::string ms_text(std::int64_t ns) { return std::to_string(ns / 1'000'000) + " ms"; }

}  // namespace

const char* to_string(LinkState s) {
  switch (s) {
    case LinkState::waiting_server: return "waiting_server";
    case LinkState::taking_control: return "taking_control";
    case LinkState::preparing: return "preparing";
    case LinkState::streaming: return "streaming";
    case LinkState::busy: return "busy";
    case LinkState::fault: return "fault";
  }
  return "?";
}

struct NeckClient::Impl {
  struct ReplyInfo {
    int code = 0, mode = 0;
    std::string message;
  };
  struct StatusInfo {
    int mode = 0;
    bool homed = false, has_owner = false;
    std::array<std::uint8_t, 16> owner{};
    std::string faults, software;
  };

  NeckClientConfig cfg;
  Log log;
  Clock clock;
  std::array<std::uint8_t, 16> id{};
  std::uint32_t seq = 0;
  dds_entity_t participant = 0, w_req = 0, r_rep = 0, w_gaze = 0, r_js = 0, r_st = 0, ws = 0;
  mutable std::mutex track_mutex;  // track and listener_error: shared with the joint-state listener
  perception::JointTrack track;
  std::string listener_error;
  std::atomic<std::int64_t> last_js_rx_ns{0};
  std::atomic<std::uint64_t> joint_states{0};
  std::map<std::uint32_t, ReplyInfo> replies;
  struct Pending {
    unsigned short kind = 0;
    std::uint32_t seq = 0;
    std::int64_t deadline_ns = 0;
  };
  std::optional<Pending> pending;  // the one outstanding request
  std::optional<StatusInfo> status;
  bool status_fresh = false;  // a status arrived after our last request
  std::int64_t last_rx_ns = 0;
  LinkState state = LinkState::waiting_server;
  bool owned = false;
  std::int64_t next_action_ns = 0, backoff_ns = 0, wait_log_ns = 0;
  std::string last_once;  // dedupes repeated "waiting for ..." lines
  ClientCounters counters;

  Impl(const NeckClientConfig& c, Log l, Clock k) : cfg(c), log(std::move(l)), clock(std::move(k)), track(c.joint_state_max_age_ns) {
    std::random_device rd;
    while (std::all_of(id.begin(), id.end(), [](std::uint8_t b) { return b == 0; }))
      for (auto& b : id) b = static_cast<std::uint8_t>(rd());
    id[6] = static_cast<std::uint8_t>((id[6] & 0x0F) | 0x40);  // UUID v4
    id[8] = static_cast<std::uint8_t>((id[8] & 0x3F) | 0x80);
    backoff_ns = cfg.retry_initial_ns;
  }

  void create() {
    const auto profiles = dds::QosProfiles::from_file(cfg.qos_file.empty() ? dds::default_qos_file() : cfg.qos_file);
    participant = check(dds_create_participant(cfg.domain_id, nullptr, nullptr), "dds_create_participant");
    const dds::Topics t = dds::create_topics(participant, profiles, check);
    w_req = check(dds_create_writer(participant, t.request.entity, t.request.qos.get(), nullptr), "dds_create_writer(request)");
    r_rep = check(dds_create_reader(participant, t.reply.entity, t.reply.qos.get(), nullptr), "dds_create_reader(reply)");
    w_gaze = check(dds_create_writer(participant, t.gaze.entity, t.gaze.qos.get(), nullptr), "dds_create_writer(gaze)");
    dds_listener_t* listener = dds_create_listener(this);
    if (listener == nullptr) throw ClientError("dds_create_listener failed");
    dds_lset_data_available(listener, &Impl::on_joint_state);
    r_js = dds_create_reader(participant, t.joint_state.entity, t.joint_state.qos.get(), listener);
    dds_delete_listener(listener);  // the reader keeps its own copy
    check(r_js, "dds_create_reader(joint_state)");
    r_st = check(dds_create_reader(participant, t.status.entity, t.status.qos.get(), nullptr), "dds_create_reader(status)");
    ws = check(dds_create_waitset(participant), "dds_create_waitset");
    for (dds_entity_t r : {r_rep, r_st}) {
      const dds_entity_t rc = check(dds_create_readcondition(r, DDS_ANY_STATE), "dds_create_readcondition");
      check(dds_waitset_attach(ws, rc, static_cast<dds_attach_t>(rc)), "dds_waitset_attach");
    }
  }

  void once(const std::string& key, const std::string& msg) {
    if (key == last_once) return;
    last_once = key;
    log(msg);
  }

  void wait(std::int64_t wait_ns) {
    dds_attach_t triggered[4];
    check(dds_waitset_wait(ws, triggered, 4, std::max<std::int64_t>(0, wait_ns)), "dds_waitset_wait");
  }

  void drain() {
    constexpr int kMax = 16;
    void* samples[kMax] = {};
    dds_sample_info_t infos[kMax];
    for (;;) {
      const dds_return_t n = check(dds_take(r_rep, samples, infos, kMax, kMax), "dds_take(reply)");
      if (n == 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& r = *static_cast<const panohead_Reply*>(samples[i]);
        if (std::memcmp(r.client_id, id.data(), 16) != 0) continue;  // another client's reply
        replies[r.sequence_number] = ReplyInfo{static_cast<int>(r.code), static_cast<int>(r.mode), std::string(r.message, strnlen(r.message, sizeof r.message))};
      }
      check(dds_return_loan(r_rep, samples, n), "dds_return_loan(reply)");
    }
    for (;;) {
      const dds_return_t n = check(dds_take(r_st, samples, infos, kMax, kMax), "dds_take(status)");
      if (n == 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& st = *static_cast<const panohead_Status*>(samples[i]);
        ++counters.statuses;
        last_rx_ns = clock();
        StatusInfo s;
        s.mode = static_cast<int>(st.mode);
        s.homed = st.homed;
        s.has_owner = st.has_owner;
        std::memcpy(s.owner.data(), st.owner_id, 16);
        for (std::uint32_t f = 0; f < st.faults._length && f < panohead_MAX_FAULTS; ++f) {
          if (!s.faults.empty()) s.faults += "; ";
          s.faults += std::to_string(st.faults._buffer[f].code) + ": " +
                      std::string(st.faults._buffer[f].text, strnlen(st.faults._buffer[f].text, sizeof st.faults._buffer[f].text));
        }
        s.software = std::string(st.software_version, strnlen(st.software_version, sizeof st.software_version));
        status = s;
        status_fresh = true;
      }
      check(dds_return_loan(r_st, samples, n), "dds_return_loan(status)");
    }
  }

  // Cyclone receive thread: never throws (a failure is reported by the next poll()).
  static void on_joint_state(dds_entity_t reader, void* arg) {
    auto* self = static_cast<Impl*>(arg);
    constexpr int kMax = 16;
    void* samples[kMax] = {};
    dds_sample_info_t infos[kMax];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
      if (n < 0) {
        std::lock_guard lock(self->track_mutex);
        self->listener_error = std::string("dds_take(joint_state) failed: ") + dds_strretcode(n);
        return;
      }
      if (n == 0) return;
      {
        std::lock_guard lock(self->track_mutex);
        for (int i = 0; i < n; ++i) {
          if (!infos[i].valid_data) continue;
          const auto& js = *static_cast<const panohead_JointState*>(samples[i]);
          // JointTrack::add refuses out-of-order and non-finite samples (bad server data never used).
          const std::uint64_t count = ++self->joint_states;
          if (self->track.add({js.stamp_ns, js.joints[0].position_rad, js.joints[1].position_rad, js.joints[2].position_rad}) &&
              count % 64 == 0)
            self->track.trim_before(js.stamp_ns - 2'000'000'000);
        }
      }
      self->last_js_rx_ns = self->clock();
      if (const dds_return_t rc = dds_return_loan(reader, samples, n); rc < 0) {
        std::lock_guard lock(self->track_mutex);
        self->listener_error = std::string("dds_return_loan(joint_state) failed: ") + dds_strretcode(rc);
        return;
      }
    }
  }

  panohead_RequestHeader header() {
    panohead_RequestHeader h{};
    std::memcpy(h.client_id, id.data(), 16);
    h.sequence_number = ++seq;
    h.version_major = panohead_PROTOCOL_VERSION_MAJOR;
    h.version_minor = panohead_PROTOCOL_VERSION_MINOR;
    return h;
  }

  // Writes one request; its reply is taken by a later poll() (check_pending), so the frame loop
  // never waits for the server. One request at a time; never resent blindly.
  std::uint32_t send_request(unsigned short kind) {
    panohead_Request rq{};
    rq.header = header();
    std::memcpy(rq.client_id, id.data(), 16);
    rq.kind = kind;
    rq.parameters._buffer = nullptr;
    rq.parameters._length = rq.parameters._maximum = 0;
    rq.parameters._release = false;
    check(dds_write(w_req, &rq), "dds_write(request)");
    ++counters.requests;
    status_fresh = false;
    return rq.header.sequence_number;
  }

  void issue(unsigned short kind) { pending = Pending{kind, send_request(kind), clock() + cfg.reply_timeout_ns}; }

  // The reply of `sequence` if it has arrived (older replies, of timed-out requests, are dropped).
  std::optional<ReplyInfo> take_reply(std::uint32_t sequence) {
    const auto it = replies.find(sequence);
    if (it == replies.end()) return std::nullopt;
    ReplyInfo r = it->second;
    replies.clear();
    ++counters.replies;
    return r;
  }

  void log_timeout(unsigned short kind) {
    ++counters.timeouts;
    log(std::string(kind_name(kind)) + ": no reply within " + ms_text(cfg.reply_timeout_ns));
  }

  // Only for RELEASE_CONTROL on the way out: sends and waits for the reply (bounded).
  std::optional<ReplyInfo> request_blocking(unsigned short kind) {
    pending.reset();
    const std::uint32_t sent_seq = send_request(kind);
    const std::int64_t deadline = clock() + cfg.reply_timeout_ns;
    for (;;) {
      drain();
      if (auto r = take_reply(sent_seq)) return r;
      const std::int64_t left = deadline - clock();
      if (left <= 0) break;
      wait(left);
    }
    log_timeout(kind);
    return std::nullopt;
  }

  // The outstanding request: its reply (or its timeout) ends it and is acted on. True while a
  // request is (or was just) outstanding: nothing else is decided in this poll.
  bool check_pending(std::int64_t now) {
    if (!pending) return false;
    std::optional<ReplyInfo> r = take_reply(pending->seq);
    if (!r && now < pending->deadline_ns) return true;
    const unsigned short kind = pending->kind;
    pending.reset();
    if (!r) log_timeout(kind);
    on_reply(kind, r, now);
    return true;
  }

  void on_reply(unsigned short kind, const std::optional<ReplyInfo>& r, std::int64_t now) {
    if (!accepted(kind, r, now) || kind != panohead_REQ_TAKE_CONTROL) return;
    owned = true;
    ++counters.control_taken;
    log("control taken (client id " + id_text(id.data()) + ")");
    set_state(LinkState::preparing);
    last_once.clear();
  }

  void retry_later(std::int64_t now, const std::string& why) {
    log(why + "; retry in " + ms_text(backoff_ns));
    next_action_ns = now + backoff_ns;
    backoff_ns = std::min(cfg.retry_max_ns, backoff_ns * 2);
  }

  bool server_present(std::int64_t now) const {
    dds_publication_matched_status_t m{};
    check(dds_get_publication_matched_status(w_req, &m), "dds_get_publication_matched_status");
    return m.current_count > 0 && status && now - std::max(last_rx_ns, last_js_rx_ns.load()) < cfg.server_lost_ns;
  }

  void set_state(LinkState s) { state = s; }

  // Ends a motion request: logs the refusal with the server's message.
  bool accepted(unsigned short kind, const std::optional<ReplyInfo>& r, std::int64_t now) {
    if (!r) {
      retry_later(now, std::string(kind_name(kind)) + " failed");
      return false;
    }
    if (r->code != panohead_OK) {
      if (r->code == panohead_BUSY) {
        ++counters.busy;
        owned = false;
        set_state(LinkState::busy);
        retry_later(now, std::string("neck busy: another client owns control (") + r->message + ")");
      } else {
        retry_later(now, std::string(kind_name(kind)) + " refused: " + code_name(r->code) + " (" + r->message + "), mode " + mode_name(r->mode));
      }
      return false;
    }
    log(std::string(kind_name(kind)) + ": OK" + (r->message.empty() ? "" : " (" + r->message + ")") + ", mode " + mode_name(r->mode));
    backoff_ns = cfg.retry_initial_ns;
    return true;
  }

  void step() {
    const std::int64_t now = clock();
    if (!server_present(now)) {
      if (state != LinkState::waiting_server) {
        log(std::string("neck controller gone (no joint state/status for ") + ms_text(cfg.server_lost_ns) +
            " or no request reader matched); stopped streaming, waiting for it");
        set_state(LinkState::waiting_server);
        owned = false;
        pending.reset();  // its reply will not come, or no longer matters
        wait_log_ns = now + backoff_ns;
      } else if (now >= wait_log_ns) {
        log("neck controller not found on DDS domain " + std::to_string(cfg.domain_id) + "; still waiting (next message in " + ms_text(backoff_ns) + ")");
        wait_log_ns = now + backoff_ns;
        backoff_ns = std::min(cfg.retry_max_ns, backoff_ns * 2);
      }
      return;
    }
    if (state == LinkState::waiting_server) {
      log("neck controller found (" + status->software + ", mode " + mode_name(status->mode) + ")");
      set_state(LinkState::taking_control);
      backoff_ns = cfg.retry_initial_ns;
      next_action_ns = now;
      last_once.clear();
    }
    if (check_pending(now)) return;
    if (now < next_action_ns) return;
    if (owned && status_fresh && (!status->has_owner || status->owner != id)) {
      log(std::string("lost control of the neck (owner now ") + (status->has_owner ? id_text(status->owner.data()) : "none") +
          "): server restarted or watchdog; stopped streaming, re-taking control");
      owned = false;
      set_state(LinkState::taking_control);
    }
    if (!owned) {
      issue(panohead_REQ_TAKE_CONTROL);
      return;
    }
    if (!status_fresh) return;  // decide on the status that follows our last request
    const StatusInfo& s = *status;
    switch (s.mode) {
      case panohead_FAULT:
      case panohead_ESTOP:
        if (state != LinkState::fault)
          log(std::string("neck in ") + mode_name(s.mode) + (s.faults.empty() ? "" : ": " + s.faults) + "; stopped streaming" +
              (cfg.auto_reset_fault && s.mode == panohead_FAULT ? ", sending RESET_FAULT" : ""));
        set_state(LinkState::fault);
        if (cfg.auto_reset_fault && s.mode == panohead_FAULT) issue(panohead_REQ_RESET_FAULT);
        return;
      case panohead_DISABLED:
        set_state(LinkState::preparing);
        if (cfg.enable_on_start) issue(panohead_REQ_ENABLE);
        else once("disabled", "neck DISABLED and enable_on_start is false: waiting for an operator to ENABLE");
        return;
      case panohead_HOMING:
        set_state(LinkState::preparing);
        once("homing", "neck homing; waiting");
        return;
      default: break;  // READY, TRACKING
    }
    if (!s.homed) {
      set_state(LinkState::preparing);
      if (cfg.home_on_start) issue(panohead_REQ_HOME);
      else once("unhomed", "neck not homed and home_on_start is false: waiting for an operator to HOME");
      return;
    }
    if (state != LinkState::streaming) {
      log(std::string("streaming gaze targets (neck ") + mode_name(s.mode) + ", homed)");
      set_state(LinkState::streaming);
      last_once.clear();
    }
  }
};

NeckClient::NeckClient(const NeckClientConfig& config, Log log, Clock clock)
    : impl_(std::make_unique<Impl>(config, std::move(log), std::move(clock))) {
  try {
    impl_->create();
  } catch (const dds::QosError& e) {
    if (impl_->participant > 0) dds_delete(impl_->participant);
    throw ClientError(std::string("QoS: ") + e.what());
  } catch (...) {
    if (impl_->participant > 0) dds_delete(impl_->participant);
    throw;
  }
}

NeckClient::~NeckClient() {
  try {
    release();
  } catch (const std::exception& e) {
    impl_->log(std::string("release on exit failed: ") + e.what());
  }
  // Also waits for a running listener callback.
  if (const dds_return_t rc = dds_delete(impl_->participant); rc < 0) impl_->log(std::string("dds_delete(participant) failed: ") + dds_strretcode(rc));
}

void NeckClient::poll(std::int64_t wait_ns) {
  {
    std::lock_guard lock(impl_->track_mutex);
    if (!impl_->listener_error.empty()) throw ClientError(impl_->listener_error);
  }
  // An outstanding request's deadline bounds the wait (its timeout is acted on in time).
  if (impl_->pending) wait_ns = std::min(wait_ns, impl_->pending->deadline_ns - impl_->clock());
  impl_->wait(wait_ns);
  impl_->drain();
  impl_->step();
}

std::optional<perception::JointSample> NeckClient::pose_at(std::int64_t stamp_ns) const {
  std::lock_guard lock(impl_->track_mutex);
  return impl_->track.at(stamp_ns);
}

bool NeckClient::stream_gaze(const std::optional<GazeOut>& t) {
  if (impl_->state != LinkState::streaming) return false;
  panohead_GazeStream s{};
  s.header = impl_->header();
  std::memcpy(s.client_id, impl_->id.data(), 16);
  s.has_target = t.has_value();
  if (t) s.target = panohead_GazeTarget{t->azimuth_rad, t->elevation_rad, t->disparity_rad, t->confidence, t->image_stamp_ns, t->target_id};
  check(dds_write(impl_->w_gaze, &s), "dds_write(gaze)");
  ++impl_->counters.stream_sent;
  return true;
}

void NeckClient::release() {
  if (!impl_->owned) return;
  impl_->owned = false;
  impl_->set_state(LinkState::waiting_server);
  if (!impl_->server_present(impl_->clock())) return;
  if (auto r = impl_->request_blocking(panohead_REQ_RELEASE_CONTROL))
    impl_->log(std::string("RELEASE_CONTROL: ") + code_name(r->code) + (r->message.empty() ? "" : " (" + r->message + ")"));
}

LinkState NeckClient::state() const { return impl_->state; }
ClientCounters NeckClient::counters() const {
  ClientCounters c = impl_->counters;
  c.joint_states = impl_->joint_states;
  return c;
}
std::string NeckClient::client_id_text() const { return id_text(impl_->id.data()); }

}  // namespace panohead::vision
