// Encoder model and quadrature signal generator: 2000 counts per motor revolution, 16-bit wrap
// across ±32768, index latch once per revolution, Gray-code A/B sequence.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "panohead/sim/encoder.hpp"
#include "panohead/sim/quadrature.hpp"

namespace panohead::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

TEST(Encoder, TwoThousandCountsPerRevolutionStartingAtZero) {
  EncoderParams p;
  Encoder e(p, 1.234);
  EXPECT_EQ(e.count(), 0);
  EXPECT_EQ(e.counter16(), 0);
  e.update(1.234 + kTwoPi * 0.5);
  EXPECT_NEAR(static_cast<double>(e.count()), 1000.0, 1.0);
  e.update(1.234 + kTwoPi * 0.999);
  e.update(1.234 + kTwoPi * 1.0 + 1e-9);
  EXPECT_EQ(e.count(), 2000);
  // Resolution at the joint: 360° / (2000 · 138) ≈ 0.0013° (SPEC §1).
  EXPECT_NEAR(360.0 / (p.counts_per_rev() * 138.0), 0.0013, 0.00005);
}

TEST(Encoder, SixteenBitCounterWrapsAndUnwrapsAcrossPlusMinus32768) {
  EncoderParams p;
  for (double dir : {+1.0, -1.0}) {
    Encoder e(p, 0.0);
    std::uint16_t last = e.counter16();
    std::int64_t unwrapped = 0;
    bool wrapped = false;
    // 40 revolutions = 80000 counts: passes ±32768 and the 16-bit wrap at least once.
    for (int k = 1; k <= 4000; ++k) {
      const double angle = dir * kTwoPi * 40.0 * k / 4000.0;
      e.update(angle);
      const std::uint16_t now = e.counter16();
      const auto delta = static_cast<std::int16_t>(static_cast<std::uint16_t>(now - last));
      if ((dir > 0 && now < last) || (dir < 0 && now > last)) wrapped = true;
      unwrapped += delta;
      last = now;
      EXPECT_EQ(unwrapped, e.count());
      EXPECT_EQ(static_cast<std::uint16_t>(e.count() & 0xFFFF), now);
    }
    EXPECT_TRUE(wrapped);
    EXPECT_NEAR(static_cast<double>(e.count()), dir * 80000.0, 1.0);
  }
  Encoder e(p, 0.0);
  e.update(-0.5 * kTwoPi / p.counts_per_rev());  // half a count backwards
  EXPECT_EQ(e.count(), -1);
  EXPECT_EQ(e.counter16(), 0xFFFF);
}

TEST(Encoder, IndexLatchesCounterOncePerRevolutionInBothDirections) {
  EncoderParams p;
  p.index_angle_rad = 1.0;
  Encoder e(p, 0.0);
  EXPECT_FALSE(e.index_valid());
  e.update(0.9);
  EXPECT_FALSE(e.index_valid());
  e.update(1.1);
  ASSERT_TRUE(e.index_valid());
  const auto first = e.index_latch();
  EXPECT_NEAR(static_cast<double>(first), 1.0 * p.counts_per_rev() / kTwoPi, 1.0);
  // One revolution later the latch moves by exactly 2000 counts.
  for (int k = 1; k <= 20; ++k) e.update(1.1 + kTwoPi * k / 20.0);
  EXPECT_EQ(static_cast<std::uint16_t>(e.index_latch() - first), 2000);
  // Going back across the same pulse latches the same counter value again.
  for (int k = 19; k >= 0; --k) e.update(1.1 + kTwoPi * k / 20.0 - 0.3);
  EXPECT_EQ(e.index_latch(), static_cast<std::uint16_t>(first + 2000) == e.index_latch() ? e.index_latch() : first);
  EXPECT_NEAR(static_cast<double>(static_cast<std::int16_t>(e.index_latch() - first)), 0.0, 1.0);
  // An injected jump shifts subsequent counts and latches.
  const auto before = e.count();
  e.jump(-17);
  EXPECT_EQ(e.count(), before - 17);
}

TEST(Quadrature, GrayCodeChangesOneLinePerCountAndReverses) {
  const QuadratureLevels q0 = quadrature_levels(0), q1 = quadrature_levels(1), q2 = quadrature_levels(2),
                         q3 = quadrature_levels(3);
  EXPECT_EQ(q0, (QuadratureLevels{false, false, false}));
  EXPECT_EQ(q1, (QuadratureLevels{true, false, false}));
  EXPECT_EQ(q2, (QuadratureLevels{true, true, false}));
  EXPECT_EQ(q3, (QuadratureLevels{false, true, false}));
  EXPECT_EQ(quadrature_levels(-1), q3);
  EXPECT_EQ(quadrature_levels(4), q0);
  std::vector<QuadratureLevels> seq;
  quadrature_edges(-5, 7, [&](const QuadratureLevels& l) { seq.push_back(l); });
  ASSERT_EQ(seq.size(), 12u);
  QuadratureLevels prev = quadrature_levels(-5);
  for (const auto& l : seq) {
    EXPECT_EQ((l.a != prev.a) + (l.b != prev.b), 1) << "exactly one line changes per count";
    prev = l;
  }
  EXPECT_EQ(seq.back(), quadrature_levels(7));
  std::array<QuadratureLevels, 4> buf{};
  EXPECT_EQ(quadrature_edges(3, -3, std::span<QuadratureLevels>(buf)), 6u);
  EXPECT_EQ(buf[0], quadrature_levels(2));
  EXPECT_EQ(buf[3], quadrature_levels(-1));
}

TEST(Quadrature, IndexLineHighOncePerRevolution) {
  int highs = 0;
  quadrature_edges(0, 3 * 2000, [&](const QuadratureLevels& l) { highs += l.index; }, 2000, 123);
  EXPECT_EQ(highs, 3);
  EXPECT_TRUE(quadrature_levels(123 + 2000, 2000, 123).index);
  EXPECT_FALSE(quadrature_levels(124, 2000, 123).index);
  EXPECT_FALSE(quadrature_levels(123).index) << "no index without counts_per_rev";
}

}  // namespace
}  // namespace panohead::sim
