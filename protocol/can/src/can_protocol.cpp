// Typed wrapper over the cantools-generated pack/unpack code (see can_protocol.hpp).
#include "panohead/can_protocol.hpp"

#include <cmath>
#include <cstring>

#include "panohead_can.h"

namespace panohead::can::proto {
namespace {

bool is_data_frame(const Frame& f) { return !f.error && !f.rtr && !f.extended; }

// Fills id/dlc/data from a packed buffer and, for E2E frames, writes the CRC into byte 0.
Result finish(std::uint32_t frame_id, const std::uint8_t* buf, int packed, bool e2e, Frame& out) {
  if (packed <= 0 || packed > 8) return Result::wrong_dlc;  // cannot happen with the generated code
  Frame f;
  f.id = frame_id;
  f.dlc = static_cast<std::uint8_t>(packed);
  std::memcpy(f.data.data(), buf, static_cast<std::size_t>(packed));
  if (e2e) f.data[0] = e2e_crc(frame_id, std::span<const std::uint8_t>(f.data.data(), f.dlc));
  out = f;
  return Result::ok;
}

// Common decode prologue: frame type, id, dlc, CRC.
Result check_frame(const Frame& f, std::uint32_t expected_id, std::uint8_t expected_dlc, bool e2e) {
  if (!is_data_frame(f)) return Result::not_data_frame;
  if (f.id != expected_id) return Result::wrong_id;
  if (f.dlc != expected_dlc) return Result::wrong_dlc;
  if (e2e && f.data[0] != e2e_crc(f.id, std::span<const std::uint8_t>(f.data.data(), f.dlc))) return Result::bad_crc;
  return Result::ok;
}

bool finite_in(double v, bool (*in_phys_range)(double)) { return std::isfinite(v) && in_phys_range(v); }

// Per-node messages have one generated struct and function set per node; these tables pick them.
template <class C>
struct Codec {
  int (*pack)(std::uint8_t*, const C*, std::size_t);
  int (*unpack)(C*, const std::uint8_t*, std::size_t);
};

constexpr Codec<panohead_can_drive_config_1_t> kConfig1{panohead_can_drive_config_1_pack, panohead_can_drive_config_1_unpack};
constexpr Codec<panohead_can_drive_config_2_t> kConfig2{panohead_can_drive_config_2_pack, panohead_can_drive_config_2_unpack};
constexpr Codec<panohead_can_drive_config_3_t> kConfig3{panohead_can_drive_config_3_pack, panohead_can_drive_config_3_unpack};
constexpr Codec<panohead_can_drive_fb_1_t> kFb1{panohead_can_drive_fb_1_pack, panohead_can_drive_fb_1_unpack};
constexpr Codec<panohead_can_drive_fb_2_t> kFb2{panohead_can_drive_fb_2_pack, panohead_can_drive_fb_2_unpack};
constexpr Codec<panohead_can_drive_fb_3_t> kFb3{panohead_can_drive_fb_3_pack, panohead_can_drive_fb_3_unpack};
constexpr Codec<panohead_can_drive_status_1_t> kStatus1{panohead_can_drive_status_1_pack, panohead_can_drive_status_1_unpack};
constexpr Codec<panohead_can_drive_status_2_t> kStatus2{panohead_can_drive_status_2_pack, panohead_can_drive_status_2_unpack};
constexpr Codec<panohead_can_drive_status_3_t> kStatus3{panohead_can_drive_status_3_pack, panohead_can_drive_status_3_unpack};
constexpr Codec<panohead_can_heartbeat_0_t> kHb0{panohead_can_heartbeat_0_pack, panohead_can_heartbeat_0_unpack};
constexpr Codec<panohead_can_heartbeat_1_t> kHb1{panohead_can_heartbeat_1_pack, panohead_can_heartbeat_1_unpack};
constexpr Codec<panohead_can_heartbeat_2_t> kHb2{panohead_can_heartbeat_2_pack, panohead_can_heartbeat_2_unpack};
constexpr Codec<panohead_can_heartbeat_3_t> kHb3{panohead_can_heartbeat_3_pack, panohead_can_heartbeat_3_unpack};

// The per-node variants share one layout (same DBC signals), so the node 1 signal codecs
// (scale, range) apply to all three.
template <class C>
Result encode_config(const Codec<C>& codec, const DriveConfig& m, Frame& out) {
  if (m.counter > 15 || static_cast<unsigned>(m.mode) > 1 ||
      !finite_in(m.current_limit_a, panohead_can_drive_config_1_current_limit_is_in_phys_range))
    return Result::out_of_range;
  C c{};
  c.counter = m.counter;
  c.mode = static_cast<std::uint8_t>(m.mode);
  c.current_limit = panohead_can_drive_config_1_current_limit_encode(m.current_limit_a);
  std::uint8_t buf[8]{};
  return finish(id::drive_config(m.node), buf, codec.pack(buf, &c, sizeof buf), true, out);
}

template <class C>
Result decode_config(const Codec<C>& codec, const Frame& f, Node node, DriveConfig& out) {
  if (auto r = check_frame(f, id::drive_config(node), PANOHEAD_CAN_DRIVE_CONFIG_1_LENGTH, true); r != Result::ok) return r;
  C c{};
  if (codec.unpack(&c, f.data.data(), f.dlc) < 0) return Result::wrong_dlc;
  if (!panohead_can_drive_config_1_mode_is_in_range(c.mode)) return Result::out_of_range;
  out = DriveConfig{node, c.counter, static_cast<DriveMode>(c.mode),
                    panohead_can_drive_config_1_current_limit_decode(c.current_limit)};
  return Result::ok;
}

template <class C>
Result encode_fb(const Codec<C>& codec, const DriveFeedback& m, Frame& out) {
  if (m.counter > 15 || static_cast<unsigned>(m.state) > 3) return Result::out_of_range;
  C c{};
  c.counter = m.counter;
  c.state = static_cast<std::uint8_t>(m.state);
  c.stop_pos = m.stop_pos ? 1 : 0;
  c.stop_neg = m.stop_neg ? 1 : 0;
  c.encoder_count = m.encoder_count;
  std::uint8_t buf[8]{};
  return finish(id::drive_fb(m.node), buf, codec.pack(buf, &c, sizeof buf), true, out);
}

template <class C>
Result decode_fb(const Codec<C>& codec, const Frame& f, Node node, DriveFeedback& out) {
  if (auto r = check_frame(f, id::drive_fb(node), PANOHEAD_CAN_DRIVE_FB_1_LENGTH, true); r != Result::ok) return r;
  C c{};
  if (codec.unpack(&c, f.data.data(), f.dlc) < 0) return Result::wrong_dlc;
  out = DriveFeedback{node, c.counter, static_cast<DriveState>(c.state), c.stop_pos != 0, c.stop_neg != 0, c.encoder_count};
  return Result::ok;
}

template <class C>
Result encode_status(const Codec<C>& codec, const DriveStatus& m, Frame& out) {
  if (m.counter > 15 || !finite_in(m.current_a, panohead_can_drive_status_1_current_is_in_phys_range) ||
      !finite_in(m.supply_voltage_v, panohead_can_drive_status_1_supply_voltage_is_in_phys_range))
    return Result::out_of_range;
  C c{};
  c.counter = m.counter;
  c.index_valid = m.index_valid ? 1 : 0;
  c.current = panohead_can_drive_status_1_current_encode(m.current_a);
  c.index_latch = m.index_latch;
  c.supply_voltage = panohead_can_drive_status_1_supply_voltage_encode(m.supply_voltage_v);
  c.faults = m.faults;
  std::uint8_t buf[8]{};
  return finish(id::drive_status(m.node), buf, codec.pack(buf, &c, sizeof buf), true, out);
}

template <class C>
Result decode_status(const Codec<C>& codec, const Frame& f, Node node, DriveStatus& out) {
  if (auto r = check_frame(f, id::drive_status(node), PANOHEAD_CAN_DRIVE_STATUS_1_LENGTH, true); r != Result::ok) return r;
  C c{};
  if (codec.unpack(&c, f.data.data(), f.dlc) < 0) return Result::wrong_dlc;
  if (!panohead_can_drive_status_1_supply_voltage_is_in_range(c.supply_voltage)) return Result::out_of_range;
  out = DriveStatus{node,
                    c.counter,
                    c.index_valid != 0,
                    panohead_can_drive_status_1_current_decode(c.current),
                    c.index_latch,
                    panohead_can_drive_status_1_supply_voltage_decode(c.supply_voltage),
                    c.faults};
  return Result::ok;
}

bool valid_nmt(unsigned s) { return s == 0 || s == 4 || s == 5 || s == 127; }

template <class C>
Result encode_hb(const Codec<C>& codec, const Heartbeat& m, Frame& out) {
  if (!valid_nmt(static_cast<unsigned>(m.state))) return Result::out_of_range;
  C c{};
  c.state = static_cast<std::uint8_t>(m.state);
  std::uint8_t buf[8]{};
  return finish(id::heartbeat(m.node), buf, codec.pack(buf, &c, sizeof buf), false, out);
}

template <class C>
Result decode_hb(const Codec<C>& codec, const Frame& f, Node node, Heartbeat& out) {
  if (auto r = check_frame(f, id::heartbeat(node), PANOHEAD_CAN_HEARTBEAT_0_LENGTH, false); r != Result::ok) return r;
  C c{};
  if (codec.unpack(&c, f.data.data(), f.dlc) < 0) return Result::wrong_dlc;
  if (!valid_nmt(c.state)) return Result::out_of_range;
  out = Heartbeat{node, static_cast<NmtState>(c.state)};
  return Result::ok;
}

// Node of a per-node frame, or false when the id is not one of that kind.
bool node_for(const Frame& f, Kind want, Node& node) { return kind_of(f.id, &node) == want; }

}  // namespace

const char* to_string(Result r) noexcept {
  switch (r) {
    case Result::ok: return "ok";
    case Result::not_data_frame: return "not a standard data frame";
    case Result::wrong_id: return "wrong id";
    case Result::wrong_dlc: return "wrong dlc";
    case Result::bad_crc: return "bad CRC";
    case Result::out_of_range: return "value out of range";
  }
  return "?";
}

const char* to_string(CounterStatus s) noexcept {
  switch (s) {
    case CounterStatus::first: return "first";
    case CounterStatus::ok: return "ok";
    case CounterStatus::repeated: return "repeated";
    case CounterStatus::jump: return "jump";
  }
  return "?";
}

Kind kind_of(std::uint32_t frame_id, Node* node) noexcept {
  auto set = [&](std::uint32_t n, Kind k) {
    if (node) *node = static_cast<Node>(n);
    return k;
  };
  if (node) *node = Node::ctrl;
  if (frame_id == id::estop) return Kind::estop;
  if (frame_id == id::sync) return Kind::sync;
  if (frame_id == id::drive_cmd) return Kind::drive_cmd;
  const std::uint32_t low = frame_id & 0x0Fu, base = frame_id & ~0x0Fu;
  if (low >= 1 && low <= 3) {
    if (base == id::drive_config_base) return set(low, Kind::drive_config);
    if (base == id::drive_fb_base) return set(low, Kind::drive_fb);
    if (base == id::drive_status_base) return set(low, Kind::drive_status);
  }
  if (base == id::heartbeat_base && low <= 3) return set(low, Kind::heartbeat);
  return Kind::unknown;
}

std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> bytes) noexcept {
  std::uint8_t crc = 0xFF;
  for (std::uint8_t b : bytes) {
    crc ^= b;
    for (int i = 0; i < 8; ++i) crc = static_cast<std::uint8_t>((crc & 0x80u) ? (crc << 1) ^ 0x1Du : crc << 1);
  }
  return static_cast<std::uint8_t>(crc ^ 0xFF);
}

