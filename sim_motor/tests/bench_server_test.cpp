// Modbus test-bench server: register decoding and range checks, and a real TCP round trip with a
// libmodbus client (ground truth read, injection written, bad writes refused).
#include <gtest/gtest.h>
#include <modbus.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <chrono>
#include <thread>

#include "panohead/sim/bench_server.hpp"
#include "panohead/sim/register_map.hpp"

namespace panohead::sim {
namespace {

TEST(Registers, InjectionFromRegistersAppliesAndRangeChecks) {
  std::array<std::uint16_t, regs::hold::count> h{};
  Injection inj;
  h[regs::hold::node_stride * 1 + regs::hold::n_stall] = 1;
  h[regs::hold::node_stride * 2 + regs::hold::n_count_jump] = static_cast<std::uint16_t>(-300);
  h[regs::hold::node_stride * 0 + regs::hold::n_drop_permille] = 250;
  h[regs::hold::supply_sag_mv] = 5000;
  h[regs::hold::estop_line] = 1;
  EXPECT_EQ(injection_from_registers(h.data(), regs::hold::count, 24.0, inj), "");
  EXPECT_TRUE(inj.node[kMotorA].stall);
  EXPECT_EQ(inj.node[kMotorB].count_jump_serial, 1u);
  EXPECT_EQ(inj.node[kMotorB].count_jump_counts, -300);
  EXPECT_EQ(inj.node[kYaw].drop_permille, 250);
  EXPECT_DOUBLE_EQ(inj.supply_sag_v, 5.0);
  EXPECT_TRUE(inj.estop_line);
  h[regs::hold::node_stride * 0 + regs::hold::n_drop_permille] = 1001;
  EXPECT_NE(injection_from_registers(h.data(), regs::hold::count, 24.0, inj).find("permille"), std::string::npos);
  h[regs::hold::node_stride * 0 + regs::hold::n_drop_permille] = 0;
  h[regs::hold::supply_sag_mv] = 30000;
  EXPECT_NE(injection_from_registers(h.data(), regs::hold::count, 24.0, inj), "");
  h[regs::hold::supply_sag_mv] = 0;
  h[regs::hold::brake_release] = 1;
  EXPECT_EQ(injection_from_registers(h.data(), regs::hold::count, 24.0, inj), "");
  EXPECT_TRUE(inj.brake_release);
  h[regs::hold::brake_release] = 2;
  EXPECT_NE(injection_from_registers(h.data(), regs::hold::count, 24.0, inj).find("brake_release"), std::string::npos);
}

TEST(Registers, HostPortParsing) {
  std::string host;
  int port = 0;
  parse_host_port("127.0.0.1:15020", host, port);
  EXPECT_EQ(host, "127.0.0.1");
  EXPECT_EQ(port, 15020);
  EXPECT_THROW(parse_host_port("127.0.0.1", host, port), BenchServerError);
  EXPECT_THROW(parse_host_port("127.0.0.1:70000", host, port), BenchServerError);
  EXPECT_THROW(parse_host_port("127.0.0.1:x", host, port), BenchServerError);
}

TEST(BenchServer, TcpRoundTripTruthAndInjection) {
  Exchange ex;
  Truth t;
  t.step = 123456789012LL;
  t.joint_angle_rad = {0.25, -0.5, 0.125};
  t.motor[kMotorA].drive_state = 2;
  t.motor[kMotorA].encoder_count = -70000;
  t.lockstep = true;
  ex.truth.store(t);
  const int port = 20000 + static_cast<int>(getpid() % 20000);
  BenchServer server("127.0.0.1", port, ex, 24.0);
  server.start();
  modbus_t* c = modbus_new_tcp("127.0.0.1", port);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(modbus_connect(c), 0) << modbus_strerror(errno);
  std::array<std::uint16_t, regs::in::count> r{};
  ASSERT_EQ(modbus_read_input_registers(c, 0, regs::in::count, r.data()), regs::in::count);
  EXPECT_EQ(r[regs::in::map_version], regs::kMapVersion);
  EXPECT_EQ(r[regs::in::clock_mode], 1);
  std::uint64_t step = 0;
  for (int k = 0; k < 4; ++k) step = step << 16 | r[regs::in::step + k];
  EXPECT_EQ(step, 123456789012ULL);
  const std::uint32_t bits = static_cast<std::uint32_t>(r[regs::in::joint_angle + 2]) << 16 | r[regs::in::joint_angle + 3];
  EXPECT_FLOAT_EQ(std::bit_cast<float>(bits), -0.5f) << "float32, high word first";
  const int mA = regs::in::motor_base + regs::in::motor_stride * kMotorA;
  EXPECT_EQ(r[mA + regs::in::m_state], 2);
  EXPECT_EQ(static_cast<std::int32_t>(r[mA + regs::in::m_encoder_count] << 16 | r[mA + regs::in::m_encoder_count + 1]), -70000);

  ASSERT_EQ(modbus_write_register(c, regs::hold::node_stride * kMotorB + regs::hold::n_silent, 1), 1);
  ASSERT_EQ(modbus_write_register(c, regs::hold::node_stride * kYaw + regs::hold::n_count_jump, 42), 1);
  // Refused: rate above 1000 ‰; nothing changes.
  EXPECT_EQ(modbus_write_register(c, regs::hold::node_stride * kYaw + regs::hold::n_drop_permille, 2000), -1);
  EXPECT_EQ(errno, EMBXILVAL);
  const auto inj = ex.injection.load();
  EXPECT_TRUE(inj.node[kMotorB].silent);
  EXPECT_EQ(inj.node[kYaw].count_jump_serial, 1u);
  EXPECT_EQ(inj.node[kYaw].count_jump_counts, 42);
  EXPECT_EQ(inj.node[kYaw].drop_permille, 0);
  std::uint16_t jump_reg = 99;
  ASSERT_EQ(modbus_read_registers(c, regs::hold::node_stride * kYaw + regs::hold::n_count_jump, 1, &jump_reg), 1);
  EXPECT_EQ(jump_reg, 0) << "one-shot register reads back 0";
  ASSERT_EQ(modbus_write_register(c, regs::hold::clear_all, 1), 1);
  EXPECT_FALSE(ex.injection.load().node[kMotorB].silent);
  EXPECT_EQ(ex.injection.load().node[kYaw].count_jump_serial, 1u) << "clear does not replay a jump";
  // Out-of-map read is a Modbus exception, not a crash.
  EXPECT_EQ(modbus_read_input_registers(c, regs::in::count, 1, r.data()), -1);
  modbus_close(c);
  modbus_free(c);
  server.stop();
}

TEST(BenchServer, ListenFailureNamesTheAddress) {
  Exchange ex;
  try {
    BenchServer s("203.0.113.7", 15020, ex, 24.0);  // not a local address
    FAIL() << "listening on a foreign address must fail";
  } catch (const BenchServerError& e) {
    EXPECT_NE(std::string(e.what()).find("203.0.113.7:15020"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace panohead::sim
