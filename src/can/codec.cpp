#include "kart/can/codec.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kart/can/crc8.hpp"
#include "kart/can/vesc.hpp"
#include "kart/common/log.hpp"

namespace kart::can {

const char* to_string(FrameVerdict v) {
  switch (v) {
    case FrameVerdict::ok: return "ok";
    case FrameVerdict::unknown_id: return "unknown_id";
    case FrameVerdict::bad_length: return "bad_length";
    case FrameVerdict::bad_crc: return "bad_crc";
    case FrameVerdict::repeated_counter: return "repeated_counter";
    case FrameVerdict::bad_value: return "bad_value";
  }
  return "?";
}

std::unique_ptr<VehicleCodec> make_codec(const VehicleParams& vehicle, const std::string& dbc_path) {
  switch (vehicle.can_profile) {
    case CanProfile::dbc: return std::make_unique<KartDbcCodec>(load_dbc_file(dbc_path));
    case CanProfile::vesc: return std::make_unique<VescCodec>(vehicle.vesc);
  }
  throw std::invalid_argument("unknown CAN profile");
}

// --- KartDbcCodec --------------------------------------------------------------------------------
namespace {
const DbcSignal* need(const DbcMessage& m, const char* name, int length, bool is_signed) {
  const DbcSignal* s = m.find_signal(name);
  if (s == nullptr) throw DbcError("message " + m.name + " lacks signal " + name);
  if (length > 0 && s->length != length)
    throw DbcError("signal " + m.name + "." + name + " must be " + std::to_string(length) + " bits");
  if (s->is_signed != is_signed)
    throw DbcError("signal " + m.name + "." + name + (is_signed ? " must be signed" : " must be unsigned"));
  return s;
}

/// Encodes a physical value clamped to the signal's [min|max]; true when it had to be clamped or saturated.
bool put(const DbcSignal& s, double value, std::uint8_t* data) {
  bool clamped = false;
  if (s.has_range() && std::isfinite(value)) {
    const double v = std::clamp(value, s.minimum, s.maximum);
    clamped = v != value;
    value = v;
  }
  const EncodeResult r = encode_signal(s, value, data);
  return clamped || r == EncodeResult::saturated || r == EncodeResult::not_finite;
}
}  // namespace

KartDbcCodec::KartDbcCodec(DbcDatabase database) : db_(std::move(database)) {
  cmd_ = db_.find("KART_CMD");
  fb_ = db_.find("KART_FEEDBACK");
  if (cmd_ == nullptr || fb_ == nullptr) throw DbcError("the database needs messages KART_CMD and KART_FEEDBACK");
  if (cmd_->extended || fb_->extended || cmd_->dlc != 8 || fb_->dlc != 8)
    throw DbcError("KART_CMD and KART_FEEDBACK must be standard-id messages of 8 bytes");
  c_steer_ = need(*cmd_, "SteeringAngleCmd", 0, true);
  c_speed_ = need(*cmd_, "SpeedCmd", 0, false);
  c_brake_ = need(*cmd_, "BrakeCmd", 0, false);
  c_mode_ = need(*cmd_, "Mode", 0, false);
  c_stop_ = need(*cmd_, "StopRequest", 1, false);
  c_counter_ = need(*cmd_, "Counter", 4, false);
  c_seq_ = need(*cmd_, "SourceSeq", 8, false);
  c_crc_ = need(*cmd_, "Crc", 8, false);
  f_speed_ = need(*fb_, "SpeedMeasured", 0, true);
  f_steer_ = need(*fb_, "SteeringAngleMeasured", 0, true);
  f_state_ = need(*fb_, "ControllerState", 0, false);
  f_faults_ = need(*fb_, "FaultBits", 0, false);
  f_seq_ = need(*fb_, "SourceSeqEcho", 8, false);
  f_counter_ = need(*fb_, "Counter", 4, false);
  f_crc_ = need(*fb_, "Crc", 8, false);
  // The CRC covers bytes 0..6 and sits in byte 7 (see the database's comment).
  for (const DbcSignal* crc : {c_crc_, f_crc_}) {
    std::uint8_t probe[8] = {};
    insert_raw(*crc, 0xFF, probe);
    for (int i = 0; i < 7; ++i)
      if (probe[i] != 0) throw DbcError("the Crc signals must occupy byte 7 exactly");
    if (probe[7] != 0xFF) throw DbcError("the Crc signals must occupy byte 7 exactly");
  }
}

CanFrame KartDbcCodec::encode_command_frame(const DriveCommand& c, std::uint8_t counter) {
  CanFrame f;
  f.id = cmd_->id;
  f.dlc = 8;
  std::uint8_t* d = f.data.data();
  bool clamped = false;
  clamped |= put(*c_steer_, c.steering_rad, d);
  clamped |= put(*c_speed_, c.speed_mps, d);
  clamped |= put(*c_brake_, c.brake_fraction * 100.0, d);
  insert_raw(*c_mode_, static_cast<std::uint64_t>(c.mode), d);
  insert_raw(*c_stop_, c.stop_request ? 1 : 0, d);
  insert_raw(*c_counter_, counter & 0x0F, d);
  insert_raw(*c_seq_, c.source_seq, d);
  insert_raw(*c_crc_, kart_crc(f.id, d), d);
  if (clamped) {
    ++stats_.clamped;
    KART_LOG_RATE_LIMITED(log::Level::warn, "can",
                          "KART_CMD setpoint outside the database range clamped (steering %.4f rad, speed %.3f m/s, "
                          "brake %.3f)", c.steering_rad, c.speed_mps, c.brake_fraction);
  }
  return f;
}

FrameBatch KartDbcCodec::encode_command(const DriveCommand& command) {
  FrameBatch b;
  b.push(encode_command_frame(command, tx_counter_));
  tx_counter_ = static_cast<std::uint8_t>((tx_counter_ + 1) & 0x0F);
  ++stats_.commands_encoded;
  return b;
}

bool KartDbcCodec::decode_command(const CanFrame& f, DriveCommand& out, CommandCheck& check) {
  check = CommandCheck{};
  check.has_integrity = true;
  if (f.error || f.rtr || f.extended || f.id != cmd_->id) {
    check.verdict = FrameVerdict::unknown_id;
    ++stats_.unknown_id;
    return false;
  }
  if (f.dlc != 8) {
    check.verdict = FrameVerdict::bad_length;
    ++stats_.bad_length;
    return false;
  }
  const std::uint8_t* d = f.data.data();
  if (extract_raw(*c_crc_, d) != kart_crc(f.id, d)) {
    check.verdict = FrameVerdict::bad_crc;
    ++stats_.bad_crc;
    return false;
  }
  check.counter = static_cast<std::uint8_t>(extract_raw(*c_counter_, d));
  check.expected_counter = static_cast<std::uint8_t>((rx_counter_ + 1) & 0x0F);
  if (have_rx_counter_ && check.counter == rx_counter_) {
    check.verdict = FrameVerdict::repeated_counter;
    ++stats_.repeated_counter;
    return false;
  }
  const std::uint64_t mode = extract_raw(*c_mode_, d);
  if (mode > static_cast<std::uint64_t>(DriveMode::estop)) {
    check.verdict = FrameVerdict::bad_value;
    ++stats_.bad_value;
    return false;
  }
  check.counter_in_sequence = !have_rx_counter_ || check.counter == check.expected_counter;
  have_rx_counter_ = true;
  rx_counter_ = check.counter;
  out.steering_rad = decode_signal(*c_steer_, d);
  out.speed_mps = decode_signal(*c_speed_, d);
  out.brake_fraction = decode_signal(*c_brake_, d) / 100.0;
  out.mode = static_cast<DriveMode>(mode);
  out.stop_request = extract_raw(*c_stop_, d) != 0;
  out.source_seq = static_cast<std::uint8_t>(extract_raw(*c_seq_, d));
  ++stats_.commands_decoded;
  return true;
}

CanFrame KartDbcCodec::encode_feedback_frame(const VehicleFeedback& fb, std::uint8_t counter) {
  CanFrame f;
  f.id = fb_->id;
  f.dlc = 8;
  std::uint8_t* d = f.data.data();
  bool clamped = put(*f_speed_, fb.speed_mps, d);
  clamped |= put(*f_steer_, fb.steering_rad, d);
  insert_raw(*f_state_, static_cast<std::uint64_t>(fb.state), d);
  insert_raw(*f_faults_, fb.fault_bits, d);
  insert_raw(*f_seq_, fb.source_seq_echo, d);
  insert_raw(*f_counter_, counter & 0x0F, d);
  insert_raw(*f_crc_, kart_crc(f.id, d), d);
  if (clamped) ++stats_.clamped;
  return f;
}

FrameBatch KartDbcCodec::encode_feedback(const VehicleFeedback& feedback) {
  FrameBatch b;
  b.push(encode_feedback_frame(feedback, fb_tx_counter_));
  fb_tx_counter_ = static_cast<std::uint8_t>((fb_tx_counter_ + 1) & 0x0F);
  return b;
}

bool KartDbcCodec::decode_feedback(const CanFrame& f, VehicleFeedback& out) {
  if (f.error || f.rtr || f.extended || f.id != fb_->id) return false;
  if (f.dlc != 8) {
    ++stats_.bad_length;
    KART_LOG_RATE_LIMITED(log::Level::warn, "can", "KART_FEEDBACK with DLC %d dropped", f.dlc);
    return false;
  }
  const std::uint8_t* d = f.data.data();
  if (extract_raw(*f_crc_, d) != kart_crc(f.id, d)) {
    ++stats_.bad_crc;
    KART_LOG_RATE_LIMITED(log::Level::warn, "can", "KART_FEEDBACK with a bad CRC dropped");
    return false;
  }
  const std::uint64_t state = extract_raw(*f_state_, d);
  if (state > static_cast<std::uint64_t>(ControllerState::fault)) {
    ++stats_.bad_value;
    KART_LOG_RATE_LIMITED(log::Level::warn, "can", "KART_FEEDBACK with ControllerState %llu dropped",
                          static_cast<unsigned long long>(state));
    return false;
  }
  out.speed_mps = decode_signal(*f_speed_, d);
  out.steering_rad = decode_signal(*f_steer_, d);
  out.has_steering = true;
  out.state = static_cast<ControllerState>(state);
  out.fault_bits = static_cast<std::uint8_t>(extract_raw(*f_faults_, d));
  out.source_seq_echo = static_cast<std::uint8_t>(extract_raw(*f_seq_, d));
  ++stats_.feedback_decoded;
  return true;
}

}  // namespace kart::can