std::uint8_t e2e_crc(std::uint32_t frame_id, std::span<const std::uint8_t> data) noexcept {
  std::array<std::uint8_t, 10> buf{};
  buf[0] = static_cast<std::uint8_t>(frame_id & 0xFFu);
  buf[1] = static_cast<std::uint8_t>((frame_id >> 8) & 0xFFu);
  std::size_t n = 2;
  for (std::size_t i = 1; i < data.size() && i < 8; ++i) buf[n++] = data[i];
  return crc8_sae_j1850(std::span<const std::uint8_t>(buf.data(), n));
}

E2eStatus E2eChecker::check(const Frame& f) noexcept {
  E2eStatus s;
  s.crc_ok = f.dlc >= 2 && f.dlc <= 8 && f.data[0] == e2e_crc(f.id, std::span<const std::uint8_t>(f.data.data(), f.dlc));
  if (!s.crc_ok) {
    ++crc_errors_;
    return s;
  }
  const std::uint8_t c = e2e_counter(f);
  if (!has_last_) {
    s.counter = CounterStatus::first;
  } else {
    const std::uint8_t delta = static_cast<std::uint8_t>((c - last_counter_) & 0x0Fu);
    if (delta == 0) {
      s.counter = CounterStatus::repeated;
      ++repeated_;
    } else if (delta == 1) {
      s.counter = CounterStatus::ok;
    } else {
      s.counter = CounterStatus::jump;
      s.lost_frames = static_cast<std::uint8_t>(delta - 1);
      ++jumps_;
      lost_frames_ += s.lost_frames;
    }
  }
  has_last_ = true;
  last_counter_ = c;
  return s;
}

