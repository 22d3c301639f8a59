#pragma once
// The kart's own footprint against the cost grid, along the arc it is about to drive. The expansion and the
// dead-end check look at the planned path's cells, a line as wide as one cell; the kart is 1.2 m wide and pure
// pursuit drives a circle towards its lookahead point, not the path. Where that circle takes the body onto a cone
// (hugging the outside of a slow corner, cutting the inside of a tight one) nothing else notices until it is hit.
// The guard sweeps the body along the steering's arc up to the lookahead and, where it would touch an obstacle
// cell, tries the other steering angles the grip allows: it takes the one nearest the pursuit's that gives room to
// stop, and the speed then allows stopping short of whatever remains in the way.
#include <vector>

#include "kart/common/types.hpp"
#include "kart/common/vehicle.hpp"

namespace kart::planning {

struct FootprintGuardParams {
  bool enabled = true;
  /// Cells from this cost (0..100) are obstacles to the body. With the footprint-guard switch perception makes the
  /// cells that hold an obstacle's returns 100 and caps everything its blur and its links make at 99, so the guard
  /// sees the cones themselves, not their blur (which saturates over a band 1.3 m wide where cones stand 2 m
  /// apart) and not a link, perception's guess at a boundary (a wrong link across the track, between the start
  /// line's orange cones, would hold the kart for nothing; the dead-end check answers links). Unknown cells (-1)
  /// are not obstacles here either.
  int obstacle_cost = 100;
  /// m. The body is grown by this on every side.
  double clearance_m = 0.05;
  /// m. Step along the arc, and spacing of the points on the body's outline.
  double step_m = 0.1;
  /// m. The arc is swept at least this far (the pursuit's lookahead is longer at speed).
  double min_horizon_m = 2.0;
  /// Steering angles tried across the vehicle's range when the pursuit's arc is not free (odd: includes 0).
  int steering_candidates = 21;
  /// rad. Farthest the guard turns from the pursuit's angle. A tight circle is free where a wall stands across the
  /// path (the dead-end stop answers that), but the inside of a hairpin needs the whole steering range: by default
  /// the whole range.
  double max_deviation_rad = 1.0;
  /// m. The kart plans to stand still this far short of where its body would touch.
  double stop_margin_m = 0.2;
  /// Sweep the curve the wheels actually follow: from the measured road-wheel angle, towards the command in effect
  /// for the actuation delay, then towards the angle tried, with the steering's lag and rate limit (vehicle.yaml),
  /// at the measured speed. Off (the default): the arc of constant commanded angle. It models the kart better, yet
  /// on 40 Formula Student tracks the laps came closer to the cones with it (median of the smallest gap 0.37-0.39 m
  /// against 0.46-0.48 m, docs/results.md); why is not known.
  bool steering_dynamics = false;
  /// m/s. Lowest speed the steering's time is reckoned at (a kart at rest turns its wheels before it moves).
  double min_dynamics_speed_mps = 0.5;

  void validate() const;
};

struct GuardResult {
  bool hit = false;            ///< the pursuit's arc touches an obstacle within the horizon
  bool steered = false;        ///< another steering angle was chosen
  double steering_rad = 0.0;   ///< the angle to drive (the pursuit's unless steered)
  double free_m = 0.0;         ///< rear-axle travel along that angle's arc before the body touches (horizon if never)
  double pursuit_free_m = 0.0; ///< the same for the pursuit's angle
};

class FootprintGuard {
 public:
  FootprintGuard(const VehicleParams& vehicle, const FootprintGuardParams& params);

  /// Rear-axle travel along the arc of constant steering angle `steering_rad` (from the base origin, heading +x)
  /// before the body's outline touches an obstacle cell, up to horizon_m. Cells the body covers where it stands
  /// now do not count: nothing can steer away from them, and blur that reaches under the body from a cone beside
  /// it is not a collision.
  double free_travel(const CostGrid& grid, double steering_rad, double horizon_m) const;

  /// Where the wheels are when a new angle is commanded.
  struct Wheels {
    double measured_rad = 0.0;   ///< the road-wheel angle measured
    double commanded_rad = 0.0;  ///< the angle commanded last, which they are turning towards
  };

  /// The same along the curve the wheels follow when `target_rad` is commanded now and the kart is at
  /// `speed_mps`: towards the command in effect for the actuation delay, then towards the target, with the
  /// first-order lag and the rate limit of vehicle.yaml (the constant-angle arc when steering_dynamics is off).
  double free_travel(const CostGrid& grid, Wheels wheels, double target_rad, double speed_mps, double horizon_m) const;

  /// The pursuit's angle if its arc is free up to horizon_m; else the angle nearest it whose arc is free for
  /// needed_m (the stopping distance), within the grip at speed_mps (lateral acceleration at most
  /// max_lat_accel_mps2); else the angle with the most room. Every angle is swept from where the wheels are
  /// (see steering_dynamics). Never throws, never allocates.
  GuardResult check(const CostGrid& grid, double pursuit_steering_rad, Wheels wheels, double speed_mps,
                    double horizon_m, double needed_m, double max_lat_accel_mps2) const;

 private:
  VehicleParams vehicle_;
  FootprintGuardParams params_;
  std::vector<double> outline_x_, outline_y_;  ///< the grown body's outline in base, every step_m
  double x_min_ = 0.0, x_max_ = 0.0, half_width_ = 0.0;

  /// The body's outline at the rear axle's pose (px, py, th): true where it touches an obstacle cell.
  bool touches(const CostGrid& grid, double px, double py, double th) const;
};

}  // namespace kart::planning
