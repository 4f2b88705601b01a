// State machine, command validation and every watchdog/fault reaction with its timing (in
// control cycles), against the in-process plant.
#include "panohead/neck/controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "closed_loop_fixture.hpp"

namespace panohead::neck {
namespace {

using K = Command::Kind;
using testing::Loop;

bool outputs_off(const ControlOutput& o) {
  return !o.enable[0] && !o.enable[1] && !o.enable[2] && o.voltage_v == Vec3{0.0, 0.0, 0.0};
}

TEST(ControllerConfig, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_EQ(validate(ControllerConfig::defaults()), "");
  ControllerConfig c = ControllerConfig::defaults();
  c.pid[kMotorB].kd_v_s_per_rad = -1.0;
  EXPECT_NE(validate(c).find("pid.B"), std::string::npos) << validate(c);
  c = ControllerConfig::defaults();
  c.trajectory[kRoll].max_jerk_rad_s3 = std::numeric_limits<double>::infinity();
  EXPECT_NE(validate(c).find("trajectory.roll"), std::string::npos);
  c = ControllerConfig::defaults();
  c.range.soft_margin_rad[kPitch] = deg_to_rad(45.0);
  EXPECT_NE(validate(c).find("pitch"), std::string::npos);
  c = ControllerConfig::defaults();
  c.watchdog.feedback_timeout_cycles = 0;
  EXPECT_NE(validate(c).find("watchdog"), std::string::npos);
}

TEST(StateMachine, StartsDisabledUnhomedEnableHoldsAndRefusesTargets) {
  Loop loop;
  loop.run(5);
  EXPECT_EQ(loop.ctl.mode(), Mode::disabled);
  EXPECT_TRUE(outputs_off(loop.last));
  EXPECT_EQ(loop.joint({0.1, 0.0, 0.0}).code, Result::rejected_state);
  // Protocol order ENABLE then HOME: an unhomed READY holds where it is and refuses targets.
  const auto r = loop.command(K::enable);
  EXPECT_EQ(r.code, Result::ok);
  EXPECT_NE(std::string(r.message.data()).find("not homed"), std::string::npos);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  EXPECT_FALSE(loop.ctl.homed());
  const auto t = loop.joint({0.1, 0.0, 0.0});
  EXPECT_EQ(t.code, Result::rejected_state);
  EXPECT_NE(std::string(t.message.data()).find("not homed"), std::string::npos);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  loop.run(200);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);  // holding causes no fault
  EXPECT_EQ(loop.command(K::home).code, Result::ok);
  for (int i = 0; i < 5000 && loop.ctl.mode() == Mode::homing; ++i) loop.cycle();
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  EXPECT_TRUE(loop.ctl.homed());
  EXPECT_EQ(loop.joint({0.1, 0.0, 0.0}).code, Result::ok);
}

// Yaw homing by the half-range flag, then the index: the encoder index repeats every 6° of yaw
// (60:1), so the flag edge has to pick the revolution from anywhere in the range.
class YawFlagHoming : public ::testing::TestWithParam<double> {};

TEST_P(YawFlagHoming, ZeroIsExactFromAnywhereInTheRange) {
  sim::PlantParams p = testing::plant_params();
  p.initial_joint_rad[kYaw] = deg_to_rad(GetParam());
  Loop loop(testing::fixture_config(), p);
  const std::uint64_t start = loop.n;
  ASSERT_TRUE(loop.home_and_ready(20000)) << to_string(loop.ctl.mode());
  const std::uint64_t homing_cycles = loop.n - start;
  // Motor-side ground truth: the encoder is on the motor, so the zero it defines is the motor angle
  // over the ratio (the joint itself differs by up to half the gear play).
  const double truth_rad = loop.drives.plant().state().motor[kMotorYaw].angle_rad / p.motor[kMotorYaw].gear_ratio;
  const double rad_per_count = 2.0 * kPi / (loop.ctl.config().gears.counts_per_rev * loop.ctl.config().gears.gear_ratio[kMotorYaw]);
  const double error_counts = (loop.ctl.telemetry().position_rad[kYaw] - truth_rad) / rad_per_count;
  std::printf("{\"start_deg\": %.1f, \"homing_cycles\": %llu, \"zero_error_counts\": %.2f}\n", GetParam(),
              static_cast<unsigned long long>(homing_cycles), error_counts);
  EXPECT_LE(std::fabs(error_counts), 2.0);
  EXPECT_NEAR(loop.truth()[kYaw], 0.0, p.motor[kYaw].backlash_rad / 2 + 1e-3);
}

INSTANTIATE_TEST_SUITE_P(StartAngles, YawFlagHoming, ::testing::Values(-80.0, -7.0, 2.0, 45.0, 85.0));

TEST(YawFlagHoming, EdgeOffsetIsHonoured) {
  sim::PlantParams p = testing::plant_params();
  p.yaw_home_flag.edge_rad = deg_to_rad(10.0);
  p.initial_joint_rad[kYaw] = deg_to_rad(-30.0);
  ControllerConfig c = testing::fixture_config();
  c.homing.yaw_flag_edge_rad = deg_to_rad(10.0);
  Loop loop(c, p);
  ASSERT_TRUE(loop.home_and_ready(20000)) << to_string(loop.ctl.mode());
  const double truth_rad = loop.drives.plant().state().motor[kMotorYaw].angle_rad / p.motor[kMotorYaw].gear_ratio;
  EXPECT_NEAR(loop.ctl.telemetry().position_rad[kYaw], truth_rad, deg_to_rad(0.01));
}

TEST(YawFlagHoming, FlagThatNeverChangesIsAHomingFault) {
  sim::PlantParams p = testing::plant_params();
  p.yaw_home_flag.fitted = false;  // reads open everywhere: the search runs positive and never sees an edge
  ControllerConfig c = testing::fixture_config();
  c.homing.yaw_flag_search_rad = deg_to_rad(20.0);  // keeps the test short
  Loop loop(c, p);
  loop.run(5);
  ASSERT_EQ(loop.command(K::home).code, Result::ok);
  const double travel_s = c.homing.yaw_flag_search_rad / c.homing.speed_rad_s;
  loop.run(static_cast<int>(travel_s / c.period_s) + 10);
  ASSERT_EQ(loop.ctl.mode(), Mode::fault);
  ASSERT_GE(loop.ctl.telemetry().fault_count, 1);
  EXPECT_EQ(loop.ctl.telemetry().faults[0].code, FaultCode::homing_failed);
  EXPECT_EQ(loop.ctl.telemetry().faults[0].index, kYaw);
  EXPECT_EQ(describe(loop.ctl.telemetry().faults[0]),
            "yaw: homing failed (home flag did not change over 20.0 deg of travel: flag missing or broken)");
  EXPECT_FALSE(loop.ctl.homed());
}

TEST(StateMachine, FullCycleDisabledHomingReadyTrackingReadyDisabled) {
  Loop loop;
  loop.run(5);
  EXPECT_EQ(loop.command(K::home).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::homing);
  EXPECT_EQ(loop.joint({0.1, 0.0, 0.0}).code, Result::rejected_state);  // not during homing
  for (int i = 0; i < 5000 && loop.ctl.mode() == Mode::homing; ++i) loop.cycle();
  ASSERT_EQ(loop.ctl.mode(), Mode::ready);
  EXPECT_EQ(loop.joint({0.1, 0.05, 0.0}).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::tracking);
  loop.run(100);
  EXPECT_EQ(loop.command(K::stop).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  loop.cycle();
  EXPECT_EQ(loop.ctl.telemetry().hold, HoldReason::stop_request);
  loop.run(1000);
  const double held = loop.ctl.telemetry().setpoint_rad[kYaw];
  EXPECT_LT(held, 0.1);  // stopped short: decelerated, not continued
  loop.run(100);
  EXPECT_EQ(loop.ctl.telemetry().setpoint_rad[kYaw], held);
  EXPECT_EQ(loop.command(K::disable).code, Result::ok);
  loop.cycle();
  EXPECT_EQ(loop.ctl.mode(), Mode::disabled);
  EXPECT_TRUE(outputs_off(loop.last));
  // Homed stays homed: enable goes straight to READY.
  EXPECT_EQ(loop.command(K::enable).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
}

TEST(Commands, MalformedTargetsAreRejectedAndChangeNothing) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  ASSERT_EQ(loop.joint({0.2, 0.1, 0.0}).code, Result::ok);
  loop.run(50);
  const Vec3 before = loop.ctl.telemetry().target_rad;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const Vec3& bad : {Vec3{nan, 0, 0}, Vec3{0, inf, 0}, Vec3{0, 0, -inf}, Vec3{1e300, 0, 0}, Vec3{0, deg_to_rad(41), 0},
                          Vec3{0, 0, deg_to_rad(-31)}, Vec3{deg_to_rad(91), 0, 0}}) {
    const auto r = loop.joint(bad);
    EXPECT_EQ(r.code, Result::rejected_range) << r.message.data();
    loop.cycle();
    EXPECT_EQ(loop.ctl.telemetry().target_rad, before);
  }
  EXPECT_EQ(loop.joint({0.0, 0.0, 0.0}, -1.0).code, Result::rejected_range);
  EXPECT_EQ(loop.joint({0.0, 0.0, 0.0}, nan).code, Result::rejected_range);
  EXPECT_EQ(loop.joint({0.0, 0.0, 0.0}, 11.0).code, Result::rejected_range);

  Command g;
  g.kind = K::gaze_target;
  for (auto [a, e, d] : {std::tuple{nan, 0.0, 0.0}, {0.0, 2.0, 0.0}, {4.0, 0.0, 0.0}, {0.0, 0.0, -0.1}, {0.0, 0.0, inf}}) {
    g.azimuth_rad = a;
    g.elevation_rad = e;
    g.disparity_rad = d;
    EXPECT_EQ(loop.ctl.handle(g, 0).code, Result::rejected_range);
  }
  loop.cycle();
  EXPECT_EQ(loop.ctl.telemetry().target_rad, before);
  EXPECT_EQ(loop.ctl.mode(), Mode::tracking);
}

TEST(Commands, InRangeTargetBeyondSoftLimitIsClamped) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  const auto r = loop.joint({deg_to_rad(90.0), deg_to_rad(-40.0), deg_to_rad(30.0)});
  EXPECT_EQ(r.code, Result::ok);
  loop.cycle();
  const JointRange& jr = loop.ctl.config().range;
  const auto& t = loop.ctl.telemetry();
  EXPECT_DOUBLE_EQ(t.target_rad[kYaw], jr.soft_max(kYaw));
  EXPECT_DOUBLE_EQ(t.target_rad[kPitch], jr.soft_min(kPitch));
  EXPECT_DOUBLE_EQ(t.target_rad[kRoll], jr.soft_max(kRoll));
  EXPECT_EQ(t.limit_flags[kYaw], 2);
  EXPECT_EQ(t.limit_flags[kPitch], 1);
}

