#pragma once
// The kart side of the driver without DDS, threads or a clock: the rules that decide what goes on the CAN bus.
// The driver participant hands it what arrives (drive commands, planned paths, operator requests, CAN frames),
// calls tick() on its send grid (and when trip_deadline_ns() is due), sends the frames tick() returns and
// publishes status(). Every time is passed in: monotonic for the watchdog's timing, wall clock for message stamps
// and the odometry the stop steers by.
//
// The rules (the README's "Safety and reliability"):
//  - It starts latched (unless watchdog.start_armed): nothing drives before a re-arm.
//  - A command is refused before the watchdog sees it when it does not answer one of this driver's own clouds, or
//    names a cloud not sent yet (checked when the command says which clouds were sent: CommandSource::checked).
//    The watchdog refuses stale, repeated, out-of-sequence and non-finite commands, and trips when no valid one
//    arrives within its timeout.
//  - A stop the planner commands (speed 0 with a deceleration) brakes in proportion to that deceleration.
//  - A stop request trips at once. A re-arm must name the trip count the driver has reached, and the watchdog
//    accepts it only latched, at a standstill, with a fresh stream of commands.
//  - While the watchdog brakes, the steering follows the newest planned path (dead reckoning from the kart's
//    feedback) when the stop came from missing commands or from the operator; it is held when the planner itself
//    asked for the stop (its last path led to what made it stop) or when no fresh path is known.
//  - Every setpoint names the newest command accepted, also while braking.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kart/can/codec.hpp"
#include "kart/can/frame.hpp"
#include "kart/common/config.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/control/stop_path.hpp"
#include "kart/drive/watchdog.hpp"

namespace kart::drive {

/// The driver's kart side: the `can:` map of profiles/kart/can.yaml.
struct DriveParams {
  std::string bus = "udp://127.0.0.1:47001?listen=47002";  ///< bus URI (see kart/can/bus.hpp); on the kart: socketcan:can0
  std::string dbc = "can/kart.dbc";  ///< DBC database, relative to the profiles folder unless absolute
  double send_rate_hz = 50.0;        ///< setpoint rate: the VESC and kart ECU expect 20 ms frames
  WatchdogParams watchdog;
  control::StopPathParams stop_path;  ///< how the kart steers while the watchdog brakes
  /// Throws config::ConfigError naming the field.
  void validate() const;
};
/// Reads the `can:` map (unknown keys rejected) and validates it.
DriveParams load_drive_params(config::Reader& reader);

/// Where the cloud a command answers came from, and what the driver has sent.
struct CommandSource {
  bool checked = false;          ///< the driver publishes the clouds here: the two checks below apply
  bool from_own_clouds = true;   ///< the cloud was written by this driver
  std::int64_t newest_cloud_seq = 0;  ///< the newest cloud this driver has sent (or is sending)
};

/// A drive command as the planner sends it (ackermann_msgs/AckermannDriveStamped).
struct CommandIn {
  double steering_rad = 0.0;
  double speed_mps = 0.0;
  double acceleration_mps2 = 0.0;  ///< negative with speed 0: a stop at that deceleration
  std::int64_t stamp_wall_ns = 0;  ///< the command's stamp: the time of the cloud it answers
  std::int64_t sequence = 0;       ///< the cloud's sequence number (its sample's)
  CommandSource source;
};

enum class CommandVerdict : std::uint8_t { accepted, foreign, ahead_of_clouds, rejected };

struct CommandResult {
  CommandVerdict verdict = CommandVerdict::accepted;
  Rejection rejection = Rejection::none;  ///< the watchdog's reason (verdict rejected)
  double age_s = 0.0;                     ///< arrival minus the command's stamp
};

/// rt/kart/driver/request kinds (kart_msgs/msg/DriverRequest).
enum class RequestKind : std::uint8_t { stop = 1, rearm = 2 };

/// A request to the driver as an operator or a participant sends it (kart_msgs/msg/DriverRequest).
struct Request {
  RequestKind kind = RequestKind::stop;
  std::uint32_t trip_count = 0;  ///< for a re-arm: the trips the driver reports (see the re-arm rule)
  std::string requested_by;      ///< who asks, for the driver's log
  std::string reason;
};

/// rearm_answered: the watchdog answered (RequestResult::rearm); wrong_trip_count: refused before it.
enum class RequestVerdict : std::uint8_t { stopped, rearm_answered, wrong_trip_count, unknown_kind };

struct RequestResult {
  RequestVerdict verdict = RequestVerdict::unknown_kind;
  RearmResult rearm = RearmResult::already_armed;  ///< the watchdog's answer to a re-arm
};

/// How the kart steers in a stop.
enum class StopSteering : std::uint8_t { none, along_path, held_no_path, held_planner_stop };
const char* to_string(StopSteering steering);

struct TickOutput {
  can::FrameBatch frames;   ///< to send now
  can::DriveCommand setpoint;
  WatchdogState state = WatchdogState::latched;
  TripCause cause = TripCause::startup;
  bool changed = false;     ///< state or cause differ from the previous tick's
  StopSteering steering = StopSteering::none;  ///< how this stop steers (none while armed)
  bool stop_began = false;  ///< this tick began a stop
};

/// What the driver reports on rt/kart/vehicle/state (kart_msgs/msg/VehicleState), but the frames sent.
struct VehicleStatus {
  double speed_mps = 0.0;
  double steering_rad = 0.0;  ///< measured, or the last setpoint when the kart does not report it
  double commanded_speed_mps = 0.0;
  double commanded_steering_rad = 0.0;
  bool armed = false;
  std::uint8_t stop_state = 2;  ///< 0 armed, 1 braking, 2 latched
  std::string stop_cause;       ///< empty while armed
  std::uint32_t trip_count = 0;
  std::uint32_t commands_received = 0;
  std::uint32_t commands_rejected = 0;
  std::uint32_t feedback_received = 0;
  std::uint32_t source_seq = 0;  ///< the newest command accepted
};

struct SupervisorStats {
  std::uint64_t commands_received = 0;
  std::uint64_t commands_rejected = 0;  ///< all refusals, the two source checks and the watchdog's
  std::uint64_t rejected_foreign = 0;
  std::uint64_t rejected_ahead = 0;
  std::uint64_t feedback_received = 0;
  std::uint64_t paths_unplaced = 0;  ///< paths from clouds older than the odometry kept (or with bad points)
};

class Supervisor {
 public:
  Supervisor(const DriveParams& params, const VehicleParams& vehicle, std::unique_ptr<can::VehicleCodec> codec);

