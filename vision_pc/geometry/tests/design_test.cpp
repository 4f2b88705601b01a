// Mirror design: recovers the default mirror from its own rim constraints; dP/dω matches the model.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "panohead/geometry/camera.hpp"
#include "panohead/geometry/design.hpp"

namespace pg = panohead::geometry;

TEST(MirrorDesign, RecoversDefaultMirror) {
  const pg::Mirror m;  // a = 0.030, b = 0.020, rim 0.030
  const double z = m.z_of_r(0.03), e = m.e_m();
  pg::MirrorDesignInput in;
  in.rim_radius_m = 0.03;
  in.focal_px = 2700.0;
  in.rim_image_radius_px = 2700.0 * 0.03 / (z + e);
  in.rim_elevation_rad = std::atan((z - e) / 0.03);
  const pg::MirrorDesign d = pg::design_mirror(in, 25);
  EXPECT_NEAR(d.mirror.a_m, 0.030, 1e-12);
  EXPECT_NEAR(d.mirror.b_m, 0.020, 1e-12);
  EXPECT_NEAR(d.elevation_max_rad, in.rim_elevation_rad, 1e-12);
  EXPECT_NEAR(d.elevation_min_rad, m.elevation_at_r(0.005), 1e-12);
  ASSERT_EQ(d.curve.size(), 25u);
  EXPECT_NEAR(d.curve.front().mirror_radius_m, 0.005, 1e-12);
  EXPECT_NEAR(d.curve.back().mirror_radius_m, 0.030, 1e-12);
  EXPECT_NEAR(d.curve.back().image_radius_px, in.rim_image_radius_px, 1e-9);
}

TEST(MirrorDesign, ResolutionMatchesNumericDerivativeOfTheCameraModel) {
  const pg::OmniCamera cam(pg::CameraCalibration{}, Eigen::Vector3d::Zero());
  const pg::Mirror& m = cam.calibration().mirror;
  auto rho = [&](double el) {
    const pg::Projection p = cam.project_direction({std::cos(el), 0.0, std::sin(el)});
    return p.pixel.x() - cam.calibration().intrinsics.cx_px;
  };
  for (double el = -0.75; el <= 0.5; el += 0.05) {
    EXPECT_NEAR(pg::image_radius_px(m, 2700.0, el), rho(el), 1e-9);
    const double h = 1e-6;
    const double numeric = rho(el) * (rho(el + h) - rho(el - h)) / (2 * h) / std::cos(el);
    EXPECT_NEAR(pg::resolution_px2_per_sr(m, 2700.0, el) / numeric, 1.0, 1e-6) << el;
  }
}

TEST(MirrorDesign, ImpossibleInputsThrow) {
  pg::MirrorDesignInput in;
  in.rim_elevation_rad = 1.4;
  in.focal_px = 100.0;
  EXPECT_THROW(pg::design_mirror(in), std::invalid_argument);
  pg::MirrorDesignInput neg;
  neg.rim_radius_m = -1.0;
  EXPECT_THROW(pg::design_mirror(neg), std::invalid_argument);
}
