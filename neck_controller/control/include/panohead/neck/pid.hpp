#pragma once
// One motor's PID position loop (SPEC §4), on the gear output angle φ (radians) → drive voltage.
//
//   e  = φ_ref − φ
//   P  = kp · e
//   I ← I + ki · e · dt, except while saturated in the direction it would charge (clamping); while
//        saturated, I bleeds toward 0 by kaw · (u − u_sat) · dt (back-calculation, never past 0);
//        always |I| ≤ integral_limit_v
//   D  = kd · (ω_ref − ω_f),  ω_f ← ω_f + α (Δφ/dt − ω_f),  α = dt / (dt + 1/(2π f_c))
//        (derivative on measurement through a first-order low-pass — no kick on set-point steps;
//        ω_ref is the trajectory generator's velocity, bounded and continuous, so the damping does
//        not drag against planned motion; pass 0 for pure derivative on measurement)
//   u  = P + I + D + ff,   u_sat = clamp(u, ±output_limit_v)
// ff is the caller's feed-forward (velocity Ke·N·ω_ref, gravity), in volts.
#include <string>

namespace panohead::neck {

struct PidGains {
  double kp_v_per_rad = 0.0;
  double ki_v_per_rad_s = 0.0;
  double kd_v_s_per_rad = 0.0;
  double d_cutoff_hz = 100.0;       // derivative low-pass cut-off, < Nyquist
  double output_limit_v = 24.0;     // (0, 24]
  double integral_limit_v = 6.0;    // [0, output_limit_v]
  double kaw_per_s = 0.0;           // back-calculation gain, [0, 1/dt]
};

// Returns "" or the first problem: non-finite or negative gains, cut-off not below Nyquist,
// output limit outside (0, 24] V, integral limit above the output limit, kaw·dt > 1 (unstable).
std::string validate(const PidGains& g, double period_s);

struct PidState {
  double integral_v = 0.0;
  double speed_filtered_rad_s = 0.0;  // low-passed dφ/dt (the D term's input)
  double last_measured_rad = 0.0;
  bool primed = false;
  double output_v = 0.0;              // last saturated output
  bool saturated = false;
};

// One update; dt_s > 0. Pure: no I/O, no allocation.
double pid_update(const PidGains& g, PidState& s, double setpoint_rad, double setpoint_speed_rad_s, double measured_rad,
                  double ff_v, double dt_s);

// Bumpless re-arm at the current measurement (integral and filter cleared).
void pid_reset(PidState& s, double measured_rad);

}  // namespace panohead::neck
