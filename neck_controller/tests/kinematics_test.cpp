// Counts → motor → joint conversions, the differential, and the 16-bit counter unwrap.
#include "panohead/neck/kinematics.hpp"

#include <gtest/gtest.h>

#include <random>

namespace panohead::neck {
namespace {

TEST(Kinematics, CountToAngleUsesGearRatioAndX4Counts) {
  GearConfig g;
  g.gear_ratio = {60.0, 138.0, 138.0};
  const Kinematics k(g);
  // 360° / (2000 · 138) = 0.0013°: the paper's resolution.
  EXPECT_NEAR(rad_to_deg(k.rad_per_count(kMotorA)), 0.0013043, 1e-6);
  const auto m = k.counts_to_motor({2000 * 60, 2000 * 138 / 4, -2000 * 138});
  EXPECT_NEAR(m[0], 2.0 * kPi, 1e-12);
  EXPECT_NEAR(m[1], kPi / 2.0, 1e-12);
  EXPECT_NEAR(m[2], -2.0 * kPi, 1e-12);
  EXPECT_EQ(k.motor_to_counts(kMotorA, kPi / 2.0), 2000 * 138 / 4);
}

TEST(Kinematics, DifferentialMatchesSpecAndInvertsExactly) {
  // pitch = (φA + φB)/2, roll = (φA − φB)/2.
  const Vec3 j = Kinematics::motor_to_joint({0.1, 0.5, 0.1});
  EXPECT_DOUBLE_EQ(j[kYaw], 0.1);
  EXPECT_DOUBLE_EQ(j[kPitch], 0.3);
  EXPECT_DOUBLE_EQ(j[kRoll], 0.2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 q{u(rng), u(rng), u(rng)};
    const Vec3 back = Kinematics::motor_to_joint(Kinematics::joint_to_motor(q));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], q[k], 1e-15);
  }
}

TEST(Kinematics, TorqueMappingIsVirtualWorkConsistent) {
  // Power balance: τ_joint · δq == τ_output · δφ for any motion δq (δφ = joint_to_motor(δq)).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 100; ++i) {
    const Vec3 tau_joint{u(rng), u(rng), u(rng)};
    const Vec3 dq{u(rng), u(rng), u(rng)};
    const Vec3 tau_out = Kinematics::joint_torque_to_motor(tau_joint);
    const Vec3 dphi = Kinematics::joint_to_motor(dq);
    const double w_joint = tau_joint[0] * dq[0] + tau_joint[1] * dq[1] + tau_joint[2] * dq[2];
    const double w_out = tau_out[0] * dphi[0] + tau_out[1] * dphi[1] + tau_out[2] * dphi[2];
    EXPECT_NEAR(w_joint, w_out, 1e-12);
  }
}

TEST(Kinematics, ValidateRejectsBadGears) {
  GearConfig g;
  EXPECT_EQ(validate(g), "");
  g.gear_ratio[kMotorB] = 0.0;
  EXPECT_NE(validate(g).find("motor B"), std::string::npos);
  g.gear_ratio[kMotorB] = std::nan("");
  EXPECT_FALSE(validate(g).empty());
  g = GearConfig{};
  g.counts_per_rev = 0;
  EXPECT_FALSE(validate(g).empty());
}

TEST(CounterUnwrap, FollowsWrapInBothDirections) {
  CounterUnwrap u;
  EXPECT_EQ(u.update(65530), CounterUnwrap::Result::first);
  EXPECT_EQ(u.position(), 0);
  EXPECT_EQ(u.update(4), CounterUnwrap::Result::ok);  // +10 across 65535 → 0
  EXPECT_EQ(u.position(), 10);
  EXPECT_EQ(u.update(65534), CounterUnwrap::Result::ok);  // −6 back across 0
  EXPECT_EQ(u.position(), 4);
  // Many revolutions forward in 1000-count steps accumulate beyond 16 bits.
  std::uint16_t raw = 65534;
  for (int i = 0; i < 500; ++i) {
    raw = static_cast<std::uint16_t>(raw + 1000);
    ASSERT_EQ(u.update(raw), CounterUnwrap::Result::ok);
  }
  EXPECT_EQ(u.position(), 4 + 500 * 1000);
}

TEST(CounterUnwrap, JumpAboveThresholdIsAFaultAndLeavesPosition) {
  CounterUnwrap u(16384);
  u.update(100);
  EXPECT_EQ(u.update(100 + 16384), CounterUnwrap::Result::ok);  // exactly at the threshold: allowed
  EXPECT_EQ(u.position(), 16384);
  EXPECT_EQ(u.update(static_cast<std::uint16_t>(100 + 16384 + 16385)), CounterUnwrap::Result::jump);
  EXPECT_EQ(u.position(), 16384);
  EXPECT_EQ(u.update(static_cast<std::uint16_t>(100 + 16384 - 16385)), CounterUnwrap::Result::jump);
  EXPECT_EQ(u.position(), 16384);
  EXPECT_EQ(u.update(static_cast<std::uint16_t>(100 + 16384 - 5)), CounterUnwrap::Result::ok);
  EXPECT_EQ(u.position(), 16379);
}

TEST(CounterUnwrap, ResetRebasesAndNearbyUnwrapsLatch) {
  CounterUnwrap u;
  u.reset(-1000);
  u.update(65000);
  EXPECT_EQ(u.position(), -1000);
  u.update(65100);
  EXPECT_EQ(u.position(), -900);
  // A latch 200 counts further on, across the wrap, unwraps next to the current position.
  EXPECT_EQ(u.unwrap_nearby(static_cast<std::uint16_t>(65100 + 700)), -200);
  EXPECT_EQ(u.unwrap_nearby(64900), -1100);
}

}  // namespace
}  // namespace panohead::neck
