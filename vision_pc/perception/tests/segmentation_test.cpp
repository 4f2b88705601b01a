#include "panohead/perception/segmentation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>
#include <numbers>

#include "../src/order_stats.hpp"
#include "panohead/perception/ego_motion.hpp"
#include "synthetic.hpp"

namespace panohead::perception {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct World {
  PanoramaSpec spec{.width_px = 360, .height_px = 90, .elevation_min_rad = -45 * kDeg, .elevation_max_rad = 45 * kDeg, .level = 0};
  cv::Mat bg = testing::texture(720, 240, 11, 2.5);  // base-frame world, elevation ±60°, band-limited for a 1°/px panorama
  cv::Mat obj = testing::texture(64, 64, 12, 1.0);
  cv::Mat valid = cv::Mat(90, 360, CV_8UC1, cv::Scalar(255));
  cv::Mat frame(const Eigen::Matrix3d& r, const std::vector<testing::Disk>& disks, double gain = 1, double offset = 0) const {
    return testing::render(spec, r, bg, -60 * kDeg, 60 * kDeg, disks, obj, gain, offset);
  }
};

Eigen::Matrix3d yaw(double a) { return head_rotation({0, a, 0, 0}); }

// A still head and one disk at elevation 5° (its texture moving with it), at azimuth
// az0_deg + step_deg·t in frame t: each frame's regions, frames 0 … frames − 1.
std::vector<std::vector<Region>> still_head_disk_regions(const SegmentationConfig& c, int frames, double az0_deg,
                                                         double step_deg, double radius_deg) {
  const World w;
  MotionSegmenter seg(w.spec, w.valid, c);
  std::vector<std::vector<Region>> out;
  for (int t = 0; t < frames; ++t)
    out.push_back(seg.process(w.frame(Eigen::Matrix3d::Identity(), {{(az0_deg + step_deg * t) * kDeg, 5 * kDeg, radius_deg * kDeg}}),
                              Eigen::Matrix3d::Identity(), true));
  return out;
}
Eigen::Matrix3d pitch(double a) { return head_rotation({0, 0, a, 0}); }

TEST(Segmentation, StaticHeadFindsTheMoverAtItsCurrentPosition) {
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  std::vector<Region> regions;
  for (int t = 0; t < 10; ++t) {
    regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{(20 + 4.0 * t) * kDeg, 5 * kDeg, 5 * kDeg}}),
                          Eigen::Matrix3d::Identity(), true);
    if (t == 0) {
      EXPECT_TRUE(regions.empty()) << "decided with no stored frame";
    }
  }
  ASSERT_EQ(regions.size(), 1u);
  // At t = 9 the disk is at 56°: the background median holds no ghost of it at 52° or 48°.
  EXPECT_NEAR(regions[0].azimuth_rad / kDeg, 56.0, 1.0);
  EXPECT_NEAR(regions[0].elevation_rad / kDeg, 5.0, 1.0);
  EXPECT_GT(regions[0].motion, SegmentationConfig{}.threshold);
}

TEST(Segmentation, TorsoAndFeetSixteenRowsApartAreOneRegion) {
  // A walker's legs over a background of their own tone are not flagged (head_and_person_move frame
  // 33, 3-omni: torso and feet two regions): they must stay one region, or the centroid is the
  // torso's alone and no longer meets the other camera's ray. Disks of 6° at ±14° elevation, 1 px/°:
  // their flagged extents are 16 rows apart.
  const auto region_count = [](const SegmentationConfig& c) {
    const World w;
    MotionSegmenter seg(w.spec, w.valid, c);
    std::vector<Region> regions;
    for (int t = 0; t < 8; ++t) {
      const double az = (20 + 4.0 * t) * kDeg;
      regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{az, 14 * kDeg, 6 * kDeg}, {az, -14 * kDeg, 6 * kDeg}}),
                            Eigen::Matrix3d::Identity(), true);
    }
    return regions.size();
  };
  EXPECT_EQ(region_count(SegmentationConfig{}), 1u);
  SegmentationConfig shorter;
  shorter.vertical_close_px = 15;
  EXPECT_EQ(region_count(shorter), 2u) << "the synthetic gap no longer tells the closing lengths apart";
}

TEST(Segmentation, BootstrapDecidesTheThirdFrameAndKeepsTheFirstFramesMoversOutOfTheMedian) {
  // Frames 0 and 1 are stored before any decision. Three-frame differencing at frame 2 labels the
  // mover in all three, so frame 2 is decided (the disk where it is, no region where it was) and the
  // first medians at frames 3 and 4 do not hold it (no ghost fused to it, which would pull the
  // region back toward the start).
  World w;
  for (const bool bootstrap : {true, false}) {
    SegmentationConfig cfg;
    cfg.bootstrap = bootstrap;
    MotionSegmenter seg(w.spec, w.valid, cfg);
    for (int t = 0; t < 5; ++t) {
      // 5°/frame, radius 4°: the first positions overlap, and every pixel of frame 2's disk is
      // background in one of frames 0 and 1 (what can be decided from two stored frames).
      const double az_deg = 20 + 5.0 * t;
      const auto regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{az_deg * kDeg, 5 * kDeg, 4 * kDeg}}),
                                       Eigen::Matrix3d::Identity(), true);
      if (t < 2) continue;
      if (!bootstrap) {
        if (t == 2) {
          EXPECT_TRUE(regions.empty()) << "without the bootstrap nothing is decided before min_history";
        }
        continue;
      }
      ASSERT_EQ(regions.size(), 1u) << "t = " << t;
      // Frame 2's output also holds where it differs from both stored frames
      // (bootstrap_difference_mask), which takes in the strip its textured disk left since frame 1
      // (moved by less than its diameter): its region lags by ≈ 1.6° there, not after.
      const double tolerance_deg = t == 2 ? 2.0 : 1.0;
      EXPECT_NEAR(regions[0].azimuth_rad / kDeg, az_deg, tolerance_deg) << "t = " << t;
      EXPECT_NEAR(regions[0].elevation_rad / kDeg, 5.0, 1.0) << "t = " << t;
    }
  }
}

TEST(Segmentation, BootstrapFrameFindsATexturedMoverOverlappingItsFirstPositions) {
  // A textured disk of radius 6° moving 2°/frame covers most of its frame-2 place in frames 0 and 1:
  // the two-sample background there is its own copy (or none), so the residual flags it in parts.
  // Where frame 2 differs from both stored frames (its texture moved) gives the whole disk.
  const auto at_frame_2 = [](bool difference_mask) {
    SegmentationConfig cfg;
    cfg.bootstrap_difference_mask = difference_mask;
    return still_head_disk_regions(cfg, 3, 20.0, 2.0, 6.0).back();
  };
  const auto regions = at_frame_2(true);
  ASSERT_EQ(regions.size(), 1u);
  EXPECT_NEAR(regions[0].azimuth_rad / kDeg, 24.0, 1.0);
  EXPECT_NEAR(regions[0].elevation_rad / kDeg, 5.0, 1.0);
  EXPECT_GT(regions[0].area_px, 0.7 * std::numbers::pi * 36) << "most of the disk (1 px/°)";
  const auto without = at_frame_2(false);
  double largest = 0;
  for (const auto& r : without) largest = std::max(largest, r.area_px);
  EXPECT_LT(largest, 0.7 * std::numbers::pi * 36) << "the synthetic no longer shows the residual's partial region";
}

TEST(Segmentation, SecondFrameReportsTheMoverNotThePlaceItLeft) {
  // One stored frame: frame 1 differs from frame 0 where the disk is now and where it was; the place
  // it left has its outline in frame 0 and is dropped. Nothing of it is stored: frame 2 is decided
  // as without the key. (A disk moving by less than its diameter is one region with the place it
  // left: 5°/frame, r 4°, lags 2.4° at frame 1; 10°/frame, the closing joins the two.)
  const auto run = [](bool second_frame) {
    SegmentationConfig cfg;
    cfg.bootstrap_second_frame = second_frame;
    return still_head_disk_regions(cfg, 4, 20.0, 15.0, 4.0);
  };
  const auto with = run(true), without = run(false);
  EXPECT_TRUE(with[0].empty());
  ASSERT_EQ(with[1].size(), 1u) << "the place the disk left (20°) is not reported";
  EXPECT_NEAR(with[1][0].azimuth_rad / kDeg, 35.0, 1.0);
  EXPECT_NEAR(with[1][0].elevation_rad / kDeg, 5.0, 1.0);
  EXPECT_TRUE(without[1].empty());
  for (int t : {2, 3}) {
    ASSERT_EQ(with[t].size(), without[t].size()) << "t = " << t;
    for (std::size_t k = 0; k < with[t].size(); ++k) EXPECT_EQ(with[t][k].area_px, without[t][k].area_px) << "t = " << t;
  }
}

TEST(Segmentation, HeadPitchIsCompensatedFromJointStates) {
  World w;
  MotionSegmenter with_pose(w.spec, w.valid, SegmentationConfig{});
  MotionSegmenter without_pose(w.spec, w.valid, SegmentationConfig{});
  std::size_t fp_with = 0;
  double sigma_with = 0, sigma_without = 0;
  for (int t = 0; t < 8; ++t) {
    // 3°/frame pitch: not a rigid shift of the panorama (columns at ±90° azimuth roll instead), so
    // the affine fit alone cannot register it.
    const Eigen::Matrix3d r = pitch(3.0 * t * kDeg);
    const cv::Mat f = w.frame(r, {});
    SegmentationStats a, b;
    fp_with += with_pose.process(f, r, true, &a).size();
    without_pose.process(f, Eigen::Matrix3d::Identity(), false, &b);
    if (t > 0) {
      EXPECT_TRUE(a.have_prediction);
      EXPECT_FALSE(b.have_prediction);
      sigma_with += a.dominant.sigma;
      sigma_without += b.dominant.sigma;
    }
  }
  EXPECT_EQ(fp_with, 0u);
  EXPECT_GT(sigma_without, 3.0 * sigma_with) << "the prediction should register what the affine fit cannot";
}

