// Config loader (shipped default, errors naming key and line), the SPSC/seqlock hand-off, the DDS
// handler's INTERNAL answer for a loop that does not answer, and the CAN backend against
// sim_motor's CAN nodes on an in-process bus in lockstep (the real protocol, E2E included, without vcan).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "panohead/can/inprocess_bus.hpp"
#include "panohead/config.hpp"
#include "panohead/neck/app_config.hpp"
#include "panohead/neck/can_drives.hpp"
#include "panohead/neck/control_loop.hpp"
#include "panohead/neck/dds_handler.hpp"
#include "panohead/neck/sim_drives.hpp"
#include "panohead/neck/handoff.hpp"
#include "panohead/sim/neck_nodes.hpp"

namespace panohead::neck {
namespace {

TEST(AppConfig, ShippedDefaultLoadsAndMatchesBuiltInDefaults) {
  const NeckConfig c = load_config_file(std::string(PANOHEAD_SOURCE_DIR) + "/config/neck_controller.yaml");
  const ControllerConfig d = ControllerConfig::defaults();
  EXPECT_EQ(c.app.period_us, 1000);
  EXPECT_FALSE(c.app.lockstep);
  EXPECT_EQ(validate(c.controller), "");
  for (int m = 0; m < kMotors; ++m) EXPECT_DOUBLE_EQ(c.controller.pid[m].kp_v_per_rad, d.pid[m].kp_v_per_rad);
  EXPECT_NEAR(c.controller.trajectory[kPitch].max_speed_rad_s, d.trajectory[kPitch].max_speed_rad_s, 1e-3);
  EXPECT_NEAR(c.controller.range.soft_max(kPitch), deg_to_rad(38.0), 1e-12);
  EXPECT_EQ(c.controller.watchdog.gaze_deadline_cycles, 500);
  EXPECT_EQ(c.controller.watchdog.feedback_timeout_cycles, 3);
}

// The loader's error text for a config given as YAML text (file name "t.yaml"), or "no error".
std::string error_of(const std::string& yaml) {
  try {
    load_config_text(yaml, "t.yaml");
  } catch (const config::ConfigError& e) {
    return std::string(e.what());
  }
  return std::string("no error");
}

TEST(AppConfig, ErrorsNameTheKeyAndLine) {
  EXPECT_NE(error_of("pid:\n  a: {kp_v_per_rad: -1}\n").find("pid.a.kp_v_per_rad"), std::string::npos);
  EXPECT_NE(error_of("pid:\n  a: {kpp: 1}\n").find("unknown key 'pid.a.kpp'"), std::string::npos);
  const std::string nyq = error_of("control:\n  period_us: 2000\npid:\n  a: {d_cutoff_hz: 300}\n");
  EXPECT_NE(nyq.find("Nyquist"), std::string::npos) << nyq;
  EXPECT_NE(nyq.find("pid.A"), std::string::npos) << nyq;
  EXPECT_NE(error_of("limits:\n  soft_margin_deg: [2, 2]\n").find("soft_margin_deg"), std::string::npos);
  EXPECT_NE(error_of("gaze:\n  disparity_far_rad: 0.5\n").find("gaze"), std::string::npos);
  EXPECT_NE(error_of("control:\n  clock: sometimes\n").find("control.clock"), std::string::npos);
  EXPECT_EQ(error_of("control:\n  clock: lockstep\n"), "no error");
}

TEST(AppConfig, YawFlagSearchMustReachTheEdgeFromAnywhereInTheYawRange) {
  // The edge moved to 20° with the shipped 100° search: 110° are needed from -90°.
  const std::string moved = error_of("homing:\n  yaw_flag_edge_deg: 20\n  yaw_flag_search_deg: 100\n");
  EXPECT_NE(moved.find("t.yaml: key 'homing.yaw_flag_search_deg' (line 3)"), std::string::npos) << moved;
  EXPECT_NE(moved.find("homing.yaw_flag_edge_deg"), std::string::npos) << moved;
  EXPECT_NE(moved.find("= 110 deg"), std::string::npos) << moved;
  EXPECT_NE(error_of("homing:\n  yaw_flag_edge_deg: -20\n").find("homing.yaw_flag_search_deg"), std::string::npos)
      << "the built-in 100° search with the edge at -20°";
  EXPECT_NE(error_of("homing:\n  yaw_flag_search_deg: 89.5\n").find("= 90 deg"), std::string::npos);
  EXPECT_EQ(error_of("homing:\n  yaw_flag_edge_deg: 20\n  yaw_flag_search_deg: 110\n"), "no error");
  EXPECT_EQ(error_of("homing:\n  yaw_flag_edge_deg: -10\n"), "no error");
}

TEST(Handoff, SpscQueueIsFifoAndBounded) {
  SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(99));
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.pop(v));
}