// ---- ESTOP ----
Result encode(const Estop& m, Frame& out) noexcept {
  if (m.counter > 15 || !panohead_can_estop_source_is_in_range(static_cast<std::uint8_t>(m.source))) return Result::out_of_range;
  panohead_can_estop_t c{};
  c.counter = m.counter;
  c.active = m.active ? 1 : 0;
  c.source = static_cast<std::uint8_t>(m.source);
  std::uint8_t buf[8]{};
  return finish(id::estop, buf, panohead_can_estop_pack(buf, &c, sizeof buf), true, out);
}

Result decode(const Frame& f, Estop& out) noexcept {
  if (auto r = check_frame(f, id::estop, PANOHEAD_CAN_ESTOP_LENGTH, true); r != Result::ok) return r;
  panohead_can_estop_t c{};
  if (panohead_can_estop_unpack(&c, f.data.data(), f.dlc) < 0) return Result::wrong_dlc;
  if (!panohead_can_estop_source_is_in_range(c.source)) return Result::out_of_range;
  out = Estop{c.counter, c.active != 0, static_cast<EstopSource>(c.source)};
  return Result::ok;
}

// ---- SYNC ----
Result encode(const Sync& m, Frame& out) noexcept {
  panohead_can_sync_t c{};
  c.step = m.step;
  std::uint8_t buf[8]{};
  return finish(id::sync, buf, panohead_can_sync_pack(buf, &c, sizeof buf), false, out);
}

