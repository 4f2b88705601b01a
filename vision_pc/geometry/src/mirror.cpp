#include "panohead/geometry/mirror.hpp"

#include <cmath>

namespace panohead::geometry {

double Mirror::e_m() const { return std::sqrt(a_m * a_m + b_m * b_m); }
double Mirror::c_m() const { return 2.0 * e_m(); }
double Mirror::z_of_r(double r_m) const { return a_m * std::sqrt(1.0 + (r_m * r_m) / (b_m * b_m)); }
double Mirror::slope(double r_m) const { return a_m * a_m * r_m / (b_m * b_m * z_of_r(r_m)); }

Eigen::Vector3d Mirror::normal(const Eigen::Vector3d& m) const {
  // Gradient of z'²/a² − r²/b² points into the concave side (toward F); negate for the outside.
  const Eigen::Vector3d g(-m.x() / (b_m * b_m), -m.y() / (b_m * b_m), m.z() / (a_m * a_m));
  return -g.normalized();
}

double Mirror::xi() const {
  const double e = e_m();
  return 2.0 * a_m * e / (e * e + a_m * a_m);
}

double Mirror::eta() const {
  const double e = e_m();
  return b_m * b_m / (e * e + a_m * a_m);
}

double Mirror::elevation_at_r(double r_m) const { return std::atan2(z_of_r(r_m) - e_m(), r_m); }

Eigen::Vector3d reflect(const Eigen::Vector3d& d, const Eigen::Vector3d& n) { return d - 2.0 * d.dot(n) * n; }

double profile_slope(double r_m, double z_m, double c_m) {
  const double b = 4.0 * r_m * r_m + c_m * c_m - 4.0 * z_m * z_m;
  const double s = std::sqrt(b * b + 64.0 * r_m * r_m * z_m * z_m);
  const double den = b + s;
  return den > 0.0 ? 8.0 * r_m * z_m / den : 0.0;
}

double integrate_profile(double c_m, double r0_m, double z0_m, double r1_m, int steps) {
  const double h = (r1_m - r0_m) / steps;
  double r = r0_m, z = z0_m;
  for (int i = 0; i < steps; ++i) {
    const double k1 = profile_slope(r, z, c_m);
    const double k2 = profile_slope(r + 0.5 * h, z + 0.5 * h * k1, c_m);
    const double k3 = profile_slope(r + 0.5 * h, z + 0.5 * h * k2, c_m);
    const double k4 = profile_slope(r + h, z + h * k3, c_m);
    z += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    r = r0_m + (i + 1) * h;
  }
  return z;
}

}  // namespace panohead::geometry
