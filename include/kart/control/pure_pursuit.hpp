#pragma once
// Pure pursuit (Coulter 1992): the circular arc through the rear axle, tangent to the kart's heading, that
// passes through a goal point (x, y) in `base` has curvature kappa = 2 y / L^2 with L^2 = x^2 + y^2.
// The bicycle model turns that into a road-wheel angle delta = atan(wheelbase * kappa).
#include <span>
#include <string>

#include "kart/common/config.hpp"
#include "kart/control/path.hpp"

namespace kart::control {

/// How the pursuit point is chosen on the path.
enum class LookaheadMode {
  goal,             ///< the paper: the planner's goal (the last path node); lookahead = its distance
  speed_scheduled,  ///< lookahead_m = clamp(gain * speed, min, max); the first path point at least that far
};

struct PurePursuitParams {
  LookaheadMode mode = LookaheadMode::speed_scheduled;
  /// s. Lookahead per unit speed: 0.6 s puts the pursuit point about 4 m ahead at the paper's 6.85 m/s,
  /// several times the distance covered during the steering lag (0.15 s), which keeps the loop damped.
  double lookahead_gain_s = 0.6;
  /// m. Floor: below about 2.5 m (2.4 wheelbases) pure pursuit oscillates on a 0.1 m staircase path.
  double min_lookahead_m = 2.5;
  /// m. Ceiling: beyond about 9 m the arc cuts the 6 m radius turns of a cone track.
  double max_lookahead_m = 9.0;

  /// Throws config::ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// Reads a `pure_pursuit:` map (keys: lookahead (goal | speed_scheduled), lookahead_gain_s, min_lookahead_m,
/// max_lookahead_m). Unknown keys are rejected; the result is validated.
PurePursuitParams load_pure_pursuit(config::Reader& reader);
const char* to_string(LookaheadMode mode);

/// kappa = 2 y / (x^2 + y^2) in 1/m (positive: turn left). 0 when the goal is at the rear axle.
double pure_pursuit_curvature(double x_m, double y_m);

/// atan(wheelbase * curvature), clamped to +-max_steering_rad. `saturated` (optional) says whether it clamped.
double steering_from_curvature(double curvature_1pm, double wheelbase_m, double max_steering_rad,
                               bool* saturated = nullptr);

/// The lookahead distance for a speed in the speed-scheduled mode.
double scheduled_lookahead_m(const PurePursuitParams& params, double speed_mps);

/// Index of the first point whose distance from the rear axle is at least `lookahead_m`; when none is, the
/// farthest point (the first of equals); -1 for an empty path. The farthest, not the last: a path that turns back
/// towards the kart within the lookahead (cut short where it runs into a wall after curling round, or a wrong turn
/// through a gap in a boundary) ends beside the kart, and steering for that end is a full lock at speed into the
/// boundary beside it. On a path that never comes back the farthest point is the last.
int select_pursuit_point(std::span<const PathPoint> points, double lookahead_m);

struct PursuitCommand {
  double steering_rad = 0.0;
  double curvature_1pm = 0.0;  ///< curvature of the arc to the pursuit point (before the steering clamp)
  double lookahead_m = 0.0;    ///< distance of the pursuit point from the rear axle
  int target_index = -1;       ///< index of the pursuit point in the path, -1 when the path was empty
  bool saturated = false;      ///< the steering angle hit +-max_steering_rad
};

/// Steering towards the path: the pursuit point by `params.mode`, then the arc and the clamp.
/// An empty path gives a zero command with target_index -1.
PursuitCommand pure_pursuit(std::span<const PathPoint> points, double speed_mps, const PurePursuitParams& params,
                            double wheelbase_m, double max_steering_rad);

}  // namespace kart::control
