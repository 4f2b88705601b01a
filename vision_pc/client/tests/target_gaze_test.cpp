// TargetGaze: the streamed target of a frame, including a coasting target under a turning head.
#include "panohead/vision/target_gaze.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "panohead/vision/gaze.hpp"

namespace panohead::vision {
namespace {

perception::Track track(int id, double azimuth_rad, bool seen_now, double depth_m = 2.5) {
  perception::Track t;
  t.id = id;
  t.azimuth_rad = azimuth_rad;
  t.elevation_rad = -0.05;
  t.depth_m = depth_m;
  t.sigma_depth_m = 0.1;
  t.seen_now = seen_now;
  return t;
}

perception::FrameResult result(std::vector<perception::Track> tracks, std::optional<int> target) {
  perception::FrameResult r;
  r.tracks = std::move(tracks);
  r.target = target;
  return r;
}

TEST(RigToBaseGazeTarget, SeenTargetIsConvertedWithTheHeadPoseAtTheImageTime) {
  const geometry::Rig rig;
  TargetGaze tg;
  const perception::JointSample head{0, 0.4, 0.05, 0.0};
  const auto g = tg.update(rig, result({track(7, 0.2, true)}, 7), head, 1'000);
  ASSERT_TRUE(g);
  const BaseGaze want = rig_to_base_gaze(rig, head, 0.2, -0.05, 2.5);
  EXPECT_DOUBLE_EQ(g->azimuth_rad, want.azimuth_rad);
  EXPECT_DOUBLE_EQ(g->elevation_rad, want.elevation_rad);
  EXPECT_DOUBLE_EQ(g->disparity_rad, want.disparity_rad);
  EXPECT_DOUBLE_EQ(g->confidence, 1.0 - 0.1 / 2.5);
  EXPECT_EQ(g->image_stamp_ns, 1'000);
  EXPECT_EQ(g->target_id, 7u);
}

TEST(RigToBaseGazeTarget, CoastingTargetKeepsItsLastSeenBaseDirectionWhileTheHeadTurns) {
  const geometry::Rig rig;
  TargetGaze tg;
  const auto seen = tg.update(rig, result({track(3, 0.5, true)}, 3), {0, 0.0, 0.0, 0.0}, 1'000);
  ASSERT_TRUE(seen);
  // Next frame: the head turned 0.3 rad toward it, the tracker still holds the old rig angle 0.5.
  const auto coasting = tg.update(rig, result({track(3, 0.5, false)}, 3), {0, 0.3, 0.0, 0.0}, 2'000);
  ASSERT_TRUE(coasting);
  EXPECT_DOUBLE_EQ(coasting->azimuth_rad, seen->azimuth_rad);  // not 0.5 + 0.3
  EXPECT_EQ(coasting->image_stamp_ns, 1'000);                  // the image it was seen in
  EXPECT_LT(coasting->azimuth_rad, 0.6);
}

TEST(RigToBaseGazeTarget, NoTargetNoDepthOrNeverSeenCoastingTargetSendsNothing) {
  const geometry::Rig rig;
  TargetGaze tg;
  EXPECT_FALSE(tg.update(rig, result({track(1, 0.1, true)}, std::nullopt), {}, 1));
  EXPECT_FALSE(tg.update(rig, result({track(2, 0.1, true, NAN)}, 2), {}, 2));
  EXPECT_FALSE(tg.update(rig, result({track(4, 0.1, false)}, 4), {}, 3));
  EXPECT_FALSE(tg.update(rig, result({}, 9), {}, 4));  // target id without a track
}

TEST(RigToBaseGazeTarget, DroppedTrackIsForgottenSoAReusedIdIsNotAStaleGaze) {
  const geometry::Rig rig;
  TargetGaze tg;
  ASSERT_TRUE(tg.update(rig, result({track(5, 0.5, true)}, 5), {}, 1));
  EXPECT_FALSE(tg.update(rig, result({}, std::nullopt), {}, 2));  // the tracker dropped track 5
  EXPECT_FALSE(tg.update(rig, result({track(5, 0.5, false)}, 5), {}, 3));
}

}  // namespace
}  // namespace panohead::vision
