// StampPairer (frame_pairing.hpp): cam1/cam3 frames paired by timestamp within a tolerance.
#include "panohead/perception/frame_pairing.hpp"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <stdexcept>
#include <vector>

namespace panohead::perception {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPeriod = 166'666'667;  // 6 fps

struct Outcome {
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;  // (stamp1, stamp3) in emission order
  std::map<std::pair<int, std::int64_t>, PairIssue> rejected;  // (camera, stamp) -> why
  void add(const std::vector<PairEvent>& events) {
    for (const auto& e : events) {
      if (e.paired) pairs.emplace_back(e.cam1.stamp_ns, e.cam3.stamp_ns);
      else rejected[{e.camera, e.camera == 1 ? e.cam1.stamp_ns : e.cam3.stamp_ns}] = e.issue;
    }
  }
};

std::uint64_t g_id = 0;
StampedRef at(std::int64_t stamp_ns) { return {stamp_ns, ++g_id}; }

TEST(PerceptionSourcesPairer, EqualStreamsInOrderPairEveryFrameWithoutWaitingForTheEnd) {
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  for (int i = 0; i < 10; ++i) {
    o.add(p.push(1, at(i * kPeriod)));
    o.add(p.push(3, at(i * kPeriod + 3 * kMs)));  // cam3 3 ms after cam1
  }
  // The last pair may wait for a later frame that could be nearer; all earlier ones are out already.
  EXPECT_GE(o.pairs.size(), 9u);
  o.add(p.finish());
  ASSERT_EQ(o.pairs.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(o.pairs[i], std::make_pair(i * kPeriod, i * kPeriod + 3 * kMs));
  EXPECT_TRUE(o.rejected.empty());
  EXPECT_EQ(p.waiting(), 0u);
}

TEST(PerceptionSourcesPairer, OutOfOrderFramesStillUndecidedArePaired) {
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  // cam1 delivers 0, 2, 1 (swapped), cam3 delivers in order but behind.
  o.add(p.push(1, at(0)));
  o.add(p.push(1, at(2 * kPeriod)));
  o.add(p.push(1, at(1 * kPeriod)));
  for (int i = 0; i < 3; ++i) o.add(p.push(3, at(i * kPeriod + 10 * kMs)));
  o.add(p.finish());
  ASSERT_EQ(o.pairs.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(o.pairs[i].first, i * kPeriod);
  EXPECT_TRUE(o.rejected.empty());
}

TEST(PerceptionSourcesPairer, FrameOlderThanAnAlreadyPairedOneIsLate) {
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  for (int i = 0; i < 3; ++i) {
    o.add(p.push(1, at(i * kPeriod)));
    o.add(p.push(3, at(i * kPeriod)));
  }
  ASSERT_GE(o.pairs.size(), 2u);  // frame 1 is paired (frame 2 of both streams settles it)
  o.add(p.push(3, at(kPeriod / 2)));  // between frames 0 and 1, both already paired
  EXPECT_EQ(o.rejected.at({3, kPeriod / 2}), PairIssue::late);
}

TEST(PerceptionSourcesPairer, OneStreamStallsItsPartnerlessFramesAreReportedThenPairingResumes) {
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  for (int i = 0; i < 3; ++i) {
    o.add(p.push(1, at(i * kPeriod)));
    o.add(p.push(3, at(i * kPeriod)));
  }
  // cam3 stalls for frames 3..8 while cam1 goes on.
  for (int i = 3; i < 9; ++i) o.add(p.push(1, at(i * kPeriod)));
  // Without any cam3 frame, cam1 frames waiting longer than max_wait (cam1's time) are given up
  // before the stall ends: the queue does not grow without bound.
  EXPECT_EQ(o.rejected.count({1, 3 * kPeriod}), 1u);
  EXPECT_EQ(o.rejected.at({1, 3 * kPeriod}), PairIssue::mismatched);
  EXPECT_LE(p.waiting(), 4u);
  for (int i = 9; i < 12; ++i) {
    o.add(p.push(1, at(i * kPeriod)));
    o.add(p.push(3, at(i * kPeriod)));
  }
  o.add(p.finish());
  // Frames 0-2 and 9-11 paired; every cam1 frame of the stall rejected as mismatched.
  std::vector<std::int64_t> paired1;
  for (const auto& pr : o.pairs) paired1.push_back(pr.first / kPeriod);
  EXPECT_EQ(paired1, (std::vector<std::int64_t>{0, 1, 2, 9, 10, 11}));
  for (int i = 3; i < 9; ++i) EXPECT_EQ(o.rejected.at({1, i * kPeriod}), PairIssue::mismatched) << i;
  EXPECT_EQ(o.rejected.size(), 6u);
}

TEST(PerceptionSourcesPairer, PairWaitingForAStalledStreamIsEmittedAfterMaxWaitNotLost) {
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  // cam3 10 ms before cam1: a later cam3 frame could still be nearer to cam1's frame, so the pair
  // waits for cam3's next frame — which does not come (cam3 stalls).
  o.add(p.push(3, at(90 * kMs)));
  o.add(p.push(1, at(100 * kMs)));
  EXPECT_TRUE(o.pairs.empty());
  for (int i = 1; i <= 3; ++i) o.add(p.push(1, at(100 * kMs + i * kPeriod)));  // 600 ms of cam1 time
  ASSERT_EQ(o.pairs.size(), 1u);
  EXPECT_EQ(o.pairs[0], std::make_pair(100 * kMs, 90 * kMs));
  EXPECT_TRUE(o.rejected.empty());  // the later cam1 frames still wait (less than 500 ms old)
}

TEST(PerceptionSourcesPairer, ToleranceIsInclusiveAndOneNanosecondMoreIsMismatched) {
  for (const std::int64_t offset : {40 * kMs, 40 * kMs + 1}) {
    StampPairer p({40 * kMs, 500 * kMs});
    Outcome o;
    o.add(p.push(1, at(0)));
    o.add(p.push(3, at(offset)));
    o.add(p.push(1, at(kPeriod)));
    o.add(p.push(3, at(kPeriod)));
    o.add(p.finish());
    if (offset == 40 * kMs) {
      ASSERT_EQ(o.pairs.size(), 2u);
      EXPECT_EQ(o.pairs[0], std::make_pair(std::int64_t{0}, offset));
      EXPECT_TRUE(o.rejected.empty());
    } else {
      ASSERT_EQ(o.pairs.size(), 1u);
      EXPECT_EQ(o.pairs[0], std::make_pair(kPeriod, kPeriod));
      EXPECT_EQ(o.rejected.at({1, 0}), PairIssue::mismatched);
      EXPECT_EQ(o.rejected.at({3, offset}), PairIssue::mismatched);
    }
  }
}

TEST(PerceptionSourcesPairer, DuplicateStampInOneStreamIsReportedAndTheFirstFrameStillPairs) {
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  o.add(p.push(1, at(0)));
  o.add(p.push(1, at(0)));  // waiting duplicate
  o.add(p.push(3, at(0)));
  o.add(p.push(1, at(kPeriod)));
  o.add(p.push(3, at(kPeriod)));
  o.add(p.push(3, at(kPeriod)));  // duplicate of a frame that may already be decided
  o.add(p.finish());
  ASSERT_EQ(o.pairs.size(), 2u);
  EXPECT_EQ(o.pairs[0], std::make_pair(std::int64_t{0}, std::int64_t{0}));
  EXPECT_EQ(o.pairs[1], std::make_pair(kPeriod, kPeriod));
  EXPECT_EQ(o.rejected.at({1, 0}), PairIssue::duplicate);
  EXPECT_EQ(o.rejected.at({3, kPeriod}), PairIssue::duplicate);
  EXPECT_EQ(o.rejected.size(), 2u);
}

TEST(PerceptionSourcesPairer, FasterStreamPairsItsNearestFrameAndTheOthersAreMismatched) {
  // cam3 at twice cam1's rate, offset 5 ms: even cam3 frames pair, odd ones have no partner.
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  for (int i = 0; i < 12; ++i) {
    if (i % 2 == 0) o.add(p.push(1, at(i / 2 * kPeriod)));
    o.add(p.push(3, at(i * kPeriod / 2 + 5 * kMs)));
  }
  o.add(p.finish());
  ASSERT_EQ(o.pairs.size(), 6u);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(o.pairs[k], std::make_pair(k * kPeriod, (2 * k) * kPeriod / 2 + 5 * kMs));
  EXPECT_EQ(o.rejected.size(), 6u);
  for (const auto& [key, issue] : o.rejected) {
    EXPECT_EQ(key.first, 3);
    EXPECT_EQ(issue, PairIssue::mismatched);
  }
}

TEST(PerceptionSourcesPairer, JitteredStreamsPairTheRightPartnersAtAnyArrivalInterleaving) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::int64_t> jitter(-15 * kMs, 15 * kMs);
  std::bernoulli_distribution first_cam1(0.5);
  StampPairer p({40 * kMs, 500 * kMs});
  Outcome o;
  std::vector<std::pair<std::int64_t, std::int64_t>> truth;
  for (int i = 0; i < 200; ++i) {
    const std::int64_t a = i * kPeriod + jitter(rng), b = i * kPeriod + jitter(rng);
    truth.emplace_back(a, b);
    if (first_cam1(rng)) {
      o.add(p.push(1, at(a)));
      o.add(p.push(3, at(b)));
    } else {
      o.add(p.push(3, at(b)));
      o.add(p.push(1, at(a)));
    }
  }
  o.add(p.finish());
  EXPECT_EQ(o.pairs, truth);
  EXPECT_TRUE(o.rejected.empty());
}

TEST(PerceptionSourcesPairer, BadArgumentsAreRefused) {
  EXPECT_THROW(StampPairer({-1, 0}), std::invalid_argument);
  StampPairer p({40 * kMs, 500 * kMs});
  EXPECT_THROW(p.push(2, at(0)), std::invalid_argument);
}

}  // namespace
}  // namespace panohead::perception
