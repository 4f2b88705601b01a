#pragma once
// Hyperbolic mirror of a central catadioptric camera (SPEC §2, corrected paper Eq. 1 and 7).
//
// Mirror local frame: z' along the mirror axis (up), origin midway between the two foci.
// Viewpoint F = (0, 0, +e) and camera pinhole P = (0, 0, −e) with e = c/2 = √(a² + b²).
// The mirror is the upper sheet z'²/a² − r²/b² = 1, z' > 0, r = √(x² + y²), for
// r_min ≤ r ≤ r_max (inside r_min the camera sees its own reflection; r_max is the rim).
// Units: metres. Pure maths, no I/O, no allocation.
#include <Eigen/Dense>

namespace panohead::geometry {

struct Mirror {
  double a_m = 0.030;
  double b_m = 0.020;
  double r_min_m = 0.005;
  double r_max_m = 0.030;

  double e_m() const;  // half the focal distance, √(a² + b²)
  double c_m() const;  // focal distance F–P, 2e
  // Height z'(r) of the upper sheet, a·√(1 + r²/b²).
  double z_of_r(double r_m) const;
  // Slope dz'/dr of the upper sheet, a² r / (b² z').
  double slope(double r_m) const;
  // Outward unit normal (pointing away from F, toward the world side) at a mirror point (local frame).
  Eigen::Vector3d normal(const Eigen::Vector3d& m_local) const;
  // Unified (Mei) model parameter ξ = d/√(d² + 4p²) with d = 2e, p = b²/(2a): equals 2ae/(e² + a²).
  double xi() const;
  // Scale η = b²/(e² + a²): normalised image coordinate = η · d_xy / (ξ − d_z) for a unit ray d
  // from F (see docs/geometry.md).
  double eta() const;
  // Elevation (rad, positive up) of the ray from F through the mirror point at radius r.
  double elevation_at_r(double r_m) const;
};

// Reflects direction `d` on a surface with unit normal `n` (law of reflection, d − 2(d·n)n).
Eigen::Vector3d reflect(const Eigen::Vector3d& d, const Eigen::Vector3d& n);

// Right-hand side of the corrected profile ODE (SPEC §2, Eq. 7) for foci at ±c/2:
//   4 r z z'² + (4r² + c² − 4z²) z' − 4 r z = 0,
// solved for the root z' that is the upper hyperbola sheet (z' → 0 as r → 0), in the cancellation-
// free form z' = 8 r z / (B + √(B² + 64 r² z²)), B = 4r² + c² − 4z².
double profile_slope(double r_m, double z_m, double c_m);

// Integrates the profile ODE with classical RK4 from (r0, z0) to r1 in `steps` equal steps.
// Returns z(r1). Pure, no allocation.
double integrate_profile(double c_m, double r0_m, double z0_m, double r1_m, int steps);

}  // namespace panohead::geometry