TEST(Segmentation, HeadYawWithMoverOnlyTheMover) {
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  Mog2Segmenter mog(w.spec, w.valid, SegmentationConfig{});
  std::vector<Region> regions;
  for (int t = 0; t < 10; ++t) {
    const Eigen::Matrix3d r = yaw(2.0 * t * kDeg) * pitch(1.0 * t * kDeg);
    const cv::Mat f = w.frame(r, {{(-60 - 3.0 * t) * kDeg, -10 * kDeg, 7 * kDeg}});
    regions = seg.process(f, r, true);
    mog.process(f);
  }
  ASSERT_EQ(regions.size(), 1u);
  // Angles are in the rig frame: the disk's base azimuth −87° seen from a rig yawed 18°, pitched 9°.
  const Eigen::Matrix3d r = yaw(18 * kDeg) * pitch(9 * kDeg);
  const double a = -87 * kDeg, e = -10 * kDeg;
  const Eigen::Vector3d d = r.transpose() * Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  EXPECT_NEAR(regions[0].azimuth_rad, std::atan2(d.y(), d.x()), 1.0 * kDeg);
  EXPECT_NEAR(regions[0].elevation_rad, std::asin(d.z()), 1.0 * kDeg);
  // MOG2 (static-camera background model) sees the moving background as foreground: the baseline
  // this pipeline has to beat under ego-motion.
  const double total = static_cast<double>(w.valid.total());
  EXPECT_GT(cv::countNonZero(mog.last_mask()) / total, 0.3);
  EXPECT_LT(cv::countNonZero(seg.last_mask()) / total, 0.03);
}

TEST(Segmentation, GlobalLightingChangeIsNotMotion) {
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  std::size_t regions = 0;
  const double gains[] = {1.0, 1.0, 1.25, 1.25, 0.8};
  const double offsets[] = {0, 0, 12, 12, -5};
  for (int t = 0; t < 5; ++t) regions += seg.process(w.frame(Eigen::Matrix3d::Identity(), {}, gains[t], offsets[t]),
                                                      Eigen::Matrix3d::Identity(), true).size();
  EXPECT_EQ(regions, 0u);
}

// A lamp switched on at frame kOnFrame: the room brightens unevenly (gain 1.12 → 1.28 across the
// azimuths) and a static round object under the lamp, lit from a new direction, turns from a
// uniform grey into a top-lit ball (bright top, shadowed bottom) — shading no window of gain,
// offset and slope fits where the window also holds the wall (hil.eval lighting_change frame 28).
// A textured disk moves elsewhere in every frame.
struct LampScene {
  World w;
  static constexpr int kOnFrame = 6;
  static constexpr double kBallAzDeg = 40, kBallElDeg = 0, kBallRadiusDeg = 8;
  cv::Mat frame(int t, double mover_az_deg) const {
    cv::Mat f = w.frame(Eigen::Matrix3d::Identity(), {{mover_az_deg * kDeg, -20 * kDeg, 5 * kDeg}});
    const bool on = t >= kOnFrame;
    for (int i = 0; i < f.rows; ++i)
      for (int j = 0; j < f.cols; ++j) {
        const double az_deg = w.spec.col_to_azimuth(j) / kDeg, el_deg = w.spec.row_to_elevation(i) / kDeg;
        const double da = az_deg - kBallAzDeg, de = el_deg - kBallElDeg;
        auto& px = f.at<cv::Vec3b>(i, j);
        if (da * da + de * de < kBallRadiusDeg * kBallRadiusDeg) {
          // Before: lit evenly (grey 120); after: Lambert shading of a sphere under a light from
          // above and in front, l = (0, 0.8, 0.6) in (across, up, toward the camera).
          const double x = da / kBallRadiusDeg, y = de / kBallRadiusDeg, z = std::sqrt(1 - x * x - y * y);
          const double v = on ? 30 + 225 * std::max(0.0, 0.8 * y + 0.6 * z) : 120;
          px = cv::Vec3b::all(cv::saturate_cast<uchar>(v));
        } else if (on) {
          const double g = 1.2 + 0.08 * std::cos((az_deg - kBallAzDeg) * kDeg);
          for (int c = 0; c < 3; ++c) px[c] = cv::saturate_cast<uchar>(px[c] * g);
        }
      }
    return f;
  }
};

TEST(Segmentation, LampSwitchedOnIsALightingEventNotMotion) {
  // Without the event rule the ball is reported in the frame the lamp comes on (the check that this
  // scene tests the rule); with it nothing is reported near the ball in any frame, and the mover is
  // found again once the background has the new light (not in the 4 frames before: against a
  // background of the old light σ is ≈ 10× the noise, the known cost of a median background).
  const auto run = [](double event_ratio, std::vector<int>& ball_frames, std::vector<int>& mover_frames,
                      std::vector<int>& event_frames) {
    const LampScene scene;
    SegmentationConfig cfg;
    cfg.illumination_event_ratio = event_ratio;
    MotionSegmenter seg(scene.w.spec, scene.w.valid, cfg);
    for (int t = 0; t < 16; ++t) {
      const double mover_az_deg = -120 + 4.0 * t;
      SegmentationStats stats;
      const auto regions = seg.process(scene.frame(t, mover_az_deg), Eigen::Matrix3d::Identity(), true, &stats);
      if (stats.illumination_event) {
        event_frames.push_back(t);
        EXPECT_EQ(cv::countNonZero(seg.last_mask()), 0) << "an event frame's output mask shows pixels, t = " << t;
      }
      for (const auto& r : regions) {
        if (std::fabs(r.azimuth_rad / kDeg - LampScene::kBallAzDeg) < 10) ball_frames.push_back(t);
        if (std::fabs(r.azimuth_rad / kDeg - mover_az_deg) < 3) mover_frames.push_back(t);  // hil.eval's gate
      }
    }
  };
  std::vector<int> ball_off, mover_off, events_off;
  run(0.0, ball_off, mover_off, events_off);
  EXPECT_TRUE(events_off.empty());
  ASSERT_FALSE(ball_off.empty()) << "the lit ball is no longer reported without the event rule: the scene tests nothing";
  EXPECT_EQ(ball_off.front(), LampScene::kOnFrame);
  std::vector<int> ball, mover, events;
  run(SegmentationConfig{}.illumination_event_ratio, ball, mover, events);
  EXPECT_EQ(events, std::vector<int>{LampScene::kOnFrame});
  EXPECT_TRUE(ball.empty()) << "the ball is reported at frame " << ball.front();
  for (int t = 3; t < LampScene::kOnFrame; ++t)
    EXPECT_NE(std::find(mover.begin(), mover.end(), t), mover.end()) << "mover missed at frame " << t;
  EXPECT_NE(std::find(mover.begin(), mover.end(), 15), mover.end()) << "mover not found again after the lamp came on";
}

TEST(Segmentation, WideMoverOverNoiseIsNoLightingEvent) {
  // The event rule compares the median |frame − background| of consecutive frames: a mover
  // covering 30 % of the panorama, in noise of σ = 3 grey levels, raises it well below 3×.
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  const cv::Mat band = testing::texture(108, w.spec.height_px, 21, 1.0);
  cv::RNG rng(5);
  int found = 0;
  for (int t = 0; t < 12; ++t) {
    cv::Mat f = w.frame(Eigen::Matrix3d::Identity(), {});
    const int x0 = 20 + 4 * t;
    band.copyTo(f(cv::Rect(x0, 0, band.cols, band.rows)));
    cv::Mat noise(f.size(), CV_16SC3);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(3));
    cv::Mat f16;
    f.convertTo(f16, CV_16SC3);
    f16 += noise;
    f16.convertTo(f, CV_8UC3);
    SegmentationStats stats;
    const auto regions = seg.process(f, Eigen::Matrix3d::Identity(), true, &stats);
    EXPECT_FALSE(stats.illumination_event) << "t = " << t << ", σ " << stats.noise_sigma;
    if (t >= 3) {
      EXPECT_GT(stats.noise_sigma, 2.0) << "the noise does not reach σ: the rule is not exercised";
      const double centre_deg = w.spec.col_to_azimuth(x0 + band.cols / 2.0) / kDeg;
      found += std::any_of(regions.begin(), regions.end(), [&](const Region& r) {
        return std::fabs(r.azimuth_rad / kDeg - centre_deg) < 20;
      });
    }
  }
  EXPECT_GE(found, 7) << "the wide band is not found in most frames";
}

