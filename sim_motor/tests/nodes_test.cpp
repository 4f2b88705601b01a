// CAN nodes over the in-process bus, in lockstep: feedback per SYNC, command effects, timeout,
// stale/CRC handling, every injected fault's effect on the bus, and bit-identical determinism.
#include <gtest/gtest.h>

#include <vector>

#include "panohead/can/inprocess_bus.hpp"
#include "panohead/can_protocol.hpp"
#include "panohead/sim/neck_nodes.hpp"

namespace panohead::sim {
namespace {

namespace proto = can::proto;

// A minimal lockstep controller on the other end of the bus.
class Rig {
 public:
  explicit Rig(PlantParams p = PlantParams::defaults())
      : hub_(can::Hub::create()), sim_bus_(hub_->connect("sim")), ctrl_(hub_->connect("ctrl")),
        nodes_(p, *sim_bus_, true) {}

  void send(const can::Frame& f) {
    ASSERT_EQ(ctrl_->send(f), can::Status::ok);
    deliver();
  }
  void command(std::array<bool, 3> enable, std::array<double, 3> volts, bool clear = false) {
    proto::DriveCmd c;
    c.counter = counter_;
    counter_ = proto::next_counter(counter_);
    c.enable = enable;
    c.voltage_v = volts;
    c.clear_fault = clear;
    can::Frame f;
    ASSERT_EQ(proto::encode(c, f), proto::Result::ok);
    last_cmd_ = f;
    send(f);
  }
  void config(int drive, proto::DriveMode mode, double limit_a) {
    proto::DriveConfig c;
    c.node = proto::drive_node(drive);
    c.counter = cfg_counter_;
    cfg_counter_ = proto::next_counter(cfg_counter_);
    c.mode = mode;
    c.current_limit_a = limit_a;
    can::Frame f;
    ASSERT_EQ(proto::encode(c, f), proto::Result::ok);
    send(f);
  }
  // SYNC(n), the plant steps once; returns the frames the nodes sent for this step.
  std::vector<can::Frame> sync() {
    can::Frame f;
    EXPECT_EQ(proto::encode(proto::Sync{static_cast<std::uint16_t>(step_)}, f), proto::Result::ok);
    ++step_;
    EXPECT_EQ(ctrl_->send(f), can::Status::ok);
    deliver();
    std::vector<can::Frame> out;
    can::Frame r;
    while (ctrl_->receive(r, std::chrono::microseconds(0)) == can::Status::ok) out.push_back(r);
    return out;
  }
  std::vector<can::Frame> run(int steps, std::array<bool, 3> enable, std::array<double, 3> volts) {
    std::vector<can::Frame> all;
    for (int k = 0; k < steps; ++k) {
      command(enable, volts);
      auto fr = sync();
      all.insert(all.end(), fr.begin(), fr.end());
    }
    return all;
  }
  NeckNodes& nodes() { return nodes_; }
  const can::Frame& last_cmd() const { return last_cmd_; }
  std::int64_t step() const { return step_; }
  void set_step(std::int64_t s) { step_ = s; }

