#include "panohead/can/inprocess_bus.hpp"

#include <gtest/gtest.h>

#include <thread>

using namespace panohead::can;
using namespace std::chrono_literals;

namespace {
Frame make(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, bool ext = false) {
  Frame f;
  f.id = id;
  f.extended = ext;
  for (auto b : bytes) f.data[f.dlc++] = b;
  return f;
}
}  // namespace

TEST(InProcessBus, DeliversToOthersNotToSender) {
  auto hub = Hub::create();
  auto a = hub->connect("a");
  auto b = hub->connect("b");
  auto c = hub->connect("c");
  ASSERT_EQ(a->send(make(0x123, {0xDE, 0xAD})), Status::ok);
  Frame f;
  ASSERT_EQ(b->receive(f, 100ms), Status::ok);
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.dlc, 2);
  EXPECT_EQ(f.data[1], 0xAD);
  EXPECT_NE(f.stamp_ns, 0);
  ASSERT_EQ(c->receive(f, 100ms), Status::ok);
  EXPECT_EQ(a->receive(f, 1ms), Status::timeout);
}

TEST(InProcessBus, FiltersSelectFramesButErrorsAlwaysPass) {
  auto hub = Hub::create();
  auto tx = hub->connect("tx");
  auto rx = hub->connect("rx");
  const Filter only_0x10x[] = {{0x100, 0x7F0, false}};
  ASSERT_EQ(rx->set_filters(only_0x10x), Status::ok);
  tx->send(make(0x200, {1}));
  tx->send(make(0x105, {2}));
  tx->send(make(0x105, {3}, true));  // extended: different format, filtered out
  hub->inject_error(0x40);
  Frame f;
  ASSERT_EQ(rx->receive(f, 100ms), Status::ok);
  EXPECT_EQ(f.id, 0x105u);
  EXPECT_FALSE(f.extended);
  ASSERT_EQ(rx->receive(f, 100ms), Status::ok);
  EXPECT_TRUE(f.error);
  EXPECT_EQ(f.id, 0x40u);
  EXPECT_EQ(rx->receive(f, 1ms), Status::timeout);
}

TEST(InProcessBus, RejectsInvalidFramesAndReportsBusDown) {
  auto hub = Hub::create();
  auto a = hub->connect("a");
  Frame bad = make(0x800, {});
  EXPECT_EQ(a->send(bad), Status::invalid);  // 11-bit id out of range
  bad = make(0x1, {});
  bad.dlc = 9;
  EXPECT_EQ(a->send(bad), Status::invalid);
  hub->set_down(true);
  EXPECT_EQ(a->send(make(0x1, {})), Status::bus_down);
  hub->set_down(false);
  EXPECT_EQ(a->send(make(0x1, {})), Status::ok);
}

TEST(InProcessBus, ReceiveWakesOnFrameFromAnotherThread) {
  auto hub = Hub::create();
  auto a = hub->connect("a");
  auto b = hub->connect("b");
  std::thread t([&] {
    std::this_thread::sleep_for(20ms);
    a->send(make(0x7FF, {9}));
  });
  Frame f;
  EXPECT_EQ(b->receive(f, 2s), Status::ok);
  EXPECT_EQ(f.id, 0x7FFu);
  t.join();
}

TEST(InProcessBus, OverrunDropsOldest) {
  auto hub = Hub::create(2);
  auto a = hub->connect("a");
  auto b = hub->connect("b");
  for (std::uint8_t i = 0; i < 3; ++i) a->send(make(0x10, {i}));
  Frame f;
  ASSERT_EQ(b->receive(f, 10ms), Status::ok);
  EXPECT_EQ(f.data[0], 1);
}
