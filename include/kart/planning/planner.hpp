#pragma once
// The planner the participant calls once per cost grid: validation of the input, the expansion planner, the
// dead-end safety, pure pursuit and the speed policy. No DDS; no allocation in steady state.
//
// Safety (what the paper lacked):
// * Input: a grid whose rows * cols differs from its data length, a resolution that is not finite and positive,
//   a non-finite origin, a stamp that is zero, older than max_grid_age_s or more than max_clock_skew_s in the
//   future; a state with a non-finite speed or steering, or older than max_state_age_s: rejected (counted,
//   rate-limited log line) and answered with a stop; nothing is derived from it (the steering is held).
// * Grid quality: `empty` or `degraded`, or more than max_unknown_fraction unknown (or out-of-range) cells in the
//   forward region (the rows of the expansion horizon, +-forward_region_half_width_m around the start column):
//   stop.
// * Dead end: the first path cell with cost >= blocked_cost_threshold at arc length s_b. The kart's front must
//   stay stop_margin_m short of it, so the speed is capped by sqrt(2 decel (s_b - front - margin)) in every mode.
//   When s_b <= v t_r + v^2 / (2 decel) + front + margin (t_r the speed controller's response; the kart cannot
//   pass below its stopping distance), the output is a controlled stop: speed 0, and the deceleration that
//   stops the front margin short of s_b, at least decel and at most the vehicle's max_decel (a wall that turns
//   solid late, when its cones first return enough LiDAR points, gets the brakes it needs), steering along the
//   path.
//   This catches a wall perpendicular to the kart and an upside-down U: the expansion must go forward every row,
//   so its path runs into the wall.
// * Resume rule: after any stop the kart drives again only after resume_clear_frames consecutive clear frames
//   (default 3 = 0.3 s at 10 Hz: one flickering grid cannot restart it). A frame is clear when its input is valid,
//   the grid quality is ok, the unknown fraction is below the limit, and no blocked cell lies within the stopping
//   distance plus resume_margin_m (hysteresis: a kart stopped in front of a wall stays stopped). The planner
//   starts in the stopped state (reason `startup`), so the first command to drive also needs N clear frames.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "kart/common/log.hpp"
#include "kart/common/types.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/control/pure_pursuit.hpp"
#include "kart/control/speed_policy.hpp"
#include "kart/planning/expansion_planner.hpp"
#include "kart/planning/planner_params.hpp"

namespace kart::planning {

/// The vehicle state as the participant last received it.
struct VehicleStateInput {
  double speed_mps = 0.0;     ///< measured forward speed
  double steering_rad = 0.0;  ///< measured road-wheel angle
  std::int64_t stamp_ns = 0;  ///< when it was measured (wall clock, same clock as now_ns)
};

enum class StopReason : std::uint8_t {
  none = 0,
  startup,         ///< no clear frame yet since the planner started
  resuming,        ///< clear frames are being counted after a stop
  dead_end,        ///< a blocked path cell within the stopping distance
  grid_empty,      ///< grid quality `empty`
  grid_degraded,   ///< grid quality `degraded`
  grid_unknown,    ///< too many unknown cells in the forward region
  grid_malformed,  ///< size/data mismatch, bad resolution or origin, start cell outside the grid
  grid_stale,      ///< grid older than max_grid_age_s, from the future, or without a stamp
  state_invalid,   ///< non-finite speed or steering
  state_stale,     ///< vehicle state older than max_state_age_s or without a stamp
  no_boundary,     ///< no cell of the grid reaches min_boundary_cost: no track boundary in view (lost)
};
const char* to_string(StopReason reason);

struct PlanDiagnostics {
  std::uint64_t frames = 0;           ///< step() calls
  std::uint64_t rejected_frames = 0;  ///< frames with bad input (malformed, stale, invalid state)
  std::uint64_t stop_frames = 0;      ///< frames answered with a stop
  int expansions = 0;
  bool reached_grid_edge = false;
  int ties_equal_deviation = 0;
  double unknown_fraction = 0.0;      ///< in the forward region (unknown and out-of-range cells)
  int max_cost = 0;                   ///< highest known cost in the grid (sampled every other cell)
  int out_of_range_cells = 0;         ///< values outside -1..100 in the forward region
  int blocked_index = -1;             ///< first path cell at or above blocked_cost_threshold, -1 if none
  double blocked_arc_m = 0.0;         ///< its arc length from the rear axle
  double stopping_distance_m = 0.0;   ///< v^2 / (2 decel) + front + margin at the measured speed
  int clear_frames = 0;               ///< consecutive clear frames so far
  double grid_age_s = 0.0;
  double lookahead_m = 0.0;
  int target_index = -1;
  double curvature_1pm = 0.0;
  bool steering_saturated = false;
  double max_abs_path_curvature_1pm = 0.0;
  double confirmed_arc_m = 0.0;     ///< path arc up to the first station without a boundary on both sides
  bool corridor_confirmed = true;   ///< every station of the path had a boundary on both sides
  bool guard_hit = false;           ///< the body would touch an obstacle along the pursuit's arc
  bool guard_steered = false;       ///< the footprint guard chose another steering angle
  double guard_free_m = 0.0;        ///< rear-axle travel before the body touches along the arc driven
  std::uint64_t guard_steered_frames = 0;
};

struct PlanOutput {
  double steering_rad = 0.0;
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
  bool stop = true;
  StopReason stop_reason = StopReason::startup;
  const char* stop_reason_text = "startup";   ///< to_string(stop_reason)
  std::array<char, 160> stop_detail{};       ///< a human-readable line with the numbers, NUL-terminated
  bool has_path = false;                     ///< path and goal are valid (the grid was usable)
  std::vector<Cell> path_cells;              ///< start first, goal last
  std::vector<control::PathPoint> path_base; ///< the same cells in `base`
  std::vector<double> path_arc_m;            ///< arc length of each point from the rear axle
  Cell goal_cell;
  control::PathPoint goal_base;
  std::int64_t grid_stamp_ns = 0;            ///< the source cloud's stamp and sequence, for the command
  std::uint32_t grid_seq = 0;
  PlanDiagnostics diag;
};

class Planner {
 public:
  /// Validates the parameters (throws config::ConfigError) and reserves every buffer.
  Planner(PlannerParams params, VehicleParams vehicle);

