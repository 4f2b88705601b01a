#include "panohead/neck/pid.hpp"

#include <algorithm>
#include <cmath>

namespace panohead::neck {

namespace {
bool finite_nonneg(double x) { return std::isfinite(x) && x >= 0.0; }
}  // namespace

std::string validate(const PidGains& g, double period_s) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) return "period must be finite and > 0";
  if (!finite_nonneg(g.kp_v_per_rad)) return "kp_v_per_rad must be finite and >= 0";
  if (!finite_nonneg(g.ki_v_per_rad_s)) return "ki_v_per_rad_s must be finite and >= 0";
  if (!finite_nonneg(g.kd_v_s_per_rad)) return "kd_v_s_per_rad must be finite and >= 0";
  if (!finite_nonneg(g.kaw_per_s)) return "kaw_per_s must be finite and >= 0";
  const double nyquist_hz = 0.5 / period_s;
  if (!(std::isfinite(g.d_cutoff_hz) && g.d_cutoff_hz > 0.0 && g.d_cutoff_hz < nyquist_hz))
    return "d_cutoff_hz must be > 0 and below Nyquist (" + std::to_string(nyquist_hz) + " Hz)";
  if (!(std::isfinite(g.output_limit_v) && g.output_limit_v > 0.0 && g.output_limit_v <= 24.0))
    return "output_limit_v must be in (0, 24] V";
  if (!(finite_nonneg(g.integral_limit_v) && g.integral_limit_v <= g.output_limit_v))
    return "integral_limit_v must be in [0, output_limit_v]";
  if (g.kaw_per_s * period_s > 1.0) return "kaw_per_s * period must be <= 1 (back-calculation would overshoot)";
  return {};
}

double pid_update(const PidGains& g, PidState& s, double setpoint_rad, double setpoint_speed_rad_s, double measured_rad,
                  double ff_v, double dt_s) {
  if (!s.primed) pid_reset(s, measured_rad);
  const double error_rad = setpoint_rad - measured_rad;
  const double raw_speed = (measured_rad - s.last_measured_rad) / dt_s;
  s.last_measured_rad = measured_rad;
  const double alpha = dt_s / (dt_s + 1.0 / (2.0 * 3.14159265358979323846 * g.d_cutoff_hz));
  s.speed_filtered_rad_s += alpha * (raw_speed - s.speed_filtered_rad_s);

  const double unsat = g.kp_v_per_rad * error_rad + s.integral_v + g.kd_v_s_per_rad * (setpoint_speed_rad_s - s.speed_filtered_rad_s) + ff_v;
  const double out = std::clamp(unsat, -g.output_limit_v, g.output_limit_v);
  s.saturated = out != unsat;
  // Integrate after computing the output (the I term acts from the next cycle on). Anti-windup:
  // while saturated, the integral never charges further into the saturation (clamping), and what
  // it holds in that direction bleeds off at kaw (back-calculation), never past zero.
  double integral = s.integral_v;
  const double excess_v = unsat - out;  // > 0 saturated high, < 0 saturated low
  const double di = g.ki_v_per_rad_s * error_rad * dt_s;
  if (!(s.saturated && excess_v * di > 0.0)) integral += di;
  if (s.saturated && integral * excess_v > 0.0) {
    const double bled = integral - g.kaw_per_s * excess_v * dt_s;
    integral = bled * integral > 0.0 ? bled : 0.0;
  }
  s.integral_v = std::clamp(integral, -g.integral_limit_v, g.integral_limit_v);
  s.output_v = out;
  return out;
}

void pid_reset(PidState& s, double measured_rad) {
  s.integral_v = 0.0;
  s.speed_filtered_rad_s = 0.0;
  s.last_measured_rad = measured_rad;
  s.primed = true;
  s.output_v = 0.0;
  s.saturated = false;
}

}  // namespace panohead::neck
