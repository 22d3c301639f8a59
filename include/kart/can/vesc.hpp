#pragma once
// VESC motor controllers on CAN: 29-bit extended id (command << 8) | controller_id, big-endian int32 payloads.
//   SET_CURRENT 1 (A x 1000), SET_CURRENT_BRAKE 2 (A x 1000), SET_RPM 3 (electrical rpm), SET_POS 4 (deg x 1e6),
//   STATUS 9: erpm int32, current int16 (A x 10), duty int16 (x 1000).
// The VESC's own CAN timeout (1 s) only releases the motor (it coasts): braking is the watchdog's job.
#include <cstdint>
#include <optional>

#include "kart/can/codec.hpp"

namespace kart::can {

enum class VescCommand : std::uint8_t {
  set_duty = 0,
  set_current = 1,
  set_current_brake = 2,
  set_rpm = 3,
  set_pos = 4,
  status = 9,
};

inline constexpr std::uint32_t vesc_id(VescCommand command, std::uint8_t controller_id) {
  return (static_cast<std::uint32_t>(command) << 8) | controller_id;
}

/// A frame carrying one big-endian int32 (value already scaled).
CanFrame vesc_int32_frame(VescCommand command, std::uint8_t controller_id, std::int32_t value);
/// SET_CURRENT: current_a x 1000 (rounded, saturated to int32).
CanFrame vesc_set_current(std::uint8_t controller_id, double current_a);
CanFrame vesc_set_current_brake(std::uint8_t controller_id, double current_a);
CanFrame vesc_set_rpm(std::uint8_t controller_id, double erpm);
CanFrame vesc_set_pos(std::uint8_t controller_id, double position_deg);

/// Electrical rpm for a road speed: speed / (2 pi r) * 60 * gear_ratio * pole_pairs.
double erpm_from_speed(const VescParams& vesc, double speed_mps);
double speed_from_erpm(const VescParams& vesc, double erpm);

struct VescStatus {
  std::uint8_t controller_id = 0;
  double erpm = 0.0;
  double current_a = 0.0;
  double duty = 0.0;
};
/// Decodes STATUS (9); nullopt for any other frame or a short one.
std::optional<VescStatus> decode_vesc_status(const CanFrame& frame);
CanFrame encode_vesc_status(const VescStatus& status);

class VescCodec final : public VehicleCodec {
 public:
  /// Throws std::invalid_argument for controller ids outside 0..254 (255 broadcasts) or equal ids.
  explicit VescCodec(const VescParams& vesc);
  const char* name() const override { return "vesc"; }

  /// Two frames: the steering controller's SET_POS (steering_rad x steering_deg_per_rad), then the drive
  /// controller's SET_RPM (or SET_CURRENT_BRAKE with brake_fraction x brake_current_a when brake_fraction > 0).
  FrameBatch encode_command(const DriveCommand& command) override;
  /// STATUS from the drive controller: speed from its erpm.
  bool decode_feedback(const CanFrame& frame, VehicleFeedback& out) override;
  /// Accumulates into `out`: SET_POS sets the steering, SET_RPM / SET_CURRENT_BRAKE the speed or brake
  /// (check.complete is true for the drive controller's frame, which closes one command).
  bool decode_command(const CanFrame& frame, DriveCommand& out, CommandCheck& check) override;
  FrameBatch encode_feedback(const VehicleFeedback& feedback) override;

 private:
  VescParams p_;
};

}  // namespace kart::can
