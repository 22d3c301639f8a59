#include "kart/common/angles.hpp"
#include "kart/can/vesc.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace kart::can {
namespace {

std::int32_t saturate_int32(double v) {
  if (!std::isfinite(v)) return 0;
  const double r = std::round(v);
  if (r >= 2147483647.0) return std::numeric_limits<std::int32_t>::max();
  if (r <= -2147483648.0) return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(r);
}
std::int16_t saturate_int16(double v) {
  if (!std::isfinite(v)) return 0;
  const double r = std::round(v);
  if (r >= 32767.0) return 32767;
  if (r <= -32768.0) return -32768;
  return static_cast<std::int16_t>(r);
}
std::int32_t read_be32(const std::uint8_t* d) {
  return static_cast<std::int32_t>((static_cast<std::uint32_t>(d[0]) << 24) | (static_cast<std::uint32_t>(d[1]) << 16) |
                                   (static_cast<std::uint32_t>(d[2]) << 8) | d[3]);
}
std::int16_t read_be16(const std::uint8_t* d) {
  return static_cast<std::int16_t>((static_cast<std::uint16_t>(d[0]) << 8) | d[1]);
}
void write_be32(std::int32_t v, std::uint8_t* d) {
  const auto u = static_cast<std::uint32_t>(v);
  d[0] = static_cast<std::uint8_t>(u >> 24);
  d[1] = static_cast<std::uint8_t>(u >> 16);
  d[2] = static_cast<std::uint8_t>(u >> 8);
  d[3] = static_cast<std::uint8_t>(u);
}
void write_be16(std::int16_t v, std::uint8_t* d) {
  const auto u = static_cast<std::uint16_t>(v);
  d[0] = static_cast<std::uint8_t>(u >> 8);
  d[1] = static_cast<std::uint8_t>(u);
}
}  // namespace

CanFrame vesc_int32_frame(VescCommand command, std::uint8_t controller_id, std::int32_t value) {
  CanFrame f;
  f.id = vesc_id(command, controller_id);
  f.extended = true;
  f.dlc = 4;
  write_be32(value, f.data.data());
  return f;
}
CanFrame vesc_set_current(std::uint8_t id, double current_a) {
  return vesc_int32_frame(VescCommand::set_current, id, saturate_int32(current_a * 1000.0));
}
CanFrame vesc_set_current_brake(std::uint8_t id, double current_a) {
  return vesc_int32_frame(VescCommand::set_current_brake, id, saturate_int32(current_a * 1000.0));
}
CanFrame vesc_set_rpm(std::uint8_t id, double erpm) {
  return vesc_int32_frame(VescCommand::set_rpm, id, saturate_int32(erpm));
}
CanFrame vesc_set_pos(std::uint8_t id, double position_deg) {
  return vesc_int32_frame(VescCommand::set_pos, id, saturate_int32(position_deg * 1e6));
}

double erpm_from_speed(const VescParams& p, double speed_mps) {
  return speed_mps / (kTwoPi * p.wheel_radius_m) * 60.0 * p.gear_ratio * p.pole_pairs;
}
double speed_from_erpm(const VescParams& p, double erpm) {
  return erpm / (60.0 * p.gear_ratio * p.pole_pairs) * kTwoPi * p.wheel_radius_m;
}

std::optional<VescStatus> decode_vesc_status(const CanFrame& f) {
  if (!f.extended || f.rtr || f.error || (f.id >> 8) != static_cast<std::uint32_t>(VescCommand::status) || f.dlc != 8)
    return std::nullopt;
  VescStatus s;
  s.controller_id = static_cast<std::uint8_t>(f.id & 0xFF);
  s.erpm = read_be32(f.data.data());
  s.current_a = read_be16(f.data.data() + 4) / 10.0;
  s.duty = read_be16(f.data.data() + 6) / 1000.0;
  return s;
}

CanFrame encode_vesc_status(const VescStatus& s) {
  CanFrame f;
  f.id = vesc_id(VescCommand::status, s.controller_id);
  f.extended = true;
  f.dlc = 8;
  write_be32(saturate_int32(s.erpm), f.data.data());
  write_be16(saturate_int16(s.current_a * 10.0), f.data.data() + 4);
  write_be16(saturate_int16(s.duty * 1000.0), f.data.data() + 6);
  return f;
}

