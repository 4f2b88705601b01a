// Tracker: ids across frames, fast movers, movers that stop while segmentation still flags them.
#include "panohead/perception/tracker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace panohead::perception {
namespace {

constexpr std::int64_t kFrameNs = 166'666'667;  // 6 fps
constexpr double kDeg = std::numbers::pi / 180.0;

Observation at(double az_deg, double el_deg, double depth_m) { return {az_deg * kDeg, el_deg * kDeg, depth_m, 0.02, 5.0}; }

const Track& only(const std::vector<Track>& tracks) {
  EXPECT_EQ(tracks.size(), 1u);
  return tracks.front();
}

TEST(Tracker, MoverThatStopsWhileStillSeenBecomesStaticAndMovesAgain) {
  Tracker t;
  int f = 0;
  for (; f < 6; ++f) EXPECT_TRUE(only(t.update(std::vector{at(10.0 + 2.0 * f, -30, 1.8)}, f * kFrameNs)).moving);
  // Stops at 20°: still segmented (observed) for many frames; small jitter of the centroid.
  int stopped_at = -1;
  for (int k = 0; k < 8; ++k, ++f) {
    const auto& tr = only(t.update(std::vector{at(20.0 + (k % 2 ? 0.1 : -0.1), -30, 1.8 * (k % 2 ? 1.01 : 0.99))}, f * kFrameNs));
    EXPECT_TRUE(tr.seen_now);
    if (!tr.moving && stopped_at < 0) stopped_at = k;
    if (stopped_at >= 0) {
      EXPECT_FALSE(tr.moving) << "frame " << k << " after the stop";
    }
  }
  // The last displacement ended at 20° (frame 5, just before k = 0): stopped once the 0.5 s window
  // (3 frames) holds no displacement, at k = 2, not before.
  EXPECT_EQ(stopped_at, 2);
  const int id = t.tracks().front().id;
  EXPECT_FALSE(only(t.update({}, f++ * kFrameNs)).moving) << "missed for a frame while stopped: still not a mover";
  const auto& again = only(t.update(std::vector{at(23.0, -30, 1.8)}, f * kFrameNs));
  EXPECT_TRUE(again.moving) << "displaced again: a mover";
  EXPECT_EQ(again.id, id);
}

TEST(Tracker, StopRuleUsesTheWorldFixedDirectionWhileTheHeadTurns) {
  // The head turns 3°/frame toward a ball lying still: its rig azimuth changes, its base azimuth not.
  Tracker t;
  bool stopped = false;
  for (int f = 0; f < 6; ++f) {
    Observation o = at(30.0 - 3.0 * f, -35, 1.7);
    o.world_azimuth_rad = 40.0 * kDeg, o.world_elevation_rad = -33.0 * kDeg, o.world_range_m = 1.75;
    stopped = !only(t.update(std::vector{o}, f * kFrameNs)).moving;
  }
  EXPECT_TRUE(stopped);
  // The converse: still in the rig (the head follows it) but moving in the world: a mover.
  Tracker u;
  for (int f = 0; f < 6; ++f) {
    Observation o = at(0.0, -20, 2.0);
    o.world_azimuth_rad = (10.0 + 3.0 * f) * kDeg, o.world_elevation_rad = -20.0 * kDeg, o.world_range_m = 2.1;
    EXPECT_TRUE(only(u.update(std::vector{o}, f * kFrameNs)).moving) << f;
  }
}

TEST(Tracker, FoundAgainAfterAGapIsNotStopped) {
  // Seen, lost for 2 s, seen again at the same place: no evidence that it stood still in between.
  Tracker t;
  for (int f = 0; f < 3; ++f) t.update(std::vector{at(-49.0 + 0.5 * f, -13, 1.1)}, f * kFrameNs);
  const auto& again = only(t.update(std::vector{at(-48.0, -13, 1.1)}, 15 * kFrameNs));
  EXPECT_TRUE(again.seen_now);
  EXPECT_TRUE(again.moving);
}

TEST(Tracker, RadialMoverIsNotStopped) {
  // Walking straight at the head: constant direction, depth 3.0 → 1.8 m.
  Tracker t;
  for (int f = 0; f < 12; ++f) EXPECT_TRUE(only(t.update(std::vector{at(40, -15, 3.0 - 0.1 * f)}, f * kFrameNs)).moving) << f;
}

TEST(Tracker, StopDetectionCanBeSwitchedOff) {
  TrackerConfig c;
  c.stop_window_s = 0.0;
  Tracker t(c);
  for (int f = 0; f < 12; ++f) EXPECT_TRUE(only(t.update(std::vector{at(5, -15, 2.0)}, f * kFrameNs)).moving);
}

TEST(Tracker, FastMoverKeepsItsIdFromTheSecondObservation) {
  // A kicked ball: 21° per frame at 6 fps (2.2 rad/s), more than the 15° gate before it has a velocity.
  Tracker t;
  int id = -1;
  for (int f = 0; f < 4; ++f) {
    const auto& tr = only(t.update(std::vector{at(-30.0 + 21.0 * f, -37, 1.7)}, f * kFrameNs));
    if (f == 0) id = tr.id;
    EXPECT_EQ(tr.id, id) << "frame " << f;
  }
  // The wide gate is only for tracks without a velocity: a track with one does not jump 21° sideways.
  TrackerConfig c;
  Tracker slow(c);
  for (int f = 0; f < 4; ++f) slow.update(std::vector{at(0.0 + 1.0 * f, -20, 2.0)}, f * kFrameNs);
  const auto& tracks = slow.update(std::vector{at(3.0 + 21.0 + 1.0, -20, 2.0)}, 4 * kFrameNs);
  ASSERT_EQ(tracks.size(), 2u) << "a new object, not the slow track";
}

TEST(Tracker, MissedMoverCoastsThenIsNoLongerAMover) {
  Tracker t;
  for (int f = 0; f < 3; ++f) t.update(std::vector{at(5.0 * f, -20, 2.0)}, f * kFrameNs);
  EXPECT_TRUE(only(t.update({}, 3 * kFrameNs)).moving) << "one missed frame (0.17 s < coast 0.2 s)";
  EXPECT_FALSE(only(t.update({}, 4 * kFrameNs)).moving);
}

}  // namespace
}  // namespace panohead::perception
