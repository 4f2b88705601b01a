#include "panohead/neck/control_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "panohead/neck/gpio_estop.hpp"

namespace panohead::neck {

namespace {

std::int64_t now_monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

// Touches the stack the loop will use so no page fault happens in it.
void prefault_stack() {
  volatile unsigned char buf[64 * 1024];
  for (std::size_t i = 0; i < sizeof buf; i += 4096) buf[i] = 0;
}

}  // namespace

std::string setup_realtime(int priority, int cpu) {
  std::string msg;
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  msg += rc == 0 ? "SCHED_FIFO priority " + std::to_string(priority)
                 : std::string("SCHED_FIFO NOT granted (") + std::strerror(rc) + "): running SCHED_OTHER, timing not guaranteed";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    msg += "; memory locked";
  } else {
    msg += std::string("; mlockall NOT granted (") + std::strerror(errno) + ")";
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(cpu), &set);
    const int prc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    msg += prc == 0 ? "; pinned to CPU " + std::to_string(cpu) : std::string("; CPU pin NOT granted (") + std::strerror(prc) + ")";
  }
  prefault_stack();
  return msg;
}

ControlLoop::ControlLoop(Controller& ctl, DriveInterface& drives, GpioEstop* estop, const AppConfig& cfg)
    : ctl_(ctl), drives_(drives), estop_(estop), cfg_(cfg) {}

void ControlLoop::one_cycle(std::int64_t now_ns, int timeout_us) {
  drives_.receive(in_, cycle_, timeout_us);
  in_.now_ns = now_ns;
  if (estop_ && estop_->active()) in_.estop = true;
  ConfigMsg cfg;
  while (configs.pop(cfg)) {
    if (!claim(cfg.token)) continue;  // the server gave up on it: not applied
    ctl_.apply_config(cfg.config);
    ReplyMsg rep;
    rep.token = cfg.token;
    rep.cycle = cycle_;
    rep.reply.mode = ctl_.mode();
    (void)replies.push(rep);
  }
  RequestMsg req;
  while (requests.pop(req)) {
    if (req.token != 0 && !claim(req.token)) continue;  // the server gave up on it: not applied
    ReplyMsg rep;
    rep.token = req.token;
    rep.cycle = cycle_;
    rep.reply = ctl_.handle(req.cmd, now_ns);
    // A full reply queue means the server thread is stuck: the request was still applied.
    (void)replies.push(rep);
  }
  out_ = ctl_.step(in_);
}

void ControlLoop::run(const std::atomic<bool>& stop, std::int64_t max_cycles) {
  const std::int64_t period_ns = static_cast<std::int64_t>(cfg_.period_us) * 1000;
  std::int64_t next = now_monotonic_ns() + period_ns;
  while (!stop.load(std::memory_order_relaxed) && (max_cycles < 0 || static_cast<std::int64_t>(cycle_) < max_cycles)) {
    std::int64_t compute_start = 0;
    if (cfg_.lockstep) {
      drives_.send(out_, cycle_);  // commands for step n, then SYNC(n)
      compute_start = now_monotonic_ns();
      one_cycle(static_cast<std::int64_t>(cycle_) * period_ns, cfg_.lockstep_timeout_ms * 1000);
    } else {
      const timespec ts = to_timespec(next);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      compute_start = now_monotonic_ns();
      const std::int64_t late = compute_start - next;
      if (late > snap_.max_lateness_ns) snap_.max_lateness_ns = late;
      one_cycle(compute_start, 0);
      drives_.send(out_, cycle_);
      next += period_ns;
      const std::int64_t done = now_monotonic_ns();
      if (done > next) {
        ++snap_.overruns;
        next = done + period_ns - (done - next) % period_ns;  // re-anchor on the period grid
      }
    }
    ++cycle_;
    snap_.cycles = cycle_;
    snap_.last_compute_ns = now_monotonic_ns() - compute_start;
    snap_.tel = ctl_.telemetry();
    snapshot.write(snap_);
  }
  // Leave the drives off: disable through the controller, so the last command says so.
  Command off;
  off.kind = Command::Kind::disable;
  ctl_.handle(off, in_.now_ns);
  ControlOutput zero{};
  for (int m = 0; m < kMotors; ++m) zero.current_limit_a[m] = ctl_.config().motor[m].current_limit_a;
  drives_.send(zero, cycle_);
}

}  // namespace panohead::neck
