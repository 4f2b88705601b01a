#include "panohead/sim/bench_server.hpp"

#include <modbus.h>
#include <sys/select.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <array>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <vector>

#include "panohead/sim/register_map.hpp"

namespace panohead::sim {

namespace {

void put_u32(std::uint16_t* r, std::uint32_t v) {
  r[0] = static_cast<std::uint16_t>(v >> 16);
  r[1] = static_cast<std::uint16_t>(v & 0xFFFFu);
}
// IEEE 754 bits, high word first (written by hand: libmodbus 3.1.6's *_float_abcd pair is not symmetric).
void put_f32(std::uint16_t* r, double v) { put_u32(r, std::bit_cast<std::uint32_t>(static_cast<float>(v))); }
void put_u64(std::uint16_t* r, std::uint64_t v) {
  for (int k = 0; k < 4; ++k) r[k] = static_cast<std::uint16_t>(v >> (16 * (3 - k)));
}

void truth_to_registers(const Truth& t, std::uint16_t* r) {
  namespace in = regs::in;
  r[in::map_version] = regs::kMapVersion;
  r[in::clock_mode] = t.lockstep ? 1 : 0;
  put_u64(r + in::step, static_cast<std::uint64_t>(t.step));
  put_u64(r + in::time_ns, static_cast<std::uint64_t>(t.time_ns));
  for (int j = 0; j < kJointCount; ++j) {
    put_f32(r + in::joint_angle + 2 * j, t.joint_angle_rad[j]);
    put_f32(r + in::joint_speed + 2 * j, t.joint_speed_rad_s[j]);
  }
  r[in::joint_contacts] = static_cast<std::uint16_t>(t.stop_max[kJointPitch] | t.stop_min[kJointPitch] << 1 |
                                                     t.stop_max[kJointRoll] << 2 | t.stop_min[kJointRoll] << 3);
  r[in::estop_active] = t.estop_active;
  put_f32(r + in::bus_voltage, t.bus_voltage_v);
  put_u32(r + in::overruns, t.overruns);
  put_f32(r + in::max_wake_latency, t.max_wake_latency_us);
  put_u32(r + in::sync_gaps, t.sync_gaps);
  put_u32(r + in::tx_errors, t.tx_errors);
  for (int i = 0; i < kMotorCount; ++i) {
    std::uint16_t* m = r + in::motor_base + in::motor_stride * i;
    const auto& mt = t.motor[i];
    put_f32(m + in::m_angle, mt.angle_rad);
    put_f32(m + in::m_speed, mt.speed_rad_s);
    put_f32(m + in::m_current, mt.current_a);
    put_f32(m + in::m_applied_v, mt.applied_v);
    put_f32(m + in::m_gear_torque, mt.gear_torque_nm);
    put_u32(m + in::m_encoder_count, static_cast<std::uint32_t>(static_cast<std::int32_t>(mt.encoder_count)));
    m[in::m_reported] = mt.reported_counter;
    m[in::m_state] = mt.drive_state;
    m[in::m_faults] = mt.faults;
    m[in::m_stops] = static_cast<std::uint16_t>(mt.stop_pos | mt.stop_neg << 1);
    m[in::m_frames_sent] = static_cast<std::uint16_t>(mt.frames_sent);
    m[in::m_commands_ok] = static_cast<std::uint16_t>(mt.commands_ok);
    m[in::m_crc_errors] = static_cast<std::uint16_t>(mt.crc_errors);
    m[in::m_stale] = static_cast<std::uint16_t>(mt.stale_commands);
    m[in::m_timeouts] = static_cast<std::uint16_t>(mt.timeouts);
    m[in::m_brake] = mt.brake_engaged;
  }
}

}  // namespace

std::string injection_from_registers(const std::uint16_t* h, int count, double supply_nominal_v, Injection& out) {
  namespace hold = regs::hold;
  if (count < hold::count) return "holding register block too short";
  auto bad = [](const char* what, int node) {
    std::ostringstream s;
    s << what;
    if (node >= 0) s << " (node block " << node << ")";
    return s.str();
  };
  for (int i = 0; i < kMotorCount; ++i) {
    const std::uint16_t* n = h + hold::node_base + hold::node_stride * i;
    auto& ni = out.node[i];
    if (n[hold::n_stall] > 1) return bad("stall must be 0 or 1", i);
    if (n[hold::n_encoder_break] > 2) return bad("encoder_break must be 0, 1 or 2", i);
    for (int k : {hold::n_glitch_permille, hold::n_drop_permille, hold::n_corrupt_permille, hold::n_repeat_permille,
                  hold::n_delay_permille})
      if (n[k] > 1000) return bad("rates are permille, 0..1000", i);
    if (n[hold::n_delay_steps] > 64) return bad("delay_steps must be 0..64", i);
    if (n[hold::n_silent] > 1) return bad("silent must be 0 or 1", i);
    ni.stall = n[hold::n_stall] != 0;
    ni.encoder_break = static_cast<EncoderBreak>(n[hold::n_encoder_break]);
    if (n[hold::n_count_jump] != 0) {
      ++ni.count_jump_serial;
      ni.count_jump_counts = static_cast<std::int16_t>(n[hold::n_count_jump]);
    }
    ni.glitch_permille = n[hold::n_glitch_permille];
    ni.glitch_counts = static_cast<std::int16_t>(n[hold::n_glitch_counts]);
    ni.drop_permille = n[hold::n_drop_permille];
    ni.corrupt_permille = n[hold::n_corrupt_permille];
    ni.repeat_permille = n[hold::n_repeat_permille];
    ni.delay_permille = n[hold::n_delay_permille];
    ni.delay_steps = n[hold::n_delay_steps];
    ni.silent = n[hold::n_silent] != 0;
  }
  if (h[hold::supply_sag_mv] > supply_nominal_v * 1000.0) return bad("supply_sag_mv exceeds the nominal supply", -1);
  if (h[hold::estop_line] > 1) return bad("estop_line must be 0 or 1", -1);
  if (h[hold::clear_all] > 1) return bad("clear_all must be 0 or 1", -1);
  if (h[hold::brake_release] > 1) return bad("brake_release must be 0 or 1", -1);
  out.supply_sag_v = h[hold::supply_sag_mv] * 1e-3;
  out.estop_line = h[hold::estop_line] != 0;
  out.brake_release = h[hold::brake_release] != 0;
  return "";
}

void parse_host_port(const std::string& text, std::string& host, int& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size())
    throw BenchServerError("--modbus expects HOST:PORT (e.g. 127.0.0.1:15020) or 'off', got '" + text + "'");
  host = text.substr(0, colon);
  const std::string p = text.substr(colon + 1);
  if (p.find_first_not_of("0123456789") != std::string::npos || p.size() > 5)
    throw BenchServerError("--modbus port '" + p + "' is not a number");
  port = std::stoi(p);
  if (port < 1 || port > 65535) throw BenchServerError("--modbus port " + p + " outside 1..65535");
}

