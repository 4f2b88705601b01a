// The reported direction of a matched object (Pipeline::refine with direction = extent_centre): the
// centre of its vertical extent, not the silhouette centroid, and the centroid where the field of
// view cuts the object.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "panohead/perception/pipeline.hpp"

namespace pp = panohead::perception;
namespace pg = panohead::geometry;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A thin upright object at (x, y), heights [z_lo, z_hi] (rig frame), drawn into camera c's panorama
// mask: the rows between its top and bottom seen from that camera, 5 columns about its azimuth.
pp::Region draw(const pp::PanoramaSpec& spec, const Eigen::Vector3d& view, double x, double y, double z_lo, double z_hi,
                cv::Mat& mask) {
  mask = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
  const double d = std::hypot(x - view.x(), y - view.y()), az = std::atan2(y - view.y(), x - view.x());
  const double top = std::atan2(z_hi - view.z(), d), bottom = std::atan2(z_lo - view.z(), d);
  const int col = static_cast<int>(std::lround(spec.azimuth_to_col(az)));
  for (int i = 0; i < spec.height_px; ++i) {
    const double e = spec.row_to_elevation(i);
    if (e <= top && e >= bottom) mask(cv::Rect(col - 2, i, 5, 1)).setTo(255);
  }
  const auto regions = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 5);
  EXPECT_EQ(regions.size(), 1u);
  return regions.empty() ? pp::Region{} : regions[0];
}

pp::PipelineConfig extent_only() {
  pp::PipelineConfig c;
  c.refine.enabled = false;  // no images here: the direction step alone
  c.direction = pp::PipelineConfig::Direction::kExtentCentre;
  return c;
}

}  // namespace

TEST(PipelineDirection, ExtentCentreIsTheObjectCentreNotTheCentroid) {
  const pg::Rig rig = pg::default_rig();
  const pp::Pipeline p(rig, extent_only());
  const auto& spec = p.panorama();
  // A 1.2 m tall object 2 m away, centre 0.5 m below F2: its angular centroid is biased upward.
  const double x = 2.0 * std::cos(60 * kDeg), y = 2.0 * std::sin(60 * kDeg), z_lo = rig.h_m - 1.1, z_hi = rig.h_m + 0.1;
  cv::Mat m1, m3;
  pp::StereoObject o;
  o.r1 = draw(spec, rig.f1(), x, y, z_lo, z_hi, m1);
  o.r3 = draw(spec, rig.f3(), x, y, z_lo, z_hi, m3);
  o.point_m = Eigen::Vector3d(x, y, rig.h_m - 0.3);  // a centroid-like height, 0.2 m too high
  std::vector<pp::StereoObject> objs{o};
  p.refine(objs, cv::Mat(), cv::Mat(), m1, m3, Eigen::Matrix3d::Identity());
  const double centre_z = 0.5 * (z_lo + z_hi);
  EXPECT_NEAR(objs[0].point_m.z(), centre_z, 0.02);  // rows of 0.5° at 2 m: ±9 mm per edge
  EXPECT_NEAR(objs[0].elevation_rad, std::atan2(centre_z - rig.h_m, 2.0), 0.3 * kDeg);
  EXPECT_NEAR(objs[0].azimuth_rad, 60 * kDeg, 1e-9);
  EXPECT_NEAR(objs[0].depth_m, 2.0, 1e-9);

  // With direction = centroid the point is left where matching put it.
  auto c = extent_only();
  c.direction = pp::PipelineConfig::Direction::kCentroid;
  const pp::Pipeline centroid(rig, c);
  std::vector<pp::StereoObject> same{o};
  centroid.refine(same, cv::Mat(), cv::Mat(), m1, m3, Eigen::Matrix3d::Identity());
  EXPECT_NEAR(same[0].point_m.z(), rig.h_m - 0.3, 1e-12);
}

TEST(PipelineDirection, ObjectCutByTheFieldOfViewKeepsItsCentroid) {
  const pg::Rig rig = pg::default_rig();
  const pp::Pipeline p(rig, extent_only());
  const auto& spec = p.panorama();
  // 8 m tall: both cameras see it cut by the mirror ring at the top and bottom.
  const double x = 1.0, y = 1.0;
  cv::Mat m1, m3;
  pp::StereoObject o;
  o.r1 = draw(spec, rig.f1(), x, y, -4.0, 4.0, m1);
  o.r3 = draw(spec, rig.f3(), x, y, -4.0, 4.0, m3);
  o.point_m = Eigen::Vector3d(x, y, rig.h_m + 0.05);
  std::vector<pp::StereoObject> objs{o};
  p.refine(objs, cv::Mat(), cv::Mat(), m1, m3, Eigen::Matrix3d::Identity());
  EXPECT_NEAR(objs[0].point_m.z(), rig.h_m + 0.05, 1e-12);
}

TEST(PipelineDirection, BottomCutObjectTakesItsCentreFromTheRememberedHeight) {
  const Eigen::Vector3d f2(0, 0, 0.07);
  std::unordered_map<int, double> heights;
  // Frame 1: track 4 seen whole, 1.7 m tall.
  pp::FrameResult whole;
  pp::StereoObject seen;
  seen.point_m = Eigen::Vector3d(2.0, 0.0, -0.3);
  seen.top_z_m = 0.55;
  seen.height_m = 1.7;
  whole.detections = {seen};
  pp::Track t;
  t.id = 4;
  t.observation = 0;
  whole.tracks = {t};
  pp::apply_remembered_heights(heights, whole, Eigen::Matrix3d::Identity(), f2);
  ASSERT_EQ(heights.count(4), 1u);
  EXPECT_NEAR(whole.detections[0].point_m.z(), -0.3, 1e-12) << "seen whole: left as it is";
  // Frame 2: nearer, feet cut: only the top (0.56) is known; the centroid put the point at z = 0.
  pp::FrameResult cut;
  pp::StereoObject top_only;
  top_only.point_m = Eigen::Vector3d(1.5, 0.5, 0.0);
  top_only.top_z_m = 0.56;
  cut.detections = {top_only};
  cut.tracks = {t};
  pp::apply_remembered_heights(heights, cut, Eigen::Matrix3d::Identity(), f2);
  EXPECT_NEAR(cut.detections[0].point_m.z(), 0.56 - 0.85, 1e-12);
  EXPECT_NEAR(cut.tracks[0].elevation_rad, std::atan2(0.56 - 0.85 - f2.z(), std::hypot(1.5, 0.5)), 1e-12);
  EXPECT_NEAR(cut.tracks[0].azimuth_rad, std::atan2(0.5, 1.5), 1e-12);
  // Another track with a cut bottom and no memory keeps its point; memory of vanished tracks is dropped.
  pp::FrameResult other = cut;
  other.detections[0].point_m = Eigen::Vector3d(1.5, 0.5, 0.0);
  other.tracks[0].id = 9;
  pp::apply_remembered_heights(heights, other, Eigen::Matrix3d::Identity(), f2);
  EXPECT_NEAR(other.detections[0].point_m.z(), 0.0, 1e-12);
  EXPECT_EQ(heights.count(4), 0u);
}
