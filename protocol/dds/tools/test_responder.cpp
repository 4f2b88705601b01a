// dds_test_responder: a fake neck behind the real panohead DDS server, for scripted-client tests
// (hil.client) until neck_controller (#5) serves the protocol itself.
//   dds_test_responder [--domain N] [--qos FILE] [--homing-ms MS] [--joint-state-period-us US]
// Behaviour: mode machine DISABLED -ENABLE-> READY (not homed) -HOME-> HOMING (homing-ms) -> READY
// (homed) -GAZE/JOINT target-> TRACKING -STOP-> READY; DISABLE -> DISABLED; RESET_FAULT: FAULT ->
// DISABLED. Joints jump to their (clamped) target at once. Parameter test_inject_fault = 1 puts it
// in FAULT (for fault-path scripts). Prints "ready" on stdout once serving; SIGINT/SIGTERM stop it.
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <thread>

#include "panohead/cli.hpp"
#include "panohead/dds/server.hpp"

namespace {

using namespace panohead::dds;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

class FakeNeck final : public RequestHandler {
 public:
  explicit FakeNeck(std::int64_t homing_ns) : homing_ns_(homing_ns) {}

  Limits limits() const override { return limits_; }
  Mode mode() const override {
    update();
    return mode_;
  }

  Result enable() override {
    update();
    if (mode_ == Mode::fault || mode_ == Mode::estop) return Result::state(std::string("cannot enable in ") + to_string(mode_));
    if (mode_ == Mode::disabled) mode_ = Mode::ready;
    return Result::ok(homed_ ? "enabled" : "enabled; not homed: send HOME");
  }
  Result disable() override {
    update();
    if (mode_ == Mode::estop) return Result::state("E-stop active");
    if (mode_ != Mode::fault) mode_ = Mode::disabled;
    return Result::ok("disabled");
  }
  Result home() override {
    update();
    if (mode_ != Mode::ready) return Result::state(std::string("HOME needs READY, mode is ") + to_string(mode_));
    mode_ = Mode::homing;
    homing_done_ns_ = now_ns() + homing_ns_;
    return Result::ok("homing started");
  }
  Result reset_fault() override {
    update();
    if (mode_ != Mode::fault) return Result::state(std::string("no fault to reset, mode is ") + to_string(mode_));
    mode_ = Mode::disabled;
    faults_.clear();
    return Result::ok("fault reset");
  }
  Result stop() override {
    update();
    if (mode_ == Mode::tracking) mode_ = Mode::ready;
    for (int i = 0; i < kJoints; ++i) target_[static_cast<std::size_t>(i)] = position_[static_cast<std::size_t>(i)];
    return Result::ok("holding");
  }
  Result gaze_target(const GazeCommand& g) override {
    if (auto r = can_track(); r.code != ResultCode::ok) return r;
    apply_gaze(g);
    return Result::ok();
  }
  Result joint_target(const JointCommand& j) override {
    if (auto r = can_track(); r.code != ResultCode::ok) return r;
    for (std::size_t i = 0; i < kJoints; ++i) set_joint(i, j.position_rad[i]);
    return Result::ok();
  }
  std::vector<Parameter> parameters() const override {
    return {{"k_roll", k_roll_, 0.0, 1.0},
            {"soft_margin_rad", soft_margin_rad_, 0.0, 0.2},
            {"max_velocity_rad_s", max_velocity_rad_s_, 0.1, 10.0},
            {"test_inject_fault", 0.0, 0.0, 1.0}};
  }
  Result set_parameters(std::span<const Parameter> values) override {
    for (const auto& p : values) {
      if (p.name == "k_roll") k_roll_ = p.value;
      else if (p.name == "soft_margin_rad") soft_margin_rad_ = p.value;
      else if (p.name == "max_velocity_rad_s") max_velocity_rad_s_ = p.value;
      else if (p.name == "test_inject_fault" && p.value >= 0.5) {
        mode_ = Mode::fault;
        faults_.push_back({1, "test_inject_fault: injected by a client", now_ns()});
      }
    }
    return Result::ok();
  }
  void gaze_stream(const std::optional<GazeCommand>& g) override {
    if (g && can_track().code == ResultCode::ok) apply_gaze(*g);
  }
  void gaze_stream_deadline_missed() override {
    std::cerr << "responder: gaze stream deadline missed -> hold\n";
    stop();
  }
  void on_owner_lost(const ClientId& id) override {
    std::cerr << "responder: owner " << to_string(id) << " lost -> hold\n";
    stop();
  }
  JointStateSample joint_state() override {
    update();
    JointStateSample s;
    s.stamp_ns = now_ns();
    for (std::size_t i = 0; i < kJoints; ++i) {
      s.joints[i].position_rad = position_[i];
      s.joints[i].target_rad = target_[i];
      s.joints[i].limit_flags = flags_[i];
      s.motors[i].voltage_v = mode_ == Mode::disabled ? 0.0 : 0.5;
    }
    return s;
  }
  StatusSample status() override {
    update();
    StatusSample s;
    s.stamp_ns = now_ns();
    s.mode = mode_;
    s.homed = homed_;
    s.faults = faults_;
    s.loop_cycles = ++cycles_;
    return s;
  }

