// The VESC profile against the VESC documentation's example and hand-computed SET_RPM values.
#include <gtest/gtest.h>

#include <array>

#include "kart/can/vesc.hpp"

namespace kart::can {
namespace {

std::array<std::uint8_t, 8> bytes4(std::uint8_t a, std::uint8_t b, std::uint8_t c, std::uint8_t d) {
  return {a, b, c, d, 0, 0, 0, 0};
}

TEST(VescTest, DocumentedSetCurrentExample) {
  // 51 A to controller 23: id (1 << 8) | 23 = 0x117; 51 A x 1000 = 51000 = 0x0000C738, big-endian.
  const CanFrame f = vesc_set_current(23, 51.0);
  EXPECT_EQ(f.id, 0x0117u);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.dlc, 4);
  EXPECT_EQ(f.data, bytes4(0x00, 0x00, 0xC7, 0x38));
}

TEST(VescTest, SetRpmFromSpeedMatchesHandComputation) {
  VescParams p;  // r 0.14 m, gear 4, 7 pole pairs
  // 6.85 m/s / (2 pi 0.14 m) = 7.78722 wheel rev/s; x 60 = 467.233 rpm; x 4 x 7 = 13082.5 erpm -> 13083 = 0x331B.
  EXPECT_NEAR(erpm_from_speed(p, 6.85), 13082.536, 1e-3);
  EXPECT_NEAR(speed_from_erpm(p, 13082.536322), 6.85, 1e-6);
  const CanFrame f = vesc_set_rpm(23, erpm_from_speed(p, 6.85));
  EXPECT_EQ(f.id, 0x0317u);  // SET_RPM (3) << 8 | 23
  EXPECT_EQ(f.data, bytes4(0x00, 0x00, 0x33, 0x1B));
  // Negative erpm: -13083 = 0xFFFFCCE5 in two's complement.
  EXPECT_EQ(vesc_set_rpm(23, -13083).data, bytes4(0xFF, 0xFF, 0xCC, 0xE5));
}

TEST(VescTest, CommandIsSteeringPositionThenDriveOrBrake) {
  VescParams p;
  VescCodec codec(p);
  DriveCommand c;
  c.steering_rad = 0.1;  // x 572.958 deg/rad = 57.2958 deg x 1e6 = 57295780 = 0x036A43A4
  c.speed_mps = 6.85;
  FrameBatch b = codec.encode_command(c);
  ASSERT_EQ(b.count, 2u);
  EXPECT_EQ(b.frames[0].id, 0x0418u);  // SET_POS (4) << 8 | 24
  EXPECT_EQ(b.frames[0].data, bytes4(0x03, 0x6A, 0x43, 0xA4));
  EXPECT_EQ(b.frames[1].id, 0x0317u);
  EXPECT_EQ(b.frames[1].data, bytes4(0x00, 0x00, 0x33, 0x1B));

  c.brake_fraction = 1.0;  // SET_CURRENT_BRAKE 40 A = 40000 = 0x9C40
  b = codec.encode_command(c);
  ASSERT_EQ(b.count, 2u);
  EXPECT_EQ(b.frames[1].id, 0x0217u);
  EXPECT_EQ(b.frames[1].data, bytes4(0x00, 0x00, 0x9C, 0x40));
}

TEST(VescTest, SimulatorSideDecodesTheCommandFrames) {
  VescParams p;
  VescCodec kart(p), sim(p);
  DriveCommand c;
  c.steering_rad = -0.2;
  c.speed_mps = 5.0;
  DriveCommand got;
  CommandCheck check;
  const FrameBatch b = kart.encode_command(c);
  ASSERT_TRUE(sim.decode_command(b.frames[0], got, check));
  EXPECT_FALSE(check.complete);
  ASSERT_TRUE(sim.decode_command(b.frames[1], got, check));
  EXPECT_TRUE(check.complete);
  EXPECT_FALSE(check.has_integrity);
  EXPECT_NEAR(got.steering_rad, -0.2, 1e-8);
  EXPECT_NEAR(got.speed_mps, 5.0, speed_from_erpm(p, 0.5) + 1e-9);  // one erpm of rounding
  c.brake_fraction = 0.25;
  const FrameBatch brake = kart.encode_command(c);
  ASSERT_TRUE(sim.decode_command(brake.frames[1], got, check));
  EXPECT_NEAR(got.brake_fraction, 0.25, 1e-9);
  EXPECT_EQ(got.mode, DriveMode::controlled_stop);

  CanFrame other = vesc_set_rpm(99, 1000);  // another controller
  EXPECT_FALSE(sim.decode_command(other, got, check));
  EXPECT_EQ(check.verdict, FrameVerdict::unknown_id);
  CanFrame short_frame = b.frames[1];
  short_frame.dlc = 2;
  EXPECT_FALSE(sim.decode_command(short_frame, got, check));
  EXPECT_EQ(check.verdict, FrameVerdict::bad_length);
}

TEST(VescTest, StatusIsReadBackAsMeasuredSpeed) {
  VescParams p;
  VescCodec codec(p);
  // STATUS (9) from 23: id 0x917; erpm 13083 = 00 00 33 1B; current 12.3 A x 10 = 123 = 00 7B; duty 0.5 x 1000 = 01 F4.
  CanFrame f;
  f.id = 0x0917;
  f.extended = true;
  f.dlc = 8;
  f.data = {0x00, 0x00, 0x33, 0x1B, 0x00, 0x7B, 0x01, 0xF4};
  const auto s = decode_vesc_status(f);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->controller_id, 23);
  EXPECT_DOUBLE_EQ(s->erpm, 13083.0);
  EXPECT_DOUBLE_EQ(s->current_a, 12.3);
  EXPECT_DOUBLE_EQ(s->duty, 0.5);
  EXPECT_EQ(encode_vesc_status(*s), f);
  VehicleFeedback fb;
  ASSERT_TRUE(codec.decode_feedback(f, fb));
  EXPECT_NEAR(fb.speed_mps, 6.85, 1e-3);
  EXPECT_FALSE(fb.has_steering);
  f.id = 0x0918;  // the steering controller's STATUS is not the drive speed
  EXPECT_FALSE(codec.decode_feedback(f, fb));
  // The simulator side encodes STATUS for the drive controller.
  fb.speed_mps = 3.0;
  const FrameBatch out = codec.encode_feedback(fb);
  ASSERT_EQ(out.count, 1u);
  VehicleFeedback back;
  ASSERT_TRUE(codec.decode_feedback(out.frames[0], back));
  EXPECT_NEAR(back.speed_mps, 3.0, speed_from_erpm(p, 0.5) + 1e-9);
}

TEST(VescTest, RejectsBadControllerIds) {
  VescParams p;
  p.steering_controller_id = p.controller_id;
  EXPECT_THROW(VescCodec{p}, std::invalid_argument);
  p.steering_controller_id = 255;
  EXPECT_THROW(VescCodec{p}, std::invalid_argument);
}

}  // namespace
}  // namespace kart::can
