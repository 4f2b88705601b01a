#include "panohead/neck/can_drives.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>

namespace panohead::neck {

namespace proto = can::proto;

namespace {
std::int64_t monotonic_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}
}  // namespace

CanDrives::CanDrives(can::Bus& bus, bool lockstep, int period_us)
    : bus_(bus), lockstep_(lockstep), slow_every_cycles_(std::max(1, 100'000 / std::max(1, period_us))) {}

void CanDrives::transmit(const can::Frame& f) {
  if (bus_.send(f) == can::Status::ok) {
    ++stats_.frames_tx;
  } else {
    ++stats_.tx_errors;
  }
}

void CanDrives::send(const ControlOutput& out, std::uint64_t cycle) {
  can::Frame f;
  proto::DriveCmd cmd;
  cmd.counter = cmd_counter_;
  cmd_counter_ = proto::next_counter(cmd_counter_);
  cmd.enable = out.enable;
  cmd.clear_fault = out.clear_fault;
  for (int m = 0; m < kMotors; ++m) cmd.voltage_v[m] = std::clamp(out.voltage_v[m], -24.0, 24.0);
  if (proto::encode(cmd, f) == proto::Result::ok) transmit(f);

  const bool slow = cycle % static_cast<std::uint64_t>(slow_every_cycles_) == 0;
  for (int m = 0; m < kMotors; ++m) {
    const double limit = std::clamp(out.current_limit_a[m], 0.0, 12.75);
    if (!slow && limit == sent_limit_a_[m]) continue;
    proto::DriveConfig c;
    c.node = proto::drive_node(m);
    c.counter = cfg_counter_[m];
    cfg_counter_[m] = proto::next_counter(cfg_counter_[m]);
    c.mode = proto::DriveMode::voltage;
    c.current_limit_a = limit;
    if (proto::encode(c, f) == proto::Result::ok) transmit(f);
    sent_limit_a_[m] = limit;
  }
  if (slow) {
    proto::Heartbeat hb;
    hb.node = proto::Node::ctrl;
    hb.state = proto::NmtState::operational;
    if (proto::encode(hb, f) == proto::Result::ok) transmit(f);
  }
  proto::Sync s;
  s.step = static_cast<std::uint16_t>(cycle & 0xFFFFu);
  if (proto::encode(s, f) == proto::Result::ok) transmit(f);
}

void CanDrives::on_frame(const can::Frame& f, ControlInput& in, std::array<bool, 3>& got_fb) {
  ++stats_.frames_rx;
  if (f.error) {
    ++stats_.error_frames;
    return;
  }
  proto::Node node = proto::Node::ctrl;
  const proto::Kind kind = proto::kind_of(f.id, &node);
  const int m = proto::is_drive(node) ? proto::drive_index(node) : -1;
  switch (kind) {
    case proto::Kind::drive_fb: {
      if (m < 0) break;
      proto::DriveFeedback fb;
      const proto::Result r = proto::decode(f, fb);
      if (r != proto::Result::ok) {
        ++in.drive[m].bad_frames;
        ++stats_.crc_errors[m];
        break;
      }
      const proto::E2eStatus e2e = fb_check_[m].check(f);
      if (e2e.counter == proto::CounterStatus::repeated) {
        ++in.drive[m].bad_frames;
        ++stats_.stale[m];
        break;
      }
      if (e2e.counter == proto::CounterStatus::jump) {
        in.drive[m].bad_frames = static_cast<std::uint16_t>(in.drive[m].bad_frames + e2e.lost_frames);
        stats_.lost[m] += e2e.lost_frames;
      }
      DriveInput& d = in.drive[m];
      d.feedback = true;
      d.encoder_count = fb.encoder_count;
      d.state = static_cast<std::uint8_t>(fb.state);
      d.stop_pos = fb.stop_pos;
      d.stop_neg = fb.stop_neg;
      got_fb[m] = true;
      break;
    }
    case proto::Kind::drive_status: {
      if (m < 0) break;
      proto::DriveStatus st;
      if (proto::decode(f, st) != proto::Result::ok) {
        ++in.drive[m].bad_frames;
        ++stats_.crc_errors[m];
        break;
      }
      if (status_check_[m].check(f).counter == proto::CounterStatus::repeated) {
        ++in.drive[m].bad_frames;
        ++stats_.stale[m];
        break;
      }
      DriveInput& d = in.drive[m];
      d.status = true;
      d.index_valid = st.index_valid;
      d.index_latch = st.index_latch;
      d.current_a = st.current_a;
      d.faults = st.faults;
      break;
    }
    case proto::Kind::estop: {
      proto::Estop e;
      // A corrupt E-stop frame cannot be trusted either way: fail safe (treat as active).
      if (proto::decode(f, e) != proto::Result::ok) {
        estop_active_ = true;
        break;
      }
      estop_check_.check(f);
      estop_active_ = e.active;
      break;
    }
    case proto::Kind::drive_cmd:
    case proto::Kind::drive_config:
    case proto::Kind::sync:
    case proto::Kind::heartbeat:
      break;  // other nodes' heartbeats; our own frames are not looped back
    case proto::Kind::unknown:
      ++stats_.unknown_frames;
      break;
  }
}

void CanDrives::receive(ControlInput& in, std::uint64_t /*cycle*/, int timeout_us) {
  for (auto& d : in.drive) d = DriveInput{};
  std::array<bool, 3> got{};
  can::Frame f;
  if (!lockstep_) {
    while (bus_.receive(f, std::chrono::microseconds(0)) == can::Status::ok) on_frame(f, in, got);
  } else {
    const std::int64_t deadline = monotonic_us() + timeout_us;
    while (!(got[0] && got[1] && got[2])) {
      const std::int64_t left = deadline - monotonic_us();
      if (left <= 0) break;
      if (bus_.receive(f, std::chrono::microseconds(left)) != can::Status::ok) continue;
      on_frame(f, in, got);
    }
    // Slow frames sent with this step's feedback may trail it by a few microseconds.
    while (bus_.receive(f, std::chrono::microseconds(0)) == can::Status::ok) on_frame(f, in, got);
  }
  in.estop = estop_active_;
}

}  // namespace panohead::neck
