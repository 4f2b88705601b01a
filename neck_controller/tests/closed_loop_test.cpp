// Closed loop against sim_motor's plant model: homing, step responses (SPEC acceptance: overshoot
// ≤ 2 %, steady-state error ≤ 2 counts, settling as the trajectory planned), soft limits on the
// ground truth, hard-stop homing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "closed_loop_fixture.hpp"

namespace panohead::neck {
namespace {

using testing::Loop;

TEST(ClosedLoop, HomingFindsYawFlagEdgeThenIndexAndReachesReady) {
  sim::PlantParams p = testing::plant_params();
  p.initial_joint_rad[kYaw] = deg_to_rad(-37.0);  // far beyond half a motor revolution (3°) of zero
  Loop loop(testing::fixture_config(), p);
  ASSERT_TRUE(loop.home_and_ready(20000)) << to_string(loop.ctl.mode());
  EXPECT_TRUE(loop.ctl.homed());
  loop.run(500);
  const Vec3 truth = loop.truth();
  const Vec3 q = loop.ctl.telemetry().position_rad;
  // The encoder is on the motor: the joint differs by up to half the gear backlash.
  EXPECT_NEAR(q[kYaw], truth[kYaw], p.motor[kYaw].backlash_rad / 2 + 1e-3);
  EXPECT_NEAR(truth[kYaw], 0.0, p.motor[kYaw].backlash_rad / 2 + 1e-3);
}

struct StepCase {
  int joint;
  double step_deg;
};

class StepResponse : public ::testing::TestWithParam<StepCase> {};

TEST_P(StepResponse, MeetsAcceptance) {
  const StepCase sc = GetParam();
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  loop.run(200);
  Vec3 target{0.0, 0.0, 0.0};
  target[sc.joint] = deg_to_rad(sc.step_deg);
  ASSERT_EQ(loop.joint(target).code, Result::ok);
  const double step = target[sc.joint];
  double max_meas = -1e9, max_truth = -1e9, max_sp = -1e9;
  int traj_settle = -1, meas_settle = -1;
  const double rpc = Kinematics(loop.ctl.config().gears).rad_per_count(sc.joint == kYaw ? kMotorYaw : kMotorA);
  const int cycles = 4000;
  for (int i = 0; i < cycles; ++i) {
    loop.cycle();
    const auto& t = loop.ctl.telemetry();
    max_meas = std::max(max_meas, t.position_rad[sc.joint]);
    max_truth = std::max(max_truth, loop.truth()[sc.joint]);
    max_sp = std::max(max_sp, t.setpoint_rad[sc.joint]);
    // Settled = within 2 encoder counts of the target for good (the trajectory's tail is exponential).
    const bool sp_in = std::fabs(t.setpoint_rad[sc.joint] - step) <= 2 * rpc;
    if (!sp_in) traj_settle = -1;
    if (sp_in && traj_settle < 0) traj_settle = i;
    const bool meas_in = std::fabs(t.position_rad[sc.joint] - step) <= 2 * rpc;
    if (!meas_in) meas_settle = -1;
    if (meas_in && meas_settle < 0) meas_settle = i;
  }
  ASSERT_EQ(loop.ctl.mode(), Mode::tracking);
  const double overshoot = (max_meas - step) / step;
  const double overshoot_truth = (max_truth - step) / step;
  const auto& t = loop.ctl.telemetry();
  // Steady state on the encoder (what the controller can see), per motor.
  double worst_counts = 0.0;
  const Vec3 phi_ref = Kinematics::joint_to_motor(t.setpoint_rad);
  const Vec3 phi = Kinematics::joint_to_motor(t.position_rad);
  for (int m = 0; m < kMotors; ++m) {
    const double r = Kinematics(loop.ctl.config().gears).rad_per_count(m);
    worst_counts = std::max(worst_counts, std::fabs(phi_ref[m] - phi[m]) / r);
  }
  std::printf("set-point overshoot %.4f %%\n", 100 * (max_sp - step) / step);
  std::printf("step %s %.0f deg: overshoot %.3f %% (truth %.3f %%), trajectory settled (2 counts) %.3f s, measured settled (2 counts) %.3f s, "
              "steady-state %.2f counts, truth error %.4f deg\n",
              joint_name(sc.joint), sc.step_deg, 100 * overshoot, 100 * overshoot_truth, traj_settle * 1e-3, meas_settle * 1e-3,
              worst_counts, rad_to_deg(loop.truth()[sc.joint] - step));
  EXPECT_LE(overshoot, 0.02);
  EXPECT_LE(worst_counts, 2.0);
  ASSERT_GT(traj_settle, 0);
  ASSERT_GT(meas_settle, 0);
  EXPECT_LE(meas_settle - traj_settle, 100) << "measured position settles within 0.1 s of the planned trajectory";
}

INSTANTIATE_TEST_SUITE_P(Acceptance, StepResponse,
                         ::testing::Values(StepCase{kPitch, 10.0}, StepCase{kRoll, 10.0}, StepCase{kYaw, 60.0}),
                         [](const ::testing::TestParamInfo<StepCase>& p) { return std::string(joint_name(p.param.joint)); });

TEST(ClosedLoop, GroundTruthNeverPastSoftLimitsForClampedTargets) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  const JointRange& r = loop.ctl.config().range;
  const Vec3 corners[] = {{r.max_rad[0], r.max_rad[1], 0.0}, {r.min_rad[0], r.min_rad[1], 0.0}, {0.0, 0.0, r.max_rad[2]},
                          {0.0, 0.0, r.min_rad[2]}};
  double worst_past = -1.0;
  int worst_joint = -1;
  for (const Vec3& c : corners) {
    ASSERT_EQ(loop.joint(c).code, Result::ok);
    for (int i = 0; i < 2500; ++i) {
      loop.cycle();
      const Vec3 truth = loop.truth();
      for (int j = 0; j < kJoints; ++j) {
        const double past = std::max(truth[j] - r.soft_max(j), r.soft_min(j) - truth[j]);
        if (past > worst_past) {
          worst_past = past;
          worst_joint = j;
        }
      }
    }
  }
  std::printf("worst ground-truth excursion beyond a soft limit: %.4f deg (%s)\n", rad_to_deg(worst_past), joint_name(worst_joint));
  EXPECT_LE(worst_past, deg_to_rad(0.2)) << "backlash and tracking error only";
  EXPECT_EQ(loop.ctl.mode(), Mode::tracking);
}

TEST(ClosedLoop, HardStopHomingFindsPitchAndRollZero) {
  ControllerConfig c = ControllerConfig::defaults();
  c.homing.pitch_roll = PitchRollHoming::hard_stop;
  sim::PlantParams p = testing::plant_params();
  p.initial_joint_rad = {0.0, deg_to_rad(7.0), deg_to_rad(-4.0)};  // unknown to the controller
  Loop loop(c, p);
  loop.run(1500);  // unpowered: the head falls onto its lower pitch stop
  ASSERT_LT(loop.truth()[kPitch], deg_to_rad(-39.0));
  const bool ok = loop.home_and_ready(40000);
  const auto& t = loop.ctl.telemetry();
  ASSERT_TRUE(ok) << to_string(loop.ctl.mode()) << " " << (t.fault_count ? describe(t.faults[0]) : "") << " at cycle " << t.cycle;
  loop.run(500);
  const Vec3 truth = loop.truth();
  EXPECT_NEAR(rad_to_deg(truth[kPitch]), 0.0, 0.3);
  EXPECT_NEAR(rad_to_deg(truth[kRoll]), 0.0, 0.3);
}

TEST(ClosedLoop, EnableRestingOnThePitchStopLiftsToTheSoftLimitWithoutFault) {
  // A head without brakes is powered up resting on its stop: the contact is closed before
  // ENABLE, which is no fault (only a contact closing while active is). READY's hold set-point is
  // clamped into the soft range like every target, so the trajectory lifts the head off the stop
  // to the soft limit (stop 40° − margin 2°), jerk-limited, and holds there.
  Loop loop;
  loop.run(1500);  // unpowered: the head falls onto its lower pitch stop
  const Vec3 rest = loop.truth();
  ASSERT_LT(rest[kPitch], deg_to_rad(-39.9));
  ASSERT_EQ(loop.command(Command::Kind::enable).code, Result::ok);
  const double soft_min = loop.ctl.config().range.soft_min(kPitch);
  double lowest = rest[kPitch], highest = rest[kPitch];
  for (int i = 0; i < 2000; ++i) {
    loop.cycle();
    lowest = std::min(lowest, loop.truth()[kPitch]);
    highest = std::max(highest, loop.truth()[kPitch]);
  }
  EXPECT_EQ(loop.ctl.mode(), Mode::ready);
  EXPECT_EQ(loop.ctl.telemetry().fault_count, 0);
  EXPECT_DOUBLE_EQ(loop.ctl.telemetry().target_rad[kPitch], soft_min);
  EXPECT_GT(lowest, rest[kPitch] - deg_to_rad(0.05)) << "not pushed into the stop";
  EXPECT_LT(highest, soft_min + deg_to_rad(0.2)) << "no overshoot past the soft limit";
  EXPECT_NEAR(loop.ctl.telemetry().position_rad[kPitch], soft_min, deg_to_rad(0.01));
}

TEST(ClosedLoop, LockedRotorIsAFollowingErrorFault) {
  Loop loop;
  ASSERT_TRUE(loop.home_and_ready());
  loop.drives.lock_rotor(kMotorA, true);
  ASSERT_EQ(loop.joint({0.0, deg_to_rad(30.0), 0.0}).code, Result::ok);
  loop.run(3000);
  EXPECT_EQ(loop.ctl.mode(), Mode::fault);
  ASSERT_GE(loop.ctl.telemetry().fault_count, 1);
  EXPECT_EQ(loop.ctl.telemetry().faults[0].code, FaultCode::following_error);
  EXPECT_FALSE(loop.last.enable[kMotorA]);
}

}  // namespace
}  // namespace panohead::neck
