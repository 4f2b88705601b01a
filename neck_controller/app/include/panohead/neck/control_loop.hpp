#pragma once
// The real-time control thread (SPEC §4, §7): one Controller::step per period between a receive
// and a send on the DriveInterface; commands in and replies out through SPSC queues, telemetry out
// through a seqlock, so the loop never locks, allocates or blocks (beyond the bus I/O).
//   real time: clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC deadlines; a cycle that starts
//              after its next deadline counts as an overrun and the schedule re-anchors;
//   lockstep:  send commands(n) + SYNC(n), wait for feedback(n), compute n+1; time = n × period.
#include <atomic>
#include <cstdint>
#include <string>

#include "panohead/neck/app_config.hpp"
#include "panohead/neck/controller.hpp"
#include "panohead/neck/drive_interface.hpp"
#include "panohead/neck/handoff.hpp"

namespace panohead::neck {

class GpioEstop;

struct RequestMsg {
  std::uint64_t token = 0;  // the server's correlation handle; 0: nobody waits (stream samples)
  Command cmd{};
};
struct ReplyMsg {
  std::uint64_t token = 0;
  std::uint64_t cycle = 0;  // snapshot.cycles > cycle: the snapshot includes this request's effect
  CommandReply reply{};
};
// New gains/limits (already validate()d by the sender), applied at a cycle boundary; answered on
// `replies` with the same token.
struct ConfigMsg {
  std::uint64_t token = 0;
  ControllerConfig config{};
};
struct LoopSnapshot {
  Telemetry tel{};
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  std::int64_t max_lateness_ns = 0;
  std::int64_t last_compute_ns = 0;
};

// Applies SCHED_FIFO at `priority` (and the CPU pin) to the calling thread and mlockall(); returns
// a line saying what was granted and what was not (never fails: an unprivileged run goes on).
std::string setup_realtime(int priority, int cpu);

class ControlLoop {
 public:
  ControlLoop(Controller& ctl, DriveInterface& drives, GpioEstop* estop, const AppConfig& cfg);
  // Runs until `stop` is set or max_cycles ran (−1: no limit); then sends outputs-off commands.
  void run(const std::atomic<bool>& stop, std::int64_t max_cycles = -1);

  SpscQueue<RequestMsg, 64> requests;
  SpscQueue<ReplyMsg, 64> replies;
  SpscQueue<ConfigMsg, 2> configs;
  SeqLock<LoopSnapshot> snapshot;

  // The token of the request or config the server is waiting for (0: none). Whoever swaps it to
  // 0 first decides: the loop applies a waited-for message only after claiming it here, and a
  // server that gave up waiting cancels it the same way — so a request answered INTERNAL ("did
  // not answer") is never applied later by a loop that resumes. One CAS: lock-free, RT-safe.
  std::atomic<std::uint64_t> awaited{0};
  bool claim(std::uint64_t token) { return awaited.compare_exchange_strong(token, 0); }

 private:
  void one_cycle(std::int64_t now_ns, int timeout_us);
  Controller& ctl_;
  DriveInterface& drives_;
  GpioEstop* estop_;
  AppConfig cfg_;
  ControlInput in_{};
  ControlOutput out_{};
  std::uint64_t cycle_ = 0;
  LoopSnapshot snap_{};
};

}  // namespace panohead::neck
