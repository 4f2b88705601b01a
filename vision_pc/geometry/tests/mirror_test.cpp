// Mirror: closed form vs profile ODE, foci and the law of reflection (SPEC §2).
#include <cmath>

#include <gtest/gtest.h>

#include "panohead/geometry/mirror.hpp"

namespace pg = panohead::geometry;

TEST(Mirror, DefaultRigConstants) {
  const pg::Mirror m;  // SPEC §2: a = 0.030, b = 0.020
  EXPECT_NEAR(m.c_m(), 2.0 * std::sqrt(0.03 * 0.03 + 0.02 * 0.02), 1e-15);
  EXPECT_NEAR(m.c_m(), 0.07211102550927978, 1e-15);
  EXPECT_NEAR(m.z_of_r(0.0), m.a_m, 1e-15);
  // Points of the sheet satisfy z'²/a² − r²/b² = 1.
  for (double r = 0.0; r <= 0.04; r += 0.001) {
    const double z = m.z_of_r(r);
    EXPECT_NEAR(z * z / (m.a_m * m.a_m) - r * r / (m.b_m * m.b_m), 1.0, 1e-12);
  }
}

TEST(Mirror, FocalDistanceProperty) {
  // |M − P| − |M − F| = 2a for every point of the upper sheet (F = +e, P = −e).
  const pg::Mirror m;
  const double e = m.e_m();
  for (double r = 0.0; r <= 0.03; r += 0.0025) {
    const double z = m.z_of_r(r);
    EXPECT_NEAR(std::hypot(r, z + e) - std::hypot(r, z - e), 2.0 * m.a_m, 1e-14);
  }
}

TEST(Mirror, RaysTowardViewpointReflectThroughPinhole) {
  const pg::Mirror m;
  const Eigen::Vector3d f(0, 0, m.e_m()), p(0, 0, -m.e_m());
  int checked = 0;
  for (double r = 0.001; r <= 0.03; r += 0.001) {
    for (double phi = 0.0; phi < 6.28; phi += 0.7) {
      const Eigen::Vector3d mp(r * std::cos(phi), r * std::sin(phi), m.z_of_r(r));
      const Eigen::Vector3d incoming = (f - mp).normalized();  // travelling toward F
      const Eigen::Vector3d out = pg::reflect(incoming, m.normal(mp));
      const Eigen::Vector3d to_pinhole = (p - mp).normalized();
      EXPECT_LT((out - to_pinhole).norm(), 1e-12) << "r=" << r << " phi=" << phi;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(Mirror, ProfileOdeMatchesClosedForm) {
  for (const auto& [a, b] : {std::pair{0.030, 0.020}, std::pair{0.020, 0.035}, std::pair{0.012, 0.008}}) {
    const pg::Mirror m{a, b, 0.0, 0.03};
    double worst = 0.0;
    for (double r1 = 0.002; r1 <= 0.04; r1 += 0.002) {
      const double z = pg::integrate_profile(m.c_m(), 0.0, a, r1, 4000);
      worst = std::max(worst, std::abs(z - m.z_of_r(r1)));
    }
    EXPECT_LE(worst, 1e-9) << "a=" << a << " b=" << b;
  }
}

TEST(Mirror, ClosedFormSolvesCorrectedOdeButNotPrintedOne) {
  const pg::Mirror m;
  const double c = m.c_m();
  for (double r = 0.001; r <= 0.03; r += 0.003) {
    const double z = m.z_of_r(r), zp = m.slope(r);
    EXPECT_NEAR(4 * r * z * zp * zp + (4 * r * r + c * c - 4 * z * z) * zp - 4 * r * z, 0.0, 1e-15);
    EXPECT_NEAR(pg::profile_slope(r, z, c), zp, 1e-12);
    // The paper's printed Eq. 7 (−(4r² + c² − 8z²)) is not satisfied: the correction matters.
    EXPECT_GT(std::abs(4 * r * z * zp * zp - (4 * r * r + c * c - 8 * z * z) * zp - 4 * r * z), 1e-6);
  }
}

TEST(Mirror, MeiParameterMatchesSpecFormula) {
  const pg::Mirror m;
  const double d = m.c_m(), p = m.b_m * m.b_m / (2.0 * m.a_m);  // 4p = latus rectum 2b²/a
  EXPECT_NEAR(m.xi(), d / std::sqrt(d * d + 4 * p * p), 1e-15);
  EXPECT_GT(m.xi(), 0.0);
  EXPECT_LT(m.xi(), 1.0);
}
