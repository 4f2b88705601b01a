// The reported direction of a matched object (Pipeline::refine with direction = extent_centre): the
// centre of its vertical extent, not the silhouette centroid, and the centroid where the field of
// view cuts the object (or, where the field of view cuts its bottom only, the middle of its top and
// the floor).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <string>

#include "panohead/config.hpp"
#include "panohead/perception/pipeline.hpp"

namespace pp = panohead::perception;
namespace pg = panohead::geometry;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// One frame of track `t` seen as one extent (top, height, whether it stands on the floor) at (x, y),
// its point the visible part's extent centre: apply_remembered_heights' centre z (rig frame).
double remembered_centre_z(std::unordered_map<int, pp::RememberedExtent>& memory, const pp::Track& t,
                           const pp::HiddenBottomRule& hidden, const Eigen::Vector3d& f2, double x, double y,
                           double top_z_m, double height_m, bool stands) {
  pp::FrameResult r;
  pp::StereoObject o;
  o.top_z_m = top_z_m;
  o.height_m = height_m;
  o.stands = stands;
  o.point_m = Eigen::Vector3d(x, y, top_z_m - 0.5 * height_m);
  r.detections = {o};
  r.tracks = {t};
  pp::apply_remembered_heights(memory, r, Eigen::Matrix3d::Identity(), 0.1, f2, hidden);
  return r.detections[0].point_m.z();
}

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

// Each of `bad` as `section: {key: value}` is refused with an error naming section.key.
void expect_refused_naming_key(const std::string& section, const std::string& key, std::initializer_list<std::string> bad) {
  for (const std::string& value : bad) {
    try {
      const auto r = panohead::config::Reader::from_string(section + ": {" + key + ": " + value + "}\n");
      pp::read_pipeline_config(r.root());
      ADD_FAILURE() << section << "." << key << " = " << value << " accepted";
    } catch (const panohead::config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(section + "." + key), std::string::npos) << e.what();
    }
  }
}

// The pipeline config read from YAML text, and from the shipped config/vision_pc.yaml.
pp::PipelineConfig read_yaml(const std::string& yaml) {
  const auto r = panohead::config::Reader::from_string(yaml);
  return pp::read_pipeline_config(r.root());
}