TEST(Handoff, SpscQueueAcrossThreadsLosesNothing) {
  SpscQueue<std::uint64_t, 64> q;
  constexpr std::uint64_t kN = 200000;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kN;) {
      if (q.push(i)) ++i;
    }
  });
  std::uint64_t expect = 1, v = 0;
  while (expect <= kN) {
    if (q.pop(v)) {
      ASSERT_EQ(v, expect);
      ++expect;
    }
  }
  producer.join();
}

struct Pair {
  std::uint64_t a = 0, b = 0;
  double pad[30]{};
};

TEST(Handoff, SeqLockNeverShowsATornValue) {
  SeqLock<Pair> lock;
  Pair p;
  EXPECT_FALSE(lock.read(p));
  std::atomic<bool> done{false};
  std::atomic<bool> reader_running{false};
  std::atomic<std::uint64_t> reads{0};
  // The writer keeps writing until the reader has completed reads *during* the writes (bounded):
  // a fixed write count alone let the writer finish before the reader was ever scheduled.
  std::thread writer([&] {
    while (!reader_running) std::this_thread::yield();
    for (std::uint64_t i = 1; i < 50'000'000 && (i < 200000 || reads < 1000); ++i) {
      Pair w;
      w.a = i;
      w.b = ~i;
      lock.write(w);
    }
    done = true;
  });
  reader_running = true;
  while (!done) {
    if (lock.read(p)) {
      ASSERT_EQ(p.b, ~p.a);
      ++reads;
    }
  }
  writer.join();
  EXPECT_GE(reads.load(), 1000u);
}

// Controller + CanDrives on one side of an in-process bus, sim_motor's NeckNodes on the other:
// the whole lockstep exchange (DRIVE_CMD, SYNC, DRIVE_FB, DRIVE_STATUS, DRIVE_CONFIG) in process.
// A stalled control loop (not running: it cannot take requests) makes the handler answer INTERNAL
// after its reply timeout, and the protocol's promise holds: nothing was applied, not even when
// the loop resumes with the request still in its queue. A running loop then answers normally.
TEST(DdsHandler, StalledLoopAnswersInternalAndAppliesNothingWhenItResumes) {
  ControllerConfig cfg = ControllerConfig::defaults();
  cfg.homing.pitch_roll = PitchRollHoming::parked;
  Controller ctl(cfg);
  SimDrives drives(sim::PlantParams::defaults());
  AppConfig app;
  app.lockstep = true;  // cycles as fast as the in-process plant answers
  ControlLoop loop(ctl, drives, nullptr, app);
  NeckDdsHandler handler(loop, cfg, 50);
  std::atomic<bool> stop{false};
  loop.run(stop, 5);  // feedback seen: ENABLE's preconditions hold

  Command enable;
  enable.kind = Command::Kind::enable;
  const CommandReply r = handler.submit(enable);
  EXPECT_EQ(r.code, Result::internal);
  EXPECT_NE(std::string(r.message.data()).find("did not answer within 50 ms; not applied"), std::string::npos) << r.message.data();
  const double k_roll = ctl.config().gaze.k_roll;
  const dds::Parameter p{"k_roll", k_roll + 0.1, 0.0, 0.0};
  const dds::Result pr = handler.set_parameters(std::span<const dds::Parameter>(&p, 1));
  EXPECT_EQ(pr.code, dds::ResultCode::internal);
  EXPECT_NE(pr.message.find("not applied"), std::string::npos) << pr.message;

  loop.run(stop, 20);  // resumes with both messages still queued: dropped, not applied
  EXPECT_EQ(ctl.mode(), Mode::disabled);
  EXPECT_EQ(ctl.config().gaze.k_roll, k_roll);

  std::thread rt([&] { loop.run(stop); });
  const CommandReply ok = handler.submit(enable);
  EXPECT_EQ(ok.code, Result::ok) << ok.message.data();
  EXPECT_EQ(ok.mode, Mode::ready);
  EXPECT_EQ(handler.set_parameters(std::span<const dds::Parameter>(&p, 1)).code, dds::ResultCode::ok);
  stop = true;
  rt.join();  // (a stopping loop switches the outputs off itself)
  EXPECT_EQ(ctl.config().gaze.k_roll, k_roll + 0.1);
}

