// Loop-timing benchmark of the neck controller (issue #5): runs the real Controller against the
// in-process plant (SimDrives) on absolute CLOCK_MONOTONIC deadlines, exactly like the RT loop, and
// measures per cycle: wake latency (wake − deadline, what cyclictest measures), period jitter
// (|period − nominal|) and compute time of Controller::step alone (plant excluded). Then runs
// cyclictest with the same period, priority and cycle count as the baseline and prints one JSON.
// Usage: bench_neck_loop [cycles=5000] [period_us=1000] [priority=80]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "panohead/neck/control_loop.hpp"
#include "panohead/neck/sim_drives.hpp"

namespace {

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Stats {
  double p50 = 0, p99 = 0, max = 0;
};

Stats stats_of(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.p50 = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(v.size()))) - 1)];
  s.max = v.back();
  return s;
}

std::string json(const Stats& s) {
  char b[160];
  std::snprintf(b, sizeof b, "{\"median\": %.2f, \"p99\": %.2f, \"max\": %.2f}", s.p50, s.p99, s.max);
  return b;
}

// cyclictest histogram (one line per µs bucket: "LAT COUNT") → latency samples.
bool run_cyclictest(int cycles, int period_us, int priority, std::vector<double>& lat_us, std::string& note) {
  const std::string hist = "/tmp/bench_neck_cyclictest_hist.txt";
  const std::string cmd = "cyclictest -m -t1 -p" + std::to_string(priority) + " -i" + std::to_string(period_us) + " -l" +
                          std::to_string(cycles) + " -q -h 20000 --histfile=" + hist + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream f(hist);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    long us = 0, count = 0;
    if (in >> us >> count)
      for (long i = 0; i < count; ++i) lat_us.push_back(static_cast<double>(us));
  }
  if (rc != 0 || lat_us.empty()) {
    note = "cyclictest failed (exit " + std::to_string(rc) + "): is rt-tests installed?";
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace panohead::neck;
  const int cycles = argc > 1 ? std::atoi(argv[1]) : 5000;
  const int period_us = argc > 2 ? std::atoi(argv[2]) : 1000;
  const int priority = argc > 3 ? std::atoi(argv[3]) : 80;
  const std::string rt = setup_realtime(priority, -1);

  ControllerConfig cfg = ControllerConfig::defaults();
  cfg.homing.pitch_roll = PitchRollHoming::parked;
  cfg.period_s = period_us * 1e-6;
  Controller ctl(cfg);
  panohead::sim::PlantParams pp = panohead::sim::PlantParams::defaults();
  pp.period_us = period_us;
  SimDrives drives(pp);
  ControlInput in;
  ControlOutput out;
  std::vector<double> lat_us, jitter_us, compute_us;
  lat_us.reserve(cycles);
  jitter_us.reserve(cycles);
  compute_us.reserve(cycles);
  const std::int64_t period_ns = static_cast<std::int64_t>(period_us) * 1000;
  std::int64_t next = now_ns() + period_ns, prev_wake = 0;
  std::uint64_t overruns = 0;
  Command c;
  for (int n = 0; n < cycles; ++n) {
    timespec ts{static_cast<time_t>(next / 1'000'000'000), static_cast<long>(next % 1'000'000'000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    const std::int64_t wake = now_ns();
    lat_us.push_back((wake - next) / 1e3);
    if (prev_wake) jitter_us.push_back(std::fabs((wake - prev_wake) - period_ns) / 1e3);
    prev_wake = wake;
    drives.receive(in, static_cast<std::uint64_t>(n), 0);
    // Exercise the whole controller: home, then sweep the gaze between two targets.
    if (n == 5) {
      c.kind = Command::Kind::home;
      ctl.handle(c, in.now_ns);
    }
    if (ctl.mode() == Mode::ready || (ctl.mode() == Mode::tracking && n % 700 == 0)) {
      c.kind = Command::Kind::stream_gaze;
      c.azimuth_rad = (n / 700) % 2 ? 0.8 : -0.8;
      c.elevation_rad = (n / 700) % 2 ? 0.3 : -0.2;
      c.disparity_rad = 0.2;
      ctl.handle(c, in.now_ns);
    }
    const std::int64_t t0 = now_ns();
    out = ctl.step(in);
    compute_us.push_back((now_ns() - t0) / 1e3);
    drives.send(out, static_cast<std::uint64_t>(n));
    next += period_ns;
    if (now_ns() > next) {
      ++overruns;
      next = now_ns() + period_ns;
    }
  }
  std::vector<double> ct;
  std::string note = "same period, priority and cycle count, run right after on this machine";
  const bool have_ct = run_cyclictest(cycles, period_us, priority, ct, note);
  const Stats ours = stats_of(lat_us), base = stats_of(ct);
  std::printf("{\"bench\": \"neck_controller_loop\", \"cycles\": %d, \"period_us\": %d, \"realtime\": \"%s\",\n", cycles, period_us,
              rt.c_str());
  std::printf(" \"final_mode\": \"%s\", \"overruns\": %llu,\n", to_string(ctl.mode()), static_cast<unsigned long long>(overruns));
  std::printf(" \"wake_latency_us\": %s,\n", json(ours).c_str());
  std::printf(" \"period_jitter_us\": %s,\n", json(stats_of(jitter_us)).c_str());
  std::printf(" \"compute_us\": %s,\n", json(stats_of(compute_us)).c_str());
  if (have_ct) {
    std::printf(" \"baseline\": {\"name\": \"cyclictest\", \"latency_us\": %s, \"note\": \"%s\"},\n", json(base).c_str(), note.c_str());
    std::printf(" \"p99_ratio_ours_over_cyclictest\": %.3f}\n", base.p99 > 0 ? ours.p99 / base.p99 : 0.0);
  } else {
    std::printf(" \"baseline\": {\"name\": \"cyclictest\", \"error\": \"%s\"}}\n", note.c_str());
  }
  return 0;
}
