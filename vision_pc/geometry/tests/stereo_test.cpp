// Stereo: exact triangulation, Eq. 14 through 1-desired rectification, singular bands, sigma, and
// the depth-error table under 0.5 px noise (printed; docs/geometry.md quotes it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "panohead/geometry/stereo.hpp"

namespace pg = panohead::geometry;

namespace {

// A random point at horizontal distance `depth` from the z axis, seen by both cameras.
bool sample_point(const pg::StereoRig& s, std::mt19937& rng, double depth, Eigen::Vector3d& x, Eigen::Vector2d& p1,
                  Eigen::Vector2d& p3, double min_abs_sin_az = 0.0) {
  std::uniform_real_distribution<double> az(-M_PI, M_PI), dz(-0.4, 0.4);
  for (int tries = 0; tries < 1000; ++tries) {
    const double a = az(rng);
    if (std::abs(std::sin(a)) < min_abs_sin_az) continue;
    x = Eigen::Vector3d(depth * std::cos(a), depth * std::sin(a), s.rig().h_m + dz(rng) * depth);
    const pg::Projection q1 = s.camera1().project(x), q3 = s.camera3().project(x);
    if (!q1.valid() || !q3.valid()) continue;
    p1 = q1.pixel;
    p3 = q3.pixel;
    return true;
  }
  return false;
}

}  // namespace

TEST(Stereo, ExactProjectionsTriangulateBack) {
  const pg::StereoRig s(pg::default_rig());
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> dd(0.3, 8.0);
  double worst = 0.0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d x;
    Eigen::Vector2d p1, p3;
    ASSERT_TRUE(sample_point(s, rng, dd(rng), x, p1, p3));
    const pg::Triangulation t = s.triangulate(p1, p3);
    ASSERT_TRUE(t.valid()) << pg::to_string(t.status) << " at " << x.transpose();
    worst = std::max(worst, (t.point_m - x).norm());
    EXPECT_NEAR(t.depth_m, std::hypot(x.x(), x.y()), 1e-6);
    EXPECT_NEAR(t.azimuth_rad, std::atan2(x.y(), x.x()), 1e-6);
    EXPECT_NEAR(t.elevation_rad, std::atan2(x.z() - s.rig().h_m, std::hypot(x.x(), x.y())), 1e-6);
    EXPECT_LT(t.gap_m, 1e-6);
    EXPECT_GT(t.sigma_depth_m, 0.0);
  }
  EXPECT_LE(worst, 1e-6);
}

TEST(Stereo, Eq14ThroughOneDesiredMatchesTruth) {
  const pg::StereoRig s(pg::default_rig());
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> dd(0.5, 6.0);
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d x;
    Eigen::Vector2d p1, p3;
    ASSERT_TRUE(sample_point(s, rng, dd(rng), x, p1, p3, std::sin(0.1)));
    const pg::Rectified1Desired r = s.rectify_1desired(p1, p3);
    const pg::Projection direct = s.camera2().project(x);
    if (!direct.valid()) {
      EXPECT_FALSE(r.valid());  // the virtual camera cannot see it either
      continue;
    }
    ASSERT_TRUE(r.valid()) << pg::to_string(r.status) << " at " << x.transpose();
    EXPECT_NEAR(r.depth_eq14_m, std::hypot(x.x(), x.y()), 1e-6);
    EXPECT_LT((r.pixel_1desired - direct.pixel).norm(), 1e-6);  // X_M^{1-desired} is F2's view of X
    EXPECT_LT((r.mirror_point_m - direct.mirror_point).norm(), 1e-9);
    EXPECT_NEAR(r.azimuth_rad, std::atan2(x.y(), x.x()), 1e-9);
    // Signed elevations: ε₂ from F2, ε₃ from F3 = F2 + D_V ẑ.
    EXPECT_NEAR(std::tan(r.elevation2_rad), (x.z() - s.rig().h_m) / std::hypot(x.x(), x.y()), 1e-6);
    EXPECT_NEAR(std::tan(r.elevation3_rad), (x.z() - s.rig().h_m - s.rig().d_v_m) / std::hypot(x.x(), x.y()), 1e-6);
  }
}

TEST(Stereo, Eq14SignsAndDegenerateCases) {
  double d = -1;
  ASSERT_TRUE(pg::depth_eq14(0.15, std::atan(0.1), std::atan(-0.05), d));
  EXPECT_NEAR(d, 1.0, 1e-12);
  EXPECT_FALSE(pg::depth_eq14(0.15, 0.1, 0.1, d));   // parallel: infinity
  EXPECT_FALSE(pg::depth_eq14(0.15, 0.1, 0.2, d));   // negative disparity
}