TEST(CanDrives, LockstepAgainstSimMotorNodesHomesAndTracks) {
  auto hub = can::Hub::create();
  auto ctrl_bus = hub->connect("ctrl");
  auto sim_bus = hub->connect("sim");
  sim::PlantParams pp = sim::PlantParams::defaults();
  sim::NeckNodes nodes(pp, *sim_bus, true);
  nodes.start();
  CanDrives drives(*ctrl_bus, true, 1000);
  ControllerConfig cfg = ControllerConfig::defaults();
  cfg.homing.pitch_roll = PitchRollHoming::parked;
  Controller ctl(cfg);
  ControlInput in;
  ControlOutput out;
  auto step = [&](std::uint64_t n) {
    drives.send(out, n);
    can::Frame f;
    while (sim_bus->receive(f, std::chrono::microseconds(0)) == can::Status::ok) {
      if (nodes.on_frame(f, static_cast<std::int64_t>(n) * 1'000'000)) nodes.step(static_cast<std::int64_t>(n) * 1'000'000);
    }
    drives.receive(in, n, 100000);
    in.now_ns = static_cast<std::int64_t>(n) * 1'000'000;
    out = ctl.step(in);
  };
  std::uint64_t n = 0;
  for (; n < 5; ++n) step(n);
  for (int m = 0; m < kMotors; ++m) EXPECT_TRUE(in.drive[m].feedback) << m;
  Command c;
  c.kind = Command::Kind::home;
  ASSERT_EQ(ctl.handle(c, 0).code, Result::ok);
  for (int i = 0; i < 5000 && ctl.mode() == Mode::homing; ++i) step(n++);
  ASSERT_EQ(ctl.mode(), Mode::ready) << (ctl.telemetry().fault_count ? describe(ctl.telemetry().faults[0]) : "");
  c.kind = Command::Kind::joint_target;
  c.joint_rad = {deg_to_rad(20.0), deg_to_rad(10.0), deg_to_rad(-5.0)};
  ASSERT_EQ(ctl.handle(c, 0).code, Result::ok);
  for (int i = 0; i < 2000; ++i) step(n++);
  const auto& t = ctl.telemetry();
  EXPECT_EQ(ctl.mode(), Mode::tracking);
  for (int j = 0; j < kJoints; ++j) EXPECT_NEAR(t.position_rad[j], c.joint_rad[j], 1e-4) << joint_name(j);
  const auto& s = nodes.plant().state();
  EXPECT_NEAR(s.joint[kPitch].angle_rad, deg_to_rad(10.0), 2e-3);
  EXPECT_EQ(drives.stats().tx_errors, 0u);
  for (int m = 0; m < kMotors; ++m) {
    EXPECT_EQ(drives.stats().crc_errors[m], 0u);
    EXPECT_EQ(drives.stats().lost[m], 0u);
  }
}

}  // namespace
}  // namespace panohead::neck
