#include "panohead/sim/runner.hpp"

#include <algorithm>
#include <thread>

#include "panohead/sim/clock.hpp"

namespace panohead::sim {

namespace {

Truth make_truth(const NeckNodes& nodes, const RunStats& st) {
  Truth t;
  nodes.fill_truth(t);
  t.overruns = st.overruns;
  t.max_wake_latency_us = static_cast<double>(st.max_wake_latency_ns) * 1e-3;
  return t;
}

void note_bus_problem(can::Status s, can::Bus& bus, RunStats& st, std::ostream& log, std::int64_t now_ns,
                      std::int64_t& last_log_ns) {
  ++st.bus_errors;
  if (now_ns - last_log_ns > 1'000'000'000) {
    log << "sim_motor: CAN " << bus.name() << ": " << can::to_string(s) << " (errno " << bus.last_errno()
        << "), " << st.bus_errors << " problems so far\n";
    log.flush();
    last_log_ns = now_ns;
  }
}

}  // namespace

RunStats run_realtime(NeckNodes& nodes, can::Bus& bus, Exchange& ex, std::ostream& log, std::int64_t max_steps) {
  RunStats st;
  PeriodicClock clock(nodes.period_ns());
  std::int64_t last_log_ns = 0;
  ex.truth.store(make_truth(nodes, st));
  clock.start();
  while (!ex.stop.load(std::memory_order_relaxed) && (max_steps < 0 || st.steps < max_steps)) {
    // Real time never waits for the Modbus thread: try_lock, else keep / publish next period.
    Injection inj;
    if (ex.injection.try_load(inj)) nodes.set_injection(inj);
    can::Frame f;
    for (;;) {
      const auto r = bus.receive(f, std::chrono::microseconds(0));
      if (r == can::Status::timeout) break;
      if (r != can::Status::ok) {
        note_bus_problem(r, bus, st, log, monotonic_ns(), last_log_ns);
        break;
      }
      if (f.error) {
        ++st.bus_errors;
        continue;
      }
      nodes.on_frame(f, monotonic_ns());
    }
    nodes.integrate(monotonic_ns());
    ++st.steps;
    ex.truth.try_store(make_truth(nodes, st));
    nodes.send_step_frames();
    st.max_wake_latency_ns = std::max(st.max_wake_latency_ns, clock.wait());
    st.overruns = clock.overruns();
  }
  return st;
}

RunStats run_lockstep(NeckNodes& nodes, can::Bus& bus, Exchange& ex, std::ostream& log, std::int64_t max_steps) {
  RunStats st;
  std::int64_t last_log_ns = 0;
  ex.truth.store(make_truth(nodes, st));
  while (!ex.stop.load(std::memory_order_relaxed) && (max_steps < 0 || st.steps < max_steps)) {
    can::Frame f;
    // The timeout only bounds how long a stop request or a test-bench write waits.
    const auto r = bus.receive(f, std::chrono::milliseconds(20));
    if (r == can::Status::timeout) continue;
    if (r != can::Status::ok) {
      note_bus_problem(r, bus, st, log, monotonic_ns(), last_log_ns);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // a down bus returns at once
      continue;
    }
    if (f.error) {
      ++st.bus_errors;
      continue;
    }
    const std::int64_t now_ns = nodes.steps() * nodes.period_ns();
    // Lockstep may wait for the lock (time does not run): an injection acknowledged before a frame
    // was sent applies to that frame and its step, and the truth of a step is readable once its
    // feedback is on the bus. That keeps fault-injection runs deterministic.
    nodes.set_injection(ex.injection.load());
    if (nodes.on_frame(f, now_ns)) {
      nodes.integrate(now_ns);
      ++st.steps;
      ex.truth.store(make_truth(nodes, st));
      nodes.send_step_frames();
    }
  }
  return st;
}

}  // namespace panohead::sim