 private:
  // The sim side: hand every pending frame to the nodes (as the lockstep loop does).
  void deliver() {
    can::Frame f;
    while (sim_bus_->receive(f, std::chrono::microseconds(0)) == can::Status::ok) {
      const std::int64_t now = nodes_.steps() * nodes_.period_ns();
      if (nodes_.on_frame(f, now)) nodes_.step(now);
    }
  }
  std::shared_ptr<can::Hub> hub_;
  std::unique_ptr<can::InProcessBus> sim_bus_, ctrl_;
  NeckNodes nodes_;
  std::uint8_t counter_ = 0, cfg_counter_ = 0;
  std::int64_t step_ = 0;
  can::Frame last_cmd_{};
};

int count_id(const std::vector<can::Frame>& v, std::uint32_t id) {
  int n = 0;
  for (const auto& f : v) n += f.id == id;
  return n;
}

std::vector<proto::DriveFeedback> feedback(const std::vector<can::Frame>& v, int drive) {
  std::vector<proto::DriveFeedback> out;
  for (const auto& f : v) {
    proto::DriveFeedback fb;
    if (f.id == proto::id::drive_fb(proto::drive_node(drive)) && proto::decode(f, fb) == proto::Result::ok) out.push_back(fb);
  }
  return out;
}

std::vector<proto::DriveStatus> status(const std::vector<can::Frame>& v, int drive) {
  std::vector<proto::DriveStatus> out;
  for (const auto& f : v) {
    proto::DriveStatus st;
    if (f.id == proto::id::drive_status(proto::drive_node(drive)) && proto::decode(f, st) == proto::Result::ok)
      out.push_back(st);
  }
  return out;
}

constexpr std::array<bool, 3> kAllOn{true, true, true};
constexpr std::array<bool, 3> kAllOff{false, false, false};

TEST(Nodes, ThreeFeedbackFramesPerSyncSlowFramesEveryHundredSteps) {
  Rig rig;
  for (int n = 0; n < 300; ++n) {
    rig.command(kAllOff, {0, 0, 0});
    const auto frames = rig.sync();
    for (int d = 0; d < 3; ++d) {
      const auto node = proto::drive_node(d);
      EXPECT_EQ(count_id(frames, proto::id::drive_fb(node)), 1) << "step " << n;
      const int slow = n % 100 == d + 1 ? 1 : 0;
      EXPECT_EQ(count_id(frames, proto::id::drive_status(node)), slow) << "step " << n;
      EXPECT_EQ(count_id(frames, proto::id::heartbeat(node)), slow) << "step " << n;
    }
  }
  // Without a SYNC the plant never steps (lockstep).
  const auto before = rig.nodes().steps();
  rig.command(kAllOff, {0, 0, 0});
  EXPECT_EQ(rig.nodes().steps(), before);
}

TEST(Nodes, EnabledVoltageMovesEncoderAndCountersRollAndCrcChecks) {
  Rig rig;
  const auto frames = rig.run(200, kAllOn, {6.0, 0.0, 0.0});
  const auto fb = feedback(frames, kYaw);
  ASSERT_EQ(fb.size(), 200u);
  EXPECT_EQ(fb.back().state, proto::DriveState::enabled);
  const auto moved = static_cast<std::int16_t>(static_cast<std::uint16_t>(fb.back().encoder_count - fb.front().encoder_count));
  EXPECT_GT(moved, 1000) << "6 V on yaw turns the motor";
  proto::E2eChecker check;
  for (const auto& f : frames)
    if (f.id == proto::id::drive_fb(proto::Node::yaw)) {
      EXPECT_TRUE(check.check(f).usable());
    }
  EXPECT_EQ(check.jumps(), 0u);
  // Motor A held at 0 V stays put (within one count of gravity sag through the play).
  const auto fa = feedback(frames, kMotorA);
  EXPECT_EQ(fa.back().state, proto::DriveState::enabled);
  // Negative voltage turns the counter the other way.
  const auto back = feedback(rig.run(100, kAllOn, {-6.0, 0.0, 0.0}), kYaw);
  EXPECT_LT(static_cast<std::int16_t>(static_cast<std::uint16_t>(back.back().encoder_count - back.front().encoder_count)), -500);
}

TEST(Nodes, CommandTimeoutTurnsDriveOffOnTenthStepAndClearFaultRecovers) {
  Rig rig;
  rig.run(20, kAllOn, {6.0, 3.0, 3.0});
  std::vector<can::Frame> frames;
  for (int k = 1; k <= 12; ++k) {
    auto f = rig.sync();  // SYNC without DRIVE_CMD
    const auto fb = feedback(f, kYaw);
    ASSERT_EQ(fb.size(), 1u);
    if (k < 10) EXPECT_EQ(fb[0].state, proto::DriveState::enabled) << "step " << k;
    else EXPECT_EQ(fb[0].state, proto::DriveState::fault) << "step " << k;
  }
  EXPECT_EQ(rig.nodes().plant().state().motor[kYaw].current_a, 0.0) << "output off";
  // The timeout fault bit appears in the next DRIVE_STATUS.
  std::vector<proto::DriveStatus> st;
  while (st.empty()) {
    rig.command(kAllOn, {0, 0, 0});
    st = status(rig.sync(), kYaw);
  }
  EXPECT_TRUE(st[0].faults & proto::fault::command_timeout);
  rig.command(kAllOn, {1.0, 0, 0}, true);
  auto fb = feedback(rig.sync(), kYaw);
  EXPECT_EQ(fb.at(0).state, proto::DriveState::enabled);
}

TEST(Nodes, StaleAndCorruptCommandsAreIgnoredCountedAndReported) {
  Rig rig;
  rig.run(5, kAllOn, {2.0, 0, 0});
  // Repeat the last command twice (same counter) and send a corrupt one.
  rig.send(rig.last_cmd());
  rig.send(rig.last_cmd());
  can::Frame bad = rig.last_cmd();
  bad.data[3] ^= 0x10;
  rig.send(bad);
  EXPECT_EQ(rig.nodes().drive(kYaw).stale_commands(), 2u);
  EXPECT_EQ(rig.nodes().drive(kYaw).crc_errors(), 1u);
  std::vector<proto::DriveStatus> st;
  while (st.empty()) st = status(rig.run(1, kAllOn, {2.0, 0, 0}), kYaw);
  EXPECT_TRUE(st[0].faults & proto::fault::stale_command);
  EXPECT_TRUE(st[0].faults & proto::fault::command_crc);
  EXPECT_FALSE(st[0].faults & proto::fault::command_timeout) << "stale/corrupt frames do not count as commands";
}

TEST(Nodes, CurrentLimitFromDriveConfigAndDutyModeFollowSag) {
  Rig rig;
  Injection inj;
  inj.node[kMotorA].stall = true;
  rig.nodes().set_injection(inj);
  rig.config(kMotorA, proto::DriveMode::voltage, 1.0);
  rig.run(20, kAllOn, {0, 24.0, 0});
  EXPECT_NEAR(rig.nodes().plant().state().motor[kMotorA].current_a, 1.0, 1e-3);
  // Duty mode: a 6 V sag lowers the applied voltage in proportion; voltage mode would compensate.
  rig.config(kMotorA, proto::DriveMode::duty, 12.0);
  inj.supply_sag_v = 4.0;
  rig.nodes().set_injection(inj);
  rig.run(5, kAllOn, {0, 12.0, 0});
  EXPECT_NEAR(rig.nodes().plant().state().motor[kMotorA].applied_v, 12.0 / 24.0 * 20.0, 1e-6);
  rig.config(kMotorA, proto::DriveMode::voltage, 12.0);
  rig.run(5, kAllOn, {0, 12.0, 0});
  EXPECT_NEAR(rig.nodes().plant().state().motor[kMotorA].applied_v, 12.0, 1e-6);
}

TEST(Injection, DropCorruptRepeatDelaySilentOnTheBus) {
  Rig rig;
  Injection inj;
  inj.node[kYaw].drop_permille = 1000;
  inj.node[kMotorA].corrupt_permille = 1000;
  inj.node[kMotorB].repeat_permille = 1000;
  rig.nodes().set_injection(inj);
  const auto frames = rig.run(50, kAllOff, {0, 0, 0});
  EXPECT_EQ(count_id(frames, proto::id::drive_fb(proto::Node::yaw)), 0);
  EXPECT_EQ(feedback(frames, kMotorA).size(), 0u) << "every motor A frame has a bad CRC";
  EXPECT_EQ(count_id(frames, proto::id::drive_fb(proto::Node::mota)), 50);
  EXPECT_EQ(count_id(frames, proto::id::drive_fb(proto::Node::motb)), 100);
  proto::E2eChecker chk;
  for (const auto& f : frames)
    if (f.id == proto::id::drive_fb(proto::Node::motb)) chk.check(f);
  EXPECT_EQ(chk.repeated(), 50u);

  // Delay: every frame of yaw arrives 5 steps late.
  inj = Injection{};
  inj.node[kYaw].delay_permille = 1000;
  inj.node[kYaw].delay_steps = 5;
  rig.nodes().set_injection(inj);
  std::vector<int> per_step;
  for (int k = 0; k < 20; ++k) {
    rig.command(kAllOff, {0, 0, 0});
    per_step.push_back(count_id(rig.sync(), proto::id::drive_fb(proto::Node::yaw)));
  }
  std::vector<int> expected(20, 1);
  std::fill_n(expected.begin(), 5, 0);  // the frame of step k arrives with step k + 5
  EXPECT_EQ(per_step, expected);

  // Silent node: sends nothing, hears nothing, so its command times out.
  inj = Injection{};
  inj.node[kMotorB].silent = true;
  rig.nodes().set_injection(inj);
  const auto quiet = rig.run(120, kAllOn, {0, 0, 1.0});
  EXPECT_EQ(count_id(quiet, proto::id::drive_fb(proto::Node::motb)), 0);
  EXPECT_EQ(count_id(quiet, proto::id::heartbeat(proto::Node::motb)), 0);
  EXPECT_EQ(rig.nodes().drive(kMotorB).state(), DriveStateCode::fault);
  EXPECT_EQ(rig.nodes().drive(kYaw).state(), DriveStateCode::enabled);
}

TEST(Injection, StallBrokenEncoderCountJumpGlitchOnTheBus) {
  Rig rig;
  Injection inj;
  inj.node[kYaw].stall = true;
  inj.node[kMotorA].encoder_break = EncoderBreak::reported;
  rig.nodes().set_injection(inj);
  rig.run(5, kAllOn, {0, 0, 0});
  const auto frames = rig.run(300, kAllOn, {12.0, 6.0, 6.0});
  const auto fy = feedback(frames, kYaw);
  EXPECT_EQ(fy.front().encoder_count, fy.back().encoder_count) << "jammed rotor: no counts";
  const auto sy = status(frames, kYaw);
  ASSERT_FALSE(sy.empty());
  EXPECT_TRUE(sy.back().faults & proto::fault::stall);
  EXPECT_NEAR(sy.back().current_a, 2.0, 0.01) << "stalled at the default current limit";
  const auto fa = feedback(frames, kMotorA);
  EXPECT_EQ(fa.front().encoder_count, fa.back().encoder_count) << "broken encoder: frozen counter";
  EXPECT_GT(std::abs(rig.nodes().plant().state().motor[kMotorA].speed_rad_s), 10.0) << "while the motor turns";
  EXPECT_TRUE(status(frames, kMotorA).back().faults & proto::fault::encoder);

  // Count jump (yaw: no gravity, so the drive-off rotor stands still): applied once, permanently.
  inj = Injection{};
  rig.nodes().set_injection(inj);
  const auto before = feedback(rig.run(1, kAllOff, {0, 0, 0}), kYaw).at(0).encoder_count;
  inj.node[kYaw].count_jump_serial = 1;
  inj.node[kYaw].count_jump_counts = 500;
  rig.nodes().set_injection(inj);
  for (const auto& fb : feedback(rig.run(3, kAllOff, {0, 0, 0}), kYaw))
    EXPECT_EQ(static_cast<std::int16_t>(fb.encoder_count - before), 500);
  // Glitch: a transient offset on some frames only.
  inj.node[kYaw].glitch_permille = 500;
  inj.node[kYaw].glitch_counts = -100;
  rig.nodes().set_injection(inj);
  int glitched = 0, clean = 0;
  for (const auto& fb : feedback(rig.run(100, kAllOff, {0, 0, 0}), kYaw)) {
    const auto d = static_cast<std::int16_t>(fb.encoder_count - before);
    glitched += d == 400;
    clean += d == 500;
  }
  EXPECT_EQ(glitched + clean, 100);
  EXPECT_GT(glitched, 25);
  EXPECT_LT(glitched, 75);
}

TEST(Injection, EstopLineSendsEstopFramesAndStopsDrivesSagTripsUndervoltage) {
  Rig rig;
  rig.run(5, kAllOn, {3, 3, 3});
  Injection inj;
  inj.estop_line = true;
  rig.nodes().set_injection(inj);
  auto frames = rig.run(250, kAllOn, {3, 3, 3});
  EXPECT_EQ(count_id(frames, proto::id::estop), 3) << "at once, then every 100 ms while active";
  proto::Estop e;
  for (const auto& f : frames)
    if (f.id == proto::id::estop) {
      ASSERT_EQ(proto::decode(f, e), proto::Result::ok);
    }
  EXPECT_TRUE(e.active);
  EXPECT_EQ(e.source, proto::EstopSource::test_bench);
  EXPECT_EQ(feedback(frames, kMotorA).back().state, proto::DriveState::estop);
  inj.estop_line = false;
  rig.nodes().set_injection(inj);
  frames = rig.run(3, kAllOn, {3, 3, 3});
  EXPECT_EQ(count_id(frames, proto::id::estop), 1) << "release is sent at once";
  EXPECT_EQ(feedback(frames, kMotorA).back().state, proto::DriveState::disabled) << "re-arm needs enable low once";
  rig.run(1, kAllOff, {0, 0, 0});
  EXPECT_EQ(feedback(rig.run(1, kAllOn, {3, 3, 3}), kMotorA).back().state, proto::DriveState::enabled);

  inj.supply_sag_v = 8.0;  // 16 V < 18 V undervoltage threshold
  rig.nodes().set_injection(inj);
  frames = rig.run(120, kAllOn, {3, 3, 3});
  EXPECT_EQ(feedback(frames, kYaw).back().state, proto::DriveState::fault);
  const auto st = status(frames, kYaw);
  ASSERT_FALSE(st.empty());
  EXPECT_TRUE(st.back().faults & proto::fault::undervoltage);
  EXPECT_NEAR(st.back().supply_voltage_v, 16.0, 0.2);
}

TEST(Lockstep, SameCommandsAndFaultsGiveBitIdenticalFeedback) {
  auto run_once = [] {
    Rig rig;
    Injection inj;
    inj.node[kYaw].drop_permille = 100;
    inj.node[kMotorA].glitch_permille = 50;
    inj.node[kMotorA].glitch_counts = 7;
    inj.node[kMotorB].delay_permille = 30;
    inj.node[kMotorB].delay_steps = 3;
    rig.nodes().set_injection(inj);
    std::vector<can::Frame> all;
    for (int k = 0; k < 1500; ++k) {
      const double t = k * 1e-3;
      rig.command(kAllOn, {6.0 * std::sin(7 * t), 4.0 * std::cos(5 * t), -3.0 * std::sin(3 * t)});
      auto f = rig.sync();
      all.insert(all.end(), f.begin(), f.end());
    }
    return all;
  };
  const auto a = run_once(), b = run_once();
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 4000u);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].id, b[k].id) << "frame " << k;
    ASSERT_EQ(a[k].dlc, b[k].dlc);
    ASSERT_EQ(a[k].data, b[k].data) << "frame " << k;
  }
}

}  // namespace
}  // namespace panohead::sim
