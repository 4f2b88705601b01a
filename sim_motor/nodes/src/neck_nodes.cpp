#include "panohead/sim/neck_nodes.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>

namespace panohead::sim {

namespace proto = can::proto;

StopContact stop_contact(const Plant& plant, int motor) {
  const PlantState& s = plant.state();
  switch (motor) {
    case kMotorA:  // φA = pitch + roll
      return {s.stop_max[kJointPitch] || s.stop_max[kJointRoll], s.stop_min[kJointPitch] || s.stop_min[kJointRoll]};
    case kMotorB:  // φB = pitch − roll
      return {s.stop_max[kJointPitch] || s.stop_min[kJointRoll], s.stop_min[kJointPitch] || s.stop_max[kJointRoll]};
    default:  // yaw has no stops: stop_pos carries the half-range home flag (docs/can_bus_design.md)
      return {plant.yaw_home_flag_closed(), false};
  }
}

NeckNodes::NeckNodes(const PlantParams& p, can::Bus& bus, bool lockstep)
    : p_(p),
      bus_(bus),
      lockstep_(lockstep),
      period_ns_(static_cast<std::int64_t>(p.period_us) * 1000),
      slow_every_steps_(std::max<std::int64_t>(1, 100'000 / p.period_us)),
      plant_(p) {
  for (int i = 0; i < kMotorCount; ++i) {
    drive_[i] = DriveLogic(p.drive, p.supply);
    encoder_[i] = Encoder(p.encoder, plant_.state().motor[i].angle_rad);
    rng_[i] = Rng(p.seed * 4 + static_cast<std::uint64_t>(i) + 1);
  }
}

void NeckNodes::start() {
  for (int i = 0; i < kMotorCount; ++i) {
    can::Frame f;
    if (proto::encode(proto::Heartbeat{proto::drive_node(i), proto::NmtState::boot_up}, f) == proto::Result::ok)
      transmit(i, f);
  }
}

bool NeckNodes::on_frame(const can::Frame& f, std::int64_t now_ns) {
  if (f.error || f.rtr || f.extended) return false;
  proto::Node node = proto::Node::ctrl;
  switch (proto::kind_of(f.id, &node)) {
    case proto::Kind::sync: {
      proto::Sync s;
      if (proto::decode(f, s) != proto::Result::ok) return false;
      if (have_sync_ && static_cast<std::uint16_t>(last_sync_ + 1) != s.step) ++sync_gaps_;
      have_sync_ = true;
      last_sync_ = s.step;
      if (lockstep_) schedule_step_ = s.step;
      return true;
    }
    case proto::Kind::drive_cmd: {
      proto::DriveCmd cmd;
      const auto r = proto::decode(f, cmd);
      for (int i = 0; i < kMotorCount; ++i) {
        if (inj_.node[i].silent) continue;
        if (r != proto::Result::ok) {
          drive_[i].on_bad_crc();  // corrupt or malformed: counted and ignored
          continue;
        }
        if (cmd_check_[i].check(f).counter == proto::CounterStatus::repeated) {
          drive_[i].on_stale();
          continue;
        }
        ++commands_ok_[i];
        drive_[i].on_command(cmd.enable[i], cmd.voltage_v[i], cmd.clear_fault, now_ns);
      }
      return false;
    }
    case proto::Kind::drive_config: {
      proto::DriveConfig cfg;
      if (!proto::is_drive(node)) return false;
      const int i = proto::drive_index(node);
      if (inj_.node[i].silent) return false;
      if (proto::decode(f, cfg) != proto::Result::ok) {
        drive_[i].on_bad_crc();
        return false;
      }
      if (cfg_check_[i].check(f).counter == proto::CounterStatus::repeated) {
        drive_[i].on_stale();
        return false;
      }
      drive_[i].on_config(cfg.mode == proto::DriveMode::duty ? BridgeMode::duty : BridgeMode::voltage,
                          cfg.current_limit_a);
      return false;
    }
    case proto::Kind::estop: {
      proto::Estop e;
      if (proto::decode(f, e) == proto::Result::ok) bus_estop_ = e.active;
      return false;
    }
    default:
      return false;
  }
}

bool NeckNodes::send_with_retry(const can::Frame& f) {
  // A CAN controller queues a burst; a full kernel queue (ENOBUFS, seen under emulation) is
  // retried for up to ~1 ms before the frame counts as lost.
  for (int attempt = 0; attempt < 20; ++attempt) {
    const auto r = bus_.send(f);
    if (r == can::Status::ok) return true;
    if (r != can::Status::would_block) break;
    const timespec pause{0, 50'000};
    nanosleep(&pause, nullptr);
  }
  ++tx_errors_;
  return false;
}

void NeckNodes::send_raw(int node, const can::Frame& f) {
  if (send_with_retry(f)) ++frames_sent_[node];
}

void NeckNodes::transmit(int node, const can::Frame& f) {
  const auto& inj = inj_.node[node];
  if (inj.silent) return;
  auto& rng = rng_[node];
  if (rng.chance_permille(inj.drop_permille)) return;
  can::Frame out = f;
  if (out.dlc > 1 && rng.chance_permille(inj.corrupt_permille)) {
    // Flip one bit behind the CRC byte, as line noise would: the receiver's CRC check must catch it.
    const auto bit = rng.next() % (8u * (out.dlc - 1u));
    out.data[1 + bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
  }
  if (inj.delay_steps > 0 && rng.chance_permille(inj.delay_permille)) {
    for (auto& slot : delayed_[node]) {
      if (!slot.used) {
        slot = {out, steps() + std::min<std::int64_t>(inj.delay_steps, kDelaySlots), true};
        return;
      }
    }
    return;  // delay line full: the frame is lost, as in an overloaded gateway
  }
  send_raw(node, out);
  if (rng.chance_permille(inj.repeat_permille)) send_raw(node, out);
}

void NeckNodes::send_estop(bool active) {
  proto::Estop e;
  e.counter = estop_counter_;
  estop_counter_ = proto::next_counter(estop_counter_);
  e.active = active;
  e.source = active ? proto::EstopSource::test_bench : proto::EstopSource::none;
  can::Frame f;
  if (proto::encode(e, f) == proto::Result::ok) send_with_retry(f);
}

std::uint16_t NeckNodes::reported_count(int i) {
  const auto& inj = inj_.node[i];
  const bool broken = inj.encoder_break != EncoderBreak::none;
  if (broken && !broken_[i]) frozen_count_[i] = last_reported_[i];
  broken_[i] = broken;
  if (broken) return frozen_count_[i];
  std::int64_t c = encoder_[i].count();
  if (p_.encoder.noise_counts > 0) c += std::llround(p_.encoder.noise_counts * rng_[i].normal());
  if (inj.glitch_counts != 0 && rng_[i].chance_permille(inj.glitch_permille)) c += inj.glitch_counts;
  return static_cast<std::uint16_t>(static_cast<std::uint64_t>(c) & 0xFFFFu);
}

void NeckNodes::step(std::int64_t now_ns) {
  integrate(now_ns);
  send_step_frames();
}

void NeckNodes::integrate(std::int64_t now_ns) {
  if (!lockstep_) schedule_step_ = steps();

  PlantInputs in;
  in.supply_sag_v = inj_.supply_sag_v;
  in.brakes_released_by_hand = inj_.brake_release;
  const double bus_v = plant_.bus_voltage_v(inj_.supply_sag_v);
  for (int i = 0; i < kMotorCount; ++i) {
    const auto& inj = inj_.node[i];
    drive_[i].set_estop(inj_.estop_line || bus_estop_);
    drive_[i].set_encoder_fault(inj.encoder_break == EncoderBreak::reported);
    if (inj.count_jump_serial != jump_serial_seen_[i]) {
      jump_serial_seen_[i] = inj.count_jump_serial;
      encoder_[i].jump(inj.count_jump_counts);
    }
    in.bridge[i] = drive_[i].begin_period(now_ns, bus_v);
    in.rotor_locked[i] = inj.stall;
  }
  plant_.step(in);

  const auto& s = plant_.state();
  const double period_s = static_cast<double>(period_ns_) * 1e-9;
  for (int i = 0; i < kMotorCount; ++i) {
    drive_[i].end_period(s.motor[i].current_a, s.motor[i].speed_rad_s, period_s);
    encoder_[i].update(s.motor[i].angle_rad);
    last_reported_[i] = reported_count(i);
  }
}

void NeckNodes::send_step_frames() {
  const auto& s = plant_.state();
  for (int i = 0; i < kMotorCount; ++i) {
    proto::DriveFeedback fb;
    fb.node = proto::drive_node(i);
    fb.counter = fb_counter_[i];
    fb.state = static_cast<proto::DriveState>(drive_[i].state());
    const auto contact = stop_contact(plant_, i);
    fb.stop_pos = contact.positive;
    fb.stop_neg = contact.negative;
    fb.encoder_count = last_reported_[i];
    can::Frame f;
    if (proto::encode(fb, f) == proto::Result::ok) {
      fb_counter_[i] = proto::next_counter(fb_counter_[i]);
      transmit(i, f);
    }
  }

  // Frames whose injected delay has run out (after this step's fresh ones: they arrive late).
  for (int i = 0; i < kMotorCount; ++i)
    for (auto& slot : delayed_[i])
      if (slot.used && slot.due_step <= steps()) {
        slot.used = false;
        if (!inj_.node[i].silent) send_raw(i, slot.frame);
      }

  // E-stop line of the test bench: at once on change, then every 100 ms while active. Sent after
  // the feedback, so that DRIVE_FB always opens a step's frames on the bus.
  if (inj_.estop_line != line_estop_sent_) {
    send_estop(inj_.estop_line);
    line_estop_sent_ = inj_.estop_line;
    line_estop_since_step_ = steps();
  } else if (inj_.estop_line && (steps() - line_estop_since_step_) % slow_every_steps_ == 0) {
    send_estop(true);
  }

  // Slow frames: node n when step % (100 ms / period) == n (docs/can_bus_design.md).
  for (int i = 0; i < kMotorCount; ++i) {
    const int node_number = i + 1;
    if (schedule_step_ % slow_every_steps_ != node_number % slow_every_steps_) continue;
    proto::DriveStatus st;
    st.node = proto::drive_node(i);
    st.counter = status_counter_[i];
    st.index_valid = encoder_[i].index_valid();
    st.current_a = std::clamp(s.motor[i].current_a, -32.768, 32.767);
    st.index_latch = encoder_[i].index_latch();
    st.supply_voltage_v = std::clamp(s.bus_voltage_v, 0.0, 51.0);
    st.faults = drive_[i].take_status_faults();
    can::Frame f;
    if (proto::encode(st, f) == proto::Result::ok) {
      status_counter_[i] = proto::next_counter(status_counter_[i]);
      transmit(i, f);
    }
    if (proto::encode(proto::Heartbeat{proto::drive_node(i), proto::NmtState::operational}, f) == proto::Result::ok)
      transmit(i, f);
  }
}

void NeckNodes::fill_truth(Truth& t) const {
  const auto& s = plant_.state();
  t.step = s.step;
  t.time_ns = s.time_ns;
  t.lockstep = lockstep_;
  for (int j = 0; j < kJointCount; ++j) {
    t.joint_angle_rad[j] = s.joint[j].angle_rad;
    t.joint_speed_rad_s[j] = s.joint[j].speed_rad_s;
    t.stop_max[j] = s.stop_max[j];
    t.stop_min[j] = s.stop_min[j];
  }
  for (int i = 0; i < kMotorCount; ++i) {
    auto& m = t.motor[i];
    m.angle_rad = s.motor[i].angle_rad;
    m.speed_rad_s = s.motor[i].speed_rad_s;
    m.current_a = s.motor[i].current_a;
    m.applied_v = s.motor[i].applied_v;
    m.gear_torque_nm = s.gear_torque_nm[i];
    m.encoder_count = encoder_[i].count();
    m.reported_counter = last_reported_[i];
    m.drive_state = static_cast<std::uint8_t>(drive_[i].state());
    m.faults = drive_[i].faults();
    m.frames_sent = frames_sent_[i];
    m.commands_ok = commands_ok_[i];
    m.crc_errors = drive_[i].crc_errors();
    m.stale_commands = drive_[i].stale_commands();
    m.timeouts = drive_[i].timeouts();
    const auto contact = stop_contact(plant_, i);
    m.stop_pos = contact.positive;
    m.stop_neg = contact.negative;
    m.brake_engaged = s.brake_engaged[i];
  }
  t.bus_voltage_v = s.bus_voltage_v;
  t.estop_active = inj_.estop_line || bus_estop_;
  t.sync_gaps = sync_gaps_;
  t.tx_errors = tx_errors_;
}

}  // namespace panohead::sim
