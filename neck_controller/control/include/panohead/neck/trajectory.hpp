#pragma once
// Online jerk-, acceleration- and rate-limited set-point generator, one per joint (SPEC §4:
// "natural tracking"). Each period it picks one constant jerk j for the next period:
//
//  1. Desired jerk from a cascade whose linear part has a triple pole at −ω (critically damped, no
//     overshoot from rest):  v_ref = clamp(ω/3 · (g − p), ±V),  a_ref = ω · (v_ref − v),
//     j_des = 3ω · (a_ref − a).
//  2. j is clamped into the interval of jerks that keep every limit, by construction:
//       |j| ≤ J;  |a + j·dt| ≤ A;
//       velocity: v' + b(a') ≤ V and v' − b(−a') ≥ −V, with b(a) the exact velocity gained while
//       braking the acceleration a to 0 at −J per period (discrete sum, so braking is always
//       feasible: the invariant is preserved exactly by the braking jerk);
//       position: p' + d↑(v', a') ≤ P↑ and p' − d↓(v', a') ≥ P↓, with d the continuous-time
//       time-optimal stopping distance under (A, J) plus one period of travel as discretisation
//       margin. P↑ = min(max_rad, g) when approaching g from below (likewise P↓), so a step never
//       overshoots its target, and the soft limits [min_rad, max_rad] are never crossed.
//     The four conditions are monotonic in j, so the interval ends come from bisection (skipped
//     when j_des already satisfies all of them).
// Guaranteed at every sample: |j| ≤ J, |a| ≤ A, |v| ≤ V (tests check it against random targets);
// no overshoot of a step target from rest (tests: ≤ 1e-9 rad); position within [min_rad, max_rad]
// up to O(J·dt³) when a target stream forces conflicting constraints (tests measure ≤ 2 µrad
// over 400 random streams, a twentieth of a pitch encoder count). Pure: no I/O, no allocation, dt passed in at configure().
#include <string>

namespace panohead::neck {

struct AxisLimits {
  double max_speed_rad_s = 1.0;
  double max_accel_rad_s2 = 10.0;
  double max_jerk_rad_s3 = 100.0;
  double min_rad = -1.0;  // soft limits the set-point never leaves
  double max_rad = 1.0;
};

// Returns "" or the first problem (non-finite or ≤ 0 limits, min ≥ max, ω·dt outside (0, 0.1]).
std::string validate(const AxisLimits& l, double omega_rad_s, double dt_s);

struct AxisState {
  double p_rad = 0.0;
  double v_rad_s = 0.0;
  double a_rad_s2 = 0.0;
};

// Continuous-time distance travelled in +direction before the motion (v, a) can be stopped
// (v = a = 0) with |a| ≤ A, |j| ≤ J; 0 when it is not moving toward +. Exposed for tests.
double stopping_distance_up(double v, double a, double max_accel, double max_jerk);
// Exact velocity gained while braking a ≥ 0 to 0 with jerk −J per period dt (discrete).
double braking_velocity_gain(double a, double max_jerk, double dt);

class AxisTrajectory {
 public:
  enum class Mode : unsigned char { position, hold };
  // limits must pass validate().
  void configure(const AxisLimits& l, double omega_rad_s, double dt_s);
  // At rest at p. A p outside [min_rad, max_rad] (a head pushed past its soft limit while off) is
  // kept: the generator then never moves further out and returns inside at its limits.
  void reset(double p_rad);
  // New position target, clamped into [min_rad, max_rad]; speed_rad_s in (0, max] lowers the
  // speed limit for this move (0 or out of range: the configured maximum).
  void set_target(double g_rad, double speed_rad_s = 0.0);
  // Decelerate to rest at the jerk/accel limits' pace, then hold there.
  void hold();
  void step();

  const AxisState& state() const { return s_; }
  double target() const { return target_; }
  double last_jerk() const { return jerk_; }
  Mode mode() const { return mode_; }
  const AxisLimits& limits() const { return l_; }
  bool at_rest() const;

 private:
  bool upper_ok(double j, double p_hi) const;
  bool lower_ok(double j, double p_lo) const;
  AxisLimits l_{};
  double omega_ = 10.0, dt_ = 1e-3;
  AxisState s_{};
  double target_ = 0.0;
  double jerk_ = 0.0;
  double speed_ = 1.0;  // speed limit of the current move
  Mode mode_ = Mode::position;
};

}  // namespace panohead::neck
