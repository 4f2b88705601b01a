#include "panohead/sim/clock.hpp"

#include <cerrno>
#include <ctime>

namespace panohead::sim {

namespace {
timespec to_timespec(std::int64_t ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}
}  // namespace

std::int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void PeriodicClock::start() { deadline_ns_ = monotonic_ns() + period_ns_; }

std::int64_t PeriodicClock::wait() {
  const timespec ts = to_timespec(deadline_ns_);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const std::int64_t now = monotonic_ns();
  const std::int64_t late = now - deadline_ns_;
  if (late > period_ns_) {
    ++overruns_;
    deadline_ns_ = now + period_ns_;
  } else {
    deadline_ns_ += period_ns_;
  }
  return late;
}

}  // namespace panohead::sim