struct BenchServer::Impl {
  modbus_t* ctx = nullptr;
  modbus_mapping_t* map = nullptr;
  int listen_fd = -1;
  double nominal_v = 24.0;
  Injection injection{};
  ~Impl() {
    if (listen_fd >= 0) close(listen_fd);
    if (map) modbus_mapping_free(map);
    if (ctx) modbus_free(ctx);
  }
};

BenchServer::BenchServer(const std::string& host, int port, Exchange& ex, double supply_nominal_v)
    : impl_(std::make_unique<Impl>()), ex_(ex), port_(port) {
  const std::string where = host + ":" + std::to_string(port);
  impl_->nominal_v = supply_nominal_v;
  impl_->ctx = modbus_new_tcp(host.c_str(), port);
  if (!impl_->ctx) throw BenchServerError("Modbus TCP " + where + ": " + modbus_strerror(errno));
  impl_->map = modbus_mapping_new(0, 0, regs::hold::count, regs::in::count);
  if (!impl_->map) throw BenchServerError("Modbus mapping: " + std::string(modbus_strerror(errno)));
  impl_->listen_fd = modbus_tcp_listen(impl_->ctx, 8);
  if (impl_->listen_fd < 0)
    throw BenchServerError("Modbus TCP: cannot listen on " + where + ": " + modbus_strerror(errno));
}