TEST(Segmentation, RegionAcrossThe360SeamIsOneRegion) {
  PanoramaSpec spec{.width_px = 100, .height_px = 20, .elevation_min_rad = -0.5, .elevation_max_rad = 0.5, .level = 0};
  cv::Mat mask = cv::Mat::zeros(20, 100, CV_8UC1);
  mask(cv::Rect(0, 5, 4, 6)).setTo(255);
  mask(cv::Rect(96, 5, 4, 6)).setTo(255);
  const cv::Mat bgr(20, 100, CV_8UC3, cv::Scalar(10, 20, 30));
  const auto regions = extract_regions(mask, cv::Mat(), bgr, spec, 1);
  ASSERT_EQ(regions.size(), 1u);
  EXPECT_NEAR(std::fabs(regions[0].azimuth_rad), std::numbers::pi, 1e-9);
  EXPECT_DOUBLE_EQ(regions[0].area_px, 48.0);
  EXPECT_EQ(regions[0].bbox.width, 8);
  EXPECT_NEAR(regions[0].rgb_mean[0], 30.0, 1e-9);  // RGB order out, BGR in
  EXPECT_NEAR(regions[0].rgb_var[2], 0.0, 1e-9);
}


TEST(Segmentation, LocalLightingChangeIsNotMotionButAMoverStillIs) {
  // A lamp switched off over a flat wall (a smooth ramp, no texture for a local correlation to
  // hold on to): a smooth, spatially varying gain (down to 0.55 at its centre) from frame 5 on,
  // while a textured disk keeps moving elsewhere.
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  cv::Mat lamp(w.spec.height_px, w.spec.width_px, CV_32FC3);
  for (int i = 0; i < lamp.rows; ++i)
    for (int j = 0; j < lamp.cols; ++j) {
      const double dx = (j - 250) / 30.0, dy = (i - 45) / 30.0;
      const auto g = static_cast<float>(1.0 - 0.45 * std::exp(-(dx * dx + dy * dy)));
      lamp.at<cv::Vec3f>(i, j) = cv::Vec3f(g, g, g);
    }
  std::vector<Region> regions;
  std::size_t lit_regions = 0;
  for (int t = 0; t < 10; ++t) {
    cv::Mat f = w.frame(Eigen::Matrix3d::Identity(), {{(-120 + 4.0 * t) * kDeg, 0.0, 5 * kDeg}});
    for (int i = 10; i < 80; ++i)
      for (int j = 190; j < 310; ++j) f.at<cv::Vec3b>(i, j) = cv::Vec3b::all(static_cast<uchar>(60 + j / 3 + i / 2));
    if (t >= 5) {
      cv::Mat ff;
      f.convertTo(ff, CV_32FC3);
      ff = ff.mul(lamp);
      ff.convertTo(f, CV_8UC3);
    }
    regions = seg.process(f, Eigen::Matrix3d::Identity(), true);
    for (const auto& r : regions) lit_regions += std::fabs(r.azimuth_rad / kDeg - 70.0) < 35.0;  // column 250 ↔ +70°
  }
  EXPECT_EQ(lit_regions, 0u);
  ASSERT_EQ(regions.size(), 1u);
  EXPECT_NEAR(regions[0].azimuth_rad / kDeg, -84.0, 1.0);
}

TEST(Segmentation, ObjectThatStopsIsNoLongerReportedAsMoving) {
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  std::vector<std::size_t> counts;
  for (int t = 0; t < 12; ++t) {
    const double az = (20 + 4.0 * std::min(t, 7)) * kDeg;  // moves until t = 7, then stays at 48°
    counts.push_back(seg.process(w.frame(Eigen::Matrix3d::Identity(), {{az, 5 * kDeg, 5 * kDeg}}),
                                 Eigen::Matrix3d::Identity(), true).size());
  }
  EXPECT_EQ(counts[7], 1u) << "still moving at t = 7";
  for (int t = 9; t < 12; ++t) EXPECT_EQ(counts[static_cast<std::size_t>(t)], 0u) << "stopped since t = 7, reported at t = " << t;
}

// A mover too small for a region of its own (below min_area_px: a disk of 24–28 flagged px) is
// returned down to min_partner_area_px, for the pipeline to keep as the other camera's partner of
// a region; not when min_partner_area_px equals min_area_px.
TEST(Segmentation, RegionBelowMinAreaIsReturnedDownToMinPartnerArea) {
  const auto areas = [](const SegmentationConfig& c) {
    std::vector<double> a;
    for (const auto& regions : still_head_disk_regions(c, 8, 20.0, 5.0, 3.4))
      a.push_back(regions.size() == 1 ? regions[0].area_px : regions.empty() ? 0.0 : -1.0);
    return a;
  };
  const SegmentationConfig c;
  const auto with = areas(c);
  for (std::size_t t = 3; t < with.size(); ++t) {
    EXPECT_GE(with[t], c.min_partner_area_px) << "t = " << t;
    EXPECT_LT(with[t], c.min_area_px) << "t = " << t << ": the disk is no longer below min_area_px";
  }
  // From t = 3 (the first frames are decided by differencing, which holds more than the disk).
  SegmentationConfig off;
  off.min_partner_area_px = off.min_area_px;
  const auto without = areas(off);
  for (std::size_t t = 3; t < without.size(); ++t) EXPECT_EQ(without[t], 0.0) << "t = " << t;
}

// A person pacing near the head: a disk much wider than its motion per frame slows down at its
// turning point, so its inner pixels are covered in all N stored frames; the median of all
// samples there is the disk itself, which then trails the returning mover as a fused ghost
// (the region is shifted, or judged a ghost whole). The held background keeps the wall seen
// there before, so the returning disk is found where it is.
void expect_wide_mover_turning_slowly_found(const SegmentationConfig& c) {
  World w;
  MotionSegmenter seg(w.spec, w.valid, c);
  int found = 0, checked = 0;
  for (int t = 0; t < 27; ++t) {
    // 3°/frame from −6° to 30° (t = 12), 10 frames within ±1° of 31° (the turning point), back at
    // 3°/frame; the first frames (stored before any decision) stay clear of where it is checked.
    const double az_deg = t <= 12 ? -6.0 + 3.0 * t : (t <= 22 ? 31.0 + (t % 3 == 0 ? 0.0 : (t % 2 ? 1.0 : -1.0))
                                                               : 31.0 - 3.0 * (t - 22));
    const auto regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{az_deg * kDeg, 0.0, 8 * kDeg}}),
                                     Eigen::Matrix3d::Identity(), true);
    if (t < 24) continue;
    ++checked;
    if (regions.size() == 1 && std::fabs(regions[0].azimuth_rad / kDeg - az_deg) < 2.0) ++found;
    for (const auto& r : regions) EXPECT_LT(std::fabs(r.azimuth_rad / kDeg - az_deg), 2.0) << "t = " << t;
  }
  EXPECT_EQ(found, checked) << "the returning disk alone, where it is";
}

TEST(Segmentation, WideMoverTurningSlowlyDoesNotLearnItselfIntoTheBackground) {
  expect_wide_mover_turning_slowly_found(SegmentationConfig{});
}

TEST(Segmentation, PlaceAnObjectLeftStaysOutOfTheOutputWhileNotAbsorbed) {
  // An object at rest for 10 frames (learnt into the background) starts moving: the place it
  // left is a ghost fused to it. The fused-ghost split drops that part every frame; it is kept out
  // of the background (stored as moving) rather than absorbed, since on a real mover's periodic
  // interior (a checkered shirt moving by its period) the split can be wrong, and absorbing puts
  // the mover into the background. So the ghost must not come back as a region of its own.
  // (This guards the change; it passes with absorption too: no synthetic mover found so far makes
  // the split misjudge a mover's interior as on hil.eval's case 2, see docs/perception.md.)
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  for (int t = 0; t < 24; ++t) {
    const double az_deg = t < 10 ? -30.0 : -30.0 + 3.0 * (t - 9);
    const auto regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{az_deg * kDeg, 0.0, 6 * kDeg}}),
                                     Eigen::Matrix3d::Identity(), true);
    if (t < 16) continue;  // the first frames of the motion: the region is the disk and a trailing part of its rest place
    for (const auto& r : regions) EXPECT_LT(std::fabs(r.azimuth_rad / kDeg - az_deg), 1.5) << "t = " << t;
    EXPECT_EQ(regions.size(), 1u) << "t = " << t;
  }
}

TEST(Segmentation, BodyStripedAlongItsMotionIsNotLearntAsAGhost) {
  // hil.eval case 2's far person A: a body with horizontal stripes walking sideways in front of a
  // horizontally striped wall, wider (15 px) than its motion per frame (3 px). Its interior does
  // not change from frame to frame, so the first frames (and any frame that flags only its edges)
  // put it into the stack; a region found next, with the body's own copy a few pixels behind in
  // the background, can pass the ghost test. Absorbed, it is written into every stored frame and
  // the body is lost frame after frame (without the rule: found in 1 of the 12 frames checked);
  // a ghost is absorbed only once it is static.
  World w;
  const cv::Mat base = w.frame(Eigen::Matrix3d::Identity(), {});
  const auto frame = [&](int left_px) {
    cv::Mat f(base.size(), CV_8UC3);
    for (int i = 0; i < f.rows; ++i)
      for (int j = 0; j < f.cols; ++j) {
        const bool body = j >= left_px && j < left_px + 15 && i >= 30 && i < 70;
        const int stripe = body ? ((i / 3) % 2 ? 60 : 35) : ((i / 4) % 2 ? 200 : 130);
        const cv::Vec3b tx = base.at<cv::Vec3b>(i, j);  // a faint texture: the dominant-motion fit needs some
        for (int c = 0; c < 3; ++c) f.at<cv::Vec3b>(i, j)[c] = cv::saturate_cast<std::uint8_t>(stripe + (tx[c] - 128) / 8);
      }
    return f;
  };
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  int found = 0, checked = 0;
  for (int t = 0; t < 24; ++t) {
    const int left_px = 60 + 3 * t;
    const auto regions = seg.process(frame(left_px), Eigen::Matrix3d::Identity(), true);
    if (t < 12) continue;  // the first frames' copies of the body have left the stack
    ++checked;
    const double centre_deg = w.spec.col_to_azimuth(left_px + 7.0) / kDeg;
    for (const auto& r : regions)
      if (std::fabs(r.azimuth_rad / kDeg - centre_deg) < 3.0 && r.area_px >= 0.5 * 15 * 40) ++found;
  }
  EXPECT_EQ(found, checked) << "the body (at least half of it), where it is, in every frame from t = 12";
}

