// Unit tests of the typed CAN protocol layer. Byte layouts below are worked out by hand from
// docs/can_bus_design.md (not from the generated code), so a DBC/contract mismatch fails here.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string_view>

#include "panohead/can_protocol.hpp"

namespace proto = panohead::can::proto;
using panohead::can::Frame;
using proto::Result;

namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(Crc8, SaeJ1850CheckValue) {
  // Catalogue check value of CRC-8/SAE-J1850 over "123456789".
  EXPECT_EQ(proto::crc8_sae_j1850(bytes_of("123456789")), 0x4B);
  EXPECT_EQ(proto::crc8_sae_j1850({}), 0x00);  // init 0xFF xor out 0xFF
}

TEST(Crc8, E2eCoversIdAndPayloadButNotCrcByte) {
  const std::uint8_t data[4] = {0xAA, 0x12, 0x34, 0x56};
  const std::uint8_t expect_input[5] = {0x81, 0x01, 0x12, 0x34, 0x56};
  EXPECT_EQ(proto::e2e_crc(0x181, data), proto::crc8_sae_j1850(expect_input));
  const std::uint8_t other_crc_byte[4] = {0x00, 0x12, 0x34, 0x56};
  EXPECT_EQ(proto::e2e_crc(0x181, data), proto::e2e_crc(0x181, other_crc_byte));
  EXPECT_NE(proto::e2e_crc(0x181, data), proto::e2e_crc(0x182, data));
}

TEST(DriveCmd, LayoutMatchesContract) {
  proto::DriveCmd cmd;
  cmd.counter = 1;
  cmd.enable = {true, false, true};
  cmd.voltage_v = {-24.0, 12.0, 0.012};
  Frame f;
  ASSERT_EQ(proto::encode(cmd, f), Result::ok);
  EXPECT_EQ(f.id, 0x100u);
  ASSERT_EQ(f.dlc, 7);
  // byte1: counter 1, enable_yaw (bit 4), enable_b (bit 6).
  EXPECT_EQ(f.data[1], 0x51);
  // voltage_yaw = -2000 = 0x830 (12-bit two's complement) at bits 16..27.
  EXPECT_EQ(f.data[2], 0x30);
  EXPECT_EQ(f.data[3] & 0x0F, 0x08);
  // voltage_a = 1000 = 0x3E8 at bits 28..39.
  EXPECT_EQ(f.data[3] >> 4, 0x8);
  EXPECT_EQ(f.data[4], 0x3E);
  // voltage_b = 1 at bits 40..51, spare bits zero.
  EXPECT_EQ(f.data[5], 0x01);
  EXPECT_EQ(f.data[6], 0x00);
  EXPECT_EQ(f.data[0], proto::e2e_crc(f.id, {f.data.data(), f.dlc}));
}

