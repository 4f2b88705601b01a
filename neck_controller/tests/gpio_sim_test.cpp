// libgpiod backends against a real gpio-sim chip (ci/vcan-run --gpio-sim exports
// PANOHEAD_GPIOSIM_CHIP = /dev/gpiochipN and PANOHEAD_GPIOSIM_DIR = its sysfs dir with
// sim_gpioN/pull). Lines are driven by writing pull-up / pull-down, as a switch or an encoder would.
// Without gpio-sim every test skips, saying so.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "panohead/neck/gpio_estop.hpp"

namespace panohead::neck {
namespace {

struct Sim {
  std::string chip, dir;
  static Sim from_env() {
    const char* c = std::getenv("PANOHEAD_GPIOSIM_CHIP");
    const char* d = std::getenv("PANOHEAD_GPIOSIM_DIR");
    return {c ? c : "", d ? d : ""};
  }
  bool ok() const { return !chip.empty() && !dir.empty(); }
  void pull(unsigned line, bool high) const {
    std::ofstream f(dir + "/sim_gpio" + std::to_string(line) + "/pull");
    ASSERT_TRUE(f.good()) << "cannot open " << dir << "/sim_gpio" << line << "/pull";
    f << (high ? "pull-up" : "pull-down");
    f.close();
    ASSERT_TRUE(f.good()) << "write to sim_gpio" << line << "/pull failed";
  }
};

#define REQUIRE_GPIOSIM(sim) \
  if (!(sim).ok()) GTEST_SKIP() << "no gpio-sim chip (PANOHEAD_GPIOSIM_CHIP/DIR unset): run through ci/vcan-run --gpio-sim"

TEST(GpioSim, EstopActiveLowFollowsTheLine) {
  const Sim sim = Sim::from_env();
  REQUIRE_GPIOSIM(sim);
  sim.pull(0, true);
  GpioEstop estop(sim.chip, 0, /*active_low=*/true, "neck_gpio_test");
  EXPECT_FALSE(estop.active());
  sim.pull(0, false);
  EXPECT_TRUE(estop.active());
  sim.pull(0, true);
  EXPECT_FALSE(estop.active());
  EXPECT_EQ(estop.read_errors(), 0u);
}

TEST(GpioSim, EstopActiveHigh) {
  const Sim sim = Sim::from_env();
  REQUIRE_GPIOSIM(sim);
  sim.pull(0, false);
  GpioEstop estop(sim.chip, 0, /*active_low=*/false, "neck_gpio_test");
  EXPECT_FALSE(estop.active());
  sim.pull(0, true);
  EXPECT_TRUE(estop.active());
}

TEST(GpioSim, MissingLineIsAClearError) {
  const Sim sim = Sim::from_env();
  REQUIRE_GPIOSIM(sim);
  try {
    GpioEstop estop(sim.chip, 999, true, "neck_gpio_test");
    FAIL() << "line 999 accepted";
  } catch (const GpioError& e) {
    EXPECT_NE(std::string(e.what()).find("999"), std::string::npos) << e.what();
  }
}

TEST(GpioSim, EncoderDecodesQuadratureAndDetectsMissedEdges) {
  const Sim sim = Sim::from_env();
  REQUIRE_GPIOSIM(sim);
  const unsigned a = 1, b = 2;
  sim.pull(a, false);
  sim.pull(b, false);
  GpioEncoder enc(sim.chip, a, b, "neck_gpio_test");
  ASSERT_TRUE(enc.poll());  // primes the phase at (0,0)
  // Forward: (A,B) 00 -> 10 -> 11 -> 01 -> 00, three cycles = 12 counts, one poll per edge.
  const bool fwd[4][2] = {{true, false}, {true, true}, {false, true}, {false, false}};
  for (int cycle = 0; cycle < 3; ++cycle)
    for (const auto& s : fwd) {
      sim.pull(a, s[0]);
      sim.pull(b, s[1]);
      ASSERT_TRUE(enc.poll());
    }
  EXPECT_EQ(enc.decoder().count(), 12);
  // Backward two edges: 00 -> 01 -> 11.
  sim.pull(b, true);
  ASSERT_TRUE(enc.poll());
  sim.pull(a, true);
  ASSERT_TRUE(enc.poll());
  EXPECT_EQ(enc.decoder().count(), 10);
  EXPECT_EQ(enc.decoder().missed_edges(), 0u);
  // Both lines change between two polls (11 -> 00): a missed edge, count unchanged.
  sim.pull(a, false);
  sim.pull(b, false);
  ASSERT_TRUE(enc.poll());
  EXPECT_EQ(enc.decoder().count(), 10);
  EXPECT_EQ(enc.decoder().missed_edges(), 1u);
}

}  // namespace
}  // namespace panohead::neck