TEST(Segmentation, MoverFusedToALargerGhostOfItselfIsFound) {
  // A dark body at rest in the first two frames (stored before any decision, so the background
  // holds it) walks from a bright stretch of wall onto a grey one. Its region is the body fused
  // with the place it left, whose outline in the background (dark on bright) outweighs the body's
  // in frame t (dark on grey), so the whole region fails the outline test — as hil.eval case 2's
  // far person A in frames 3-8, fused to the copy the first frames stored. The region changed
  // since t-1, so it is split like a fused ghost and the body, which has its own stretch of the
  // outline in frame t, is kept: found in frames 4-9 (without the rescue in 3 of the 6).
  World w;
  constexpr int kWidthPx = 15, kStepPx = 3, kBrightEndCol = 78;
  const cv::Mat base = w.frame(Eigen::Matrix3d::Identity(), {});
  const auto frame = [&](int left_px) {
    cv::Mat f(base.size(), CV_8UC3);
    for (int i = 0; i < f.rows; ++i)
      for (int j = 0; j < f.cols; ++j) {
        const bool body = j >= left_px && j < left_px + kWidthPx && i >= 30 && i < 70;
        const cv::Vec3b tx = base.at<cv::Vec3b>(i, j);  // a faint texture on the wall: the dominant-motion fit needs some
        const cv::Vec3b ob = w.obj.at<cv::Vec3b>(i - 30 + 10, j - left_px + 10);  // the body's texture moves with it
        for (int c = 0; c < 3; ++c) {
          const double v = body ? 30.0 + ob[c] / 4.0 : (j < kBrightEndCol ? 235.0 : 120.0) + (tx[c] - 128) / 8.0;
          f.at<cv::Vec3b>(i, j)[c] = cv::saturate_cast<std::uint8_t>(v);
        }
      }
    return f;
  };
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  int found = 0, checked = 0;
  for (int t = 0; t < 10; ++t) {
    const int left_px = 60 + kStepPx * std::max(0, t - 1);
    const auto regions = seg.process(frame(left_px), Eigen::Matrix3d::Identity(), true);
    if (t < 4) continue;  // frame 3: the place it left between frames 2 and 3 is a region of its own
    ++checked;
    const double centre_deg = w.spec.col_to_azimuth(left_px + 0.5 * (kWidthPx - 1)) / kDeg;
    for (const auto& r : regions) {
      EXPECT_LT(std::fabs(r.azimuth_rad / kDeg - centre_deg), 3.0) << "t = " << t << ": nothing where the body was";
      // 2°: the region also holds the strip the body left since t−1 (3 px), which no temporal cue
      // tells from the body.
      if (std::fabs(r.azimuth_rad / kDeg - centre_deg) < 2.0 && r.area_px >= 0.5 * kWidthPx * 40) ++found;
    }
  }
  EXPECT_EQ(found, checked) << "the body (at least half of it, centred within 2 deg) in frames 4-9";
}

TEST(Segmentation, PlaceAnArmLeftOnAHorizontallyStripedShirtIsAGhostAndAnArmArrivingThereIsNot) {
  // hil.eval case 3: an arm hanging in front of a horizontally striped shirt (at rest, so in the
  // background) swings away and reveals its place. There the stripes' vertical gradient lies on
  // the outline of the revealed band in frame t as much as in the background, so |∇I| summed on
  // the outline did not call the band a ghost (reported as a mover); the arm's edges, across the
  // band's sides, are only in the background. Measured across the outline the band is a ghost,
  // and an arm arriving over the stripes (its edges across the outline in frame t) stays a mover.
  World w;
  constexpr int kLeftPx = 100, kWidthPx = 10, kTopPx = 25, kBottomPx = 65;
  const cv::Mat base = w.frame(Eigen::Matrix3d::Identity(), {});
  const auto frame = [&](bool arm) {
    cv::Mat f(base.size(), CV_8UC3);
    for (int i = 0; i < f.rows; ++i)
      for (int j = 0; j < f.cols; ++j) {
        const bool on_arm = arm && j >= kLeftPx && j < kLeftPx + kWidthPx && i >= kTopPx && i < kBottomPx;
        // The arm is a shaded cylinder (brightest at its axis), the shirt striped every 4 rows.
        const double v = on_arm ? 110.0 + 70.0 * std::sin(std::numbers::pi * (j - kLeftPx + 0.5) / kWidthPx)
                                : ((i / 4) % 2 ? 200.0 : 120.0);
        const cv::Vec3b tx = base.at<cv::Vec3b>(i, j);  // a faint texture: the dominant-motion fit needs some
        for (int c = 0; c < 3; ++c) f.at<cv::Vec3b>(i, j)[c] = cv::saturate_cast<std::uint8_t>(v + (tx[c] - 128) / 8.0);
      }
    return f;
  };
  const double arm_deg = w.spec.col_to_azimuth(kLeftPx + 0.5 * (kWidthPx - 1)) / kDeg;
  const auto regions_at_arm = [&](bool before, bool after) {
    MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
    std::vector<Region> regions;
    for (int t = 0; t <= 10; ++t) regions = seg.process(frame(t < 10 ? before : after), Eigen::Matrix3d::Identity(), true);
    int n = 0;
    for (const auto& r : regions)
      if (std::fabs(r.azimuth_rad / kDeg - arm_deg) < 5.0) ++n;
    return n;
  };
  EXPECT_EQ(regions_at_arm(true, false), 0) << "the place the arm left is reported as a mover";
  EXPECT_EQ(regions_at_arm(false, true), 1) << "the arm arriving over the stripes is not found";
}

TEST(Segmentation, MoverTurningBySubPixelStepsStaysAMoverButOneThatStopsDoesNot) {
  // An untextured disk (r 8°) walks at 3°/frame and slows to 1° at its turning point: only its
  // outline changes since t−1, and less than the misregistration tolerance lets the change test
  // see, so under 5 % of it changed (hil.eval case 2's far person B in frame 10, the near person in
  // frame 19: 4.3–4.7 %). It was a mover at t−1, so it is static only below
  // stopped_mover_change_share (2 %). The same disk stopping dead changes in no pixel: static at once.
  World w;
  w.obj = cv::Mat(64, 64, CV_8UC3, cv::Scalar(70, 60, 50));
  const auto turn_found = [&](const SegmentationConfig& c, double last_step_deg) {
    MotionSegmenter seg(w.spec, w.valid, c);
    std::vector<Region> regions;
    double az_deg = 0.0;
    for (int t = 0; t <= 10; ++t) {
      az_deg += t == 0 ? 0.0 : (t < 10 ? 3.0 : last_step_deg);
      regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{az_deg * kDeg, 5 * kDeg, 8 * kDeg}}),
                            Eigen::Matrix3d::Identity(), true);
    }
    for (const auto& r : regions)
      if (std::fabs(r.azimuth_rad / kDeg - az_deg) < 1.5) return true;
    return false;
  };
  SegmentationConfig without;
  without.stopped_mover_change_share = without.static_change_share;
  EXPECT_TRUE(turn_found(SegmentationConfig{}, 1.0)) << "the disk at its turning point";
  EXPECT_FALSE(turn_found(without, 1.0)) << "the synthetic turn no longer tells the rule apart";
  EXPECT_FALSE(turn_found(SegmentationConfig{}, 0.0)) << "a disk that stopped is static";
}

// A disk (r 6°) moving 1°/frame from the first frame overlaps its earlier positions, which the
// first frames' labels and partial regions leave in the stack as still: without relabelling the
// mover's copy in the stored frames (a stored sample inside a region found at t that equals
// frame t), its region trails it by 3.1–3.7° in frames 8–11 and is within 1.5° in 2 of the 8
// frames 6–13; with it, in 6 of 8. Returns in how many of frames 6–13 it is.
int slow_mover_close_frames(const SegmentationConfig& c) {
  World w;
  MotionSegmenter seg(w.spec, w.valid, c);
  int close = 0;
  for (int t = 0; t < 14; ++t) {
    const double azimuth_deg = 20 + 1.0 * t;
    const auto regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{azimuth_deg * kDeg, 5 * kDeg, 6 * kDeg}}),
                                     Eigen::Matrix3d::Identity(), true);
    if (t < 6) continue;
    double best_deg = std::numeric_limits<double>::infinity();
    for (const auto& r : regions) best_deg = std::min(best_deg, std::fabs(r.azimuth_rad / kDeg - azimuth_deg));
    if (best_deg < 1.5) ++close;
  }
  return close;
}

TEST(Segmentation, SlowMoverIsNotPulledBackByItsOwnStoredCopy) {
  EXPECT_GE(slow_mover_close_frames(SegmentationConfig{}), 6) << "frames 6-13 with a region within 1.5 deg of the disk";
}


