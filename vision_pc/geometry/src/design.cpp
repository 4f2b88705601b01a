#include "panohead/geometry/design.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace panohead::geometry {

double image_radius_px(const Mirror& m, double focal_px, double el) {
  return focal_px * m.eta() * std::cos(el) / (m.xi() - std::sin(el));
}

double resolution_px2_per_sr(const Mirror& m, double focal_px, double el) {
  const double xi = m.xi(), eta = m.eta(), s = std::sin(el);
  const double d = xi - s;
  return focal_px * focal_px * eta * eta * (1.0 - xi * s) / (d * d * d);
}

MirrorDesign design_mirror(const MirrorDesignInput& in, int samples) {
  if (!(in.rim_radius_m > 0.0)) throw std::invalid_argument("rim radius must be positive");
  if (!(in.focal_px > 0.0)) throw std::invalid_argument("focal length must be positive");
  if (!(in.rim_image_radius_px > 0.0)) throw std::invalid_argument("rim image radius must be positive");
  if (!(std::abs(in.rim_elevation_rad) < 1.5)) throw std::invalid_argument("rim elevation must be within ±86°");
  const double r = in.rim_radius_m, t = std::tan(in.rim_elevation_rad);
  // Rim M = (R, z): imaged at ρ = f·R/(z + e) and seen from F at tan ε = (z − e)/R  ⇒  2e = R f/ρ − R tan ε.
  const double e = 0.5 * (r * in.focal_px / in.rim_image_radius_px - r * t);
  if (!(e > 0.0)) {
    throw std::invalid_argument("rim elevation too high for this focal length and rim image radius (no focus above the rim)");
  }
  const double z = e + r * t;
  // Focal property of the upper sheet: |M − P| − |M − F| = 2a.
  const double a = 0.5 * (std::hypot(r, z + e) - std::hypot(r, z - e));
  if (!(z > a) || !(a > 0.0) || !(a < e)) throw std::invalid_argument("no hyperbola through the rim with these constraints");
  MirrorDesign d;
  d.mirror.a_m = a;
  d.mirror.b_m = std::sqrt(e * e - a * a);
  d.mirror.r_max_m = r;
  d.mirror.r_min_m = in.r_min_m;
  if (!(in.r_min_m >= 0.0 && in.r_min_m < r)) throw std::invalid_argument("r_min must be in [0, rim radius)");
  d.elevation_min_rad = d.mirror.elevation_at_r(in.r_min_m);
  d.elevation_max_rad = d.mirror.elevation_at_r(r);
  for (int i = 0; i < samples; ++i) {
    const double f = samples > 1 ? static_cast<double>(i) / (samples - 1) : 0.0;
    const double el = d.elevation_min_rad + f * (d.elevation_max_rad - d.elevation_min_rad);
    // Mirror radius along the ray of elevation ε from F: s = b²/(a − e sin ε), r = s cos ε.
    const double s = d.mirror.b_m * d.mirror.b_m / (a - e * std::sin(el));
    d.curve.push_back({el, s * std::cos(el), image_radius_px(d.mirror, in.focal_px, el),
                       resolution_px2_per_sr(d.mirror, in.focal_px, el)});
  }
  return d;
}

}  // namespace panohead::geometry
