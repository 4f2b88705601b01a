#pragma once
// The two clocks of SPEC §7.
//   PeriodicClock: real time, absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME),
//     wake-up lateness measured, overruns counted.
//   Lockstep needs no clock object: the plant steps once per SYNC and time is step × period.
#include <cstdint>

namespace panohead::sim {

std::int64_t monotonic_ns();

class PeriodicClock {
 public:
  explicit PeriodicClock(std::int64_t period_ns) : period_ns_(period_ns) {}
  // Schedules the first deadline one period from now.
  void start();
  // Sleeps until the next deadline and returns how late the wake-up was (ns). A wake-up later than
  // one whole period is an overrun: counted, and the schedule restarts from now instead of
  // bursting through the missed steps.
  std::int64_t wait();
  std::int64_t deadline_ns() const { return deadline_ns_; }
  std::uint32_t overruns() const { return overruns_; }
  std::int64_t period_ns() const { return period_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t deadline_ns_ = 0;
  std::uint32_t overruns_ = 0;
};

}  // namespace panohead::sim
