#pragma once
// The kart's CAN protocol behind one interface, so the driver and the simulator do not care which profile
// the vehicle speaks:
//   - KartDbcCodec: the messages of profiles/can/kart.dbc (KART_CMD 0x100 with counter and CRC, KART_FEEDBACK 0x110).
//   - VescCodec: VESC motor controllers (SET_RPM / SET_CURRENT_BRAKE / SET_POS out, STATUS back).
// Kart side: encode_command, decode_feedback. Simulator side: decode_command, encode_feedback.
// Per-frame calls never throw and never allocate.
#include <cstdint>
#include <memory>
#include <string>

#include "kart/can/dbc.hpp"
#include "kart/can/frame.hpp"
#include "kart/common/vehicle.hpp"

namespace kart::can {

/// The Mode signal of KART_CMD (VAL_ table in kart.dbc).
enum class DriveMode : std::uint8_t { idle = 0, autonomous = 1, controlled_stop = 2, estop = 3 };
/// The ControllerState signal of KART_FEEDBACK.
enum class ControllerState : std::uint8_t { init = 0, ready = 1, active = 2, braking = 3, estop = 4, fault = 5 };

/// Fault bits of KART_FEEDBACK.FaultBits.
inline constexpr std::uint8_t kFaultOvercurrent = 0x01;
inline constexpr std::uint8_t kFaultUndervoltage = 0x02;
inline constexpr std::uint8_t kFaultOvertemperature = 0x04;
inline constexpr std::uint8_t kFaultCommandTimeout = 0x08;
inline constexpr std::uint8_t kFaultCommandCrc = 0x10;

/// One setpoint for the kart's controllers.
struct DriveCommand {
  double steering_rad = 0.0;    ///< road-wheel angle, positive left
  double speed_mps = 0.0;       ///< speed setpoint (forward only)
  double brake_fraction = 0.0;  ///< 0 = no brake, 1 = full brake (VESC: fraction of brake_current_a)
  DriveMode mode = DriveMode::idle;
  bool stop_request = false;    ///< the planner asks for a controlled stop
  std::uint8_t source_seq = 0;  ///< low 8 bits of the source LiDAR revolution sequence (latency tracing, lockstep)
};

/// What the kart reports back.
struct VehicleFeedback {
  double speed_mps = 0.0;
  double steering_rad = 0.0;
  bool has_steering = false;  ///< false when the profile does not report the steering angle (VESC)
  ControllerState state = ControllerState::init;
  std::uint8_t fault_bits = 0;
  std::uint8_t source_seq_echo = 0;  ///< source_seq of the last command the kart accepted
};

/// The result of checking a received command frame (simulator side).
enum class FrameVerdict : std::uint8_t { ok, unknown_id, bad_length, bad_crc, repeated_counter, bad_value };
const char* to_string(FrameVerdict verdict);

struct CommandCheck {
  FrameVerdict verdict = FrameVerdict::ok;
  bool has_integrity = false;   ///< the profile carries a counter and a CRC (DBC: yes, VESC: no)
  std::uint8_t counter = 0;     ///< the frame's rolling counter (0..15)
  std::uint8_t expected_counter = 0;
  bool counter_in_sequence = true;  ///< counter == previous + 1 (mod 16); false for the first frame after a gap
  bool complete = true;         ///< the command is complete with this frame (VESC: after the drive frame)
};

struct CodecStats {
  std::uint64_t commands_encoded = 0;
  std::uint64_t feedback_decoded = 0;
  std::uint64_t commands_decoded = 0;
  std::uint64_t unknown_id = 0;
  std::uint64_t bad_length = 0;
  std::uint64_t bad_crc = 0;
  std::uint64_t repeated_counter = 0;
  std::uint64_t bad_value = 0;
  std::uint64_t clamped = 0;    ///< setpoints outside the encodable range
};

class VehicleCodec {
 public:
  virtual ~VehicleCodec() = default;
  virtual const char* name() const = 0;

  /// Kart side: the frames for one setpoint (advances the rolling counter). Values outside what the frame can
  /// carry are saturated and counted in stats().clamped (the watchdog already clamps to the vehicle's limits).
  virtual FrameBatch encode_command(const DriveCommand& command) = 0;
  /// Kart side: true when the frame is valid feedback and `out` was updated. Other frames: false (counted when
  /// they carry a feedback id but are malformed or fail the CRC).
  virtual bool decode_feedback(const CanFrame& frame, VehicleFeedback& out) = 0;

  /// Simulator side: true when the frame is a valid command frame and `out` was updated; `check` says why not
  /// (unknown id, DLC not 8, bad CRC, a counter that did not advance, a Mode outside its VAL_ table: all counted).
  /// A skipped counter (lost frames) is accepted with check.counter_in_sequence false.
  virtual bool decode_command(const CanFrame& frame, DriveCommand& out, CommandCheck& check) = 0;
  /// Simulator side: the feedback frames.
  virtual FrameBatch encode_feedback(const VehicleFeedback& feedback) = 0;

  const CodecStats& stats() const { return stats_; }

 protected:
  CodecStats stats_;
};

/// The profile the vehicle names (VehicleParams::can_profile). `dbc_path` is read for the DBC profile only.
/// Throws DbcError / std::invalid_argument for a bad database or parameters.
std::unique_ptr<VehicleCodec> make_codec(const VehicleParams& vehicle, const std::string& dbc_path);

// --- the DBC profile -------------------------------------------------------------------------------
class KartDbcCodec final : public VehicleCodec {
 public:
  /// Checks that the database has KART_CMD and KART_FEEDBACK with the signals this codec uses
  /// (throws DbcError naming what is missing).
  explicit KartDbcCodec(DbcDatabase database);
  const char* name() const override { return "dbc"; }

  FrameBatch encode_command(const DriveCommand& command) override;
  bool decode_feedback(const CanFrame& frame, VehicleFeedback& out) override;
  bool decode_command(const CanFrame& frame, DriveCommand& out, CommandCheck& check) override;
  FrameBatch encode_feedback(const VehicleFeedback& feedback) override;

  /// Encodes with an explicit counter (tests, and tools that replay a stream); does not advance the counter.
  CanFrame encode_command_frame(const DriveCommand& command, std::uint8_t counter);
  CanFrame encode_feedback_frame(const VehicleFeedback& feedback, std::uint8_t counter);

  const DbcDatabase& database() const { return db_; }
  std::uint32_t command_id() const { return cmd_->id; }
  std::uint32_t feedback_id() const { return fb_->id; }

 private:
  DbcDatabase db_;
  const DbcMessage* cmd_ = nullptr;
  const DbcMessage* fb_ = nullptr;
  const DbcSignal *c_steer_, *c_speed_, *c_brake_, *c_mode_, *c_stop_, *c_counter_, *c_seq_, *c_crc_;
  const DbcSignal *f_speed_, *f_steer_, *f_state_, *f_faults_, *f_seq_, *f_counter_, *f_crc_;
  std::uint8_t tx_counter_ = 0;
  std::uint8_t fb_tx_counter_ = 0;
  bool have_rx_counter_ = false;
  std::uint8_t rx_counter_ = 0;
};

}  // namespace kart::can
