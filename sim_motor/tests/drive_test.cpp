// Drive logic: command timeout counted in steps, fault latching and clear, E-stop re-arm,
// undervoltage, overcurrent, stall, event faults.
#include <gtest/gtest.h>

#include "panohead/sim/drive.hpp"

namespace panohead::sim {
namespace {

constexpr std::int64_t kPeriodNs = 1'000'000;

DriveLogic make() {
  DriveParams d;
  SupplyParams s;
  return DriveLogic(d, s);
}

TEST(DriveLogic, DisabledUntilEnabledAndObeysCommand) {
  auto d = make();
  EXPECT_EQ(d.state(), DriveStateCode::disabled);
  EXPECT_FALSE(d.begin_period(0, 24.0).output_on);
  d.on_command(true, 3.5, false, 0);
  const auto c = d.begin_period(0, 24.0);
  EXPECT_TRUE(c.output_on);
  EXPECT_DOUBLE_EQ(c.command_v, 3.5);
  EXPECT_EQ(d.state(), DriveStateCode::enabled);
  d.on_config(BridgeMode::duty, 1.25);
  EXPECT_EQ(d.begin_period(0, 24.0).mode, BridgeMode::duty);
  EXPECT_DOUBLE_EQ(d.begin_period(0, 24.0).current_limit_a, 1.25);
}

TEST(DriveLogic, TimeoutOnTenthStepWithoutCommandLatchesUntilClear) {
  auto d = make();
  d.on_command(true, 5.0, false, 0);
  for (int step = 1; step < 10; ++step) {
    EXPECT_TRUE(d.begin_period(step * kPeriodNs, 24.0).output_on) << "step " << step;
  }
  EXPECT_FALSE(d.begin_period(10 * kPeriodNs, 24.0).output_on);
  EXPECT_EQ(d.state(), DriveStateCode::fault);
  EXPECT_TRUE(d.faults() & fault_bit::command_timeout);
  EXPECT_EQ(d.timeouts(), 1u);
  // A new enable command alone does not leave the fault; clear_fault does.
  d.on_command(true, 5.0, false, 11 * kPeriodNs);
  EXPECT_FALSE(d.begin_period(11 * kPeriodNs, 24.0).output_on);
  d.on_command(true, 5.0, true, 12 * kPeriodNs);
  EXPECT_TRUE(d.begin_period(12 * kPeriodNs, 24.0).output_on);
  EXPECT_EQ(d.faults() & fault_bit::command_timeout, 0);
}

TEST(DriveLogic, UndervoltageLatchesAndReLatchesWhileBusLow) {
  auto d = make();
  d.on_command(true, 5.0, false, 0);
  EXPECT_FALSE(d.begin_period(0, 17.0).output_on);
  EXPECT_TRUE(d.faults() & fault_bit::undervoltage);
  d.on_command(true, 5.0, true, 0);
  EXPECT_FALSE(d.begin_period(0, 17.0).output_on) << "cause still present";
  d.on_command(true, 5.0, true, 0);
  EXPECT_TRUE(d.begin_period(0, 24.0).output_on);
}

TEST(DriveLogic, EstopTurnsOffAndNeedsReArmAfterRelease) {
  auto d = make();
  d.on_command(true, 5.0, false, 0);
  d.set_estop(true);
  EXPECT_EQ(d.state(), DriveStateCode::estop);
  EXPECT_FALSE(d.begin_period(0, 24.0).output_on);
  d.set_estop(false);
  d.on_command(true, 5.0, false, 0);
  EXPECT_EQ(d.state(), DriveStateCode::disabled) << "enable must go low once after an E-stop";
  d.on_command(false, 0.0, false, 0);
  d.on_command(true, 5.0, false, 0);
  EXPECT_EQ(d.state(), DriveStateCode::enabled);
}

TEST(DriveLogic, EventsReportedOnceConditionsWhilePresent) {
  auto d = make();
  d.on_bad_crc();
  d.on_stale();
  d.set_encoder_fault(true);
  const auto f = d.take_status_faults();
  EXPECT_TRUE(f & fault_bit::command_crc);
  EXPECT_TRUE(f & fault_bit::stale_command);
  EXPECT_TRUE(f & fault_bit::encoder);
  const auto g = d.take_status_faults();
  EXPECT_FALSE(g & fault_bit::command_crc);
  EXPECT_TRUE(g & fault_bit::encoder);
  EXPECT_EQ(d.crc_errors(), 1u);
  EXPECT_EQ(d.stale_commands(), 1u);
}

TEST(DriveLogic, StallReportedAfterStallTimeAtLimitOvercurrentLatches) {
  auto d = make();
  d.on_command(true, 24.0, false, 0);
  d.on_config(BridgeMode::voltage, 2.0);
  for (int k = 0; k < 199; ++k) d.end_period(2.0, 0.0, 1e-3);
  EXPECT_FALSE(d.faults() & fault_bit::stall);
  d.end_period(2.0, 0.0, 1e-3);
  EXPECT_TRUE(d.faults() & fault_bit::stall);
  EXPECT_EQ(d.state(), DriveStateCode::enabled) << "stall is reported, not latched";
  d.end_period(2.0, 50.0, 1e-3);
  EXPECT_FALSE(d.faults() & fault_bit::stall);
  d.end_period(9.0, 0.0, 1e-3);
  EXPECT_EQ(d.state(), DriveStateCode::fault);
  EXPECT_TRUE(d.faults() & fault_bit::overcurrent);
}

}  // namespace
}  // namespace panohead::sim