VescCodec::VescCodec(const VescParams& vesc) : p_(vesc) {
  auto ok = [](int id) { return id >= 0 && id <= 254; };
  if (!ok(p_.controller_id) || !ok(p_.steering_controller_id))
    throw std::invalid_argument("vesc: controller ids must be 0..254 (255 is the broadcast id)");
  if (p_.controller_id == p_.steering_controller_id)
    throw std::invalid_argument("vesc: the drive and steering controllers need different ids");
  if (!(p_.gear_ratio > 0) || !(p_.wheel_radius_m > 0) || p_.pole_pairs <= 0 || !(p_.brake_current_a > 0) ||
      !(p_.steering_deg_per_rad > 0))
    throw std::invalid_argument("vesc: gear_ratio, wheel_radius_m, pole_pairs, brake_current_a and the steering "
                                "ratio must be positive");
}

FrameBatch VescCodec::encode_command(const DriveCommand& c) {
  FrameBatch b;
  const auto drive = static_cast<std::uint8_t>(p_.controller_id);
  const auto steer = static_cast<std::uint8_t>(p_.steering_controller_id);
  if (!std::isfinite(c.steering_rad) || !std::isfinite(c.speed_mps) || !std::isfinite(c.brake_fraction))
    ++stats_.clamped;
  b.push(vesc_set_pos(steer, std::isfinite(c.steering_rad) ? c.steering_rad * p_.steering_deg_per_rad : 0.0));
  if (c.brake_fraction > 0.0 || !std::isfinite(c.brake_fraction)) {
    const double f = std::isfinite(c.brake_fraction) ? std::min(c.brake_fraction, 1.0) : 1.0;
    b.push(vesc_set_current_brake(drive, f * p_.brake_current_a));
  } else {
    b.push(vesc_set_rpm(drive, std::isfinite(c.speed_mps) ? erpm_from_speed(p_, c.speed_mps) : 0.0));
  }
  ++stats_.commands_encoded;
  return b;
}

bool VescCodec::decode_feedback(const CanFrame& f, VehicleFeedback& out) {
  const auto s = decode_vesc_status(f);
  if (!s || s->controller_id != p_.controller_id) return false;
  out.speed_mps = speed_from_erpm(p_, s->erpm);
  out.has_steering = false;
  out.state = ControllerState::active;
  ++stats_.feedback_decoded;
  return true;
}

bool VescCodec::decode_command(const CanFrame& f, DriveCommand& out, CommandCheck& check) {
  check = CommandCheck{};
  check.has_integrity = false;
  check.complete = false;
  if (!f.extended || f.rtr || f.error) {
    check.verdict = FrameVerdict::unknown_id;
    ++stats_.unknown_id;
    return false;
  }
  const std::uint32_t cmd = f.id >> 8;
  const std::uint32_t ctrl = f.id & 0xFF;
  const bool drive = ctrl == static_cast<std::uint32_t>(p_.controller_id);
  const bool steer = ctrl == static_cast<std::uint32_t>(p_.steering_controller_id);
  const bool known = (steer && cmd == static_cast<std::uint32_t>(VescCommand::set_pos)) ||
                     (drive && (cmd == static_cast<std::uint32_t>(VescCommand::set_rpm) ||
                                cmd == static_cast<std::uint32_t>(VescCommand::set_current_brake)));
  if (!known) {
    check.verdict = FrameVerdict::unknown_id;
    ++stats_.unknown_id;
    return false;
  }
  if (f.dlc != 4) {
    check.verdict = FrameVerdict::bad_length;
    ++stats_.bad_length;
    return false;
  }
  const std::int32_t v = read_be32(f.data.data());
  if (cmd == static_cast<std::uint32_t>(VescCommand::set_pos)) {
    out.steering_rad = v / 1e6 / p_.steering_deg_per_rad;
    return true;
  }
  if (cmd == static_cast<std::uint32_t>(VescCommand::set_rpm)) {
    out.speed_mps = speed_from_erpm(p_, v);
    out.brake_fraction = 0.0;
    out.mode = DriveMode::autonomous;
  } else {
    if (v < 0) {
      check.verdict = FrameVerdict::bad_value;
      ++stats_.bad_value;
      return false;
    }
    out.brake_fraction = v / 1000.0 / p_.brake_current_a;
    out.speed_mps = 0.0;
    out.mode = DriveMode::controlled_stop;
  }
  check.complete = true;
  ++stats_.commands_decoded;
  return true;
}

FrameBatch VescCodec::encode_feedback(const VehicleFeedback& fb) {
  FrameBatch b;
  VescStatus s;
  s.controller_id = static_cast<std::uint8_t>(p_.controller_id);
  s.erpm = erpm_from_speed(p_, fb.speed_mps);
  b.push(encode_vesc_status(s));
  return b;
}

}  // namespace kart::can