pp::PipelineConfig shipped_config() {
  const auto file = panohead::config::Reader::from_file(std::string(PANOHEAD_SOURCE_DIR) + "/config/vision_pc.yaml");
  return pp::read_pipeline_config(file.root());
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

TEST(PipelineDirection, BottomCutByTheFieldOfViewStandsOnTheFloor) {
  const pg::Rig rig = pg::default_rig();
  auto c = extent_only();
  c.floor_z_m = -1.25;  // base frame: the rig origin is mounting.translation_m (0.10 m) above the pivot
  const double floor_rig_z = *c.floor_z_m - rig.mounting.translation_m.z();
  const pp::Pipeline p(rig, c);
  const auto& spec = p.panorama();
  // A 1.7 m person standing on the floor 1.2 m away: its feet are below both cameras' panoramas.
  const double x = 1.2 * std::cos(-30 * kDeg), y = 1.2 * std::sin(-30 * kDeg), z_top = floor_rig_z + 1.7;
  cv::Mat m1, m3;
  pp::StereoObject o;
  o.r1 = draw(spec, rig.f1(), x, y, floor_rig_z, z_top, m1);
  o.r3 = draw(spec, rig.f3(), x, y, floor_rig_z, z_top, m3);
  ASSERT_EQ(cv::countNonZero(m1.row(spec.height_px - 1)), 5) << "the test object must be cut at the bottom";
  ASSERT_EQ(cv::countNonZero(m3.row(spec.height_px - 1)), 5);
  o.point_m = Eigen::Vector3d(x, y, floor_rig_z + 1.1);  // the visible part's centroid: too high
  std::vector<pp::StereoObject> objs{o};
  p.refine(objs, cv::Mat(), cv::Mat(), m1, m3, Eigen::Matrix3d::Identity());
  const double centre_z = floor_rig_z + 0.85;
  EXPECT_NEAR(objs[0].point_m.z(), centre_z, 0.01);  // the top edge: rows of 0.5° at 1.2 m, half of it
  EXPECT_NEAR(objs[0].elevation_rad, std::atan2(centre_z - rig.h_m, 1.2), 0.3 * kDeg);
  EXPECT_FALSE(objs[0].height_m) << "not seen whole: a remembered height still takes precedence";
  ASSERT_TRUE(objs[0].top_z_m);
  EXPECT_NEAR(*objs[0].top_z_m, z_top, 0.02);

  // The same head yawed 40°: the floor is level, the rig's axes turn.
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(40 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<pp::StereoObject> turned{o};
  p.refine(turned, cv::Mat(), cv::Mat(), m1, m3, yaw);
  EXPECT_NEAR(turned[0].point_m.z(), centre_z, 0.01);

  // No floor configured: the centroid stays (the earlier behaviour).
  c.floor_z_m.reset();
  const pp::Pipeline no_floor(rig, c);
  std::vector<pp::StereoObject> same{o};
  no_floor.refine(same, cv::Mat(), cv::Mat(), m1, m3, Eigen::Matrix3d::Identity());
  EXPECT_NEAR(same[0].point_m.z(), floor_rig_z + 1.1, 1e-12);

  // Bottom cut in one camera only (3-omni's region ends above the panorama's last row): that camera's
  // edges are the object's own, its extent centre is used, not the floor.
  cv::Mat m3_short;
  pp::StereoObject raised = o;
  raised.r3 = draw(spec, rig.f3(), x, y, floor_rig_z + 0.6, z_top, m3_short);
  std::vector<pp::StereoObject> one_cut{raised};
  p.refine(one_cut, cv::Mat(), cv::Mat(), m1, m3_short, Eigen::Matrix3d::Identity());
  EXPECT_NEAR(one_cut[0].point_m.z(), floor_rig_z + 0.6 + 0.55, 0.01);
}

TEST(PipelineDirection, FloorHeightIsReadFromTheStereoSection) {
  EXPECT_EQ(read_yaml("stereo: {direction: extent_centre}\n").floor_z_m, pp::PipelineConfig{}.floor_z_m);
  EXPECT_DOUBLE_EQ(*read_yaml("stereo: {floor_z_m: -0.8}\n").floor_z_m, -0.8);
  EXPECT_FALSE(read_yaml("stereo: {floor_z_m: none}\n").floor_z_m);
  expect_refused_naming_key("stereo", "floor_z_m", {"abc", "-1.2m", "0.5", "-11", ".nan"});
  // The default robot's configuration file and the built-in default (hil.eval's `vision_pc detect`
  // runs without --config) give the same floor.
  const pp::PipelineConfig shipped = shipped_config(), built_in;
  EXPECT_EQ(shipped.floor_z_m, built_in.floor_z_m);
  EXPECT_EQ(shipped.hidden_bottom.height_share, built_in.hidden_bottom.height_share);
  EXPECT_EQ(shipped.hidden_bottom.top_tolerance_m, built_in.hidden_bottom.top_tolerance_m);
  EXPECT_EQ(shipped.occluder_depth_share, built_in.occluder_depth_share);
  EXPECT_DOUBLE_EQ(read_yaml("stereo: {occluder_depth_share: 0}\n").occluder_depth_share, 0.0);
  EXPECT_THROW(read_yaml("stereo: {occluder_depth_share: 0.95}\n"), panohead::config::ConfigError);
  EXPECT_EQ(shipped.cut_uncorrelated_bottom, built_in.cut_uncorrelated_bottom);
  EXPECT_FALSE(read_yaml("stereo: {cut_uncorrelated_bottom: false}\n").cut_uncorrelated_bottom);
  EXPECT_THROW(read_yaml("stereo: {cut_uncorrelated_bottom: 0.5}\n"), panohead::config::ConfigError);
  EXPECT_EQ(shipped.top_continuation_rows, built_in.top_continuation_rows);
  EXPECT_EQ(read_yaml("stereo: {top_continuation_rows: 0}\n").top_continuation_rows, 0);
  EXPECT_THROW(read_yaml("stereo: {top_continuation_rows: 41}\n"), panohead::config::ConfigError);
  EXPECT_THROW(read_yaml("stereo: {top_continuation_rows: 2.5}\n"), panohead::config::ConfigError);
  EXPECT_EQ(shipped.centre_between_ends, built_in.centre_between_ends);
  EXPECT_FALSE(read_yaml("stereo: {centre_between_ends: false}\n").centre_between_ends);
  EXPECT_EQ(shipped.top_continuation_agree, built_in.top_continuation_agree);
  EXPECT_TRUE(built_in.top_continuation_agree);
  EXPECT_FALSE(read_yaml("stereo: {top_continuation_agree: false}\n").top_continuation_agree);
  EXPECT_THROW(read_yaml("stereo: {top_continuation_agree: 2}\n"), panohead::config::ConfigError);
  EXPECT_EQ(shipped.bottom_agree, built_in.bottom_agree);
  EXPECT_TRUE(built_in.bottom_agree);
  EXPECT_FALSE(read_yaml("stereo: {bottom_agree: false}\n").bottom_agree);
  EXPECT_THROW(read_yaml("stereo: {bottom_agree: 1.5}\n"), panohead::config::ConfigError);
}

TEST(AgreeingTops, TheLowerTopIsContinuedUntilBothCamerasHeightsAgree) {
  // Two cameras 0.15 m apart in height, the object 2.2 m away, rows of 0.5°: the top edge 0.06 m
  // below the lower camera (1-omni) is at −1.56° from it and −5.46° from 3-omni.
  const double d_m = 2.2, row_rad = 0.5 * kDeg, z1_m = 0.0, z3_m = 0.15, top_m = -0.06;
  auto height_m = [&](std::size_t c, double el) { return (c == 0 ? z1_m : z3_m) + d_m * std::tan(el); };
  const double true1 = std::atan((top_m - z1_m) / d_m), true3 = std::atan((top_m - z3_m) / d_m);
  const double tol_m = d_m * row_rad;
  // 1-omni's top stopped 4 rows low (its continuation found 1 row), 3-omni's at the true top: 1-omni's
  // is continued until the two agree within a row's height, i.e. to within a row of its true top.
  auto tops = pp::agreeing_tops({true1 - 4 * row_rad, true3}, {1, 2}, 6, row_rad, tol_m, height_m);
  EXPECT_NEAR(tops[1], true3, 1e-12) << "the higher top is kept";
  EXPECT_LE(std::fabs(tops[0] - true1), row_rad + 1e-12) << (tops[0] - true1) / kDeg;
  EXPECT_LE(std::fabs(height_m(0, tops[0]) - height_m(1, tops[1])), tol_m);
  // The same from 3-omni's side.
  tops = pp::agreeing_tops({true1, true3 - 3 * row_rad}, {0, 0}, 6, row_rad, tol_m, height_m);
  EXPECT_NEAR(tops[0], true1, 1e-12);
  EXPECT_LE(std::fabs(tops[1] - true3), row_rad + 1e-12) << (tops[1] - true3) / kDeg;
  // At most max_rows continued rows in all: 1-omni had 5 of 6, so one more.
  tops = pp::agreeing_tops({true1 - 4 * row_rad, true3}, {5, 0}, 6, row_rad, tol_m, height_m);
  EXPECT_NEAR(tops[0], true1 - 3 * row_rad, 1e-12);
  // Already agreeing (within a row): unchanged.
  tops = pp::agreeing_tops({true1 - 0.5 * row_rad, true3}, {0, 0}, 6, row_rad, tol_m, height_m);
  EXPECT_NEAR(tops[0], true1 - 0.5 * row_rad, 1e-12);
  EXPECT_NEAR(tops[1], true3, 1e-12);
}

TEST(AgreeingBottoms, TheLowerBottomIsRaisedUntilBothCamerasHeightsAgree) {
  // Two cameras 0.15 m apart in height, the object's bottom end 2.2 m away, rows of 0.5°: the bottom
  // edge 0.5 m below 1-omni.
  const double d_m = 2.2, row_rad = 0.5 * kDeg, z1_m = 0.0, z3_m = 0.15, bottom_m = -0.5;
  auto height_m = [&](std::size_t c, double el) { return (c == 0 ? z1_m : z3_m) + d_m * std::tan(el); };
  const double true1 = std::atan((bottom_m - z1_m) / d_m), true3 = std::atan((bottom_m - z3_m) / d_m);
  const double tol_m = d_m * row_rad, top1 = 2.0 * kDeg, top3 = -2.0 * kDeg;
  // 3-omni's region has the place the object left fused below it, 5 rows: raised to within a row of
  // its true bottom, 1-omni's kept.
  auto bottoms = pp::agreeing_bottoms({true1, true3 - 5 * row_rad}, {top1, top3}, row_rad, tol_m, height_m);
  EXPECT_NEAR(bottoms[0], true1, 1e-12) << "the higher bottom is kept";
  EXPECT_LE(std::fabs(bottoms[1] - true3), row_rad + 1e-12) << (bottoms[1] - true3) / kDeg;
  EXPECT_LE(std::fabs(height_m(0, bottoms[0]) - height_m(1, bottoms[1])), tol_m);
  // The same from 1-omni's side.
  bottoms = pp::agreeing_bottoms({true1 - 4 * row_rad, true3}, {top1, top3}, row_rad, tol_m, height_m);
  EXPECT_NEAR(bottoms[1], true3, 1e-12);
  EXPECT_LE(std::fabs(bottoms[0] - true1), row_rad + 1e-12) << (bottoms[0] - true1) / kDeg;
  // Never raised to the camera's top: a 3-omni region whose top is 2 rows above its bottom.
  bottoms = pp::agreeing_bottoms({true1, true3 - 5 * row_rad}, {top1, true3 - 3 * row_rad}, row_rad, tol_m, height_m);
  EXPECT_NEAR(bottoms[1], true3 - 4 * row_rad, 1e-12);
  // Already agreeing (within a row): unchanged.
  bottoms = pp::agreeing_bottoms({true1 - 0.5 * row_rad, true3}, {top1, top3}, row_rad, tol_m, height_m);
  EXPECT_NEAR(bottoms[0], true1 - 0.5 * row_rad, 1e-12);
  EXPECT_NEAR(bottoms[1], true3, 1e-12);
}

TEST(PipelineDirection, IlluminationEventRatioIsReadAndCheckedAndTheFileEqualsTheBuiltIn) {
  EXPECT_DOUBLE_EQ(read_yaml("segmentation: {illumination_event_ratio: 0}\n").segmentation.illumination_event_ratio, 0.0);
  EXPECT_DOUBLE_EQ(read_yaml("segmentation: {illumination_event_ratio: 4.5}\n").segmentation.illumination_event_ratio, 4.5);
  expect_refused_naming_key("segmentation", "illumination_event_ratio", {"1.2", "-1", "101", "x"});
  EXPECT_EQ(shipped_config().segmentation.illumination_event_ratio,
            pp::PipelineConfig{}.segmentation.illumination_event_ratio);
}

TEST(PipelineDirection, ExactWhenStillIsReadAndCheckedAndTheFileEqualsTheBuiltIn) {
  EXPECT_TRUE(read_yaml("segmentation: {exact_when_still: true}\n").segmentation.exact_when_still);
  EXPECT_FALSE(read_yaml("segmentation: {exact_when_still: false}\n").segmentation.exact_when_still);
  expect_refused_naming_key("segmentation", "exact_when_still", {"1.5", "x"});
  EXPECT_EQ(shipped_config().segmentation.exact_when_still,
            pp::PipelineConfig{}.segmentation.exact_when_still);
}

TEST(PipelineDirection, ARegionBelowMinAreaIsPairedOnlyWithARegionOfTheOtherCamera) {
  // A thin upright object 2 m away: 1-omni's region 5 columns wide, 3-omni's 1 column (most of it
  // lost there), both below min_area_px in the second case.
  const pg::Rig rig = pg::default_rig();
  const pp::Pipeline p(rig, extent_only());
  const auto& spec = p.panorama();
  const double x = 2.0 * std::cos(60 * kDeg), y = 2.0 * std::sin(60 * kDeg);
  const auto region = [&](const Eigen::Vector3d& view, double z_lo, double z_hi, int cols) {
    cv::Mat mask = cv::Mat::zeros(spec.height_px, spec.width_px, CV_8UC1);
    const double d = std::hypot(x - view.x(), y - view.y()), az = std::atan2(y - view.y(), x - view.x());
    const int col = static_cast<int>(std::lround(spec.azimuth_to_col(az)));
    for (int i = 0; i < spec.height_px; ++i) {
      const double e = spec.row_to_elevation(i);
      if (e <= std::atan2(z_hi - view.z(), d) && e >= std::atan2(z_lo - view.z(), d))
        mask(cv::Rect(col - cols / 2, i, cols, 1)).setTo(255);
    }
    const auto r = pp::extract_regions(mask, cv::Mat(), cv::Mat::zeros(mask.size(), CV_8UC3), spec, 1);
    EXPECT_EQ(r.size(), 1u);
    return r.empty() ? pp::Region{} : r[0];
  };
  const double z_lo = rig.h_m - 0.5, z_hi = rig.h_m - 0.2;  // ≈ 9° tall: 17–18 rows
  const pp::Region big1 = region(rig.f1(), z_lo, z_hi, 5), small1 = region(rig.f1(), z_lo, z_hi, 1);
  const pp::Region small3 = region(rig.f3(), z_lo, z_hi, 1);
  const int min_area = pp::PipelineConfig{}.segmentation.min_area_px;
  ASSERT_GE(big1.area_px, min_area);
  ASSERT_LT(small3.area_px, min_area);
  ASSERT_LT(small1.area_px, min_area);
  ASSERT_EQ(p.match({big1}, {small3}).size(), 1u);
  EXPECT_NEAR(p.match({big1}, {small3})[0].depth_m, 2.0, 0.1);
  EXPECT_TRUE(p.match({small1}, {small3}).empty()) << "two partners make no pair";
}

TEST(PipelineDirection, MinPartnerAreaIsReadAndCheckedAndTheFileEqualsTheBuiltIn) {
  EXPECT_EQ(read_yaml("segmentation: {min_partner_area_px: 20}\n").segmentation.min_partner_area_px, 20);
  EXPECT_EQ(read_yaml("segmentation: {min_area_px: 40, min_partner_area_px: 40}\n").segmentation.min_partner_area_px, 40);
  expect_refused_naming_key("segmentation", "min_partner_area_px", {"0", "31", "2.5", "x"});
  EXPECT_EQ(shipped_config().segmentation.min_partner_area_px,
            pp::PipelineConfig{}.segmentation.min_partner_area_px);
}

TEST(PipelineDirection, GhostMovingNowIsReadAndCheckedAndTheFileEqualsTheBuiltIn) {
  EXPECT_TRUE(read_yaml("segmentation: {ghost_moving_now: true}\n").segmentation.ghost_moving_now);
  EXPECT_FALSE(read_yaml("segmentation: {ghost_moving_now: false}\n").segmentation.ghost_moving_now);
  expect_refused_naming_key("segmentation", "ghost_moving_now", {"1.5", "x"});
  EXPECT_EQ(shipped_config().segmentation.ghost_moving_now,
            pp::PipelineConfig{}.segmentation.ghost_moving_now);
}

TEST(PipelineDirection, GhostNewEdgeKeysAreReadAndCheckedAndTheFileEqualsTheBuiltIn) {
  EXPECT_DOUBLE_EQ(read_yaml("segmentation: {ghost_new_edge_ratio: 0}\n").segmentation.ghost_new_edge_ratio, 0.0);
  EXPECT_DOUBLE_EQ(read_yaml("segmentation: {ghost_new_edge_ratio: 3}\n").segmentation.ghost_new_edge_ratio, 3.0);
  EXPECT_EQ(read_yaml("segmentation: {ghost_new_edge_reach_px: 4}\n").segmentation.ghost_new_edge_reach_px, 4);
  expect_refused_naming_key("segmentation", "ghost_new_edge_ratio", {"0.5", "-1", "21", "x"});
  expect_refused_naming_key("segmentation", "ghost_new_edge_px", {"0", "1.5", "x"});
  expect_refused_naming_key("segmentation", "ghost_new_edge_extent_px", {"0", "1001", "x"});
  expect_refused_naming_key("segmentation", "ghost_new_edge_reach_px", {"-1", "21", "x"});
  const auto from_file = shipped_config().segmentation;
  const pp::PipelineConfig built_in;
  EXPECT_EQ(from_file.ghost_new_edge_ratio, built_in.segmentation.ghost_new_edge_ratio);
  EXPECT_EQ(from_file.ghost_new_edge_px, built_in.segmentation.ghost_new_edge_px);
  EXPECT_EQ(from_file.ghost_new_edge_extent_px, built_in.segmentation.ghost_new_edge_extent_px);
  EXPECT_EQ(from_file.ghost_new_edge_reach_px, built_in.segmentation.ghost_new_edge_reach_px);
}

TEST(PipelineDirection, BottomCutObjectTakesItsCentreFromTheRememberedHeight) {
  const Eigen::Vector3d f2(0, 0, 0.07);
  const pp::HiddenBottomRule hidden;
  std::unordered_map<int, pp::RememberedExtent> memory;
  // Frame 1: track 4 seen whole, 1.7 m tall.
  pp::FrameResult whole;
  pp::StereoObject seen;
  seen.point_m = Eigen::Vector3d(2.0, 0.0, -0.3);
  seen.top_z_m = 0.55;
  seen.height_m = 1.7;
  seen.stands = true;
  whole.detections = {seen};
  pp::Track t;
  t.id = 4;
  t.observation = 0;
  whole.tracks = {t};
  pp::apply_remembered_heights(memory, whole, Eigen::Matrix3d::Identity(), 0.1, f2, hidden);
  ASSERT_EQ(memory.count(4), 1u);
  EXPECT_DOUBLE_EQ(memory[4].height_m, 1.7);
  EXPECT_DOUBLE_EQ(memory[4].top_z_m, 0.65) << "about the neck pivot: the rig origin is 0.1 m above it";
  EXPECT_NEAR(whole.detections[0].point_m.z(), -0.3, 1e-12) << "seen whole: left as it is";
  // Frame 2: nearer, feet cut: only the top (0.56) is known; the centroid put the point at z = 0.
  pp::FrameResult cut;
  pp::StereoObject top_only;
  top_only.point_m = Eigen::Vector3d(1.5, 0.5, 0.0);
  top_only.top_z_m = 0.56;
  cut.detections = {top_only};
  cut.tracks = {t};
  pp::apply_remembered_heights(memory, cut, Eigen::Matrix3d::Identity(), 0.1, f2, hidden);
  EXPECT_NEAR(cut.detections[0].point_m.z(), 0.56 - 0.85, 1e-12);
  EXPECT_NEAR(cut.tracks[0].elevation_rad, std::atan2(0.56 - 0.85 - f2.z(), std::hypot(1.5, 0.5)), 1e-12);
  EXPECT_NEAR(cut.tracks[0].azimuth_rad, std::atan2(0.5, 1.5), 1e-12);
  // Another track with a cut bottom and no memory keeps its point; memory of vanished tracks is dropped.
  pp::FrameResult other = cut;
  other.detections[0].point_m = Eigen::Vector3d(1.5, 0.5, 0.0);
  other.tracks[0].id = 9;
  pp::apply_remembered_heights(memory, other, Eigen::Matrix3d::Identity(), 0.1, f2, hidden);
  EXPECT_NEAR(other.detections[0].point_m.z(), 0.0, 1e-12);
  EXPECT_EQ(memory.count(4), 0u);
}

TEST(PipelineDirection, HiddenBottomTakesItsCentreFromTheRememberedHeight) {
  const Eigen::Vector3d f2(0, 0, 0.07);
  const pp::HiddenBottomRule hidden{.height_share = 0.25, .top_tolerance_m = 0.1};
  std::unordered_map<int, pp::RememberedExtent> memory;
  pp::Track t;
  t.id = 7;
  t.observation = 0;
  // Stands: as refine() says of its visible extent, the bottom edge at the floor.
  auto frame = [&](double top_z_m, double height_m) {
    return remembered_centre_z(memory, t, hidden, f2, 3.0, -1.0, top_z_m, height_m, true);
  };
  EXPECT_NEAR(frame(0.30, 1.65), 0.30 - 0.825, 1e-12) << "seen whole";
  // The legs go behind a sofa: the bottom edge seen is the sofa's (0.85 m visible), the top stays.
  EXPECT_NEAR(frame(0.32, 0.85), 0.32 - 0.825, 1e-12);
  EXPECT_DOUBLE_EQ(memory[7].height_m, 1.65) << "a hidden bottom is not remembered";
  // Shorter by less than the share: measured, remembered.
  EXPECT_NEAR(frame(0.30, 1.40), 0.30 - 0.70, 1e-12);
  EXPECT_DOUBLE_EQ(memory[7].height_m, 1.40);
  // Shorter with the top lower too (sitting down, crouching): the object changed, measured.
  EXPECT_NEAR(frame(-0.05, 0.95), -0.05 - 0.475, 1e-12);
  EXPECT_DOUBLE_EQ(memory[7].height_m, 0.95);
  // The rule off: measured.
  memory.clear();
  const pp::HiddenBottomRule off{.height_share = 0.0, .top_tolerance_m = 0.1};
  pp::FrameResult r;
  pp::StereoObject o;
  o.top_z_m = 0.3, o.height_m = 1.65, o.point_m = Eigen::Vector3d(3.0, -1.0, 0.3 - 0.825);
  o.stands = true;
  r.detections = {o};
  r.tracks = {t};
  pp::apply_remembered_heights(memory, r, Eigen::Matrix3d::Identity(), 0.1, f2, off);
  r.detections[0].height_m = 0.85, r.detections[0].point_m.z() = 0.3 - 0.425;
  pp::apply_remembered_heights(memory, r, Eigen::Matrix3d::Identity(), 0.1, f2, off);
  EXPECT_NEAR(r.detections[0].point_m.z(), 0.3 - 0.425, 1e-12);
}

TEST(PipelineDirection, AnExtentAboveTheFloorIsNotRememberedSoAShorterOneIsMeasured) {
  // hil.eval case 3: an arm seen whole hanging (0.55 m, its bottom edge above the floor), then
  // swung toward the cameras — shorter, its top (the shoulder) in place. Nothing hides its bottom:
  // the remembered-height rule would put its centre 0.1 m too low (3° at 1.5 m).
  const Eigen::Vector3d f2(0, 0, 0.07);
  const pp::HiddenBottomRule hidden{.height_share = 0.25, .top_tolerance_m = 0.1};
  std::unordered_map<int, pp::RememberedExtent> memory;
  pp::Track t;
  t.id = 3;
  t.observation = 0;
  auto frame = [&](double top_z_m, double height_m, bool stands) {
    return remembered_centre_z(memory, t, hidden, f2, 1.5, 0.8, top_z_m, height_m, stands);
  };
  EXPECT_NEAR(frame(0.05, 0.55, false), 0.05 - 0.275, 1e-12) << "seen whole";
  EXPECT_EQ(memory.count(3), 0u) << "above the floor: not remembered";
  EXPECT_NEAR(frame(0.06, 0.30, false), 0.06 - 0.15, 1e-12) << "shorter, top in place: measured";
  // The same track standing (a person stepping onto the floor in view) is remembered again; an
  // extent of it above the floor later forgets it.
  EXPECT_NEAR(frame(0.30, 1.65, true), 0.30 - 0.825, 1e-12);
  EXPECT_EQ(memory.count(3), 1u);
  EXPECT_NEAR(frame(0.30, 1.60, false), 0.30 - 0.80, 1e-12);
  EXPECT_EQ(memory.count(3), 0u);
}