  /// One frame. The returned reference stays valid until the next call. Never throws, never allocates once the
  /// buffers have been reserved (grids of any size; the path is at most max_expansions + 1 cells).
  const PlanOutput& step(const CostGrid& grid, const VehicleStateInput& state, std::int64_t now_ns);

  /// Back to the startup state (stopped, no clear frames); counters are kept.
  void reset();

  const PlannerParams& params() const { return params_; }
  const VehicleParams& vehicle() const { return vehicle_; }

 private:
  // What lies ahead on the path against the stopping distance (the blocked cell itself is in the diagnostics).
  struct Clearance {
    double front_m = 0.0;     // rear axle to the kart's front
    double response_s = 0.0;  // the speed controller's response time
    std::size_t usable = 0;   // path points before the first blocked cell
    bool blocked = false;     // a path cell at or above blocked_cost_threshold
    bool dead_end = false;    // ... within the stopping distance
    bool clear = false;       // no blocked cell within the stopping distance plus resume_margin_m
  };

  // The phases of step(), in order. Those that can end the frame answer with a stop and return false.
  void begin_frame(const CostGrid& grid);
  bool validate_input(const CostGrid& grid, const VehicleStateInput& state, std::int64_t now_ns);
  bool find_start(const CostGrid& grid, double v_meas, Cell& start);
  void expand(const CostGrid& grid, Cell start);
  // The reason the grid's quality stops the kart (the detail set), or none.
  StopReason grid_quality(const CostGrid& grid);
  Clearance check_clearance(double v_meas);
  // Pure pursuit, then the footprint guard: the result goes to drive() for the speed.
  GuardResult steer(const CostGrid& grid, const Clearance& ahead, double v_meas, double steering_meas);
  const PlanOutput& stop_at_dead_end(const Clearance& ahead, double v_meas);
  // The resume rule: counts clear frames; a stopped kart waits (startup or resuming) until it has enough.
  bool resume(bool clear, double v_meas);
  const PlanOutput& drive(const CostGrid& grid, const Clearance& ahead, const GuardResult& guard, double v_meas);

  // A controlled stop at `decel_mps2` (the planning deceleration when <= 0), at most the vehicle's max_decel.
  void stop_output(StopReason reason, double measured_speed_mps, double decel_mps2 = 0.0);
  // A stop that starts the count of clear frames afresh; returns the output. The caller logs it, so that each
  // stop keeps a rate limiter of its own (KART_LOG_RATE_LIMITED has one per call site).
  const PlanOutput& stop(StopReason reason, double measured_speed_mps, double decel_mps2 = 0.0);
  // The same for a frame whose input cannot be used (counted as rejected).
  const PlanOutput& reject(StopReason reason, double measured_speed_mps);
  void set_detail(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  void scan_forward_region(const CostGrid& grid, Cell start);
  void fill_path(const CostGrid& grid);

  PlannerParams params_;
  VehicleParams vehicle_;
  control::SpeedPolicy speed_;
  FootprintGuard guard_;
  ExpansionPath path_;
  std::vector<int> path_costs_;
  PlanOutput out_;
  bool stopped_ = true;
  StopReason last_stop_ = StopReason::startup;
  int clear_frames_ = 0;
  double last_steering_rad_ = 0.0;
};

}  // namespace kart::planning
