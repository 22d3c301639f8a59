#pragma once
// Speed along a planned path. Two modes:
//   paper - the paper's constant speed;
//   fast  - a speed profile from the path: the lateral-grip limit v = sqrt(a_lat_max * margin / |kappa|) from the
//           path's curvature, a slowdown where the path runs through high cost, the top speed, then a
//           forward-backward pass over the arc length with the vehicle's acceleration and a braking limit, so
//           the kart brakes in time for a turn it sees ahead.
// In both modes the kart must be able to stop before the first blocked path point and (optionally) before the
// end of what it can see (the path's end), and the command changes from the measured speed at most by the
// acceleration limits over one control period.
#include <cstddef>
#include <limits>
#include <vector>

#include "kart/common/config.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/control/path.hpp"

namespace kart::control {

enum class SpeedMode { paper, fast };

struct SpeedParams {
  SpeedMode mode = SpeedMode::fast;
  /// m/s. The paper's constant speed (its 63.4 s lap over 434.2 m).
  double constant_speed_mps = 6.85;
  /// m/s. Top speed of the fast mode; below the vehicle's 15 m/s so the speed controller keeps headroom.
  double max_speed_mps = 12.0;
  /// Fraction of the vehicle's lateral grip used in turns: 0.7 leaves 30 % for curvature estimation error and
  /// the steering lag.
  double lat_accel_margin = 0.7;
  /// m/s. Floor of the curvature limit only (never of the braking limits): a noisy curvature estimate on a
  /// staircase path must not stall the kart.
  double min_turn_speed_mps = 2.0;
  /// m. Half-width (in arc length) of the local quadratic fit that gives the path's curvature: +-2 m spans
  /// about 40 rows of a 0.1 m grid: the staircase of single-cell steps leaves at most about 0.016 1/m of error
  /// (+-1 m leaves 0.09 1/m), while a 6 m radius turn is still resolved (the fit sees 38 deg of it).
  double curvature_window_m = 2.0;
  /// Path cost (0..100) up to which the cost does not slow the fast mode: the floor of a blurred valley.
  int free_cost = 30;
  /// Path cost at which the cost slowdown reaches `slow_cost_speed_factor`; linear in between.
  int slow_cost = 80;
  /// Fraction of max_speed_mps allowed at `slow_cost` and above.
  double slow_cost_speed_factor = 0.4;
  /// m/s^2. Braking used for planning (braking for turns, blocked points, the horizon, controlled stops);
  /// 4.0 keeps a reserve below the vehicle's 6.0 m/s^2 limit.
  double decel_mps2 = 4.0;
  /// s. Time until the next command (the LiDAR's 10 Hz): the rate limit allows max_accel * period per command.
  double control_period_s = 0.1;
  /// Treat the path's end as a possible wall: never faster than what stops before the end of the seen path.
  bool brake_for_horizon = true;
  /// Fast mode: within the first SpeedLimits::near_arc_m of the path the turn limit takes the curvature the
  /// steering follows there (SpeedLimits::near_curvature_1pm; the planner gives pure pursuit's arc to its
  /// lookahead point) instead of the path's. A grid path's first metres are the join from where the kart is to
  /// the valley floor: a kink whose size depends on how far off the floor the kart happens to be, which the
  /// pursuit does not follow (it steers for a point 4-9 m ahead) and which braked the kart by 1-2 m/s for a frame
  /// now and then, a different frame and amount on every lap.
  bool near_turn_from_steering = false;

  /// Throws config::ConfigError naming the field when a value is out of range (also against the vehicle).
  void validate(const VehicleParams& vehicle) const;
};

/// Reads a `speed:` map (mode: paper | fast, and the fields above). Unknown keys are rejected.
SpeedParams load_speed(config::Reader& reader);
const char* to_string(SpeedMode mode);

/// Where the kart must be stopped by, in arc length from the rear axle; infinity when nothing.
struct SpeedLimits {
  double stop_by_arc_m = std::numeric_limits<double>::infinity();
  /// With SpeedParams::near_turn_from_steering: up to this arc length, the turn limit uses near_curvature_1pm.
  double near_arc_m = 0.0;
  double near_curvature_1pm = 0.0;
};

struct SpeedCommand {
  double speed_mps = 0.0;        ///< target speed
  double accel_mps2 = 0.0;       ///< (target - measured) / period, clamped to the vehicle limits
  double max_abs_curvature_1pm = 0.0;  ///< largest |kappa| estimated along the path (fast mode)
  double profile_min_mps = 0.0;  ///< lowest speed of the profile over the path
};

/// Computes speed commands; owns its working buffers (sized at construction, reused: no allocation per call as
/// long as the path is not longer than `capacity`).
class SpeedPolicy {
 public:
  SpeedPolicy(SpeedParams params, VehicleParams vehicle, std::size_t capacity);

  /// `measured_speed_mps` must be finite (the caller rejects NaN). `limits.stop_by_arc_m` is where the kart
  /// must be stopped (e.g. the front of the kart plus a margin before a blocked cell).
  SpeedCommand compute(const PathView& path, double measured_speed_mps, const SpeedLimits& limits);

  /// The speed profile of the last compute() over the path points (valid until the next call).
  const std::vector<double>& profile_mps() const { return profile_; }
  const std::vector<double>& curvature_1pm() const { return kappa_; }
  const SpeedParams& params() const { return params_; }
  /// Forgets the last command (after a stop: the next ramp starts from the measured speed).
  void reset() { last_command_mps_ = 0.0; }

 private:
  void estimate_curvature(const PathView& path);
  SpeedParams params_;
  VehicleParams vehicle_;
  std::vector<double> kappa_, profile_;
  /// The previous command. The acceleration ramp continues from it rather than from the measured speed: the
  /// kart's speed controller lags (speed_lag_s, actuation_delay_s), so a ramp from the measurement alone would
  /// reach only a fraction of the acceleration limit.
  double last_command_mps_ = 0.0;
};

}  // namespace kart::control
