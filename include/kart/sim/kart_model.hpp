#pragma once
// The simulated kart: a kinematic bicycle about the rear-axle centre (`base`) with the actuator limits of
// VehicleParams and a lateral grip limit.
//
// Actuators: a command takes effect `actuation_delay_s` after it is given (a delay line). The steering then
// follows the command through a first-order lag (steering_lag_s), limited to max_steering_rate_radps and to
// +-max_steering_rad; the speed follows through a first-order lag (speed_lag_s) whose acceleration is limited
// to [-max_decel_mps2, max_accel_mps2]. A brake command in (0, 1] decelerates at brake * max_decel_mps2 towards
// a standstill and overrides the speed command.
//
// Grip: the path's lateral acceleration v * dchi/dt (chi = direction of the velocity) cannot exceed
// max_lat_accel_mps2. Below the limit the kart follows the kinematic bicycle (yaw rate v tan(delta) / L) and a
// slip angle beta = chi - yaw relaxes to zero with slip_relax_s. Past the limit the kart slides: the velocity
// turns only at max_lat_accel_mps2 / v, so the path goes wide, while the heading keeps turning with the
// steering until |beta| reaches max_slip_rad; from then on the yaw rate equals the course rate (a_max / v).
//
// Integration is a fixed substep (default 1 ms) with a midpoint rule for the position, so results depend only on
// the sequence of commands and step() calls, never on machine load.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "kart/common/config.hpp"
#include "kart/common/types.hpp"
#include "kart/common/vehicle.hpp"

namespace kart::sim {

/// What the driver asks of the actuators.
struct ActuatorCommand {
  double steering_rad = 0.0;  ///< road-wheel angle, + = left; clamped to +-max_steering_rad
  double speed_mps = 0.0;     ///< target forward speed; clamped to [0, max_speed_mps]
  double brake = 0.0;         ///< 0..1 share of max_decel_mps2; > 0 overrides the speed target
};

/// Parameters of the model itself (the vehicle's come from VehicleParams).
struct KartModelParams {
  double substep_s = 0.001;     ///< s, fixed integration step: 1 ms keeps the lag/rate dynamics exact to < 1 %
  double slip_relax_s = 0.08;   ///< s, time constant with which a slip angle decays once grip is regained
  double max_slip_rad = 0.25;   ///< rad, largest slip angle (about 14 deg) before the heading turns with the path
  double history_s = 1.0;       ///< s, how far back pose_at() can look (at least one LiDAR revolution)
  std::size_t max_pending_commands = 256;  ///< commands waiting in the delay line; older ones are applied early

  /// Throws config::ConfigError naming the field.
  void validate() const;
};

/// Reads a `kart_model:` map (unknown keys rejected) and validates it.
KartModelParams load_kart_model_params(config::Reader& reader);

struct KartState {
  Pose2 pose_map;                 ///< base (rear-axle centre) in the map frame
  double speed_mps = 0.0;         ///< speed of the base along its velocity
  double accel_mps2 = 0.0;        ///< longitudinal acceleration of the last substep
  double steering_rad = 0.0;      ///< actual road-wheel angle
  double yaw_rate_radps = 0.0;    ///< d(yaw)/dt
  double course_rate_radps = 0.0; ///< d(chi)/dt, chi = direction of the velocity in the map frame
  double lat_accel_mps2 = 0.0;    ///< speed * course rate: the path's lateral acceleration
  double slip_angle_rad = 0.0;    ///< chi - yaw; negative in a sliding left turn (the kart points inside its path)
  bool sliding = false;           ///< the grip limit was reached in the last substep
  double time_s = 0.0;            ///< simulation time
  double distance_m = 0.0;        ///< distance driven since reset
};

class KartModel {
 public:
  /// Validates both parameter sets (throws config::ConfigError).
  explicit KartModel(const VehicleParams& vehicle, const KartModelParams& params = {});

  /// Puts the kart at `pose_map` with speed `speed_mps` (steering straight) at time `time_s`; clears the delay
  /// line and the pose history. The held command keeps that speed.
  void reset(const Pose2& pose_map, double speed_mps = 0.0, double time_s = 0.0);

  /// Gives a command at time `t_s` (normally the current time); it takes effect at t_s + actuation_delay_s.
  /// A time before the current time counts as now; a time before the previous command's counts as that time.
  /// A non-finite field drops the command (counted in rejected_commands(), rate-limited log). Returns false then.
  bool command(const ActuatorCommand& cmd, double t_s);
  /// Gives a command at the current time.
  bool command(const ActuatorCommand& cmd) { return command(cmd, state_.time_s); }

  /// Advances by dt_s (>= 0) in whole substeps; a remainder is carried to the next call, so time_s() moves
  /// on a fixed grid. Non-finite or negative dt_s is rejected (counted, nothing happens).
  void step(double dt_s);

  const KartState& state() const { return state_; }
  double time_s() const { return state_.time_s; }
  /// The command the actuators are following now (after the delay and clamping).
  const ActuatorCommand& active_command() const { return active_; }

  /// Base pose at time t_s, interpolated between substeps, for t_s within the last history_s before time_s().
  /// Outside that window the nearest recorded pose is returned.
  Pose2 pose_at(double t_s) const;

  std::uint64_t rejected_commands() const { return rejected_commands_; }
  std::uint64_t early_applied_commands() const { return early_applied_; }
  const VehicleParams& vehicle() const { return vehicle_; }
  const KartModelParams& params() const { return params_; }

 private:
  struct Pending {
    double apply_s;
    ActuatorCommand cmd;
  };
  struct Sample {
    double t_s;
    Pose2 pose;
  };
  void substep();
  void record_pose();

  VehicleParams vehicle_;
  KartModelParams params_;
  KartState state_;
  ActuatorCommand active_;
  double course_rad_ = 0.0;  // chi
  double carry_s_ = 0.0;
  std::uint64_t substeps_ = 0;  // since reset: time = t_reset + substeps * substep_s, with no drift
  double reset_time_s_ = 0.0;

  // Delay line: fixed-capacity ring, no allocation after construction.
  std::vector<Pending> pending_;
  std::size_t pending_head_ = 0;
  std::size_t pending_size_ = 0;
  double last_command_s_ = 0.0;

  // Pose history: fixed-capacity ring of substep poses.
  std::vector<Sample> history_;
  std::size_t history_head_ = 0;  // index of the oldest sample
  std::size_t history_size_ = 0;

  std::uint64_t rejected_commands_ = 0;
  std::uint64_t early_applied_ = 0;
};

}  // namespace kart::sim
