// Trajectory generator: limits hold at every sample for random target streams (the guarantee),
// step targets are reached without overshoot, soft limits are never crossed, hold decelerates.
#include "panohead/neck/trajectory.hpp"
#include "panohead/neck/types.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace panohead::neck {
namespace {

constexpr double kDt = 1e-3;
constexpr double kTol = 1e-9;  // rounding tolerance on the exact limits
// Position bounds come from a continuous-time stopping distance applied in discrete time: when a
// random target stream leaves no jerk that satisfies both sides, the residue is O(J·dt³) (≈1 µrad
// here, a twentieth of a pitch encoder count). Measured, not assumed.
constexpr double kPosTol = 2e-6;

AxisLimits pitch_like() {
  AxisLimits l;
  l.max_speed_rad_s = 3.0;
  l.max_accel_rad_s2 = 30.0;
  l.max_jerk_rad_s3 = 600.0;
  l.min_rad = deg_to_rad(-38.0);
  l.max_rad = deg_to_rad(38.0);
  return l;
}

struct Recorder {
  double max_jerk = 0, max_accel = 0, max_speed = 0, min_p = 1e9, max_p = -1e9;
  void record(const AxisTrajectory& t) {
    const auto& s = t.state();
    max_jerk = std::max(max_jerk, std::fabs(t.last_jerk()));
    max_accel = std::max(max_accel, std::fabs(s.a_rad_s2));
    max_speed = std::max(max_speed, std::fabs(s.v_rad_s));
    min_p = std::min(min_p, s.p_rad);
    max_p = std::max(max_p, s.p_rad);
  }
};

TEST(TrajectoryMath, StoppingDistanceMatchesClosedFormFromConstantSpeed) {
  const double A = 10.0, J = 100.0;
  // Triangular braking (v ≤ A²/J): d = v·sqrt(v/J).
  EXPECT_NEAR(stopping_distance_up(0.5, 0.0, A, J), 0.5 * std::sqrt(0.5 / J), 1e-12);
  // Trapezoidal braking (v > A²/J): d = v/2 · (v/A + A/J).
  EXPECT_NEAR(stopping_distance_up(4.0, 0.0, A, J), 2.0 * (0.4 + 0.1), 1e-12);
  EXPECT_EQ(stopping_distance_up(-1.0, 0.0, A, J), 0.0);
  EXPECT_EQ(stopping_distance_up(0.0, 0.0, A, J), 0.0);
  // Monotonic in v and in a.
  double prev = 0.0;
  for (double v = 0.0; v < 5.0; v += 0.01) {
    const double d = stopping_distance_up(v, 1.0, A, J);
    EXPECT_GE(d, prev - 1e-15);
    prev = d;
  }
  prev = 0.0;
  for (double a = -A; a <= A; a += 0.05) {
    const double d = stopping_distance_up(0.5, a, A, J);
    EXPECT_GE(d, prev - 1e-15);
    prev = d;
  }
}

TEST(TrajectoryMath, BrakingVelocityGainIsTheDiscreteSum) {
  const double J = 100.0;
  for (double a : {0.0, 0.05, 0.1, 0.1234, 3.7, 10.0}) {
    double acc = a, gain = 0.0;
    while (acc > 0.0) {
      const double next = std::max(acc - J * kDt, 0.0);
      gain += kDt * (acc + next) / 2.0;
      acc = next;
    }
    EXPECT_NEAR(braking_velocity_gain(a, J, kDt), gain, 1e-12) << "a=" << a;
  }
}

TEST(Trajectory, ValidateRejectsBadLimits) {
  AxisLimits l = pitch_like();
  EXPECT_EQ(validate(l, 50.0, kDt), "");
  EXPECT_FALSE(validate(l, 200.0, kDt).empty());  // ω·dt > 0.1
  l.max_jerk_rad_s3 = 0.0;
  EXPECT_FALSE(validate(l, 50.0, kDt).empty());
  l = pitch_like();
  l.min_rad = l.max_rad;
  EXPECT_FALSE(validate(l, 50.0, kDt).empty());
  l = pitch_like();
  l.max_speed_rad_s = std::nan("");
  EXPECT_FALSE(validate(l, 50.0, kDt).empty());
}

class StepTest : public ::testing::TestWithParam<double> {};

TEST_P(StepTest, ReachesTargetWithoutOvershootWithinLimits) {
  const AxisLimits l = pitch_like();
  AxisTrajectory t;
  t.configure(l, 50.0, kDt);
  t.reset(0.0);
  t.set_target(GetParam());
  const double target = t.target();  // clamped into the soft limits
  Recorder r;
  int settled_at = -1;
  for (int i = 0; i < 10000; ++i) {
    t.step();
    r.record(t);
    // Never past the target on the far side.
    if (target > 0) {
      ASSERT_LE(t.state().p_rad, target + 1e-9) << "step " << i;
    } else {
      ASSERT_GE(t.state().p_rad, target - 1e-9) << "step " << i;
    }
    if (settled_at < 0 && std::fabs(t.state().p_rad - target) < 1e-6) settled_at = i;
  }
  EXPECT_LE(r.max_jerk, l.max_jerk_rad_s3 + kTol);
  EXPECT_LE(r.max_accel, l.max_accel_rad_s2 + kTol);
  EXPECT_LE(r.max_speed, l.max_speed_rad_s + kTol);
  EXPECT_NEAR(t.state().p_rad, target, 1e-9);
  EXPECT_GT(settled_at, 0);
  EXPECT_LT(settled_at, 2000) << "a step within the limits settles to 1 µrad in < 2 s";
}

INSTANTIATE_TEST_SUITE_P(Steps, StepTest, ::testing::Values(1e-4, -0.01, 0.05, 0.1745, -0.3, 0.6, -1.2, 1.3));

TEST(Trajectory, RandomTargetStreamsNeverBreakLimits) {
  std::mt19937 rng(2024);
  const AxisLimits l = pitch_like();
  std::uniform_real_distribution<double> where(-1.5, 1.5);  // includes targets beyond the soft limits
  std::uniform_int_distribution<int> hold_steps(1, 400);
  std::bernoulli_distribution hold_instead(0.1);
  for (int run = 0; run < 400; ++run) {
    AxisTrajectory t;
    t.configure(l, 50.0, kDt);
    t.reset(where(rng) * 0.4);  // start inside the soft limits
    Recorder r;
    for (int seg = 0; seg < 40; ++seg) {
      if (hold_instead(rng)) {
        t.hold();
      } else {
        t.set_target(where(rng));
      }
      const int n = hold_steps(rng);
      for (int i = 0; i < n; ++i) {
        t.step();
        r.record(t);
      }
    }
    EXPECT_LE(r.max_jerk, l.max_jerk_rad_s3 + kTol) << "run " << run;
    EXPECT_LE(r.max_accel, l.max_accel_rad_s2 + kTol) << "run " << run;
    EXPECT_LE(r.max_speed, l.max_speed_rad_s + kTol) << "run " << run;
    EXPECT_GE(r.min_p, l.min_rad - kPosTol) << "run " << run << " by " << (l.min_rad - r.min_p);
    EXPECT_LE(r.max_p, l.max_rad + kPosTol) << "run " << run << " by " << (r.max_p - l.max_rad);
  }
}

TEST(Trajectory, HoldDeceleratesToRestAndStays) {
  const AxisLimits l = pitch_like();
  AxisTrajectory t;
  t.configure(l, 50.0, kDt);
  t.reset(-0.6);
  t.set_target(0.6);
  for (int i = 0; i < 300; ++i) t.step();
  ASSERT_GT(t.state().v_rad_s, 1.0);
  t.hold();
  Recorder r;
  for (int i = 0; i < 2000; ++i) {
    t.step();
    r.record(t);
  }
  EXPECT_EQ(t.state().v_rad_s, 0.0);
  EXPECT_LT(t.state().p_rad, 0.6);  // stopped short of the old target
  const double p = t.state().p_rad;
  for (int i = 0; i < 100; ++i) t.step();
  EXPECT_EQ(t.state().p_rad, p);
  EXPECT_LE(r.max_jerk, l.max_jerk_rad_s3 + kTol);
}

TEST(Trajectory, TargetsOutsideSoftLimitsAreClamped) {
  AxisTrajectory t;
  t.configure(pitch_like(), 50.0, kDt);
  t.reset(0.0);
  t.set_target(-100.0);
  EXPECT_DOUBLE_EQ(t.target(), pitch_like().min_rad);
  t.set_target(100.0);
  EXPECT_DOUBLE_EQ(t.target(), pitch_like().max_rad);
}

TEST(Trajectory, StartOutsideSoftLimitReturnsInsideNeverFurtherOut) {
  const AxisLimits l = pitch_like();
  AxisTrajectory t;
  t.configure(l, 50.0, kDt);
  t.reset(l.max_rad + 0.02);  // pushed past the soft limit while disabled
  EXPECT_DOUBLE_EQ(t.state().p_rad, l.max_rad + 0.02);  // no set-point jump
  EXPECT_DOUBLE_EQ(t.target(), l.max_rad);
  Recorder r;
  for (int i = 0; i < 3000; ++i) {
    t.step();
    r.record(t);
  }
  EXPECT_LE(r.max_p, l.max_rad + 0.02);
  EXPECT_NEAR(t.state().p_rad, l.max_rad, 1e-9);
  EXPECT_LE(r.max_jerk, l.max_jerk_rad_s3 + kTol);
}

TEST(Trajectory, PerMoveSpeedLimitIsObeyed) {
  const AxisLimits l = pitch_like();
  AxisTrajectory t;
  t.configure(l, 50.0, kDt);
  t.reset(-0.5);
  t.set_target(0.5, 0.4);
  Recorder r;
  for (int i = 0; i < 4000; ++i) {
    t.step();
    r.record(t);
  }
  EXPECT_LE(r.max_speed, 0.4 + kTol);
  EXPECT_GT(r.max_speed, 0.39);
  EXPECT_NEAR(t.state().p_rad, 0.5, 1e-9);
}

}  // namespace
}  // namespace panohead::neck