TEST(Gaze, MappingAndRollFromNearness) {
  GazeConfig g;
  g.k_roll = 0.3;
  g.disparity_far = 0.05;
  g.disparity_near = 0.25;
  EXPECT_EQ(nearness(g, 0.0), 0.0);
  EXPECT_EQ(nearness(g, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(nearness(g, 0.15), 0.5);
  const Vec3 q = gaze_to_joints(g, 0.4, 0.2, 0.15);
  EXPECT_DOUBLE_EQ(q[kYaw], 0.4);
  EXPECT_DOUBLE_EQ(q[kPitch], 0.2);
  EXPECT_DOUBLE_EQ(q[kRoll], 0.3 * 0.2 * 0.5);
  EXPECT_FALSE(validate(GazeConfig{0.3, 0.2, 0.1}).empty());

  // Through the controller: an azimuth behind the head clamps yaw to its soft limit.
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  Command c;
  c.kind = K::gaze_target;
  c.azimuth_rad = 3.0;
  c.elevation_rad = -0.1;
  c.disparity_rad = 0.0;
  EXPECT_EQ(loop.ctl.handle(c, 0).code, Result::ok);
  loop.cycle();
  EXPECT_DOUBLE_EQ(loop.ctl.telemetry().target_rad[kYaw], loop.ctl.config().range.soft_max(kYaw));
  EXPECT_DOUBLE_EQ(loop.ctl.telemetry().target_rad[kPitch], -0.1);
  EXPECT_DOUBLE_EQ(loop.ctl.telemetry().target_rad[kRoll], 0.0);
}

TEST(Watchdog, GazeStreamDeadlineDeceleratesToHold) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  Command c;
  c.kind = K::stream_gaze;
  c.azimuth_rad = 1.0;
  ASSERT_EQ(loop.ctl.handle(c, 0).code, Result::ok);
  const int deadline = loop.ctl.config().watchdog.gaze_deadline_cycles;
  loop.run(deadline);
  EXPECT_EQ(loop.ctl.mode(), Mode::tracking);  // exactly at the deadline: still tracking
  loop.cycle();
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  EXPECT_EQ(loop.ctl.telemetry().hold, HoldReason::gaze_deadline);
  loop.run(1000);
  EXPECT_LT(loop.ctl.telemetry().setpoint_rad[kYaw], 1.0);  // held short of the stale target
  EXPECT_FALSE(outputs_off(loop.last));                      // hold: outputs stay on
}

TEST(Watchdog, ServerSignalledStreamDeadlineHoldsOnlyAStream) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  ASSERT_EQ(loop.joint({0.4, 0.0, 0.0}).code, Result::ok);  // a one-shot target is not a stream
  EXPECT_EQ(loop.command(K::stream_deadline).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::tracking);
  Command c;
  c.kind = K::stream_gaze;
  c.azimuth_rad = 1.0;
  ASSERT_EQ(loop.ctl.handle(c, 0).code, Result::ok);
  loop.run(10);
  EXPECT_EQ(loop.command(K::stream_deadline).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  loop.cycle();
  EXPECT_EQ(loop.ctl.telemetry().hold, HoldReason::gaze_deadline);
}

TEST(Watchdog, StreamSamplesKeepTrackingAndNoTargetHolds) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  Command c;
  c.kind = K::stream_gaze;
  c.azimuth_rad = 0.3;
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(loop.ctl.handle(c, 0).code, Result::ok);
    loop.run(300);
    ASSERT_EQ(loop.ctl.mode(), Mode::tracking);
  }
  EXPECT_EQ(loop.command(K::stream_no_target).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  loop.cycle();
  EXPECT_EQ(loop.ctl.telemetry().hold, HoldReason::no_target);
}

