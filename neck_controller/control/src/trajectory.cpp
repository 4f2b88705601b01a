#include "panohead/neck/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace panohead::neck {

namespace {

struct Kin {
  double p, v, a;
};

// Exact constant-jerk motion over t.
Kin advance(Kin s, double j, double t) {
  return {s.p + s.v * t + s.a * t * t / 2.0 + j * t * t * t / 6.0, s.v + s.a * t + j * t * t / 2.0, s.a + j * t};
}

bool pos_finite(double x) { return std::isfinite(x) && x > 0.0; }

constexpr int kBisections = 40;

}  // namespace

std::string validate(const AxisLimits& l, double omega_rad_s, double dt_s) {
  if (!pos_finite(l.max_speed_rad_s)) return "max speed must be finite and > 0";
  if (!pos_finite(l.max_accel_rad_s2)) return "max acceleration must be finite and > 0";
  if (!pos_finite(l.max_jerk_rad_s3)) return "max jerk must be finite and > 0";
  if (!(std::isfinite(l.min_rad) && std::isfinite(l.max_rad) && l.min_rad < l.max_rad))
    return "soft limits must be finite with min < max";
  if (!pos_finite(dt_s)) return "period must be finite and > 0";
  if (!pos_finite(omega_rad_s) || omega_rad_s * dt_s > 0.1)
    return "trajectory bandwidth must be > 0 with omega * period <= 0.1 (discrete stability)";
  return {};
}

double stopping_distance_up(double v, double a, double A, double J) {
  const double vz = v + a * std::fabs(a) / (2.0 * J);  // velocity once a is ramped to 0 at max jerk
  if (vz < 0.0) {
    if (v <= 0.0) return 0.0;
    // v > 0, a < 0: already decelerating hard enough; v reaches 0 while a ramps up at +J.
    const double disc = std::max(0.0, a * a - 2.0 * J * v);
    const double t = (-a - std::sqrt(disc)) / J;
    return v * t + a * t * t / 2.0 + J * t * t * t / 6.0;
  }
  double ap = std::sqrt(J * v + a * a / 2.0);  // peak deceleration of the triangular profile
  double t2 = 0.0;
  if (ap > A) {
    ap = A;
    t2 = (v + a * a / (2.0 * J) - A * A / J) / A;
  }
  Kin s{0.0, v, a};
  s = advance(s, -J, (a + ap) / J);
  s = advance(s, 0.0, std::max(0.0, t2));
  s = advance(s, +J, ap / J);
  return std::max(0.0, s.p);
}

double braking_velocity_gain(double a, double J, double dt) {
  if (a <= 0.0) return 0.0;
  const double d = J * dt;
  const double m = std::floor(a / d);
  return dt * (a / 2.0 + m * a - d * m * (m + 1.0) / 2.0);
}

void AxisTrajectory::configure(const AxisLimits& l, double omega_rad_s, double dt_s) {
  l_ = l;
  omega_ = omega_rad_s;
  dt_ = dt_s;
  reset(s_.p_rad);
}

void AxisTrajectory::reset(double p_rad) {
  s_ = {p_rad, 0.0, 0.0};
  target_ = std::clamp(p_rad, l_.min_rad, l_.max_rad);
  speed_ = l_.max_speed_rad_s;
  jerk_ = 0.0;
  mode_ = Mode::position;
}

void AxisTrajectory::set_target(double g_rad, double speed_rad_s) {
  target_ = std::clamp(g_rad, l_.min_rad, l_.max_rad);
  speed_ = (speed_rad_s > 0.0 && speed_rad_s < l_.max_speed_rad_s) ? speed_rad_s : l_.max_speed_rad_s;
  mode_ = Mode::position;
}

void AxisTrajectory::hold() { mode_ = Mode::hold; }

bool AxisTrajectory::at_rest() const { return s_.v_rad_s == 0.0 && s_.a_rad_s2 == 0.0; }

// Next state for jerk j satisfies the + side velocity and position invariants.
bool AxisTrajectory::upper_ok(double j, double p_hi) const {
  const Kin n = advance({s_.p_rad, s_.v_rad_s, s_.a_rad_s2}, j, dt_);
  if (n.v + braking_velocity_gain(n.a, l_.max_jerk_rad_s3, dt_) > speed_) return false;
  const double margin = std::max(0.0, n.v) * dt_;
  return n.p + stopping_distance_up(n.v, n.a, l_.max_accel_rad_s2, l_.max_jerk_rad_s3) + margin <= p_hi;
}

