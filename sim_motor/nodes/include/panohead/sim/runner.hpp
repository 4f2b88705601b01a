#pragma once
// The plant thread's loops. Both exchange ground truth and injected faults with the test bench
// (Modbus thread) through Snapshot, outside the plant step: injection read before integrating,
// truth published after integrating and before the step's frames are sent.
//   run_realtime: drain received frames, step, send feedback, sleep to the next absolute deadline.
//   run_lockstep: block on the bus; every SYNC integrates exactly one period (time = step × period);
//                 without SYNC the plant never advances.
#include <atomic>
#include <cstdint>
#include <ostream>

#include "panohead/can/can_bus.hpp"
#include "panohead/sim/injection.hpp"
#include "panohead/sim/neck_nodes.hpp"
#include "panohead/sim/snapshot.hpp"

namespace panohead::sim {

struct Exchange {
  Snapshot<Truth> truth;
  Snapshot<Injection> injection;
  std::atomic<bool> stop{false};
};

struct RunStats {
  std::int64_t steps = 0;
  std::uint32_t overruns = 0;
  std::int64_t max_wake_latency_ns = 0;
  std::uint32_t bus_errors = 0;  // error frames and failed receives
};

// max_steps < 0: until ex.stop. log receives bus problems (rate-limited).
RunStats run_realtime(NeckNodes& nodes, can::Bus& bus, Exchange& ex, std::ostream& log, std::int64_t max_steps = -1);
RunStats run_lockstep(NeckNodes& nodes, can::Bus& bus, Exchange& ex, std::ostream& log, std::int64_t max_steps = -1);

}  // namespace panohead::sim