 private:
  void update() const {
    if (mode_ == Mode::homing && now_ns() >= homing_done_ns_) {
      mode_ = Mode::ready;
      homed_ = true;
      position_ = target_ = {0, 0, 0};
    }
  }
  Result can_track() {
    update();
    if (mode_ != Mode::ready && mode_ != Mode::tracking) return Result::state(std::string("targets need READY or TRACKING, mode is ") + to_string(mode_));
    if (!homed_) return Result::state("not homed: send HOME first");
    mode_ = Mode::tracking;
    return Result::ok();
  }
  void set_joint(std::size_t i, double v) {
    const double lo = limits_.joint_min_rad[i] + soft_margin_rad_, hi = limits_.joint_max_rad[i] - soft_margin_rad_;
    flags_[i] = v < lo ? 1 : v > hi ? 2 : 0;  // LIMIT_SOFT_MIN / LIMIT_SOFT_MAX
    target_[i] = position_[i] = std::clamp(v, lo, hi);
  }
  void apply_gaze(const GazeCommand& g) {
    // nearness in [0, 1] from the angular disparity (0.2 rad and more: nearest).
    const double nearness = std::clamp(g.disparity_rad / 0.2, 0.0, 1.0);
    set_joint(0, g.azimuth_rad);
    set_joint(1, g.elevation_rad);
    set_joint(2, k_roll_ * g.elevation_rad * nearness);
  }

  Limits limits_;
  std::int64_t homing_ns_;
  mutable Mode mode_ = Mode::disabled;
  mutable bool homed_ = false;
  mutable std::int64_t homing_done_ns_ = 0;
  mutable std::array<double, kJoints> position_{}, target_{};
  std::array<std::uint8_t, kJoints> flags_{};
  std::vector<FaultInfo> faults_;
  double k_roll_ = 0.3, soft_margin_rad_ = 0.035, max_velocity_rad_s_ = 2.0;
  std::uint64_t cycles_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  panohead::cli::Parser cli("dds_test_responder", "Fake neck behind the panohead DDS server (for scripted-client tests)");
  cli.option("domain", "N", "DDS domain id (0..232)", "0")
      .option("qos", "FILE", "QoS profile file (default: PANOHEAD_QOS_FILE or the source tree's protocol/dds/qos.xml)")
      .option("homing-ms", "MS", "simulated homing duration (0..60000)", "200")
      .option("joint-state-period-us", "US", "joint state publication period (1000..1000000)", "10000");
  try {
    cli.parse(argc, argv);
    if (cli.answer_help_or_version(std::cout)) return 0;
    ServerConfig cfg;
    cfg.domain_id = static_cast<std::uint32_t>(cli.integer("domain", 0, 232));
    cfg.qos_file = cli.value_or("qos", "");
    cfg.joint_state_period_ns = cli.integer("joint-state-period-us", 1000, 1'000'000) * 1000;
    cfg.software_version = "dds_test_responder";
    FakeNeck neck(cli.integer("homing-ms", 0, 60000) * 1'000'000);

    // Signals are taken by sigwait on the main thread; the server spins on its own thread.
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);

    Server server(cfg, neck);
    std::exception_ptr failure;
    std::thread spinner([&] {
      try {
        server.spin();
      } catch (...) {
        failure = std::current_exception();
      }
      kill(getpid(), SIGTERM);  // wake the main thread if the server died on its own
    });
    std::cout << "ready" << std::endl;
    int sig = 0;
    sigwait(&set, &sig);
    server.stop();
    spinner.join();
    if (failure) std::rethrow_exception(failure);
    const auto& st = server.stats();
    std::cerr << "responder: requests=" << st.requests << " replies=" << st.replies << " rejected=" << st.rejected
              << " stream=" << st.stream_samples << " owner_lost=" << st.owner_lost << "\n";
    return 0;
  } catch (const panohead::cli::UsageError& e) {
    std::cerr << "dds_test_responder: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dds_test_responder: " << e.what() << "\n";
    return 1;
  }
}