TEST(Segmentation, MoverOscillatingInPlaceIsNotHeldAsBackground) {
  // A textured disk (r 4°) swinging ±3° about 30° with a 4.5-frame period (hil.eval case 3's arm:
  // 0.75 s at 6 fps) covers its inner pixels in most stored frames. Where a decision misses it,
  // the sample is stored as still and the held background takes it: the background there is the
  // disk. Stored t−1 differing from both t−2 and t is relabelled moving and the held value it gave
  // is dropped, so the disk is found in every frame 6–39 (15 of 34 without).
  World w;
  const auto found = [&](bool relabel) {
    SegmentationConfig c;
    c.relabel_by_differencing = relabel;
    MotionSegmenter seg(w.spec, w.valid, c);
    int n = 0;
    for (int t = 0; t < 40; ++t) {
      const double az_deg = 30 + 3.0 * std::sin(2 * std::numbers::pi * t / 4.5);
      const auto regions = seg.process(w.frame(Eigen::Matrix3d::Identity(), {{az_deg * kDeg, 5 * kDeg, 4 * kDeg}}),
                                       Eigen::Matrix3d::Identity(), true);
      if (t < 6) continue;
      for (const auto& r : regions) EXPECT_LT(std::fabs(r.azimuth_rad / kDeg - az_deg), 2.0) << "t = " << t;
      n += regions.size() == 1;
    }
    return n;
  };
  EXPECT_EQ(found(true), 34);
  EXPECT_LT(found(false), 30) << "the synthetic swing no longer tells the relabelling apart";
}

TEST(Segmentation, LocalMisregistrationOfStaticStructureIsNotMotion) {
  // Parallax: a near static object shifts against the far background while the head turns; here a
  // 30°×20° patch of the frame is displaced by 1–2 px relative to the rest, differently every frame.
  World w;
  MotionSegmenter seg(w.spec, w.valid, SegmentationConfig{});
  std::size_t regions = 0;
  const int shifts[] = {0, 1, 2, 1, 0, -1, -2, -1, 0, 1};
  for (int t = 0; t < 10; ++t) {
    cv::Mat f = w.frame(Eigen::Matrix3d::Identity(), {});
    const cv::Rect patch(100, 30, 30, 20);
    cv::Mat src = w.frame(Eigen::Matrix3d::Identity(), {})(patch + cv::Point(-shifts[t], 0)).clone();
    src.copyTo(f(patch));
    regions += seg.process(f, Eigen::Matrix3d::Identity(), true).size();
  }
  EXPECT_EQ(regions, 0u);
}

// A thin bright bar (hil.eval case 3's arm: 7 px wide in the panorama, its blurred edges most of
// its pixels) at `col`, rows 30–59, 4 px plus a half-tone column on each side, drawn over f.
void draw_bar(cv::Mat& f, int col) {
  for (int i = 30; i < 60; ++i) {
    for (int j = col; j < col + 4; ++j) f.at<cv::Vec3b>(i, j) = cv::Vec3b::all(210);
    for (const int j : {col - 1, col + 4}) f.at<cv::Vec3b>(i, j) = (f.at<cv::Vec3b>(i, j) / 2) + cv::Vec3b::all(105);
  }
}

// Frames (of 4) in which a region lies within 2° of the bar while it sways by ±1 px about where it rested
// for 12 frames (so the stack and the held background hold it at rest); `yaw_frames`: the head
// turns by 2°/frame in the first frames (the stack is carried), then stays still.
int bar_sway_found(const SegmentationConfig& c, int yaw_frames) {
  const World w;
  MotionSegmenter seg(w.spec, w.valid, c);
  int found = 0;
  const int sway[] = {1, 0, -1, 0, 1, 0, -1, 0};
  for (int t = 0; t < 20; ++t) {
    const double head_deg = 2.0 * std::min(t, yaw_frames);
    cv::Mat f = w.frame(yaw(head_deg * kDeg), {});
    const int col = 100 + (t < 12 ? 0 : sway[t - 12]);
    draw_bar(f, col);  // panorama columns: the bar turns with the head while it turns
    const auto regions = seg.process(f, yaw(head_deg * kDeg), true);
    if (t < 12) continue;
    if (col == 100) continue;  // back at its rest place: what the background holds
    for (const auto& r : regions) found += std::fabs(r.col - (col + 1.5)) < 2.0 ? 1 : 0;
  }
  return found;
}

TEST(Segmentation, ExactWhenStillFindsAThinBarSwayingOverItsOwnStoredCopy) {
  // Its 1 px steps change its edges, which δ·|∇I| (δ = 0.5 px) excuses and the parallax test
  // matches to the stored copy a pixel away: neither error exists while nothing was carried.
  // Found in its steps to the right (t = 12, 16), not in those to the left (t = 14, 18): the wall
  // its left edge moves onto lies inside the region found at t = 12, dilated, where the stored
  // samples equal to frame t were relabelled as the mover's copies, so its background there is a
  // fallback, where the tolerance applies (next test).
  SegmentationConfig tolerant;
  tolerant.exact_when_still = false;
  EXPECT_EQ(bar_sway_found(SegmentationConfig{}, 0), 2) << "the first two steps off its rest place";
  EXPECT_EQ(bar_sway_found(tolerant, 0), 0) << "the synthetic sway no longer tells the modes apart";
}

TEST(Segmentation, ExactWhenStillKeepsTheToleranceWhereTheBackgroundIsAFallback) {
  // Without relabelling t−1, a slow or wide mover missed at the bootstrap frame is stored (and held)
  // as still: where the mover then leaves, the background is its copy, read from the held value
  // (too few still samples). Exact there, the flagged region reaches the blur tail past the copy's
  // edge, the ghost tests no longer recognise the copy, and it stays fused to the mover (8 of 8
  // frames off by more than 1.5°, a region 9.5° off at t = 26). δ = 0 applies only where the
  // background is the median of still samples; the fallbacks keep the tolerance.
  SegmentationConfig c;
  c.relabel_by_differencing = false;
  ASSERT_TRUE(c.exact_when_still);
  EXPECT_GE(slow_mover_close_frames(c), 6) << "frames 6-13 with a region within 1.5 deg of the disk";
  expect_wide_mover_turning_slowly_found(c);
}

TEST(Segmentation, ExactWhenStillEndsWithACarryOfTheStack) {
  // The head turned until 12 frames before the sway: the held background (24 frames) still holds
  // carried samples, so δ and the parallax test apply again.
  SegmentationConfig exact;
  exact.exact_when_still = true;
  EXPECT_EQ(bar_sway_found(exact, 4), 0);
}

TEST(Segmentation, ExactWhenStillLightMustKeepTheTextureInPlace) {
  // A lamp dimming the textured wall smoothly (to 60 % at its centre) is light in both modes; a
  // patch of the wall moved by one pixel correlates with the background about as well (a
  // band-limited texture), but better with the background shifted back: exactly registered, that
  // is motion, not light.
  const auto found = [](bool exact_mode, bool shift) {
    const World w;
    SegmentationConfig c;
    c.exact_when_still = exact_mode;
    MotionSegmenter seg(w.spec, w.valid, c);
    const cv::Rect patch(200, 30, 24, 24);
    std::size_t n = 0;
    for (int t = 0; t < 7; ++t) {
      cv::Mat f = w.frame(Eigen::Matrix3d::Identity(), {});
      if (t == 6) {
        if (shift) {
          f(patch + cv::Point(-1, 0)).clone().copyTo(f(patch));
        } else {
          for (int i = 0; i < f.rows; ++i)
            for (int j = 0; j < f.cols; ++j) {
              const double dx = (j - 212) / 12.0, dy = (i - 42) / 12.0;
              f.at<cv::Vec3b>(i, j) *= 1.0 - 0.4 * std::exp(-(dx * dx + dy * dy));
            }
        }
      }
      const auto regions = seg.process(f, Eigen::Matrix3d::Identity(), true);
      if (t == 6) n = regions.size();
    }
    return n;
  };
  EXPECT_EQ(found(true, false), 0u) << "darkened: light";
  EXPECT_EQ(found(false, false), 0u);
  EXPECT_EQ(found(true, true), 1u) << "moved by a pixel: motion";
}

// A textured bar 6 px wide, rows 30–65 (hil.eval case 3's arm), its texture moving with it, with
// its left edge at `col`.
void draw_textured_bar(cv::Mat& f, const cv::Mat& texture, int col) {
  for (int i = 30; i < 66; ++i)
    for (int j = 0; j < 6; ++j) f.at<cv::Vec3b>(i, col + j) = texture.at<cv::Vec3b>(i - 20, 10 + 3 * j) / 2 + cv::Vec3b::all(120);
}

TEST(Segmentation, GhostMovingNowFindsABarSwingingOverItsOwnStoredCopy) {
  // The bar rests 14 frames (the stack and the held background learn it), then swings ±3 px about
  // its rest place with case 3's 4.5-frame period. Swinging back over its stored copy, the region
  // (the bar fused with the copy it uncovers) has its outline in the background and is judged a
  // ghost whole; the part of it that differs from t−1, t−2 and the background while t−1 also
  // differed from the background is the bar now. Found in 20 of the 23 frames off its rest place
  // (16 without), and no region lies away from the bar.
  const auto found = [](bool moving_now) {
    const World w;
    SegmentationConfig c;
    c.ghost_moving_now = moving_now;
    MotionSegmenter seg(w.spec, w.valid, c);
    int n = 0;
    for (int t = 0; t < 40; ++t) {
      cv::Mat f = w.frame(Eigen::Matrix3d::Identity(), {});
      const int col = 100 + (t < 14 ? 0 : static_cast<int>(std::lround(3.0 * std::sin(2 * std::numbers::pi * (t - 14) / 4.5))));
      draw_textured_bar(f, w.obj, col);
      const auto regions = seg.process(f, Eigen::Matrix3d::Identity(), true);
      if (t < 14) continue;
      bool hit = false;
      for (const auto& r : regions) {
        EXPECT_LT(std::fabs(r.col - (col + 2.5)), 6.0) << "t = " << t << ": a region away from the bar";
        hit = hit || std::fabs(r.col - (col + 2.5)) < 2.0;
      }
      n += col != 100 && hit;
    }
    return n;
  };
  EXPECT_GE(found(true), 20) << "of 23 frames off its rest place";
  EXPECT_LE(found(false), 16) << "the synthetic swing no longer tells the rule apart";
}