TEST(Watchdog, ClientLivelinessLostHolds) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  ASSERT_EQ(loop.joint({1.0, 0.0, 0.0}).code, Result::ok);
  loop.run(100);
  loop.command(K::client_lost);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  loop.cycle();
  EXPECT_EQ(loop.ctl.telemetry().hold, HoldReason::client_lost);
}

TEST(Watchdog, FeedbackTimeoutFaultsInThreeCyclesOutputsOff) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  ASSERT_EQ(loop.joint({0.3, 0.1, 0.0}).code, Result::ok);
  loop.run(100);
  loop.drives.drop_feedback(kMotorB, true);
  loop.cycle();
  loop.cycle();
  EXPECT_EQ(loop.ctl.mode(), Mode::tracking);  // 2 missing: not yet
  EXPECT_FALSE(outputs_off(loop.last));
  loop.cycle();                                // 3rd missing cycle
  EXPECT_EQ(loop.ctl.mode(), Mode::fault);
  EXPECT_TRUE(outputs_off(loop.last));
  ASSERT_EQ(loop.ctl.telemetry().fault_count, 1);
  EXPECT_EQ(loop.ctl.telemetry().faults[0].code, FaultCode::feedback_timeout);
  EXPECT_EQ(loop.ctl.telemetry().faults[0].index, kMotorB);
  EXPECT_EQ(describe(loop.ctl.telemetry().faults[0]), "drive B: no feedback for 3 cycles");
  EXPECT_FALSE(loop.ctl.homed());
  // Reset refused while the cause is present, accepted once it is gone.
  EXPECT_EQ(loop.command(K::reset_fault).code, Result::rejected_state);
  loop.drives.drop_feedback(kMotorB, false);
  loop.cycle();
  EXPECT_EQ(loop.command(K::reset_fault).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::disabled);
  EXPECT_EQ(loop.command(K::enable).code, Result::ok);  // position lost: holds, but ...
  EXPECT_EQ(loop.joint({0.1, 0.0, 0.0}).code, Result::rejected_state);  // ... home again before targets
}