  CommandResult on_command(const CommandIn& command, std::int64_t now_mono_ns, std::int64_t now_wall_ns);
  /// The planner's newest path, in `base` at the time of the cloud it came from; false when it cannot be placed.
  bool on_path(const std::vector<control::PathPoint>& points_base, std::int64_t stamp_wall_ns);
  /// An operator's request: `kind` as it arrived (unknown kinds are answered, not thrown).
  RequestResult on_request(std::uint8_t kind, std::uint32_t trip_count, std::int64_t now_mono_ns);
  /// A frame from the bus; true when it was the kart's feedback.
  bool on_frame(const can::CanFrame& frame, std::int64_t now_mono_ns, std::int64_t now_wall_ns);
  /// An e-stop from the driver itself (it is shutting down).
  void estop(std::int64_t now_mono_ns);
  /// The setpoint and its frames, now.
  TickOutput tick(std::int64_t now_mono_ns, std::int64_t now_wall_ns);
  /// While armed, the time the watchdog trips if no command comes (INT64_MAX otherwise).
  std::int64_t trip_deadline_ns() const { return watchdog_.trip_deadline_ns(); }

  VehicleStatus status() const;
  const SupervisorStats& stats() const { return stats_; }
  const WatchdogStats& watchdog_stats() const { return watchdog_.stats(); }
  const DriveParams& params() const { return params_; }
  const char* codec_name() const { return codec_->name(); }
  /// The newest command accepted (its sequence), if any.
  bool has_command() const { return have_seq_; }
  std::uint32_t last_sequence() const { return last_seq_; }

 private:
  DriveParams params_;
  VehicleParams vehicle_;
  std::unique_ptr<can::VehicleCodec> codec_;
  Watchdog watchdog_;
  control::StopPathFollower stop_path_;
  SupervisorStats stats_;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
  can::DriveCommand last_setpoint_;
  can::VehicleFeedback feedback_;
  WatchdogState last_state_ = WatchdogState::latched;
  TripCause last_cause_ = TripCause::startup;
  StopSteering steering_ = StopSteering::none;
};

}  // namespace kart::drive