// hil.eval case 3's arm swinging back toward its rest pose, beside a flat wall: the bar rested 12
// frames (the stack and the held background hold it), then alternates with a pose 3 px to the left,
// 14 px shorter and darker (foreshortened, turned from the light). Returns the frames (of 4 in that
// pose) with a region within 3° (hil.eval's match angle; 1°/px here) of the bar at t.
int bar_swinging_back_found(const SegmentationConfig& c) {
  const World w;
  MotionSegmenter seg(w.spec, w.valid, c);
  int found = 0;
  for (int t = 0; t < 20; ++t) {
    cv::Mat f = w.frame(Eigen::Matrix3d::Identity(), {});
    for (int i = 15; i < 75; ++i)  // a faint texture left: the dominant-motion fit needs some
      for (int j = 85; j < 120; ++j) f.at<cv::Vec3b>(i, j) = cv::Vec3b::all(65) + (f.at<cv::Vec3b>(i, j) / 16);
    const bool swung = t >= 12 && t % 2 == 0;
    const int col = swung ? 97 : 100, bottom = swung ? 46 : 60;
    const std::uint8_t tone = swung ? 165 : 210;
    for (int i = 30; i < bottom; ++i) {
      for (int j = col; j < col + 4; ++j) f.at<cv::Vec3b>(i, j) = cv::Vec3b::all(tone);
      for (const int j : {col - 1, col + 4}) f.at<cv::Vec3b>(i, j) = (f.at<cv::Vec3b>(i, j) / 2) + cv::Vec3b::all(tone / 2);
    }
    const auto regions = seg.process(f, Eigen::Matrix3d::Identity(), true);
    if (!swung) continue;
    for (const auto& r : regions) found += std::hypot(r.col - (col + 1.5), r.row - 0.5 * (30 + bottom - 1)) < 3.0 ? 1 : 0;
  }
  return found;
}

TEST(Segmentation, ABarSwingingBackOverItsStoredCopyIsFoundByItsNewEdges) {
  // The region is the bar at t fused with its copy's revealed end, in about the copy's columns: by
  // its outline (the copy's sharp sides) a ghost, and changed since t−1 everywhere, so the fused
  // split takes no part off. Inside it frame t has edges that neither the background nor t−1 has
  // there (the bar's end, its shifted sides); the region's part around them is the bar (2.8° low:
  // it takes some of the revealed place). Found at t = 12, 14, 16, not at t = 18.
  SegmentationConfig off;
  off.ghost_new_edge_ratio = 0;
  EXPECT_EQ(bar_swinging_back_found(SegmentationConfig{}), 3);
  EXPECT_EQ(bar_swinging_back_found(off), 0) << "the synthetic swing no longer needs the new-edge rule";
}

TEST(Segmentation, EdgeImagesTreatUnseenPixelsAsZero) {
  // The ghost tests sum outline strengths along a region's boundary: one NaN there (a background
  // pixel with too few samples, next to the mirror ring) made the sum NaN and the test false.
  cv::Mat img(20, 40, CV_32FC1, cv::Scalar(100.f));
  img(cv::Rect(10, 5, 10, 10)).setTo(160.f);
  cv::Mat zeroed = img.clone();
  zeroed(cv::Rect(25, 8, 3, 3)).setTo(0.f);
  img(cv::Rect(25, 8, 3, 3)).setTo(std::numeric_limits<float>::quiet_NaN());
  const EdgeImages got = edge_images(img), want = edge_images(zeroed);
  for (const auto& [g, w] : {std::pair{got.magnitude, want.magnitude}, std::pair{got.dx, want.dx},
                             std::pair{got.dy, want.dy}}) {
    ASSERT_EQ(g.type(), CV_32FC1);
    EXPECT_TRUE(cv::checkRange(g)) << "NaN or Inf in the outline strength";
    EXPECT_EQ(cv::norm(g, w, cv::NORM_INF), 0.0);
  }
  EXPECT_GT(got.magnitude.at<float>(10, 10), 10.f);  // the square's outline is there
}

TEST(Segmentation, AcrossOutlineTakesTheGradientAcrossTheOutline) {
  // A region's vertical side over horizontal stripes: the stripes' gradient runs along the outline
  // and is no edge across it; a vertical edge there is, in full. At the region's top the stripes'
  // gradient is across. A one-pixel-wide region has no normal: |∇I|.
  cv::Mat stripes(20, 40, CV_32FC1), bar(20, 40, CV_32FC1);
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 40; ++j) {
      stripes.at<float>(i, j) = (i / 2) % 2 ? 200.f : 100.f;
      bar.at<float>(i, j) = j >= 10 ? 200.f : 100.f;
    }
  cv::Mat region = cv::Mat::zeros(20, 40, CV_8UC1);
  region(cv::Rect(10, 4, 8, 12)).setTo(255);
  const EdgeImages es = edge_images(stripes), eb = edge_images(bar);
  const int row = 7;  // rows 7 | 8: a stripe border, where the stripes' |∂y I| is 50
  ASSERT_GT(std::fabs(es.dy.at<float>(row, 10)), 20.f);
  for (const auto& [name, get] : {std::pair{"axes", +[](OutlineEdge e) { return e.axes; }},
                                  std::pair{"projection", +[](OutlineEdge e) { return e.projection; }}}) {
    SCOPED_TRACE(name);
    EXPECT_EQ(get(across_outline(es, region, row, 10)), 0.f) << "the stripes at the region's left side";
    EXPECT_FLOAT_EQ(get(across_outline(eb, region, row, 10)), std::fabs(eb.dx.at<float>(row, 10)));
    EXPECT_FLOAT_EQ(get(across_outline(es, region, 4, 13)), std::fabs(es.dy.at<float>(4, 13))) << "at its top";
    cv::Mat line = cv::Mat::zeros(20, 40, CV_8UC1);
    line(cv::Rect(10, 4, 1, 12)).setTo(255);
    EXPECT_FLOAT_EQ(get(across_outline(es, line, row, 10)), es.magnitude.at<float>(row, 10));
  }
}

TEST(Segmentation, AcrossOutlineProjectionDropsAnEdgeCrossingADiagonalOutline) {
  // A region below the diagonal i = j, over stripes parallel to the other diagonal (i + j constant):
  // at the outline the stripes' gradient (1, 1) is perpendicular to the normal (1, −1), so the
  // projection is 0; the per-axis measure counts them (|∂x I| + |∂y I|)/√2. Stripes along the
  // outline (i − j constant) are an edge across it, in full by both.
  const int h = 30, w = 30;
  cv::Mat across(h, w, CV_32FC1), along(h, w, CV_32FC1), region = cv::Mat::zeros(h, w, CV_8UC1);
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      across.at<float>(i, j) = ((i + j) / 3) % 2 ? 200.f : 100.f;
      along.at<float>(i, j) = i - j >= 0 ? 200.f : 100.f;
      if (i > j && i >= 5 && i < 25 && j >= 5) region.at<std::uint8_t>(i, j) = 255;
    }
  const EdgeImages ea = edge_images(across), el = edge_images(along);
  int checked = 0;
  for (int k = 8; k < 20; ++k) {
    const int i = k + 1, j = k;  // on the region's diagonal side
    if (ea.magnitude.at<float>(i, j) < 10.f) continue;  // between two stripe borders
    const OutlineEdge a = across_outline(ea, region, i, j);
    EXPECT_NEAR(a.projection, 0.f, 1e-3f) << i << "," << j;
    EXPECT_GT(a.axes, 0.5f * ea.magnitude.at<float>(i, j)) << i << "," << j;
    ++checked;
    const OutlineEdge b = across_outline(el, region, i, j);
    EXPECT_NEAR(b.projection, el.magnitude.at<float>(i, j), 1e-3f) << i << "," << j;
    EXPECT_NEAR(b.axes, el.magnitude.at<float>(i, j), 1e-3f) << i << "," << j;
  }
  EXPECT_GT(checked, 3);
}

TEST(Segmentation, BatcherNetworkSortsEveryInputOfEachSize) {
  // 0–1 principle: a comparator network sorts every input iff it sorts every 0/1 input.
  for (int n = 1; n <= 15; ++n) {
    const auto net = batcher_network(n);
    for (const auto& [a, b] : net) {
      ASSERT_LT(a, b);
      ASSERT_LT(b, n);
    }
    for (unsigned bits = 0; bits < (1u << n); ++bits) {
      std::vector<int> v(static_cast<std::size_t>(n));
      for (int k = 0; k < n; ++k) v[static_cast<std::size_t>(k)] = (bits >> k) & 1;
      for (const auto& [a, b] : net)
        if (v[static_cast<std::size_t>(a)] > v[static_cast<std::size_t>(b)]) std::swap(v[static_cast<std::size_t>(a)], v[static_cast<std::size_t>(b)]);
      ASSERT_TRUE(std::is_sorted(v.begin(), v.end())) << "n = " << n << ", input bits " << bits;
    }
  }
  EXPECT_EQ(batcher_network(8).size(), 19u);  // Batcher's network for 8 inputs has 19 comparators
}

