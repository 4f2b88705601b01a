#include "panohead/perception/attention.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace panohead::perception {
namespace {

constexpr std::int64_t kFrameNs = 166'666'667;  // 6 fps

std::optional<int> step(const AttentionConfig& c, AttentionState& s, std::vector<AttentionCandidate> cands, int frame) {
  return attention_step(c, s, cands, frame * kFrameNs).target;
}

TEST(Attention, NearStaticObjectIsIgnored) {
  AttentionConfig c;
  AttentionState s;
  EXPECT_EQ(step(c, s, {{1, 0.6, 0.0, false}, {2, 3.0, 0.3, true}}, 0), 2);
  EXPECT_EQ(step(c, s, {{1, 0.6, 0.0, false}}, 1), std::nullopt);
}

TEST(Attention, NoTargetMeansHold) {
  AttentionConfig c;
  AttentionState s;
  const auto d = attention_step(c, s, {}, 0);
  EXPECT_FALSE(d.target.has_value());
  EXPECT_EQ(d.reason, AttentionReason::kNone);
}

TEST(Attention, SuddenNearerMoverTakesOverAtOnce) {
  AttentionConfig c;
  AttentionState s;
  for (int f = 0; f < 3; ++f) EXPECT_EQ(step(c, s, {{1, 2.5, 0.2, true}}, f), 1);
  // Object 2 appears 1 m nearer on frame 3: no dwell, no hysteresis delay.
  const auto d = attention_step(c, s, std::vector<AttentionCandidate>{{1, 2.5, 0.2, true}, {2, 1.5, 1.0, true}}, 3 * kFrameNs);
  EXPECT_EQ(d.target, 2);
  EXPECT_EQ(d.reason, AttentionReason::kTakeOver);
}

TEST(Attention, EqualDistanceMoversAlternateWithTheDwellTime) {
  AttentionConfig c;
  c.dwell_s = 1.0;
  AttentionState s;
  std::vector<int> targets;
  for (int f = 0; f < 36; ++f) targets.push_back(*step(c, s, {{1, 2.0, 0.3, true}, {2, 2.1, 0.3, true}}, f));
  // Runs of one target last dwell_s (6 frames at 6 fps), and both get attention.
  int switches = 0;
  int run = 1;
  for (std::size_t i = 1; i < targets.size(); ++i) {
    if (targets[i] != targets[i - 1]) {
      ++switches;
      EXPECT_GE(run, 6) << "switched before the dwell time at frame " << i;
      run = 1;
    } else {
      ++run;
    }
  }
  EXPECT_GE(switches, 4);
  EXPECT_LE(switches, 6);
}

TEST(Attention, HysteresisStopsFlickerOnDepthNoise) {
  AttentionConfig c;
  c.similar_margin_m = 0.1;
  c.hysteresis_m = 0.2;
  AttentionState s;
  EXPECT_EQ(step(c, s, {{1, 2.0, 0.3, true}, {2, 2.5, 0.3, true}}, 0), 1);
  // Object 2 now 0.25 m nearer than 1: beyond the margin but within margin + hysteresis: keep 1.
  int kept = 0;
  for (int f = 1; f < 12; ++f) kept += step(c, s, {{1, f % 2 ? 2.25 : 2.05, 0.3, true}, {2, 2.0, 0.3, true}}, f) == 1;
  EXPECT_GE(kept, 5);  // the dwell rule may alternate (both are "similar"), depth noise alone never does
  // Clearly nearer (beyond margin + hysteresis): switch.
  AttentionState s2;
  step(c, s2, {{1, 2.0, 0.3, true}}, 0);
  EXPECT_EQ(step(c, s2, {{1, 2.0, 0.3, true}, {2, 1.6, 0.3, true}}, 1), 2);
}

TEST(Attention, LostTargetFallsBackToTheBestRemainingMover) {
  AttentionConfig c;
  AttentionState s;
  EXPECT_EQ(step(c, s, {{1, 1.0, 0.3, true}, {2, 3.0, 0.3, true}}, 0), 1);
  EXPECT_EQ(step(c, s, {{2, 3.0, 0.3, true}}, 1), 2);
}

TEST(Attention, ScoreAndValidation) {
  AttentionConfig c;
  EXPECT_DOUBLE_EQ(nearness(c, 0.2), 1.0);
  EXPECT_DOUBLE_EQ(nearness(c, 9.0), 0.0);
  EXPECT_NEAR(attention_score(c, {1, 2.75, 0.25, true}), 0.5 + 0.5 * 0.5, 1e-12);
  c.far_m = 0.1;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  AttentionConfig ok;
  EXPECT_NO_THROW(ok.validate());
}

}  // namespace
}  // namespace panohead::perception