TEST(Watchdog, CorruptFramesBeyondBudgetFault) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  const auto& w = loop.ctl.config().watchdog;
  loop.drives.corrupt_feedback(kMotorA, 1);  // one bad frame per cycle (feedback still arrives)
  int cycles = 0;
  while (loop.ctl.mode() == Mode::ready && cycles < 100) {
    loop.cycle();
    ++cycles;
  }
  EXPECT_EQ(loop.ctl.mode(), Mode::fault);
  EXPECT_EQ(cycles, static_cast<int>(std::floor(w.e2e_budget_frames / (1.0 - w.e2e_leak_per_cycle))) + 1);
  EXPECT_EQ(loop.ctl.telemetry().faults[0].code, FaultCode::e2e_errors);
  EXPECT_TRUE(outputs_off(loop.last));
}

TEST(Watchdog, LongCorruptBurstDelaysTheResetOnlyByOneFrameOfLeak) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  const auto& w = loop.ctl.config().watchdog;
  loop.drives.corrupt_feedback(kMotorA, 1);
  for (int i = 0; i < 2000; ++i) loop.cycle();  // a burst far beyond the budget
  ASSERT_EQ(loop.ctl.mode(), Mode::fault);
  loop.drives.corrupt_feedback(kMotorA, 0);
  int cycles = 0;
  while (loop.command(K::reset_fault).code != Result::ok && cycles < 10000) {
    loop.cycle();
    ++cycles;
  }
  EXPECT_EQ(loop.ctl.mode(), Mode::disabled);
  // One frame over the budget at most, leaking e2e_leak_per_cycle: 1 / leak cycles (+1 rounding).
  EXPECT_LE(cycles, static_cast<int>(std::ceil(1.0 / w.e2e_leak_per_cycle)) + 1);
  EXPECT_GE(cycles, 1);
}

