// PID: gain validation, derivative on measurement with its low-pass, saturation, anti-windup,
// and disturbance rejection on a simple first-order motor model.
#include "panohead/neck/pid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace panohead::neck {
namespace {

constexpr double kDt = 1e-3;

PidGains base_gains() {
  PidGains g;
  g.kp_v_per_rad = 100.0;
  g.ki_v_per_rad_s = 500.0;
  g.kd_v_s_per_rad = 2.0;
  g.d_cutoff_hz = 100.0;
  g.output_limit_v = 24.0;
  g.integral_limit_v = 6.0;
  g.kaw_per_s = 50.0;
  return g;
}

TEST(PidValidate, AcceptsSaneGainsAndNamesEachProblem) {
  EXPECT_EQ(validate(base_gains(), kDt), "");
  auto bad = [](auto mutate) {
    PidGains g = base_gains();
    mutate(g);
    return validate(g, kDt);
  };
  EXPECT_NE(bad([](PidGains& g) { g.kp_v_per_rad = -1; }).find("kp"), std::string::npos);
  EXPECT_NE(bad([](PidGains& g) { g.ki_v_per_rad_s = std::numeric_limits<double>::infinity(); }).find("ki"), std::string::npos);
  EXPECT_NE(bad([](PidGains& g) { g.kd_v_s_per_rad = std::nan(""); }).find("kd"), std::string::npos);
  EXPECT_NE(bad([](PidGains& g) { g.d_cutoff_hz = 500.0; }).find("Nyquist"), std::string::npos);  // = Nyquist at 1 kHz
  EXPECT_NE(bad([](PidGains& g) { g.d_cutoff_hz = 0.0; }).find("d_cutoff"), std::string::npos);
  EXPECT_NE(bad([](PidGains& g) { g.output_limit_v = 30.0; }).find("output_limit"), std::string::npos);
  EXPECT_NE(bad([](PidGains& g) { g.integral_limit_v = 25.0; }).find("integral_limit"), std::string::npos);
  EXPECT_NE(bad([](PidGains& g) { g.kaw_per_s = 2000.0; }).find("kaw"), std::string::npos);
  EXPECT_FALSE(validate(base_gains(), 0.0).empty());
}

TEST(Pid, ProportionalOnly) {
  PidGains g{};
  g.kp_v_per_rad = 10.0;
  PidState s;
  EXPECT_DOUBLE_EQ(pid_update(g, s, 0.5, 0.0, 0.25, 0.0, kDt), 2.5);
  EXPECT_DOUBLE_EQ(pid_update(g, s, 0.5, 0.0, 0.25, 1.0, kDt), 3.5);  // feed-forward adds
}

TEST(Pid, DerivativeOnMeasurementHasNoSetpointKick) {
  PidGains g = base_gains();
  g.ki_v_per_rad_s = 0.0;
  PidState s;
  pid_update(g, s, 0.0, 0.0, 0.0, 0.0, kDt);
  // Set-point step of 0.1 rad with the measurement still: only P acts.
  EXPECT_NEAR(pid_update(g, s, 0.1, 0.0, 0.0, 0.0, kDt), g.kp_v_per_rad * 0.1, 1e-12);
}

TEST(Pid, DerivativeLowPassConvergesToSpeedAndFiltersSteps) {
  PidGains g{};
  g.kd_v_s_per_rad = 1.0;
  g.d_cutoff_hz = 20.0;
  PidState s;
  const double speed = 2.0;
  double out = 0.0;
  for (int i = 0; i <= 1000; ++i) out = pid_update(g, s, 0.0, 0.0, speed * i * kDt, 0.0, kDt);
  EXPECT_NEAR(out, -g.kd_v_s_per_rad * speed, 1e-6);  // after 1 s ≫ 1/(2π·20 Hz)

  // A single-sample measurement jump of 1 mrad (raw derivative 1 rad/s) is attenuated by α.
  PidState t;
  pid_update(g, t, 0.0, 0.0, 0.0, 0.0, kDt);
  const double first = pid_update(g, t, 0.0, 0.0, 1e-3, 0.0, kDt);
  const double alpha = kDt / (kDt + 1.0 / (2.0 * 3.14159265358979323846 * 20.0));
  EXPECT_NEAR(first, -alpha * 1.0, 1e-12);
  EXPECT_LT(std::fabs(first), 0.2);
}

TEST(Pid, DampingActsOnSpeedErrorAgainstTheTrajectory) {
  PidGains g{};
  g.kd_v_s_per_rad = 1.0;
  g.d_cutoff_hz = 20.0;
  PidState s;
  double out = 1.0;
  // Measured motion at exactly the trajectory's speed: no damping voltage.
  for (int i = 0; i <= 1000; ++i) out = pid_update(g, s, 0.0, 2.0, 2.0 * i * kDt, 0.0, kDt);
  EXPECT_NEAR(out, 0.0, 1e-6);
}

TEST(Pid, OutputSaturatesAndIntegralDoesNotWindUp) {
  PidGains g = base_gains();
  PidState s;
  // Huge error for 2 s: output pinned at +24 V, integral must not charge past where it was.
  for (int i = 0; i < 2000; ++i) {
    const double u = pid_update(g, s, 10.0, 0.0, 0.0, 0.0, kDt);
    ASSERT_LE(u, g.output_limit_v);
    ASSERT_TRUE(s.saturated);
  }
  EXPECT_LE(std::fabs(s.integral_v), 1e-9);
  // Error reverses slightly: the output leaves saturation at once (no stored integral to unwind).
  const double u = pid_update(g, s, -0.01, 0.0, 0.0, 0.0, kDt);
  EXPECT_LT(u, 0.0);
}

TEST(Pid, StoredIntegralBleedsOffWhileSaturated) {
  PidGains g = base_gains();
  PidState s;
  for (int i = 0; i < 3000; ++i) pid_update(g, s, 0.001, 0.0, 0.0, 0.0, kDt);  // charge below saturation
  const double charged = s.integral_v;
  ASSERT_GT(charged, 1.0);
  for (int i = 0; i < 200; ++i) pid_update(g, s, 1.0, 0.0, 0.0, 0.0, kDt);  // saturate high
  EXPECT_LT(s.integral_v, charged * 0.5);  // bled at kaw = 50/s for 0.2 s
  EXPECT_GE(s.integral_v, 0.0);            // never driven past zero
}

TEST(Pid, IntegralClampedToItsLimit) {
  PidGains g = base_gains();
  g.kp_v_per_rad = 0.0;
  g.kd_v_s_per_rad = 0.0;
  PidState s;
  for (int i = 0; i < 100000; ++i) pid_update(g, s, 0.01, 0.0, 0.0, 0.0, kDt);
  EXPECT_NEAR(s.integral_v, g.integral_limit_v, 1e-12);
}

TEST(Pid, RejectsConstantDisturbanceOnMotorModel) {
  // Gear-output motor model: ω̇ = (k·u − ω)/τ − dist, φ̇ = ω; the integral must remove the offset.
  PidGains g = base_gains();
  PidState s;
  double phi = 0.0, omega = 0.0;
  const double k_rad_s_per_v = 0.5, tau_s = 0.02, dist_rad_s2 = 20.0;
  for (int i = 0; i < 5000; ++i) {
    const double u = pid_update(g, s, 0.2, 0.0, phi, 0.0, kDt);
    omega += kDt * ((k_rad_s_per_v * u - omega) / tau_s - dist_rad_s2);
    phi += kDt * omega;
  }
  EXPECT_NEAR(phi, 0.2, 1e-5);
  EXPECT_GT(s.integral_v, 0.5);  // the integral carries the disturbance
}

}  // namespace
}  // namespace panohead::neck
