// The kart's DBC profile (profiles/can/kart.dbc) against frames worked out by hand from the database.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>

#include "kart/can/codec.hpp"
#include "kart/can/crc8.hpp"

namespace kart::can {
namespace {

std::string dbc_path() { return std::string(KART_SOURCE_DIR) + "/profiles/can/kart.dbc"; }
KartDbcCodec make() { return KartDbcCodec(load_dbc_file(dbc_path())); }

/// Bit-by-bit CRC-8 SAE J1850, written from the definition, independent of the table in crc8.cpp.
std::uint8_t reference_crc(const std::vector<std::uint8_t>& bytes) {
  std::uint8_t c = 0xFF;
  for (std::uint8_t b : bytes) {
    c ^= b;
    for (int i = 0; i < 8; ++i) c = (c & 0x80) ? static_cast<std::uint8_t>((c << 1) ^ 0x1D) : static_cast<std::uint8_t>(c << 1);
  }
  return static_cast<std::uint8_t>(c ^ 0xFF);
}

TEST(Crc8Test, MatchesTheSaeJ1850CheckValue) {
  const std::uint8_t text[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc8_j1850(text, sizeof text), 0x4B);
  EXPECT_EQ(crc8_j1850(nullptr, 0), 0x00);  // 0xFF ^ 0xFF
}

TEST(Crc8Test, TableMatchesBitwiseReferenceOnRandomData) {
  std::mt19937 rng(42);
  for (int n = 0; n < 200; ++n) {
    std::vector<std::uint8_t> v(static_cast<std::size_t>(rng() % 20));
    for (auto& b : v) b = static_cast<std::uint8_t>(rng());
    EXPECT_EQ(crc8_j1850(v.data(), v.size()), reference_crc(v));
  }
}

// KART_CMD (0x100, Intel) for steering -0.12 rad, 4.5 m/s, no brake, AUTONOMOUS, no stop, counter 5, source 0x2A:
//   SteeringAngleCmd 0|16 signed, 0.0001 rad: -1200 = 0xFB50 -> byte 0 = 0x50, byte 1 = 0xFB
//   SpeedCmd 16|16, 0.001 m/s: 4500 = 0x1194 -> byte 2 = 0x94, byte 3 = 0x11
//   BrakeCmd 32|8, 0.5 %: 0 -> byte 4 = 0x00
//   Mode 40|3 = 1, StopRequest 43|1 = 0, Counter 44|4 = 5 -> byte 5 = 1 | 0 << 3 | 5 << 4 = 0x51
//   SourceSeq 48|8 = 0x2A -> byte 6
//   Crc = CRC-8 J1850 over 01 00 50 FB 94 11 00 51 2A = 0xF5 (bitwise reference above; also python:
//   crc over those bytes with poly 0x1D, init 0xFF, xorout 0xFF) -> byte 7
const std::array<std::uint8_t, 8> kCmdA = {0x50, 0xFB, 0x94, 0x11, 0x00, 0x51, 0x2A, 0xF5};
// steering +0.4363 rad (4363 = 0x110B), 0 m/s, brake 50 % (100 = 0x64), CONTROLLED_STOP (2), stop 1, counter 15,
// source 0xFF: byte 5 = 2 | 1 << 3 | 15 << 4 = 0xFA; CRC over 01 00 0B 11 00 00 64 FA FF = 0xCC.
const std::array<std::uint8_t, 8> kCmdB = {0x0B, 0x11, 0x00, 0x00, 0x64, 0xFA, 0xFF, 0xCC};

TEST(KartDbcCodecTest, CommandFramesMatchHandVectors) {
  KartDbcCodec codec = make();
  DriveCommand a;
  a.steering_rad = -0.12;
  a.speed_mps = 4.5;
  a.mode = DriveMode::autonomous;
  a.source_seq = 0x2A;
  const CanFrame fa = codec.encode_command_frame(a, 5);
  EXPECT_EQ(fa.id, 0x100u);
  EXPECT_FALSE(fa.extended);
  EXPECT_EQ(fa.dlc, 8);
  EXPECT_EQ(fa.data, kCmdA);
  EXPECT_EQ(reference_crc({0x01, 0x00, 0x50, 0xFB, 0x94, 0x11, 0x00, 0x51, 0x2A}), 0xF5);

  DriveCommand b;
  b.steering_rad = 0.4363;
  b.speed_mps = 0.0;
  b.brake_fraction = 0.5;
  b.mode = DriveMode::controlled_stop;
  b.stop_request = true;
  b.source_seq = 0xFF;
  EXPECT_EQ(codec.encode_command_frame(b, 15).data, kCmdB);
  EXPECT_EQ(reference_crc({0x01, 0x00, 0x0B, 0x11, 0x00, 0x00, 0x64, 0xFA, 0xFF}), 0xCC);
}

TEST(KartDbcCodecTest, EncodeCommandAdvancesTheRollingCounterAndWraps) {
  KartDbcCodec codec = make();
  DriveCommand c;
  for (int i = 0; i < 18; ++i) {
    const FrameBatch b = codec.encode_command(c);
    ASSERT_EQ(b.count, 1u);
    EXPECT_EQ(b.frames[0].data[5] >> 4, i % 16) << "frame " << i;
  }
}

TEST(KartDbcCodecTest, DecodeCommandVerifiesCrcLengthIdAndCounter) {
  KartDbcCodec codec = make();
  CanFrame f;
  f.id = 0x100;
  f.dlc = 8;
  f.data = kCmdA;
  DriveCommand c;
  CommandCheck check;
  ASSERT_TRUE(codec.decode_command(f, c, check));
  EXPECT_EQ(check.verdict, FrameVerdict::ok);
  EXPECT_EQ(check.counter, 5);
  EXPECT_NEAR(c.steering_rad, -0.12, 1e-12);
  EXPECT_NEAR(c.speed_mps, 4.5, 1e-12);
  EXPECT_EQ(c.mode, DriveMode::autonomous);
  EXPECT_FALSE(c.stop_request);
  EXPECT_EQ(c.source_seq, 0x2A);

  // The same frame again: the counter did not advance.
  EXPECT_FALSE(codec.decode_command(f, c, check));
  EXPECT_EQ(check.verdict, FrameVerdict::repeated_counter);

  CanFrame bad = f;
  bad.data[2] ^= 0x01;  // one flipped bit in the speed
  EXPECT_FALSE(codec.decode_command(bad, c, check));
  EXPECT_EQ(check.verdict, FrameVerdict::bad_crc);

  CanFrame short_frame = f;
  short_frame.dlc = 7;
  EXPECT_FALSE(codec.decode_command(short_frame, c, check));
  EXPECT_EQ(check.verdict, FrameVerdict::bad_length);

  CanFrame other = f;
  other.id = 0x101;
  EXPECT_FALSE(codec.decode_command(other, c, check));
  EXPECT_EQ(check.verdict, FrameVerdict::unknown_id);
  other = f;
  other.extended = true;
  EXPECT_FALSE(codec.decode_command(other, c, check));
  EXPECT_EQ(check.verdict, FrameVerdict::unknown_id);

  // Counter 15 after 5: frames were lost, the frame is accepted but flagged out of sequence.
  CanFrame b;
  b.id = 0x100;
  b.dlc = 8;
  b.data = kCmdB;
  ASSERT_TRUE(codec.decode_command(b, c, check));
  EXPECT_FALSE(check.counter_in_sequence);
  EXPECT_NEAR(c.brake_fraction, 0.5, 1e-12);
  EXPECT_TRUE(c.stop_request);
  EXPECT_EQ(c.mode, DriveMode::controlled_stop);

  // Mode 5 is outside the VAL_ table (with a correct CRC): rejected.
  CanFrame m;
  m.id = 0x100;
  m.dlc = 8;
  m.data = {0, 0, 0, 0, 0, 0x05, 0, 0};
  m.data[7] = kart_crc(0x100, m.data.data());
  EXPECT_FALSE(codec.decode_command(m, c, check));
  EXPECT_EQ(check.verdict, FrameVerdict::bad_value);

  EXPECT_EQ(codec.stats().bad_crc, 1u);
  EXPECT_EQ(codec.stats().bad_length, 1u);
  EXPECT_EQ(codec.stats().unknown_id, 2u);
  EXPECT_EQ(codec.stats().repeated_counter, 1u);
  EXPECT_EQ(codec.stats().bad_value, 1u);
}

// KART_FEEDBACK (0x110, Motorola) for 6.85 m/s, steering -0.25 rad, ACTIVE, faults 0x09, echo 0x2A, counter 3:
//   SpeedMeasured 7|16@0- 0.001: 6850 = 0x1AC2, MSB at byte 0 bit 7 -> byte 0 = 0x1A, byte 1 = 0xC2
//   SteeringAngleMeasured 23|16@0- 0.0001: -2500 = 0xF63C -> byte 2 = 0xF6, byte 3 = 0x3C
//   ControllerState 39|3@0 = 2 -> byte 4 bits 7..5 = 010; FaultBits 36|5@0 = 0x09 -> byte 4 bits 4..0 = 01001:
//   byte 4 = 0x49
//   SourceSeqEcho 47|8@0 = 0x2A -> byte 5; Counter 55|4@0 = 3 -> byte 6 bits 7..4 = 0x30
//   Crc over 01 10 1A C2 F6 3C 49 2A 30 = 0x7C -> byte 7
const std::array<std::uint8_t, 8> kFeedback = {0x1A, 0xC2, 0xF6, 0x3C, 0x49, 0x2A, 0x30, 0x7C};

TEST(KartDbcCodecTest, FeedbackFramesMatchHandVectors) {
  KartDbcCodec codec = make();
  VehicleFeedback fb;
  fb.speed_mps = 6.85;
  fb.steering_rad = -0.25;
  fb.state = ControllerState::active;
  fb.fault_bits = kFaultOvercurrent | kFaultCommandTimeout;
  fb.source_seq_echo = 0x2A;
  const CanFrame f = codec.encode_feedback_frame(fb, 3);
  EXPECT_EQ(f.id, 0x110u);
  EXPECT_EQ(f.data, kFeedback);
  EXPECT_EQ(reference_crc({0x01, 0x10, 0x1A, 0xC2, 0xF6, 0x3C, 0x49, 0x2A, 0x30}), 0x7C);

  VehicleFeedback out;
  CanFrame in;
  in.id = 0x110;
  in.dlc = 8;
  in.data = kFeedback;
  ASSERT_TRUE(codec.decode_feedback(in, out));
  EXPECT_NEAR(out.speed_mps, 6.85, 1e-12);
  EXPECT_NEAR(out.steering_rad, -0.25, 1e-12);
  EXPECT_TRUE(out.has_steering);
  EXPECT_EQ(out.state, ControllerState::active);
  EXPECT_EQ(out.fault_bits, 0x09);
  EXPECT_EQ(out.source_seq_echo, 0x2A);

  in.data[0] = 0xE5;  // -6.971 m/s would decode fine, but the CRC no longer matches
  EXPECT_FALSE(codec.decode_feedback(in, out));
  EXPECT_EQ(codec.stats().bad_crc, 1u);
  CanFrame cmd;
  cmd.id = 0x100;
  cmd.dlc = 8;
  EXPECT_FALSE(codec.decode_feedback(cmd, out));  // not feedback, not counted as bad
  EXPECT_EQ(codec.stats().bad_crc, 1u);
}

TEST(KartDbcCodecTest, OutOfRangeSetpointsAreClampedToTheDatabaseRangeAndCounted) {
  KartDbcCodec codec = make();
  DriveCommand c;
  c.steering_rad = 3.0;   // SteeringAngleCmd [-0.5|0.5]
  c.speed_mps = -2.0;     // SpeedCmd [0|20]
  c.brake_fraction = 2.0; // BrakeCmd [0|100] %
  const CanFrame f = codec.encode_command_frame(c, 0);
  // 0.5 rad = 5000 = 0x1388; 0 m/s; 100 % = 200 = 0xC8
  EXPECT_EQ(f.data[0], 0x88);
  EXPECT_EQ(f.data[1], 0x13);
  EXPECT_EQ(f.data[2], 0x00);
  EXPECT_EQ(f.data[3], 0x00);
  EXPECT_EQ(f.data[4], 0xC8);
  EXPECT_EQ(codec.stats().clamped, 1u);
}

TEST(KartDbcCodecTest, SimulatorRoundTripThroughMakeCodec) {
  VehicleParams v;
  v.can_profile = CanProfile::dbc;
  auto kart = make_codec(v, dbc_path());
  auto sim = make_codec(v, dbc_path());
  EXPECT_STREQ(kart->name(), "dbc");
  for (int i = 0; i < 40; ++i) {
    DriveCommand c;
    c.steering_rad = 0.01 * (i - 20);
    c.speed_mps = 0.25 * i;
    c.mode = DriveMode::autonomous;
    c.source_seq = static_cast<std::uint8_t>(200 + i);
    const FrameBatch b = kart->encode_command(c);
    DriveCommand got;
    CommandCheck check;
    ASSERT_TRUE(sim->decode_command(b.frames[0], got, check)) << to_string(check.verdict);
    EXPECT_TRUE(check.counter_in_sequence);
    EXPECT_NEAR(got.steering_rad, c.steering_rad, 0.5e-4 + 1e-12);
    EXPECT_NEAR(got.speed_mps, c.speed_mps, 0.5e-3 + 1e-12);
    EXPECT_EQ(got.source_seq, c.source_seq);
  }
  EXPECT_THROW(make_codec(v, "/nonexistent.dbc"), DbcError);
}

TEST(KartDbcCodecTest, RejectsADatabaseWithoutTheKartMessages) {
  EXPECT_THROW(KartDbcCodec(parse_dbc("BO_ 256 KART_CMD: 8 A\n")), DbcError);
}

}  // namespace
}  // namespace kart::can