TEST(Watchdog, OccasionalCorruptFramesAreTolerated) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  for (int i = 0; i < 5000; ++i) {
    loop.drives.corrupt_feedback(kMotorA, i % 200 == 0 ? 1 : 0);
    loop.cycle();
  }
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
}

TEST(Watchdog, EncoderJumpFaultsInTheSameCycle) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  loop.drives.encoder_jump(kMotorYaw, 20000);
  loop.cycle();
  EXPECT_EQ(loop.ctl.mode(), Mode::fault);
  EXPECT_TRUE(outputs_off(loop.last));
  EXPECT_EQ(loop.ctl.telemetry().faults[0].code, FaultCode::encoder_jump);
  EXPECT_FALSE(loop.ctl.homed());
}

TEST(Watchdog, EstopStopsAtOnceAndNeedsReleaseAndReset) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  ASSERT_EQ(loop.joint({0.5, 0.0, 0.0}).code, Result::ok);
  loop.run(200);
  loop.drives.set_estop_line(true);
  loop.cycle();
  EXPECT_EQ(loop.ctl.mode(), Mode::estop);
  EXPECT_TRUE(outputs_off(loop.last));
  EXPECT_EQ(loop.command(K::reset_fault).code, Result::rejected_state);
  EXPECT_EQ(loop.command(K::enable).code, Result::rejected_state);
  loop.drives.set_estop_line(false);
  loop.cycle();
  EXPECT_EQ(loop.ctl.mode(), Mode::estop);  // released, still latched
  EXPECT_EQ(loop.command(K::reset_fault).code, Result::ok);
  EXPECT_EQ(loop.ctl.mode(), Mode::disabled);
  loop.run(5);
  EXPECT_EQ(loop.command(K::enable).code, Result::ok);
  loop.run(10);
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
}

}  // namespace
}  // namespace panohead::neck
