// bench_sim_motor [--config FILE] [--steps N] [--seconds S]
// Prints one JSON object:
//   plant_step_ns:   Plant::step (all sub-steps) — median, p99, max, steps_per_s, realtime_factor;
//   node_step_ns:    one DRIVE_CMD decoded (CRC, counter) + NeckNodes::step (plant, drive logic,
//                    encoders, 3 DRIVE_FB encoded and sent to an in-process bus with no listener);
//   baseline_timer_ns: a back-to-back clock read pair (the measurement floor), same run;
//   realtime_wake_latency_us: PeriodicClock lateness with the node step in the loop, and
//                    baseline_wake_latency_us: the same clock loop with no work, same run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "panohead/can/inprocess_bus.hpp"
#include "panohead/cli.hpp"
#include "panohead/sim/clock.hpp"
#include "panohead/sim/neck_nodes.hpp"
#include "panohead/sim/sim_config.hpp"

namespace {

using panohead::sim::monotonic_ns;

struct Stats {
  double median = 0, p99 = 0, max = 0;
};

Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return {};
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))]; };
  return {at(0.5), at(0.99), v.back()};
}

std::string json(const char* name, const Stats& s, const char* extra = "") {
  char buf[256];
  std::snprintf(buf, sizeof buf, "  \"%s\": {\"median\": %.1f, \"p99\": %.1f, \"max\": %.1f%s}", name, s.median, s.p99,
                s.max, extra);
  return buf;
}

panohead::sim::PlantInputs inputs(std::int64_t k) {
  panohead::sim::PlantInputs in;
  for (int i = 0; i < panohead::sim::kMotorCount; ++i)
    in.bridge[i] = {true, panohead::sim::BridgeMode::voltage, 12.0 * std::sin(0.003 * static_cast<double>(k) + i), 3.0};
  return in;
}

std::vector<double> wake_latencies_us(std::int64_t period_ns, double seconds, panohead::sim::NeckNodes* nodes) {
  panohead::sim::PeriodicClock clock(period_ns);
  const auto n = static_cast<std::size_t>(seconds * 1e9 / static_cast<double>(period_ns));
  std::vector<double> lat;
  lat.reserve(n);
  clock.start();
  for (std::size_t k = 0; k < n; ++k) {
    if (nodes) nodes->step(monotonic_ns());
    lat.push_back(static_cast<double>(clock.wait()) * 1e-3);
  }
  return lat;
}

}  // namespace

int main(int argc, char** argv) {
  panohead::cli::Parser cli("bench_sim_motor", "sim_motor plant step rate and real-time loop jitter (JSON).");
  cli.option("config", "FILE", "sim_motor config", std::string(PANOHEAD_SOURCE_DIR) + "/config/sim_motor.yaml")
      .option("steps", "N", "plant steps timed", "20000")
      .option("seconds", "S", "duration of each real-time loop run", "2");
  try {
    cli.parse(argc, argv);
  } catch (const panohead::cli::UsageError& e) {
    std::fprintf(stderr, "bench_sim_motor: %s\n", e.what());
    return 2;
  }
  if (cli.help_requested()) {
    cli.print_help(std::cout);
    return 0;
  }
  panohead::sim::SimConfig cfg;
  long steps = 0;
  double seconds = 0;
  try {
    cfg = panohead::sim::load_sim_config_file(*cli.value("config"));
    steps = static_cast<long>(cli.integer("steps", 100, 1'000'000'000));
    seconds = std::stod(*cli.value("seconds"));
    if (!(seconds > 0)) throw std::invalid_argument("--seconds must be > 0");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_sim_motor: %s\n", e.what());
    return 2;
  }

  std::vector<double> timer, plant_ns, node_ns;
  timer.reserve(steps);
  plant_ns.reserve(steps);
  node_ns.reserve(steps);
  for (long k = 0; k < steps; ++k) {
    const auto a = monotonic_ns();
    const auto b = monotonic_ns();
    timer.push_back(static_cast<double>(b - a));
  }
  panohead::sim::Plant plant(cfg.plant);
  for (long k = 0; k < steps; ++k) {
    const auto in = inputs(k);
    const auto a = monotonic_ns();
    plant.step(in);
    plant_ns.push_back(static_cast<double>(monotonic_ns() - a));
  }
  auto hub = panohead::can::Hub::create();
  auto bus = hub->connect("sim");
  panohead::sim::NeckNodes nodes(cfg.plant, *bus, false);
  namespace proto = panohead::can::proto;
  proto::DriveCmd cmd;
  cmd.enable = {true, true, true};
  for (long k = 0; k < steps; ++k) {
    const auto in = inputs(k);
    for (int i = 0; i < panohead::sim::kMotorCount; ++i) cmd.voltage_v[i] = in.bridge[i].command_v;
    cmd.counter = proto::next_counter(cmd.counter);
    panohead::can::Frame f;
    proto::encode(cmd, f);
    const auto a = monotonic_ns();
    nodes.on_frame(f, a);
    nodes.step(a);
    node_ns.push_back(static_cast<double>(monotonic_ns() - a));
  }
  const std::int64_t period_ns = static_cast<std::int64_t>(cfg.plant.period_us) * 1000;
  const auto base_lat = wake_latencies_us(period_ns, seconds, nullptr);
  panohead::sim::NeckNodes rt_nodes(cfg.plant, *bus, false);
  const auto rt_lat = wake_latencies_us(period_ns, seconds, &rt_nodes);

  const auto ps = stats(plant_ns);
  const double period = static_cast<double>(period_ns);
  char extra[200];
  std::snprintf(extra, sizeof extra, ", \"steps_per_s\": %.0f, \"realtime_factor\": %.1f, \"substeps\": %d",
                1e9 / ps.median, period / ps.median, cfg.plant.substeps);
  const auto ns = stats(node_ns);
  char extra2[120];
  std::snprintf(extra2, sizeof extra2, ", \"steps_per_s\": %.0f", 1e9 / ns.median);
  std::printf("{\n  \"bench\": \"sim_motor\", \"period_us\": %d, \"steps\": %ld, \"realtime_seconds\": %.1f,\n",
              cfg.plant.period_us, steps, seconds);
  std::printf("%s,\n%s,\n%s,\n%s,\n%s\n}\n", json("plant_step_ns", ps, extra).c_str(), json("node_step_ns", ns, extra2).c_str(),
              json("baseline_timer_ns", stats(timer)).c_str(), json("realtime_wake_latency_us", stats(rt_lat)).c_str(),
              json("baseline_wake_latency_us", stats(base_lat)).c_str());
  return 0;
}
