// Software quadrature decoder against sim_motor's A/B edge generator (the same sequences the
// simulated encoder lines produce).
#include "panohead/neck/quadrature.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "panohead/sim/quadrature.hpp"

namespace panohead::neck {
namespace {

void feed(QuadratureDecoder& d, const sim::QuadratureLevels& l) { d.update(l.a, l.b); }

TEST(Quadrature, CountsEveryEdgeForwardAndBackward) {
  QuadratureDecoder d;
  feed(d, sim::quadrature_levels(0));
  sim::quadrature_edges(0, 2000, [&](const sim::QuadratureLevels& l) { feed(d, l); });
  EXPECT_EQ(d.count(), 2000);
  sim::quadrature_edges(2000, -37, [&](const sim::QuadratureLevels& l) { feed(d, l); });
  EXPECT_EQ(d.count(), -37);
  EXPECT_EQ(d.missed_edges(), 0u);
}

TEST(Quadrature, RepeatedSamplesWithoutEdgeDoNotCount) {
  QuadratureDecoder d;
  feed(d, sim::quadrature_levels(5));
  for (int i = 0; i < 10; ++i) feed(d, sim::quadrature_levels(5));
  feed(d, sim::quadrature_levels(6));
  feed(d, sim::quadrature_levels(6));
  EXPECT_EQ(d.count(), 1);
  EXPECT_EQ(d.missed_edges(), 0u);
}

TEST(Quadrature, SkippedEdgeIsAnIllegalTransitionAndCounted) {
  QuadratureDecoder d;
  feed(d, sim::quadrature_levels(0));
  feed(d, sim::quadrature_levels(1));
  feed(d, sim::quadrature_levels(3));  // count 2 never sampled: both lines changed
  EXPECT_EQ(d.missed_edges(), 1u);
  EXPECT_EQ(d.count(), 1);  // unknown direction: count not moved
  feed(d, sim::quadrature_levels(4));
  EXPECT_EQ(d.count(), 2);
  EXPECT_EQ(d.missed_edges(), 1u);
}

TEST(Quadrature, RandomWalkSampledFastEnoughIsExactAndTooSlowIsFlagged) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> step(-1, 1);
  QuadratureDecoder d;
  std::int64_t truth = 0;
  feed(d, sim::quadrature_levels(truth));
  for (int i = 0; i < 100000; ++i) {
    truth += step(rng);
    feed(d, sim::quadrature_levels(truth));
  }
  EXPECT_EQ(d.count(), truth);
  EXPECT_EQ(d.missed_edges(), 0u);

  // Sampling every second count: each sample sees a two-count move, always illegal.
  QuadratureDecoder slow;
  feed(slow, sim::quadrature_levels(0));
  for (int c = 2; c <= 20; c += 2) feed(slow, sim::quadrature_levels(c));
  EXPECT_EQ(slow.missed_edges(), 10u);
}

TEST(Quadrature, SetCountKeepsPhase) {
  QuadratureDecoder d;
  feed(d, sim::quadrature_levels(0));
  sim::quadrature_edges(0, 10, [&](const sim::QuadratureLevels& l) { feed(d, l); });
  d.set_count(1000);
  sim::quadrature_edges(10, 13, [&](const sim::QuadratureLevels& l) { feed(d, l); });
  EXPECT_EQ(d.count(), 1003);
}

}  // namespace
}  // namespace panohead::neck
