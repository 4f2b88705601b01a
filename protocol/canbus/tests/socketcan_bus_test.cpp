// SocketCAN backend against the real kernel. Convention: gtest suites whose name contains "Vcan"
// need real vcan0/vcan1; ci/test runs them inside the VM (ctest -R Vcan) and on a host without CAN
// they skip, saying why. The error-path tests run everywhere.
#include "panohead/can/socketcan_bus.hpp"

#include <gtest/gtest.h>
#include <net/if.h>

#include <optional>

using namespace panohead::can;
using namespace std::chrono_literals;

namespace {
bool have_vcan0() { return if_nametoindex("vcan0") != 0; }
#define REQUIRE_VCAN0() \
  if (!have_vcan0()) GTEST_SKIP() << "vcan0 does not exist on this kernel; run the suite through ci/vcan-run"
}  // namespace

TEST(SocketCanBus, MissingInterfaceIsAClearError) {
  try {
    SocketCanBus bus("nocan7");
    FAIL() << "opened a missing interface";
  } catch (const OpenError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("nocan7"), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("no such network interface") != std::string::npos || msg.find("no CAN support") != std::string::npos) << msg;
  }
}

TEST(SocketCanBus, InvalidNameIsAClearError) {
  EXPECT_THROW(SocketCanBus(""), OpenError);
  EXPECT_THROW(SocketCanBus("an-interface-name-far-too-long"), OpenError);
}

TEST(SocketCanBusVcan, NonCanInterfaceIsRejected) {
  if (!have_vcan0()) GTEST_SKIP() << "kernel without CAN: socket() itself fails, covered by MissingInterfaceIsAClearError";
  EXPECT_THROW(SocketCanBus("lo"), OpenError);
}

TEST(SocketCanBusVcan, RoundTripWithKernelTimestampAndFilters) {
  REQUIRE_VCAN0();
  SocketCanBus tx("vcan0");
  SocketCanBus rx("vcan0");
  const Filter flt[] = {{0x120, 0x7F0, false}};
  ASSERT_EQ(rx.set_filters(flt), Status::ok);
  Frame other;
  other.id = 0x300;
  other.dlc = 1;
  ASSERT_EQ(tx.send(other), Status::ok);
  Frame f;
  f.id = 0x123;
  f.dlc = 4;
  f.data = {0xDE, 0xAD, 0xBE, 0xEF};
  ASSERT_EQ(tx.send(f), Status::ok);
  Frame got;
  ASSERT_EQ(rx.receive(got, 500ms), Status::ok);
  EXPECT_EQ(got.id, 0x123u);
  EXPECT_EQ(got.dlc, 4);
  EXPECT_EQ(got.data[3], 0xEF);
  EXPECT_EQ(got.stamp_source, Frame::StampSource::kernel);
  EXPECT_GT(got.stamp_ns, 0);
  EXPECT_EQ(rx.receive(got, 20ms), Status::timeout);  // 0x300 was filtered out
  EXPECT_EQ(tx.receive(got, 10ms), Status::timeout);  // no own frames by default
}

TEST(SocketCanBusVcan, ExtendedIdsAndInvalidFrames) {
  REQUIRE_VCAN0();
  SocketCanBus tx("vcan0");
  SocketCanBus rx("vcan0");
  Frame f;
  f.id = 0x1ABCDEF0;
  f.extended = true;
  f.dlc = 0;
  ASSERT_EQ(tx.send(f), Status::ok);
  Frame got;
  ASSERT_EQ(rx.receive(got, 500ms), Status::ok);
  EXPECT_TRUE(got.extended);
  EXPECT_EQ(got.id, 0x1ABCDEF0u);
  f.extended = false;  // 29-bit value in an 11-bit frame
  EXPECT_EQ(tx.send(f), Status::invalid);
}