TEST(Stereo, EpipoleBandAndCentreDiscAreInvalidNeverNaN) {
  pg::StereoOptions o;
  o.epipole_band_rad = 5.0 * M_PI / 180.0;
  const pg::StereoRig s(pg::default_rig(), o);
  int band = 0;
  for (double az_deg : {0.0, 2.0, -4.9, 180.0, 177.0, -176.0}) {
    const double a = az_deg * M_PI / 180.0;
    const Eigen::Vector3d x(2.0 * std::cos(a), 2.0 * std::sin(a), s.rig().h_m + 0.05);
    const pg::Projection q1 = s.camera1().project(x), q3 = s.camera3().project(x);
    ASSERT_TRUE(q1.valid() && q3.valid()) << az_deg;
    const pg::Rectified1Desired r = s.rectify_1desired(q1.pixel, q3.pixel);
    EXPECT_EQ(r.status, pg::Status::kEpipoleBand) << az_deg;
    EXPECT_TRUE(r.pixel_1desired.allFinite() && std::isfinite(r.depth_eq14_m) && std::isfinite(r.elevation2_rad));
    band += r.status == pg::Status::kEpipoleBand;
    // Least-squares triangulation does not need Π ≠ Ω: still exact here.
    const pg::Triangulation t = s.triangulate(q1.pixel, q3.pixel);
    ASSERT_TRUE(t.valid());
    EXPECT_LT((t.point_m - x).norm(), 1e-6);
  }
  EXPECT_EQ(band, 6);
  // Just outside the band: valid.
  const double a = 5.5 * M_PI / 180.0;
  const Eigen::Vector3d x(2.0 * std::cos(a), 2.0 * std::sin(a), s.rig().h_m + 0.05);
  EXPECT_TRUE(s.rectify_1desired(s.camera1().project(x).pixel, s.camera3().project(x).pixel).valid());
  // Centre disc (self view) in either image.
  const Eigen::Vector2d centre(1279.5, 959.5), ok1 = s.camera1().project(x).pixel, ok3 = s.camera3().project(x).pixel;
  EXPECT_EQ(s.rectify_1desired(centre, ok3).status, pg::Status::kSelfView);
  EXPECT_EQ(s.rectify_1desired(ok1, centre).status, pg::Status::kSelfView);
  EXPECT_EQ(s.triangulate(centre, ok3).status, pg::Status::kSelfView);
  EXPECT_FALSE(s.triangulate({std::nan(""), 0.0}, ok3).valid());
}

TEST(Stereo, InconsistentAndBehindPairsAreRejected) {
  const pg::StereoRig s(pg::default_rig());
  const Eigen::Vector3d x(1.0, 1.0, s.rig().h_m), y(-1.5, -0.5, s.rig().h_m + 0.2);
  // Pixels of two different points: rays miss by far more than the tolerance (or cross behind).
  const pg::Triangulation t = s.triangulate(s.camera1().project(x).pixel, s.camera3().project(y).pixel);
  EXPECT_FALSE(t.valid());
  EXPECT_TRUE(t.status == pg::Status::kInconsistent || t.status == pg::Status::kBehindCamera) << pg::to_string(t.status);
  // Parallel rays (same direction from both viewpoints): no depth.
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, 0.9, -0.1).normalized();
  EXPECT_EQ(s.triangulate_rays(d, d).status, pg::Status::kDegenerate);
}

TEST(Stereo, SigmaMatchesNumericPropagation) {
  const pg::StereoRig s(pg::default_rig());
  std::mt19937 rng(5);
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d x;
    Eigen::Vector2d p1, p3;
    ASSERT_TRUE(sample_point(s, rng, 0.5 + 0.02 * i, x, p1, p3));
    const pg::Triangulation t = s.triangulate(p1, p3);
    ASSERT_TRUE(t.valid());
    Eigen::Vector4d g;
    const double h = 1e-3;
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector2d a1 = p1, a3 = p3, b1 = p1, b3 = p3;
      (k < 2 ? a1 : a3)(k % 2) += h;
      (k < 2 ? b1 : b3)(k % 2) -= h;
      g(k) = (s.triangulate(a1, a3).depth_m - s.triangulate(b1, b3).depth_m) / (2 * h);
    }
    EXPECT_NEAR(t.sigma_depth_m, 0.5 * g.norm(), 1e-6 * t.sigma_depth_m + 1e-12);
  }
}

TEST(Stereo, DepthErrorTableWithHalfPixelNoise) {
  const pg::StereoRig s(pg::default_rig());  // sigma_px = 0.5
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::printf("| depth (m) | median abs err (m) | p95 abs err (m) | predicted sigma, median (m) | 0.674 sigma | 1.96 sigma | std(err/sigma) |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (double depth : {1.0, 2.0, 4.0}) {
    std::vector<double> err, sig, z;
    for (int i = 0; i < 4000; ++i) {
      Eigen::Vector3d x;
      Eigen::Vector2d p1, p3;
      ASSERT_TRUE(sample_point(s, rng, depth, x, p1, p3));
      const Eigen::Vector2d n1(noise(rng), noise(rng)), n3(noise(rng), noise(rng));
      const pg::Triangulation t = s.triangulate(p1 + n1, p3 + n3);
      if (!t.valid()) continue;
      const pg::Triangulation exact = s.triangulate(p1, p3);
      err.push_back(std::abs(t.depth_m - depth));
      sig.push_back(exact.sigma_depth_m);
      z.push_back((t.depth_m - depth) / exact.sigma_depth_m);
    }
    ASSERT_GT(err.size(), 3900u);  // noise must not make valid pairs invalid
    auto quantile = [](std::vector<double> v, double q) {
      std::sort(v.begin(), v.end());
      return v[static_cast<std::size_t>(q * (v.size() - 1))];
    };
    double zz = 0.0;
    for (double v : z) zz += v * v;
    const double z_std = std::sqrt(zz / z.size());
    const double med = quantile(err, 0.5), p95 = quantile(err, 0.95), sig_med = quantile(sig, 0.5);
    std::vector<double> zabs;
    for (double v : z) zabs.push_back(std::abs(v));
    std::printf("| %.0f | %.4f | %.4f | %.4f | %.4f | %.4f | %.3f |\n", depth, med, p95, sig_med, 0.674 * sig_med, 1.96 * sig_med, z_std);
    // First-order sigma explains the errors: normalised errors are ~N(0, 1).
    EXPECT_GT(z_std, 0.85);
    EXPECT_LT(z_std, 1.15);
    EXPECT_NEAR(quantile(zabs, 0.5), 0.674, 0.08);
    EXPECT_NEAR(quantile(zabs, 0.95), 1.96, 0.25);
  }
}