TEST(Segmentation, StackCarryEqualsRemapThenGainBitForBit) {
  // The stack carry (carry_stack_frames, one image here) replaces cv::remap(INTER_LINEAR,
  // BORDER_WRAP) + a gain/offset pass: the same
  // numbers, also where the map leaves the image (columns and rows wrap) and on unseen samples.
  const int w = 97, h = 31;
  cv::Mat src(h, w, CV_32FC1), mx(h, w, CV_32FC1), my(h, w, CV_32FC1), inside(h, w, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(src, cv::RNG::UNIFORM, 0.0, 255.0);
  for (int k = 0; k < 40; ++k) src.at<float>(rng.uniform(0, h), rng.uniform(0, w)) = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      mx.at<float>(i, j) = static_cast<float>(j + rng.uniform(-3.0, 3.0) + (j < 5 ? -6.0 : 0.0) + (j > w - 5 ? 6.0 : 0.0));
      my.at<float>(i, j) = static_cast<float>(i + rng.uniform(-3.0, 3.0));
      inside.at<std::uint8_t>(i, j) = rng.uniform(0, 10) > 0;
    }
  const float gain = 1.03f, offset = -1.7f;
  cv::Mat ref;
  cv::remap(src, ref, mx, my, cv::INTER_LINEAR, cv::BORDER_WRAP);
  cv::Mat xy, frac, out;
  cv::convertMaps(mx, my, xy, frac, CV_16SC2, false);
  carry_stack_frames({&src, 1}, {&out, 1}, {}, {}, xy, frac, cv::Mat(), inside, gain, offset);
  int compared = 0;
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) {
      const float got = out.at<float>(i, j);
      if (!inside.at<std::uint8_t>(i, j)) {
        ASSERT_TRUE(std::isnan(got)) << i << "," << j;
        continue;
      }
      const float want = gain * ref.at<float>(i, j) + offset;
      if (std::isnan(want)) {
        ASSERT_TRUE(std::isnan(got)) << i << "," << j;
      } else {
        ASSERT_EQ(got, want) << i << "," << j;  // exact: same weights, same order
        ++compared;
      }
    }
  EXPECT_GT(compared, w * h / 2);
}

TEST(Panorama, EgoWarpMapOfAGeneralRotationMatchesTheExactMap) {
  // The map is interpolated from an 8 px grid; compare with the exact per-pixel direction mapping
  // for a head rotation of a few degrees about every axis (more than the motion between frames).
  PanoramaSpec spec{.width_px = 720, .height_px = 154, .elevation_min_rad = -0.66, .elevation_max_rad = 0.68, .level = 2};
  const Eigen::Matrix3d r = head_rotation({0, 0.09, -0.05, 0.03});
  cv::Mat mx, my;
  ego_warp_maps(spec, r, mx, my);
  double worst_px = 0.0;
  for (int i = 0; i < spec.height_px; ++i)
    for (int j = 0; j < spec.width_px; ++j) {
      const Eigen::Vector3d d = r * spec.direction(j, i);
      const double col = spec.azimuth_to_col(std::atan2(d.y(), d.x()));
      const double row = spec.elevation_to_row(std::atan2(d.z(), std::hypot(d.x(), d.y())));
      const double dcol = std::remainder(mx.at<float>(i, j) - col, spec.width_px);
      worst_px = std::max({worst_px, std::fabs(dcol), std::fabs(my.at<float>(i, j) - row)});
    }
  EXPECT_LT(worst_px, 0.02);
}

// ego_warp_maps as it was up to ea99511 (trig at every grid point, the bilinear interpolation per
// pixel): the reference the separated version must reproduce bit for bit.
void ego_warp_maps_per_pixel(const PanoramaSpec& spec, const Eigen::Matrix3d& r_rel, cv::Mat& mapx, cv::Mat& mapy) {
  mapx.create(spec.height_px, spec.width_px, CV_32FC1);
  mapy.create(spec.height_px, spec.width_px, CV_32FC1);
  constexpr int kStep = 8;
  const int gw = (spec.width_px + kStep - 1) / kStep + 1, gh = (spec.height_px + kStep - 2) / kStep + 1;
  std::vector<double> gx(static_cast<std::size_t>(gw * gh)), gy(gx.size());
  const double w = spec.width_px;
  for (int gi = 0; gi < gh; ++gi) {
    const int i = std::min(gi * kStep, spec.height_px - 1);
    for (int gj = 0; gj < gw; ++gj) {
      const int j = gj * kStep;
      const Eigen::Vector3d d = r_rel * spec.direction(j, i);
      const double col = spec.azimuth_to_col(std::atan2(d.y(), d.x()));
      const double row = spec.elevation_to_row(std::atan2(d.z(), std::hypot(d.x(), d.y())));
      gx[static_cast<std::size_t>(gi * gw + gj)] = std::remainder(col - j, w);
      gy[static_cast<std::size_t>(gi * gw + gj)] = row - i;
    }
  }
  for (int i = 0; i < spec.height_px; ++i) {
    auto* mx = mapx.ptr<float>(i);
    auto* my = mapy.ptr<float>(i);
    const int gi = std::min(i / kStep, gh - 2);
    const int i0 = gi * kStep, i1 = std::min((gi + 1) * kStep, spec.height_px - 1);
    const double fy = i1 > i0 ? static_cast<double>(i - i0) / (i1 - i0) : 0.0;
    for (int j = 0; j < spec.width_px; ++j) {
      const int gj = j / kStep;
      const double fx = static_cast<double>(j - gj * kStep) / kStep;
      const auto at = [&](const std::vector<double>& g, int r, int c) { return g[static_cast<std::size_t>(r * gw + c)]; };
      const auto lerp2 = [&](const std::vector<double>& g) {
        const double top = at(g, gi, gj) * (1 - fx) + at(g, gi, gj + 1) * fx;
        const double bottom = at(g, gi + 1, gj) * (1 - fx) + at(g, gi + 1, gj + 1) * fx;
        return top * (1 - fy) + bottom * fy;
      };
      mx[j] = static_cast<float>(j + lerp2(gx));
      my[j] = static_cast<float>(i + lerp2(gy));
    }
  }
}

TEST(Panorama, EgoWarpMapIsBitIdenticalToThePerPixelInterpolation) {
  // The pipeline's panorama, and one whose width is not a multiple of the grid step and whose last
  // grid row is clamped; rotations: between two frames, tiny, and a large one whose map crosses
  // the 360° seam everywhere.
  const std::vector<PanoramaSpec> specs = {
      {.width_px = 720, .height_px = 154, .elevation_min_rad = -0.66, .elevation_max_rad = 0.68, .level = 2},
      {.width_px = 91, .height_px = 37, .elevation_min_rad = -0.5, .elevation_max_rad = 0.7, .level = 2}};
  const std::vector<Eigen::Matrix3d> rotations = {head_rotation({0, 0.09, -0.05, 0.03}), head_rotation({0, 1e-4, 2e-5, -3e-5}),
                                                  head_rotation({0, 3.1, 0.2, -0.1}), head_rotation({0, -0.02, 0.0, 0.01})};
  for (const auto& spec : specs)
    for (const auto& r : rotations) {
      cv::Mat mx, my, want_x, want_y;
      ego_warp_maps(spec, r, mx, my);
      ego_warp_maps_per_pixel(spec, r, want_x, want_y);
      ASSERT_EQ(mx.size(), want_x.size());
      EXPECT_EQ(std::memcmp(mx.data, want_x.data, mx.total() * sizeof(float)), 0) << spec.width_px << " " << r;
      EXPECT_EQ(std::memcmp(my.data, want_y.data, my.total() * sizeof(float)), 0) << spec.width_px << " " << r;
    }
}