Result decode(const Frame& f, Sync& out) noexcept {
  if (auto r = check_frame(f, id::sync, PANOHEAD_CAN_SYNC_LENGTH, false); r != Result::ok) return r;
  panohead_can_sync_t c{};
  if (panohead_can_sync_unpack(&c, f.data.data(), f.dlc) < 0) return Result::wrong_dlc;
  out = Sync{c.step};
  return Result::ok;
}

// ---- DRIVE_CMD ----
Result encode(const DriveCmd& m, Frame& out) noexcept {
  if (m.counter > 15 || !finite_in(m.voltage_v[0], panohead_can_drive_cmd_voltage_yaw_is_in_phys_range) ||
      !finite_in(m.voltage_v[1], panohead_can_drive_cmd_voltage_a_is_in_phys_range) ||
      !finite_in(m.voltage_v[2], panohead_can_drive_cmd_voltage_b_is_in_phys_range))
    return Result::out_of_range;
  panohead_can_drive_cmd_t c{};
  c.counter = m.counter;
  c.enable_yaw = m.enable[0] ? 1 : 0;
  c.enable_a = m.enable[1] ? 1 : 0;
  c.enable_b = m.enable[2] ? 1 : 0;
  c.clear_fault = m.clear_fault ? 1 : 0;
  c.voltage_yaw = panohead_can_drive_cmd_voltage_yaw_encode(m.voltage_v[0]);
  c.voltage_a = panohead_can_drive_cmd_voltage_a_encode(m.voltage_v[1]);
  c.voltage_b = panohead_can_drive_cmd_voltage_b_encode(m.voltage_v[2]);
  std::uint8_t buf[8]{};
  return finish(id::drive_cmd, buf, panohead_can_drive_cmd_pack(buf, &c, sizeof buf), true, out);
}

