#pragma once
// Parameters of the planning/control participant, from the `planner:` map of profiles/kart/planner.yaml.
#include <string>

#include "kart/common/config.hpp"
#include "kart/common/method.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/control/pure_pursuit.hpp"
#include "kart/control/speed_policy.hpp"
#include "kart/planning/confirmed_corridor.hpp"
#include "kart/planning/expansion_planner.hpp"
#include "kart/planning/footprint_guard.hpp"

namespace kart::planning {

/// Where the expansion starts in a CostGrid.
enum class StartCell {
  grid_centre,  ///< the paper: (rows / 2, cols / 2), the LiDAR when perception centres its grid on it
  base_origin,  ///< the cell holding the rear axle, (row_of(0), col_of(0))
};
const char* to_string(StartCell start);

struct SafetyParams {
  /// Path cost (0..100) from which a cell is a wall: the ridge of a blurred cone line stays above 80 between
  /// cones 2 m apart, while the valley floor stays below 40.
  int blocked_cost_threshold = 80;
  /// m. Gap kept between the kart's front and the first blocked cell when it stops.
  double stop_margin_m = 0.5;
  /// m. Extra distance a blocked cell must be beyond the stopping distance for a frame to count as clear
  /// (hysteresis against creeping into a wall and restarting).
  double resume_margin_m = 1.0;
  /// frames. Consecutive clear frames before driving again after a stop: 3 frames = 0.3 s at 10 Hz.
  int resume_clear_frames = 3;

  /// Largest fraction of unknown (or out-of-range) cells in the forward region before the grid is not trusted.
  double max_unknown_fraction = 0.5;
  /// A grid whose highest cost stays below this shows no track boundary: the planner stops (cost 0..100).
  int min_boundary_cost = 50;
  /// m. Half-width of the forward region around the start column: 3 m covers a 4.57 m wide track from anywhere
  /// on it.
  double forward_region_half_width_m = 3.0;

  /// Stop before a blocked path (method::Addition::dead_end_stop); off: the paper, which drives into a wall.
  bool dead_end_stop = true;
  /// Stop on a grid marked empty or degraded, mostly unknown, or with no boundary in view
  /// (method::Addition::grid_checks); off: the paper, which plans on any grid. A malformed or stale grid is
  /// never planned on, whatever the method.
  bool grid_checks = true;

  void validate() const;
};

struct PlannerParams {
  ExpansionParams expansion;
  control::PurePursuitParams pure_pursuit;
  control::SpeedParams speed;
  SafetyParams safety;
  ConfirmParams confirm;  ///< speed from the confirmed corridor (method::Addition::confirmed_corridor)
  FootprintGuardParams guard;  ///< the body along the steering's arc (method::Addition::footprint_guard)
  StartCell start_cell = StartCell::grid_centre;
  /// s. Oldest grid a command may come from: 2.5 LiDAR periods; beyond that the kart has moved 1.7 m at 6.85 m/s.
  double max_grid_age_s = 0.25;
  /// s. Oldest vehicle state accepted (the driver publishes it at 50 Hz or more).
  double max_state_age_s = 0.25;
  /// s. How far in the future a stamp may lie (clock offset between hosts) before it is rejected.
  double max_clock_skew_s = 0.05;

  /// Throws config::ConfigError naming the field when a value is out of range.
  void validate(const VehicleParams& vehicle) const;
  /// The planner's side of a method: paper mode turns off each planner addition it does not name (the turning
  /// expansion, the speed-scheduled lookahead, the speed policy, the dead-end stop, the grid checks); fast mode
  /// keeps the configuration's own settings.
  void apply(const method::Method& m);
};

/// Reads the `planner:` map (children expansion, pure_pursuit, speed, safety). Unknown keys are rejected.
PlannerParams load_planner(config::Reader& reader, const VehicleParams& vehicle);
/// Loads the `planner:` map of a file.
PlannerParams load_planner_file(const std::string& path, const VehicleParams& vehicle);

}  // namespace kart::planning