TEST(DriveCmd, RoundTripQuantisesToHalfStep) {
  proto::DriveCmd cmd;
  cmd.counter = 15;
  cmd.enable = {true, true, true};
  cmd.clear_fault = true;
  cmd.voltage_v = {23.999, -0.0061, 3.3};
  Frame f;
  ASSERT_EQ(proto::encode(cmd, f), Result::ok);
  proto::DriveCmd back;
  ASSERT_EQ(proto::decode(f, back), Result::ok);
  EXPECT_EQ(back.counter, 15);
  EXPECT_TRUE(back.clear_fault);
  for (int i = 0; i < proto::kDriveCount; ++i) {
    EXPECT_TRUE(back.enable[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(back.voltage_v[static_cast<std::size_t>(i)], cmd.voltage_v[static_cast<std::size_t>(i)], 0.006 + 1e-12);
  }
}

TEST(DriveCmd, EncodeRefusesOutOfRangeAndNan) {
  proto::DriveCmd cmd;
  Frame f;
  f.id = 0x7FF;
  cmd.voltage_v = {24.02, 0, 0};
  EXPECT_EQ(proto::encode(cmd, f), Result::out_of_range);
  cmd.voltage_v = {0, std::numeric_limits<double>::quiet_NaN(), 0};
  EXPECT_EQ(proto::encode(cmd, f), Result::out_of_range);
  cmd.voltage_v = {0, 0, -std::numeric_limits<double>::infinity()};
  EXPECT_EQ(proto::encode(cmd, f), Result::out_of_range);
  cmd.voltage_v = {0, 0, 0};
  cmd.counter = 16;
  EXPECT_EQ(proto::encode(cmd, f), Result::out_of_range);
  EXPECT_EQ(f.id, 0x7FFu) << "frame must be untouched on error";
}

TEST(DriveCmd, DecodeRejectsRawBeyond2000) {
  proto::DriveCmd cmd;
  Frame f;
  ASSERT_EQ(proto::encode(cmd, f), Result::ok);
  f.data[2] = 0xD1;  // voltage_yaw raw 2001 = 0x7D1
  f.data[3] = static_cast<std::uint8_t>((f.data[3] & 0xF0) | 0x07);
  f.data[0] = proto::e2e_crc(f.id, {f.data.data(), f.dlc});
  proto::DriveCmd back;
  EXPECT_EQ(proto::decode(f, back), Result::out_of_range);
}

TEST(Decode, RejectsCorruptWrongDlcIdAndNonDataFrames) {
  proto::DriveFeedback fb;
  fb.node = proto::Node::mota;
  fb.counter = 3;
  fb.state = proto::DriveState::enabled;
  fb.encoder_count = 0xBEEF;
  Frame f;
  ASSERT_EQ(proto::encode(fb, f), Result::ok);
  EXPECT_EQ(f.id, 0x182u);
  proto::DriveFeedback out;
  ASSERT_EQ(proto::decode(f, out), Result::ok);
  EXPECT_EQ(out.node, proto::Node::mota);
  EXPECT_EQ(out.encoder_count, 0xBEEF);
  EXPECT_EQ(f.data[2], 0xEF);
  EXPECT_EQ(f.data[3], 0xBE);

  Frame bad = f;
  bad.data[3] ^= 0x01;
  EXPECT_EQ(proto::decode(bad, out), Result::bad_crc);
  bad = f;
  bad.dlc = 5;
  EXPECT_EQ(proto::decode(bad, out), Result::wrong_dlc);
  bad = f;
  bad.id = 0x184;
  EXPECT_EQ(proto::decode(bad, out), Result::wrong_id);
  bad = f;
  bad.rtr = true;
  EXPECT_EQ(proto::decode(bad, out), Result::not_data_frame);
  bad = f;
  bad.error = true;
  EXPECT_EQ(proto::decode(bad, out), Result::not_data_frame);
  proto::DriveCmd cmd;
  EXPECT_EQ(proto::decode(f, cmd), Result::wrong_id);
}

TEST(PerNode, AllFramesRoundTrip) {
  Frame f;
  proto::Estop es{9, true, proto::EstopSource::test_bench};
  ASSERT_EQ(proto::encode(es, f), Result::ok);
  EXPECT_EQ(f.id, 0u);
  EXPECT_EQ(f.data[1], 0x09 | 0x10 | (4 << 5));
  proto::Estop es2;
  ASSERT_EQ(proto::decode(f, es2), Result::ok);
  EXPECT_TRUE(es2.active);
  EXPECT_EQ(es2.source, proto::EstopSource::test_bench);

  proto::Sync sy{0xABCD};
  ASSERT_EQ(proto::encode(sy, f), Result::ok);
  EXPECT_EQ(f.id, 0x80u);
  EXPECT_EQ(f.dlc, 2);
  EXPECT_EQ(f.data[0], 0xCD);
  EXPECT_EQ(f.data[1], 0xAB);

  proto::DriveConfig dc{proto::Node::motb, 4, proto::DriveMode::duty, 12.75};
  ASSERT_EQ(proto::encode(dc, f), Result::ok);
  EXPECT_EQ(f.id, 0x113u);
  EXPECT_EQ(f.data[1], 0x04 | 0x10);
  EXPECT_EQ(f.data[2], 255);
  proto::DriveConfig dc2;
  ASSERT_EQ(proto::decode(f, dc2), Result::ok);
  EXPECT_EQ(dc2.node, proto::Node::motb);
  EXPECT_EQ(dc2.mode, proto::DriveMode::duty);
  EXPECT_DOUBLE_EQ(dc2.current_limit_a, 12.75);
  dc.current_limit_a = 12.8;
  EXPECT_EQ(proto::encode(dc, f), Result::out_of_range);

  proto::DriveStatus st{proto::Node::yaw, 7, true, -1.234, 1234, 24.2, proto::fault::stall | proto::fault::overcurrent};
  ASSERT_EQ(proto::encode(st, f), Result::ok);
  EXPECT_EQ(f.id, 0x201u);
  EXPECT_EQ(f.dlc, 8);
  // current -1234 mA = 0xFB2E, supply 24.2 V = 121.
  EXPECT_EQ(f.data[2], 0x2E);
  EXPECT_EQ(f.data[3], 0xFB);
  EXPECT_EQ(f.data[6], 121);
  EXPECT_EQ(f.data[7], 0x41);
  proto::DriveStatus st2;
  ASSERT_EQ(proto::decode(f, st2), Result::ok);
  EXPECT_NEAR(st2.current_a, -1.234, 1e-9);
  EXPECT_NEAR(st2.supply_voltage_v, 24.2, 1e-9);
  EXPECT_EQ(st2.index_latch, 1234);
  EXPECT_TRUE(st2.index_valid);

  proto::Heartbeat hb{proto::Node::ctrl, proto::NmtState::operational};
  ASSERT_EQ(proto::encode(hb, f), Result::ok);
  EXPECT_EQ(f.id, 0x700u);
  EXPECT_EQ(f.dlc, 1);
  EXPECT_EQ(f.data[0], 5);
  f.data[0] = 6;  // not an NMT state
  proto::Heartbeat hb2;
  EXPECT_EQ(proto::decode(f, hb2), Result::out_of_range);

  proto::DriveFeedback fb;
  fb.node = proto::Node::ctrl;
  EXPECT_EQ(proto::encode(fb, f), Result::wrong_id);
}

TEST(KindOf, ClassifiesEveryId) {
  proto::Node n{};
  EXPECT_EQ(proto::kind_of(0x000, &n), proto::Kind::estop);
  EXPECT_EQ(proto::kind_of(0x080, &n), proto::Kind::sync);
  EXPECT_EQ(proto::kind_of(0x100, &n), proto::Kind::drive_cmd);
  EXPECT_EQ(proto::kind_of(0x112, &n), proto::Kind::drive_config);
  EXPECT_EQ(n, proto::Node::mota);
  EXPECT_EQ(proto::kind_of(0x183, &n), proto::Kind::drive_fb);
  EXPECT_EQ(n, proto::Node::motb);
  EXPECT_EQ(proto::kind_of(0x201, &n), proto::Kind::drive_status);
  EXPECT_EQ(proto::kind_of(0x700, &n), proto::Kind::heartbeat);
  EXPECT_EQ(n, proto::Node::ctrl);
  EXPECT_EQ(proto::kind_of(0x180), proto::Kind::unknown);
  EXPECT_EQ(proto::kind_of(0x184), proto::Kind::unknown);
  EXPECT_EQ(proto::kind_of(0x704), proto::Kind::unknown);
  EXPECT_EQ(proto::kind_of(0x123), proto::Kind::unknown);
}

Frame fb_frame(std::uint8_t counter) {
  proto::DriveFeedback fb;
  fb.counter = counter;
  Frame f;
  EXPECT_EQ(proto::encode(fb, f), Result::ok);
  return f;
}

TEST(E2eChecker, CounterSequence) {
  proto::E2eChecker chk;
  EXPECT_EQ(chk.check(fb_frame(14)).counter, proto::CounterStatus::first);
  EXPECT_EQ(chk.check(fb_frame(15)).counter, proto::CounterStatus::ok);
  EXPECT_EQ(chk.check(fb_frame(0)).counter, proto::CounterStatus::ok) << "wraps 15 -> 0";
  auto rep = chk.check(fb_frame(0));
  EXPECT_EQ(rep.counter, proto::CounterStatus::repeated);
  EXPECT_FALSE(rep.usable());
  auto jump = chk.check(fb_frame(3));
  EXPECT_EQ(jump.counter, proto::CounterStatus::jump);
  EXPECT_EQ(jump.lost_frames, 2);
  EXPECT_TRUE(jump.usable());
  Frame corrupt = fb_frame(4);
  corrupt.data[2] ^= 0x80;
  auto bad = chk.check(corrupt);
  EXPECT_FALSE(bad.crc_ok);
  EXPECT_FALSE(bad.usable());
  EXPECT_EQ(chk.check(fb_frame(4)).counter, proto::CounterStatus::ok) << "bad CRC frame must not advance history";
  EXPECT_EQ(chk.crc_errors(), 1u);
  EXPECT_EQ(chk.repeated(), 1u);
  EXPECT_EQ(chk.jumps(), 1u);
  EXPECT_EQ(chk.lost_frames(), 2u);
  chk.reset();
  EXPECT_EQ(chk.check(fb_frame(9)).counter, proto::CounterStatus::first);
}

}  // namespace
