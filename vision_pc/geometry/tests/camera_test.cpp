// Camera model: round trips, analytic Jacobians, unified-model equivalence, valid region (SPEC §2).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "panohead/geometry/camera.hpp"
#include "panohead/geometry/rig.hpp"

namespace pg = panohead::geometry;

namespace {

pg::CameraCalibration distorted() {
  pg::CameraCalibration c;
  c.distortion = {-0.05, 0.01, 0.001, -0.0005};
  c.intrinsics.skew = 0.5;
  c.intrinsics.fy_px = 2690.0;
  return c;
}

double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& n) { return (a - n).norm() / n.norm(); }

}  // namespace

class CameraRoundTrip : public ::testing::TestWithParam<bool> {};

TEST_P(CameraRoundTrip, PixelRayPixelOverWholeValidDisc) {
  const pg::CameraCalibration calib = GetParam() ? distorted() : pg::CameraCalibration{};
  const pg::OmniCamera cam(calib, Eigen::Vector3d(0.12, 0.0, 0.0721));
  double worst_dir = 0.0, worst_point = 0.0;
  int valid = 0, invalid = 0;
  for (double v = -0.5; v <= 1919.5; v += 6.5) {
    for (double u = -0.5; u <= 2559.5; u += 6.5) {
      const pg::BackProjection b = cam.back_project({u, v});
      if (!b.valid()) {
        ++invalid;
        EXPECT_TRUE(b.ray.allFinite());
        continue;
      }
      ++valid;
      EXPECT_NEAR(b.ray.norm(), 1.0, 1e-12);
      const pg::Projection p = cam.project_direction(b.ray);
      ASSERT_TRUE(p.valid()) << u << "," << v << " " << pg::to_string(p.status);
      worst_dir = std::max(worst_dir, (p.pixel - Eigen::Vector2d(u, v)).norm());
      // A world point 1.7 m out along the ray projects to the same pixel.
      const pg::Projection q = cam.project(cam.viewpoint() + 1.7 * b.ray);
      ASSERT_TRUE(q.valid());
      worst_point = std::max(worst_point, (q.pixel - Eigen::Vector2d(u, v)).norm());
      EXPECT_LT((q.mirror_point - b.mirror_point).norm(), 1e-12);
    }
  }
  EXPECT_GT(valid, 50000);  // the ring between r_min and r_max is most of the disc
  EXPECT_GT(invalid, 1000);
  EXPECT_LE(worst_dir, 1e-6);
  EXPECT_LE(worst_point, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(WithAndWithoutDistortion, CameraRoundTrip, ::testing::Values(false, true));

TEST(Camera, MirrorPointIsTheUpperSheetRootBetweenPointAndViewpoint) {
  const pg::OmniCamera cam(pg::CameraCalibration{}, Eigen::Vector3d(0.3, -0.2, 1.0));
  const pg::Mirror& m = cam.calibration().mirror;
  const Eigen::Vector3d mid = cam.viewpoint() - Eigen::Vector3d(0, 0, m.e_m());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> az(-M_PI, M_PI), el(-1.2, 0.5), range(0.3, 8.0);
  int n = 0;
  for (int i = 0; i < 2000; ++i) {
    const double a = az(rng), e = el(rng);
    const Eigen::Vector3d x = cam.viewpoint() + range(rng) * Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
    const pg::Projection p = cam.project(x);
    if (!p.valid()) continue;
    ++n;
    const Eigen::Vector3d ml = p.mirror_point - mid;
    EXPECT_GT(ml.z(), 0.0);  // upper sheet
    EXPECT_NEAR(ml.z() * ml.z() / (m.a_m * m.a_m) - ml.head<2>().squaredNorm() / (m.b_m * m.b_m), 1.0, 1e-9);
    // On the segment from X to F: collinear and between them.
    const Eigen::Vector3d to_x = x - cam.viewpoint(), to_m = p.mirror_point - cam.viewpoint();
    EXPECT_LT(to_x.normalized().cross(to_m).norm(), 1e-12);
    EXPECT_GT(to_x.dot(to_m), 0.0);
    EXPECT_LT(to_m.norm(), to_x.norm());
    // Pixel from the pinhole through M (docs/frames.md pixel convention).
    const Eigen::Vector3d d = p.mirror_point - cam.pinhole();
    EXPECT_NEAR(p.pixel.x(), 1279.5 + 2700.0 * d.x() / d.z(), 1e-8);
    EXPECT_NEAR(p.pixel.y(), 959.5 + 2700.0 * d.y() / d.z(), 1e-8);
  }
  EXPECT_GT(n, 1000);
}

TEST(Camera, PixelAxesFollowRigAxes) {
  const pg::OmniCamera cam(pg::CameraCalibration{}, Eigen::Vector3d::Zero());
  const pg::Projection px = cam.project({2.0, 0.0, 0.0});
  const pg::Projection py = cam.project({0.0, 2.0, 0.0});
  ASSERT_TRUE(px.valid());
  ASSERT_TRUE(py.valid());
  EXPECT_GT(px.pixel.x(), 1279.5 + 100);  // +x → larger u
  EXPECT_NEAR(px.pixel.y(), 959.5, 1e-9);
  EXPECT_GT(py.pixel.y(), 959.5 + 100);  // +y → larger v
  EXPECT_NEAR(py.pixel.x(), 1279.5, 1e-9);
  // Lower elevation → closer to the centre (the rim sees the highest elevation).
  const pg::Projection low = cam.project({2.0, 0.0, -1.0});
  ASSERT_TRUE(low.valid());
  EXPECT_LT(low.pixel.x(), px.pixel.x());
}

TEST(Camera, AnalyticJacobiansMatchNumeric) {
  for (bool dist : {false, true}) {
    const pg::OmniCamera cam(dist ? distorted() : pg::CameraCalibration{}, Eigen::Vector3d(0.12, 0, 0.07));
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> uu(0, 2559), vv(0, 1919);
    int n = 0;
    while (n < 300) {
      const Eigen::Vector2d px(uu(rng), vv(rng));
      Eigen::Matrix<double, 3, 2> jb;
      const pg::BackProjection b = cam.back_project(px, &jb);
      if (!b.valid()) continue;
      ++n;
      Eigen::Matrix<double, 3, 2> jn;
      const double h = 1e-3;
      for (int k = 0; k < 2; ++k) {
        Eigen::Vector2d dp = Eigen::Vector2d::Zero();
        dp(k) = h;
        jn.col(k) = (cam.back_project(px + dp).ray - cam.back_project(px - dp).ray) / (2 * h);
      }
      EXPECT_LE(rel_err(jb, jn), 1e-6) << px.transpose();

      const Eigen::Vector3d x = cam.viewpoint() + 2.3 * b.ray;
      Eigen::Matrix<double, 2, 3> jp;
      ASSERT_TRUE(cam.project(x, &jp).valid());
      Eigen::Matrix<double, 2, 3> jpn;
      const double hx = 1e-5;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dx = Eigen::Vector3d::Zero();
        dx(k) = hx;
        jpn.col(k) = (cam.project(x + dx).pixel - cam.project(x - dx).pixel) / (2 * hx);
      }
      EXPECT_LE(rel_err(jp, jpn), 1e-6) << px.transpose();
      // Chain consistency: projecting the back-projected ray is the identity on the tangent plane.
      Eigen::Matrix<double, 2, 3> jd;
      cam.project_direction(b.ray, &jd);
      EXPECT_LE((jd * jb - Eigen::Matrix2d::Identity()).norm(), 1e-6);
    }
  }
}

TEST(Camera, AgreesWithUnifiedMeiModel) {
  for (bool dist : {false, true}) {
    const pg::CameraCalibration calib = dist ? distorted() : pg::CameraCalibration{};
    const pg::OmniCamera cam(calib, Eigen::Vector3d::Zero());
    std::mt19937 rng(11);
    std::normal_distribution<double> g;
    int n = 0;
    for (int i = 0; i < 5000; ++i) {
      const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      const pg::Projection p = cam.project_direction(d);
      if (!p.valid()) continue;
      Eigen::Vector2d mei;
      ASSERT_TRUE(pg::mei_project(calib, d, mei));
      EXPECT_LT((mei - p.pixel).norm(), 1e-9);
      ++n;
    }
    EXPECT_GT(n, 1000);
  }
}

TEST(Camera, ValidRegionIsFlaggedNeverNaN) {
  const pg::OmniCamera cam(pg::CameraCalibration{}, Eigen::Vector3d::Zero());
  // Image centre: the camera's own reflection.
  EXPECT_EQ(cam.back_project({1279.5, 959.5}).status, pg::Status::kSelfView);
  // Image corner: outside the rim.
  EXPECT_EQ(cam.back_project({2.0, 2.0}).status, pg::Status::kBeyondRim);
  EXPECT_EQ(cam.back_project({-3.0, 10.0}).status, pg::Status::kOutsideImage);
  EXPECT_EQ(cam.back_project({2560.0, 10.0}).status, pg::Status::kOutsideImage);
  const pg::BackProjection nan = cam.back_project({std::nan(""), 3.0});
  EXPECT_FALSE(nan.valid());
  EXPECT_TRUE(nan.ray.allFinite());
  // Straight up from F: above the asymptote, the mirror cannot see it.
  const pg::Projection up = cam.project({0.0, 0.0, 5.0});
  EXPECT_EQ(up.status, pg::Status::kUnreachable);
  EXPECT_TRUE(up.pixel.allFinite());
  // Straight down: hits the centre disc.
  EXPECT_EQ(cam.project({0.0, 0.0, -5.0}).status, pg::Status::kSelfView);
  EXPECT_EQ(cam.project(Eigen::Vector3d::Zero()).status, pg::Status::kDegenerate);
  // A point between the mirror and F (inside the mirror body).
  EXPECT_EQ(cam.project({0.001, 0.0, -0.001}).status, pg::Status::kInsideMirror);
  // Elevation just above / below the rim ray.
  const double el_rim = cam.calibration().mirror.elevation_at_r(0.030);
  EXPECT_TRUE(cam.project_direction({std::cos(el_rim - 1e-6), 0, std::sin(el_rim - 1e-6)}).valid());
  EXPECT_EQ(cam.project_direction({std::cos(el_rim + 1e-6), 0, std::sin(el_rim + 1e-6)}).status, pg::Status::kBeyondRim);
  const double el_min = cam.calibration().mirror.elevation_at_r(0.005);
  EXPECT_TRUE(cam.project_direction({std::cos(el_min + 1e-6), 0, std::sin(el_min + 1e-6)}).valid());
  EXPECT_EQ(cam.project_direction({std::cos(el_min - 1e-6), 0, std::sin(el_min - 1e-6)}).status, pg::Status::kSelfView);
}