Result decode(const Frame& f, DriveCmd& out) noexcept {
  if (auto r = check_frame(f, id::drive_cmd, PANOHEAD_CAN_DRIVE_CMD_LENGTH, true); r != Result::ok) return r;
  panohead_can_drive_cmd_t c{};
  if (panohead_can_drive_cmd_unpack(&c, f.data.data(), f.dlc) < 0) return Result::wrong_dlc;
  if (!panohead_can_drive_cmd_voltage_yaw_is_in_range(c.voltage_yaw) ||
      !panohead_can_drive_cmd_voltage_a_is_in_range(c.voltage_a) ||
      !panohead_can_drive_cmd_voltage_b_is_in_range(c.voltage_b))
    return Result::out_of_range;
  DriveCmd m;
  m.counter = c.counter;
  m.enable = {c.enable_yaw != 0, c.enable_a != 0, c.enable_b != 0};
  m.clear_fault = c.clear_fault != 0;
  m.voltage_v = {panohead_can_drive_cmd_voltage_yaw_decode(c.voltage_yaw),
                 panohead_can_drive_cmd_voltage_a_decode(c.voltage_a),
                 panohead_can_drive_cmd_voltage_b_decode(c.voltage_b)};
  out = m;
  return Result::ok;
}

// ---- per-node frames ----
Result encode(const DriveConfig& m, Frame& out) noexcept {
  switch (m.node) {
    case Node::yaw: return encode_config(kConfig1, m, out);
    case Node::mota: return encode_config(kConfig2, m, out);
    case Node::motb: return encode_config(kConfig3, m, out);
    case Node::ctrl: break;
  }
  return Result::wrong_id;
}

Result decode(const Frame& f, DriveConfig& out) noexcept {
  if (!is_data_frame(f)) return Result::not_data_frame;
  Node n{};
  if (!node_for(f, Kind::drive_config, n)) return Result::wrong_id;
  if (n == Node::yaw) return decode_config(kConfig1, f, n, out);
  if (n == Node::mota) return decode_config(kConfig2, f, n, out);
  return decode_config(kConfig3, f, n, out);
}

Result encode(const DriveFeedback& m, Frame& out) noexcept {
  switch (m.node) {
    case Node::yaw: return encode_fb(kFb1, m, out);
    case Node::mota: return encode_fb(kFb2, m, out);
    case Node::motb: return encode_fb(kFb3, m, out);
    case Node::ctrl: break;
  }
  return Result::wrong_id;
}

Result decode(const Frame& f, DriveFeedback& out) noexcept {
  if (!is_data_frame(f)) return Result::not_data_frame;
  Node n{};
  if (!node_for(f, Kind::drive_fb, n)) return Result::wrong_id;
  if (n == Node::yaw) return decode_fb(kFb1, f, n, out);
  if (n == Node::mota) return decode_fb(kFb2, f, n, out);
  return decode_fb(kFb3, f, n, out);
}

Result encode(const DriveStatus& m, Frame& out) noexcept {
  switch (m.node) {
    case Node::yaw: return encode_status(kStatus1, m, out);
    case Node::mota: return encode_status(kStatus2, m, out);
    case Node::motb: return encode_status(kStatus3, m, out);
    case Node::ctrl: break;
  }
  return Result::wrong_id;
}

Result decode(const Frame& f, DriveStatus& out) noexcept {
  if (!is_data_frame(f)) return Result::not_data_frame;
  Node n{};
  if (!node_for(f, Kind::drive_status, n)) return Result::wrong_id;
  if (n == Node::yaw) return decode_status(kStatus1, f, n, out);
  if (n == Node::mota) return decode_status(kStatus2, f, n, out);
  return decode_status(kStatus3, f, n, out);
}

Result encode(const Heartbeat& m, Frame& out) noexcept {
  switch (m.node) {
    case Node::ctrl: return encode_hb(kHb0, m, out);
    case Node::yaw: return encode_hb(kHb1, m, out);
    case Node::mota: return encode_hb(kHb2, m, out);
    case Node::motb: return encode_hb(kHb3, m, out);
  }
  return Result::wrong_id;
}

Result decode(const Frame& f, Heartbeat& out) noexcept {
  if (!is_data_frame(f)) return Result::not_data_frame;
  Node n{};
  if (!node_for(f, Kind::heartbeat, n)) return Result::wrong_id;
  switch (n) {
    case Node::ctrl: return decode_hb(kHb0, f, n, out);
    case Node::yaw: return decode_hb(kHb1, f, n, out);
    case Node::mota: return decode_hb(kHb2, f, n, out);
    case Node::motb: return decode_hb(kHb3, f, n, out);
  }
  return Result::wrong_id;
}

}  // namespace panohead::can::proto