TEST(Panorama, SseBlockAverageIsBitIdenticalToTheRoundedMean) {
  // Level 2, BGR (the SSE2 path): random bytes, blocks anywhere in the frame, including those at
  // its last rows and columns (where a 16-byte load would leave the frame: the scalar loop), in any
  // order; each panorama pixel must be (Σ block + 8) >> 4 per channel, as the scalar loop computes.
  const cv::Size full(203, 61);  // odd width: rows are not a multiple of 16 bytes
  cv::Mat img(full, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  img(cv::Rect(0, 0, 40, 20)).setTo(cv::Scalar(255, 255, 255));  // the largest sums
  PanoramaMap map;
  map.spec = {.width_px = 40, .height_px = 30, .elevation_min_rad = -0.4, .elevation_max_rad = 0.4, .level = 2};
  map.full_size = full;
  map.block_xy = cv::Mat(map.spec.height_px, map.spec.width_px, CV_32SC2, cv::Scalar(-1, -1));
  for (int k = 0; k < map.spec.width_px * map.spec.height_px; ++k) {
    if (k % 7 == 3) continue;  // unseen pixels stay 0
    cv::Vec2i xy(rng.uniform(0, full.width - 3), rng.uniform(0, full.height - 3));
    if (k < 6) xy = {full.width - 4 - k % 3, full.height - 4 - k / 3};  // the frame's last block rows and columns
    if (k >= 6 && k < 10) xy = {k - 6, 0};
    map.block_xy.at<cv::Vec2i>(k / map.spec.width_px, k % map.spec.width_px) = xy;
    map.block_order.push_back(k);
    map.block_xy_in_order.push_back(xy);
  }
  cv::Mat pano;
  unwarp(img, map, pano);
  ASSERT_EQ(pano.type(), CV_8UC3);
  for (int i = 0; i < map.spec.height_px; ++i)
    for (int j = 0; j < map.spec.width_px; ++j) {
      const cv::Vec2i xy = map.block_xy.at<cv::Vec2i>(i, j);
      cv::Vec3b want(0, 0, 0);
      if (xy[0] >= 0) {
        for (int c = 0; c < 3; ++c) {
          int sum = 0;
          for (int v = 0; v < 4; ++v)
            for (int u = 0; u < 4; ++u) sum += img.at<cv::Vec3b>(xy[1] + v, xy[0] + u)[c];
          want[c] = static_cast<uchar>((sum + 8) >> 4);
        }
      }
      ASSERT_EQ(pano.at<cv::Vec3b>(i, j), want) << i << "," << j;
    }
}

TEST(Panorama, FullFrameUnwarpAveragesTheBlockUnderEachRay) {
  // A 64×48 "omni" image seen at level 2: each panorama pixel is the mean of the 4×4 block centred
  // (within ½ px) on its ray's pixel.
  PanoramaSpec spec{.width_px = 16, .height_px = 4, .elevation_min_rad = -0.4, .elevation_max_rad = 0.4, .level = 2};
  const cv::Size full(64, 48);
  const RayToPixel ray = [](const Eigen::Vector3d& d) -> std::optional<Eigen::Vector2d> {
    const double a = std::atan2(d.y(), d.x()), e = std::asin(d.z());
    return Eigen::Vector2d(32.0 + 24.0 * std::cos(a) * (0.5 + e), 24.0 + 18.0 * std::sin(a) * (0.5 + e));
  };
  const PanoramaMap map = build_panorama_map(spec, ray, full);
  cv::Mat img(full, CV_8UC3);
  for (int v = 0; v < full.height; ++v)
    for (int u = 0; u < full.width; ++u) img.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uchar>(2 * u), static_cast<uchar>(3 * v), static_cast<uchar>((u * v) % 256));
  cv::Mat pano;
  unwarp(img, map, pano);
  ASSERT_EQ(pano.size(), cv::Size(spec.width_px, spec.height_px));
  int checked = 0;
  for (int i = 0; i < spec.height_px; ++i)
    for (int j = 0; j < spec.width_px; ++j) {
      if (!map.valid.at<uchar>(i, j)) continue;
      const auto px = *ray(spec.direction(j, i));
      const int x0 = static_cast<int>(std::lround(px[0] - 1.5)), y0 = static_cast<int>(std::lround(px[1] - 1.5));
      cv::Scalar mean = cv::mean(img(cv::Rect(x0, y0, 4, 4)));
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(pano.at<cv::Vec3b>(i, j)[c], mean[c], 0.51) << i << "," << j << " channel " << c;
      // Block centre within half a pixel of the ray: the blue channel (2u) says where it sampled.
      EXPECT_NEAR(pano.at<cv::Vec3b>(i, j)[0], 2.0 * px[0], 2.0 * 0.5 + 0.51);
      ++checked;
    }
  EXPECT_GT(checked, 40);
}

// clean_mask as it was before it worked on the rows near the mask only (the whole panorama).
void clean_mask_whole(cv::Mat& mask, int close_px, int open_px) {
  const int pad = std::max(close_px, open_px) + 1;
  cv::Mat padded;
  cv::copyMakeBorder(mask, padded, pad, pad, 0, 0, cv::BORDER_CONSTANT, 0);
  cv::copyMakeBorder(padded, padded, 0, 0, pad, pad, cv::BORDER_WRAP);
  if (close_px > 1)
    cv::morphologyEx(padded, padded, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {close_px, close_px}));
  if (open_px > 1)
    cv::morphologyEx(padded, padded, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {open_px, open_px}));
  padded(cv::Rect(pad, pad, mask.cols, mask.rows)).copyTo(mask);
}

// Sparse random masks: blobs and specks in a few row bands, some touching the top or bottom row
// or crossing the seam, and the empty mask.
std::vector<cv::Mat> sparse_masks() {
  std::vector<cv::Mat> out;
  cv::RNG rng(5);
  for (int t = 0; t < 40; ++t) {
    cv::Mat m = cv::Mat::zeros(154, 720, CV_8UC1);
    const int blobs = t % 5;
    for (int b = 0; b < blobs; ++b) {
      const int y = t % 7 == 0 ? 0 : (t % 7 == 1 ? 153 : rng.uniform(0, 154));
      const int x = t % 3 == 0 ? 719 : rng.uniform(0, 720);
      cv::ellipse(m, {x, y}, {rng.uniform(1, 30), rng.uniform(1, 20)}, rng.uniform(0, 180), 0, 360, 255, cv::FILLED);
      for (int k = 0; k < 30; ++k)  // specks and holes near it
        m.at<std::uint8_t>(std::clamp(y + rng.uniform(-25, 26), 0, 153), (x + rng.uniform(-40, 41) + 720) % 720) ^= 255;
    }
    out.push_back(m);
  }
  return out;
}

TEST(CleanMask, RowsNearTheMaskGiveTheWholePanoramasResult) {
  for (const auto& [close_px, open_px] : {std::pair{5, 3}, std::pair{1, 3}, std::pair{9, 1}, std::pair{4, 6}}) {
    for (const cv::Mat& m : sparse_masks()) {
      cv::Mat expected = m.clone(), got = m.clone();
      clean_mask_whole(expected, close_px, open_px);
      clean_mask(got, close_px, open_px);
      ASSERT_EQ(cv::countNonZero(expected != got), 0) << close_px << " " << open_px;
    }
  }
}

TEST(DilateNearSet, EqualsCvDilateInPlaceAndIntoAnotherMask) {
  for (const int k : {3, 5, 9}) {
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k});
    for (const cv::Mat& m : sparse_masks()) {
      cv::Mat expected, into = cv::Mat(m.size(), CV_8UC1, cv::Scalar(7)), in_place = m.clone();
      cv::dilate(m, expected, kernel);
      dilate_near_set(m, into, kernel);
      dilate_near_set(in_place, in_place, kernel);
      ASSERT_EQ(cv::countNonZero(expected != into), 0) << k;
      ASSERT_EQ(cv::countNonZero(expected != in_place), 0) << k;
    }
  }
}

TEST(KthSmallestNonnegative, SameValueAsNthElement) {
  cv::RNG rng(3);
  for (int t = 0; t < 200; ++t) {
    const int n = rng.uniform(1, 30000);
    std::vector<float> v(static_cast<std::size_t>(n));
    for (float& x : v) {
      switch (t % 4) {
        case 0: x = std::fabs(static_cast<float>(rng.gaussian(3.0))); break;              // residuals
        case 1: x = static_cast<float>(rng.uniform(0, 6));  break;                         // grey-level steps: many ties
        case 2: x = 0.5f * static_cast<float>(rng.uniform(0, 4)); break;                   // half steps, zeros
        default: x = rng.uniform(0, 2) ? -0.f : std::ldexp(1.f, rng.uniform(-140, 100));  // −0, denormals, huge
      }
    }
    const std::size_t k = static_cast<std::size_t>(rng.uniform(0, n));
    std::vector<float> ref = v;
    std::nth_element(ref.begin(), ref.begin() + static_cast<std::ptrdiff_t>(k), ref.end());
    const float got = kth_smallest_nonnegative(v, k);
    ASSERT_EQ(got, ref[k]) << "t " << t << " n " << n << " k " << k;
  }
}

TEST(EdgeImages, RowsOnlyEqualTheWholePanoramaOnThemAndAreZeroElsewhere) {
  cv::RNG rng(9);
  cv::Mat img(154, 720, CV_32FC1);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  for (int k = 0; k < 500; ++k)  // unseen pixels, some on the seam and the first and last rows
    img.at<float>(rng.uniform(0, 154), k % 4 ? rng.uniform(0, 720) : 719 * (k % 8 == 0)) = std::numeric_limits<float>::quiet_NaN();
  img.row(0).setTo(std::numeric_limits<float>::quiet_NaN());
  const EdgeImages whole = edge_images(img);
  const float zero = 0.f;
  for (const auto& rows : {std::pair{0, 154}, std::pair{0, 1}, std::pair{0, 40}, std::pair{37, 90}, std::pair{120, 154},
                           std::pair{153, 154}, std::pair{60, 60}}) {
    const EdgeImages part = edge_images(img, rows);
    for (const auto& [a, b] : {std::pair{&whole.dx, &part.dx}, std::pair{&whole.dy, &part.dy},
                               std::pair{&whole.magnitude, &part.magnitude}}) {
      ASSERT_EQ(b->size(), img.size());
      for (int i = 0; i < img.rows; ++i) {
        const bool in = i >= rows.first && i < rows.second;
        for (int j = 0; j < img.cols; ++j)
          ASSERT_EQ(std::memcmp(&b->at<float>(i, j), in ? &a->at<float>(i, j) : &zero, sizeof(float)), 0)
              << rows.first << ".." << rows.second << " at " << i << ", " << j;
      }
    }
  }
}

}  // namespace
}  // namespace panohead::perception