BenchServer::~BenchServer() { stop(); }

void BenchServer::start() { thread_ = std::thread([this] { run(); }); }

void BenchServer::stop() {
  ex_.stop.store(true);
  if (thread_.joinable()) thread_.join();
}

void BenchServer::run() {
  auto& im = *impl_;
  std::vector<int> clients;
  std::array<std::uint8_t, MODBUS_TCP_MAX_ADU_LENGTH> query{};
  const int header = modbus_get_header_length(im.ctx);
  while (!ex_.stop.load()) {
    fd_set fds;
    FD_ZERO(&fds);
    FD_SET(im.listen_fd, &fds);
    int max_fd = im.listen_fd;
    for (int c : clients) {
      FD_SET(c, &fds);
      max_fd = std::max(max_fd, c);
    }
    timeval tv{0, 100'000};  // stop requests are noticed within 0.1 s
    if (select(max_fd + 1, &fds, nullptr, nullptr, &tv) <= 0) continue;
    if (FD_ISSET(im.listen_fd, &fds)) {
      int s = im.listen_fd;
      const int c = modbus_tcp_accept(im.ctx, &s);
      if (c >= 0) clients.push_back(c);
    }
    for (auto it = clients.begin(); it != clients.end();) {
      const int c = *it;
      if (!FD_ISSET(c, &fds)) {
        ++it;
        continue;
      }
      modbus_set_socket(im.ctx, c);
      const int rc = modbus_receive(im.ctx, query.data());
      if (rc < 0) {  // closed or garbage: drop this client only
        close(c);
        it = clients.erase(it);
        continue;
      }
      ++it;
      if (rc == 0) continue;
      truth_to_registers(ex_.truth.load(), im.map->tab_input_registers);
      const std::uint8_t function = query[header];
      const bool write = function == MODBUS_FC_WRITE_SINGLE_REGISTER || function == MODBUS_FC_WRITE_MULTIPLE_REGISTERS;
      if (function == MODBUS_FC_WRITE_AND_READ_REGISTERS) {
        modbus_reply_exception(im.ctx, query.data(), MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
        continue;
      }
      if (write) {
        // Validate on a copy first: an out-of-range write is refused whole.
        std::array<std::uint16_t, regs::hold::count> trial{};
        std::copy_n(im.map->tab_registers, regs::hold::count, trial.begin());
        const int addr = query[header + 1] << 8 | query[header + 2];
        bool fits = true;
        if (function == MODBUS_FC_WRITE_SINGLE_REGISTER) {
          if (addr < regs::hold::count) trial[addr] = static_cast<std::uint16_t>(query[header + 3] << 8 | query[header + 4]);
        } else {
          const int n = query[header + 3] << 8 | query[header + 4];
          fits = header + 6 + 2 * n <= rc;
          for (int k = 0; fits && k < n && addr + k < regs::hold::count; ++k)
            trial[addr + k] = static_cast<std::uint16_t>(query[header + 6 + 2 * k] << 8 | query[header + 7 + 2 * k]);
        }
        Injection next = im.injection;
        if (!fits || !injection_from_registers(trial.data(), regs::hold::count, im.nominal_v, next).empty()) {
          modbus_reply_exception(im.ctx, query.data(), MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
          continue;
        }
        if (trial[regs::hold::clear_all]) {
          // Back to normal, keeping the jump serials so that no jump is replayed.
          const Injection old = next;
          next = Injection{};
          for (int i = 0; i < kMotorCount; ++i) next.node[i].count_jump_serial = old.node[i].count_jump_serial;
        }
        // Applied before the reply: once a client has its acknowledgement, the plant sees the fault.
        im.injection = next;
        ex_.injection.store(next);
      }
      if (modbus_reply(im.ctx, query.data(), rc, im.map) < 0 || !write) continue;
      std::uint16_t* h = im.map->tab_registers;
      if (h[regs::hold::clear_all]) std::fill_n(h, regs::hold::count, std::uint16_t{0});
      for (int i = 0; i < kMotorCount; ++i) h[regs::hold::node_base + regs::hold::node_stride * i + regs::hold::n_count_jump] = 0;
    }
  }
  for (int c : clients) close(c);
}

std::string register_map_json() {
  namespace in = regs::in;
  namespace hold = regs::hold;
  std::ostringstream s;
  s << "{\"version\": " << regs::kMapVersion << ", \"word_order\": \"big\",\n \"input\": {"
    << "\"map_version\": " << in::map_version << ", \"clock_mode\": " << in::clock_mode << ", \"step\": " << in::step
    << ", \"time_ns\": " << in::time_ns << ", \"joint_angle\": " << in::joint_angle << ", \"joint_speed\": "
    << in::joint_speed << ", \"joint_contacts\": " << in::joint_contacts << ", \"estop_active\": " << in::estop_active
    << ", \"bus_voltage\": " << in::bus_voltage << ", \"overruns\": " << in::overruns << ", \"max_wake_latency\": "
    << in::max_wake_latency << ", \"sync_gaps\": " << in::sync_gaps << ", \"tx_errors\": " << in::tx_errors << ", \"motor_base\": " << in::motor_base
    << ", \"motor_stride\": " << in::motor_stride << ", \"m_angle\": " << in::m_angle << ", \"m_speed\": " << in::m_speed
    << ", \"m_current\": " << in::m_current << ", \"m_applied_v\": " << in::m_applied_v << ", \"m_gear_torque\": "
    << in::m_gear_torque << ", \"m_encoder_count\": " << in::m_encoder_count << ", \"m_reported\": " << in::m_reported
    << ", \"m_state\": " << in::m_state << ", \"m_faults\": " << in::m_faults << ", \"m_stops\": " << in::m_stops
    << ", \"m_frames_sent\": " << in::m_frames_sent << ", \"m_commands_ok\": " << in::m_commands_ok
    << ", \"m_crc_errors\": " << in::m_crc_errors << ", \"m_stale\": " << in::m_stale << ", \"m_timeouts\": "
    << in::m_timeouts << ", \"m_brake\": " << in::m_brake << ", \"count\": " << in::count << "},\n \"holding\": {"
    << "\"node_base\": " << hold::node_base << ", \"node_stride\": " << hold::node_stride << ", \"n_stall\": "
    << hold::n_stall << ", \"n_encoder_break\": " << hold::n_encoder_break << ", \"n_count_jump\": " << hold::n_count_jump
    << ", \"n_glitch_permille\": " << hold::n_glitch_permille << ", \"n_glitch_counts\": " << hold::n_glitch_counts
    << ", \"n_drop_permille\": " << hold::n_drop_permille << ", \"n_corrupt_permille\": " << hold::n_corrupt_permille
    << ", \"n_repeat_permille\": " << hold::n_repeat_permille << ", \"n_delay_permille\": " << hold::n_delay_permille
    << ", \"n_delay_steps\": " << hold::n_delay_steps << ", \"n_silent\": " << hold::n_silent << ", \"supply_sag_mv\": "
    << hold::supply_sag_mv << ", \"estop_line\": " << hold::estop_line << ", \"clear_all\": " << hold::clear_all
    << ", \"brake_release\": " << hold::brake_release << ", \"count\": " << hold::count << "}}\n";
  return s.str();
}

}  // namespace panohead::sim
