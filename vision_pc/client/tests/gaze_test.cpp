#include <gtest/gtest.h>

#include <cmath>

#include "panohead/vision/gaze.hpp"

namespace panohead::vision {
namespace {

TEST(RigToBaseGaze, StillHeadAddsMountingParallax) {
  geometry::Rig rig;
  const double depth_m = 2.0;
  const BaseGaze g = rig_to_base_gaze(rig, {0, 0.0, 0.0, 0.0}, 0.0, 0.0, depth_m);
  EXPECT_NEAR(g.azimuth_rad, 0.0, 1e-12);
  // p_B = (2, 0, h + t_z): the pivot sees the point slightly up.
  EXPECT_NEAR(g.elevation_rad, std::atan2(rig.h_m + rig.mounting.translation_m.z(), depth_m), 1e-12);
}

TEST(RigToBaseGaze, YawedHeadRotatesAzimuth) {
  geometry::Rig rig;
  const BaseGaze g = rig_to_base_gaze(rig, {0, 0.5, 0.0, 0.0}, 0.3, 0.0, 3.0);
  EXPECT_NEAR(g.azimuth_rad, 0.8, 1e-9);  // yaw is about the pivot's z axis, the rig is on it
}

TEST(RigToBaseGaze, PitchedHeadRaisesElevation) {
  geometry::Rig rig;
  const BaseGaze still = rig_to_base_gaze(rig, {0, 0.0, 0.0, 0.0}, 0.0, 0.1, 2.0);
  const BaseGaze up = rig_to_base_gaze(rig, {0, 0.0, 0.2, 0.0}, 0.0, 0.1, 2.0);
  EXPECT_GT(up.elevation_rad, still.elevation_rad + 0.15);
  EXPECT_LT(up.elevation_rad, still.elevation_rad + 0.25);
}

TEST(RigToBaseGaze, DisparityShrinksWithDepth) {
  geometry::Rig rig;
  const double near_rad = rig_to_base_gaze(rig, {}, 0.0, 0.0, 0.5).disparity_rad;
  const double far_rad = rig_to_base_gaze(rig, {}, 0.0, 0.0, 5.0).disparity_rad;
  EXPECT_NEAR(near_rad, std::atan2(rig.d_v_m, 0.5), 1e-12);
  EXPECT_GT(near_rad, far_rad);
  EXPECT_GT(far_rad, 0.0);
}

}  // namespace
}  // namespace panohead::vision
