#pragma once
// The command watchdog of the driver: decides, at every tick, what setpoint goes to the kart.
// Time is injected (no clock, no threads, no DDS): the driver calls on_command() when a command arrives,
// on_feedback() when the kart reports its speed, and tick() at its send rate (50 Hz).
//
// States:
//   armed    commands pass through, clamped to the vehicle's limits (a clamp is counted and logged, rate-limited).
//   tripped  controlled stop: the speed setpoint ramps down at max_decel_mps2 from the speed at the trip (measured
//            when fresh feedback is available, else the last setpoint) with the brake at the same deceleration
//            (brake_fraction 1), the steering is held at its last setpoint, mode controlled_stop (estop for an
//            explicit e-stop).
//   latched  the ramp has reached zero: speed 0 with hold_brake_fraction (full brake while fresh feedback still
//            says the kart moves), until an explicit re-arm.
// The watchdog starts latched (cause startup) unless start_armed is set.
//
// Trips (each logged once with its cause):
//   no_command        no valid command for timeout_s (also when commands arrive but are all rejected; the log
//                     then names the last rejection: too old, repeated or old sequence)
//   bad_command       a command with a NaN or infinite value (immediately)
//   stop_requested    the planner set stop_request (immediately)
//   estop             estop() was called (immediately)
// Rejected commands (counted, rate-limited log, never refresh the timeout): older than max_command_age_s, a
// sequence equal to (repeated) or behind (old) the last accepted one.
//
// Re-arm rule (request_rearm): accepted only when
//   1. the watchdog is latched (the ramp is complete) — a re-arm while armed is a no-op, while tripped it is refused;
//   2. the kart is at standstill: feedback no older than feedback_timeout_s with |speed| <= standstill_speed_mps;
//   3. a fresh valid command stream is present: at least rearm_min_commands valid commands accepted since the trip,
//      in sequence (no rejection in between), the last no older than timeout_s, none requesting stop.
// A refused re-arm is logged with its reason and changes nothing.
#include <cstdint>
#include <optional>
#include <string>

#include "kart/can/codec.hpp"
#include "kart/common/config.hpp"
#include "kart/common/vehicle.hpp"

namespace kart::drive {

struct WatchdogParams {
  double timeout_s = 0.15;            ///< longest gap between valid commands (planner runs at 10 Hz + margin)
  double max_command_age_s = 0.25;    ///< oldest source stamp accepted (one LiDAR revolution + pipeline + margin)
  double standstill_speed_mps = 0.05; ///< measured speed below which the kart counts as stopped (for re-arm)
  double feedback_timeout_s = 0.5;    ///< feedback older than this does not prove standstill
  int rearm_min_commands = 3;         ///< valid commands in a row needed before a re-arm is accepted
  double hold_brake_fraction = 0.3;   ///< brake applied while latched at standstill
  /// Sequence numbers wrap at this value (16 for the CAN rolling counter); 0: 32-bit sequences.
  std::uint32_t sequence_modulus = 0;
  bool start_armed = false;           ///< start armed instead of latched (simulation only)

  /// Throws config::ConfigError naming the field.
  void validate() const;
};
/// Reads the `watchdog:` map (unknown keys rejected) and validates it.
WatchdogParams load_watchdog_params(config::Reader& reader);

enum class WatchdogState : std::uint8_t { armed, tripped, latched };
enum class TripCause : std::uint8_t { none, startup, no_command, bad_command, stop_requested, estop };
enum class Rejection : std::uint8_t { none, too_old, repeated_sequence, old_sequence, not_finite };
enum class RearmResult : std::uint8_t { accepted, already_armed, still_braking, not_at_standstill, no_fresh_commands };

const char* to_string(WatchdogState state);
const char* to_string(TripCause cause);
const char* to_string(Rejection rejection);
const char* to_string(RearmResult result);

struct CommandArrival {
  can::DriveCommand command;
  std::int64_t arrival_ns = 0;           ///< on the clock tick() is given
  std::optional<double> source_age_s;    ///< arrival time minus the source stamp (unknown: not checked)
  std::uint32_t sequence = 0;            ///< rolling sequence (modulo sequence_modulus when set)
};

struct WatchdogOutput {
  can::DriveCommand setpoint;
  WatchdogState state = WatchdogState::latched;
  TripCause cause = TripCause::startup;  ///< why it is not armed (none when armed)
  bool clamped = false;                  ///< this setpoint was clamped to the vehicle's limits
};

struct WatchdogStats {
  std::uint64_t accepted = 0;
  std::uint64_t rejected_too_old = 0;
  std::uint64_t rejected_repeated = 0;
  std::uint64_t rejected_old_sequence = 0;
  std::uint64_t bad_commands = 0;
  std::uint64_t clamped = 0;
  std::uint64_t trips = 0;
  std::uint64_t rearms = 0;
  std::uint64_t rearms_refused = 0;
};

class Watchdog {
 public:
  Watchdog(const WatchdogParams& params, const VehicleParams& vehicle);

  /// A command arrived. Returns what happened to it (none: accepted or it tripped the watchdog).
  Rejection on_command(const CommandArrival& arrival);
  /// The kart's measured speed at time now_ns.
  void on_feedback(double speed_mps, std::int64_t now_ns);
  /// An explicit e-stop: trips at once.
  void estop(std::int64_t now_ns);
  /// An explicit re-arm request (see the rule above).
  RearmResult request_rearm(std::int64_t now_ns);
  /// The setpoint to send now.
  WatchdogOutput tick(std::int64_t now_ns);
  /// While armed: the time after which tick() trips for lack of a command (INT64_MAX otherwise). A driver that
  /// also wakes at this time, not only on its 50 Hz grid, sends the first brake frame right after the timeout.
  std::int64_t trip_deadline_ns() const;

  WatchdogState state() const { return state_; }
  TripCause cause() const { return cause_; }
  const WatchdogStats& stats() const { return stats_; }
  const WatchdogParams& params() const { return p_; }

 private:
  void trip(TripCause cause, std::int64_t now_ns, const char* detail);
  bool sequence_is_new(std::uint32_t seq, Rejection& why) const;
  can::DriveCommand clamp(const can::DriveCommand& in, bool& clamped) const;

  WatchdogParams p_;
  VehicleParams v_;
  WatchdogState state_ = WatchdogState::latched;
  TripCause cause_ = TripCause::startup;
  Rejection last_rejection_ = Rejection::none;

  bool have_command_ = false;
  can::DriveCommand last_command_;          ///< last accepted command, already clamped
  bool last_clamped_ = false;
  std::int64_t last_command_ns_ = 0;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  int valid_since_trip_ = 0;

  bool have_feedback_ = false;
  double feedback_speed_mps_ = 0.0;
  std::int64_t feedback_ns_ = 0;

  can::DriveCommand last_output_;
  bool have_tick_ = false;
  std::int64_t armed_ns_ = 0;          ///< when the watchdog was last armed (timeout reference before any command)
  std::int64_t trip_ns_ = 0;
  double trip_speed_mps_ = 0.0;
  double held_steering_rad_ = 0.0;

  WatchdogStats stats_;
};

}  // namespace kart::drive
