// Unwarping and dense longitude-latitude rectification maps (issue #6 items 3, 4).
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "panohead/geometry/unwarp.hpp"

namespace pg = panohead::geometry;

class PanoramaMaps : public ::testing::TestWithParam<pg::PanoramaProjection> {};

TEST_P(PanoramaMaps, EveryValidEntrySeesItsAzimuthAndElevation) {
  const pg::Rig rig = pg::default_rig();
  const pg::OmniCamera cam = rig.camera3();
  const pg::PanoramaUnwarper u(cam, pg::PanoramaSpec::for_mirror(cam.calibration().mirror, 720, 200, GetParam()));
  int valid = 0;
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    for (int j = 0; j < 720; ++j) {
      if (!u.mask().at<std::uint8_t>(i, j)) {
        EXPECT_EQ(u.map_x().at<float>(i, j), -1.0f);
        continue;
      }
      ++valid;
      const pg::BackProjection b = cam.back_project({u.map_x().at<float>(i, j), u.map_y().at<float>(i, j)});
      if (!b.valid()) {
        // Only the first and last rows lie exactly on r_max / r_min, where float map rounding can fall off.
        EXPECT_TRUE(i == 0 || i == 199) << i << "," << j << " " << pg::to_string(b.status);
        continue;
      }
      const double az = std::atan2(b.ray.y(), b.ray.x()), el = std::asin(b.ray.z());
      worst = std::max(worst, std::abs(std::remainder(az - u.azimuth_of_col(j), 2 * M_PI)));
      worst = std::max(worst, std::abs(el - u.elevation_of_row(i)));
    }
  }
  EXPECT_GT(valid, 0.97 * 720 * 200);  // the spec spans the valid ring: only the ends can fall off
  EXPECT_LT(worst, 2e-6);                // float maps: ~1e-4 px
  for (double row : {0.0, 17.3, 199.0}) EXPECT_NEAR(u.row_of_elevation(u.elevation_of_row(row)), row, 1e-9);
  for (double col : {0.0, 100.5, 719.0}) EXPECT_NEAR(u.col_of_azimuth(u.azimuth_of_col(col)), col, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Projections, PanoramaMaps,
                         ::testing::Values(pg::PanoramaProjection::kCylindrical, pg::PanoramaProjection::kEquirectangular));

TEST(Panorama, AppliedImagePutsADotWhereItsDirectionIs) {
  const pg::OmniCamera cam = pg::default_rig().camera1();
  const pg::PanoramaUnwarper u(cam, pg::PanoramaSpec::for_mirror(cam.calibration().mirror, 1440, 400, pg::PanoramaProjection::kCylindrical));
  const Eigen::Vector3d d = Eigen::Vector3d(-0.6, 0.7, 0.1).normalized();
  const pg::Projection p = cam.project_direction(d);
  ASSERT_TRUE(p.valid());
  cv::Mat omni(1920, 2560, CV_8UC3, cv::Scalar(20, 20, 20));
  cv::circle(omni, cv::Point(static_cast<int>(std::lround(p.pixel.x())), static_cast<int>(std::lround(p.pixel.y()))), 6,
             cv::Scalar(0, 255, 0), -1);
  cv::Mat pano;
  u.apply(omni, pano);
  ASSERT_EQ(pano.size(), cv::Size(1440, 400));
  ASSERT_EQ(pano.type(), CV_8UC3);
  cv::Mat green;
  cv::inRange(pano, cv::Scalar(0, 128, 0), cv::Scalar(80, 255, 80), green);
  const cv::Moments m = cv::moments(green, true);
  ASSERT_GT(m.m00, 4.0);
  EXPECT_NEAR(m.m10 / m.m00, u.col_of_azimuth(std::atan2(d.y(), d.x())), 1.5);
  EXPECT_NEAR(m.m01 / m.m00, u.row_of_elevation(std::asin(d.z())), 1.5);
  // Invalid map entries are black.
  cv::Mat invalid_pixels;
  pano.copyTo(invalid_pixels, ~u.mask());
  EXPECT_EQ(cv::countNonZero(invalid_pixels.reshape(1)), 0);
}

TEST(LonLat, EpipolarLinesAreColumnsAndDisparityGivesThePoint) {
  const pg::Rig rig = pg::default_rig();
  pg::LonLatSpec spec;
  spec.width_px = 360;
  spec.height_px = 180;
  const pg::LonLatRectifier r(rig, spec);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> az(-M_PI, M_PI), dist(0.5, 5.0), dz(-0.3, 0.3);
  int n = 0;
  for (int i = 0; i < 500; ++i) {
    const double a = az(rng), d = dist(rng);
    const Eigen::Vector3d x(d * std::cos(a), d * std::sin(a), rig.h_m + dz(rng) * d);
    const Eigen::Vector3d l1 = r.rotation().transpose() * (x - rig.f1()).normalized();
    const Eigen::Vector3d l3 = r.rotation().transpose() * (x - rig.f3()).normalized();
    const double phi1 = std::atan2(l1.y(), l1.x()), phi3 = std::atan2(l3.y(), l3.x());
    EXPECT_NEAR(std::remainder(phi1 - phi3, 2 * M_PI), 0.0, 1e-9);  // same column
    const double t1 = std::acos(l1.z()), t3 = std::acos(l3.z());
    EXPECT_GT(t3, t1);  // positive disparity
    Eigen::Vector3d back;
    ASSERT_TRUE(r.point(phi1, t1, t3, back));
    EXPECT_LT((back - x).norm(), 1e-9);
    EXPECT_LT((r.direction(phi1, t1) - (x - rig.f1()).normalized()).norm(), 1e-12);
    ++n;
  }
  EXPECT_EQ(n, 500);
  // Masks: the epipole bands are empty, and masked entries are −1.
  for (const pg::Remapper* m : {&r.omni1(), &r.omni3()}) {
    EXPECT_EQ(cv::countNonZero(m->mask().row(0)), 0);
    EXPECT_EQ(cv::countNonZero(m->mask().row(spec.height_px - 1)), 0);
    EXPECT_GT(cv::countNonZero(m->mask()), spec.width_px * spec.height_px / 4);
    for (int i = 0; i < spec.height_px; i += 7) {
      for (int j = 0; j < spec.width_px; j += 5) {
        if (!m->mask().at<std::uint8_t>(i, j)) {
          EXPECT_EQ(m->map_x().at<float>(i, j), -1.0f);
        }
      }
    }
  }
  // A valid entry of omni1's map sees direction(φ, θ) from F1.
  const pg::OmniCamera c1 = rig.camera1();
  int checked = 0;
  for (int i = 10; i < spec.height_px - 10; i += 11) {
    for (int j = 0; j < spec.width_px; j += 13) {
      if (!r.omni1().mask().at<std::uint8_t>(i, j)) continue;
      const pg::BackProjection b = c1.back_project({r.omni1().map_x().at<float>(i, j), r.omni1().map_y().at<float>(i, j)});
      ASSERT_TRUE(b.valid());
      EXPECT_LT((b.ray - r.direction(r.phi_of_col(j), r.theta_of_row(i))).norm(), 2e-6);
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}