bool AxisTrajectory::lower_ok(double j, double p_lo) const {
  const Kin n = advance({s_.p_rad, s_.v_rad_s, s_.a_rad_s2}, j, dt_);
  if (n.v - braking_velocity_gain(-n.a, l_.max_jerk_rad_s3, dt_) < -speed_) return false;
  const double margin = std::max(0.0, -n.v) * dt_;
  return n.p - stopping_distance_up(-n.v, -n.a, l_.max_accel_rad_s2, l_.max_jerk_rad_s3) - margin >= p_lo;
}

void AxisTrajectory::step() {
  const double V = speed_, A = l_.max_accel_rad_s2, J = l_.max_jerk_rad_s3;
  const double p = s_.p_rad, v = s_.v_rad_s, a = s_.a_rad_s2;

  if (mode_ == Mode::hold && std::fabs(v) < 1e-9 && std::fabs(a) < 1e-7) {
    target_ = p;  // came to rest: hold exactly here
    mode_ = Mode::position;
  }
  const double v_ref = mode_ == Mode::hold ? 0.0 : std::clamp(omega_ / 3.0 * (target_ - p), -V, V);
  const double a_ref = omega_ * (v_ref - v);
  const double j_des = 3.0 * omega_ * (a_ref - a);

  // Jerk and acceleration bounds: |j| ≤ J and |a + j dt| ≤ A (non-empty because |a| ≤ A).
  const double lo = std::max(-J, (-A - a) / dt_);
  const double hi = std::min(J, (A - a) / dt_);
  // Never further out than now (a start outside the limits returns inside, never leaves further).
  const double p_hi = std::max(p, (mode_ == Mode::position && target_ >= p) ? std::min(l_.max_rad, target_) : l_.max_rad);
  const double p_lo = std::min(p, (mode_ == Mode::position && target_ <= p) ? std::max(l_.min_rad, target_) : l_.min_rad);

  double j = std::clamp(j_des, lo, hi);
  if (!(upper_ok(j, p_hi) && lower_ok(j, p_lo))) {
    // Largest feasible jerk for the + side: upper_ok is monotonically decreasing in j.
    double ju = lo;
    if (upper_ok(hi, p_hi)) {
      ju = hi;
    } else if (upper_ok(lo, p_hi)) {
      double good = lo, bad = hi;
      for (int i = 0; i < kBisections; ++i) {
        const double mid = 0.5 * (good + bad);
        (upper_ok(mid, p_hi) ? good : bad) = mid;
      }
      ju = good;
    }
    double jl = hi;
    if (lower_ok(lo, p_lo)) {
      jl = lo;
    } else if (lower_ok(hi, p_lo)) {
      double good = hi, bad = lo;
      for (int i = 0; i < kBisections; ++i) {
        const double mid = 0.5 * (good + bad);
        (lower_ok(mid, p_lo) ? good : bad) = mid;
      }
      jl = good;
    }
    if (jl <= ju) {
      j = std::clamp(j_des, jl, ju);
    } else {
      j = v >= 0.0 ? ju : jl;  // no jerk satisfies both sides: brake the side we move toward
    }
  }
  const Kin n = advance({p, v, a}, j, dt_);
  // Exact clamps are no-ops by construction except for the last rounding bit.
  s_ = {n.p, std::clamp(n.v, -l_.max_speed_rad_s, l_.max_speed_rad_s), std::clamp(n.a, -A, A)};
  jerk_ = j;
  // Snap the exponential tail onto the target once it is far below any encoder resolution, so the
  // state never decays into denormals.
  if (mode_ == Mode::position && std::fabs(s_.p_rad - target_) < 1e-12 && std::fabs(s_.v_rad_s) < 1e-10 &&
      std::fabs(s_.a_rad_s2) < 1e-8) {
    s_.p_rad = target_;
    s_.v_rad_s = 0.0;
    s_.a_rad_s2 = 0.0;
  }
}

}  // namespace panohead::neck
