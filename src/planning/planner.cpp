#include "kart/planning/planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>

namespace kart::planning {

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::none: return "none";
    case StopReason::startup: return "startup";
    case StopReason::resuming: return "resuming";
    case StopReason::dead_end: return "dead_end";
    case StopReason::grid_empty: return "grid_empty";
    case StopReason::grid_degraded: return "grid_degraded";
    case StopReason::grid_unknown: return "grid_unknown";
    case StopReason::grid_malformed: return "grid_malformed";
    case StopReason::grid_stale: return "grid_stale";
    case StopReason::state_invalid: return "state_invalid";
    case StopReason::state_stale: return "state_stale";
    case StopReason::no_boundary: return "no_boundary";
  }
  return "?";
}

namespace {
constexpr const char* kLog = "planning";
constexpr double kNsPerS = 1e9;
}  // namespace

Planner::Planner(PlannerParams params, VehicleParams vehicle)
    : params_(std::move(params)),
      vehicle_(std::move(vehicle)),
      speed_(params_.speed, vehicle_, static_cast<std::size_t>(params_.expansion.max_expansions) + 1),
      guard_(vehicle_, params_.guard) {
  vehicle_.validate();
  params_.validate(vehicle_);
  const std::size_t n = static_cast<std::size_t>(params_.expansion.max_expansions) + 1;
  path_.reserve(params_.expansion.max_expansions);
  path_costs_.reserve(n);
  out_.path_cells.reserve(n);
  out_.path_base.reserve(n);
  out_.path_arc_m.reserve(n);
  reset();
}

void Planner::reset() {
  stopped_ = true;
  last_stop_ = StopReason::startup;
  clear_frames_ = 0;
  last_steering_rad_ = 0.0;
}

void Planner::set_detail(const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  std::vsnprintf(out_.stop_detail.data(), out_.stop_detail.size(), fmt, args);
  va_end(args);
}

void Planner::stop_output(StopReason reason, double measured_speed_mps, double decel_mps2) {
  out_.stop = true;
  out_.stop_reason = reason;
  out_.stop_reason_text = to_string(reason);
  out_.speed_mps = 0.0;
  // A controlled stop at the planning deceleration unless told otherwise (<= the vehicle's max_decel); a kart
  // already standing still is not asked to brake; an unknown speed gets the deceleration all the same.
  const double decel =
      decel_mps2 > 0.0 ? std::min(decel_mps2, vehicle_.max_decel_mps2) : params_.speed.decel_mps2;
  out_.accel_mps2 = (std::isfinite(measured_speed_mps) && measured_speed_mps <= 0.0) ? 0.0 : -decel;
  ++out_.diag.stop_frames;
  stopped_ = true;
  speed_.reset();
  if (reason != StopReason::resuming && reason != StopReason::startup) last_stop_ = reason;
}

const PlanOutput& Planner::stop(StopReason reason, double measured_speed_mps, double decel_mps2) {
  clear_frames_ = 0;
  out_.diag.clear_frames = 0;
  stop_output(reason, measured_speed_mps, decel_mps2);
  return out_;
}

const PlanOutput& Planner::reject(StopReason reason, double measured_speed_mps) {
  ++out_.diag.rejected_frames;
  return stop(reason, measured_speed_mps);
}

bool Planner::validate_input(const CostGrid& grid, const VehicleStateInput& state, std::int64_t now_ns) {
  const std::uint64_t expected =
      (grid.rows > 0 && grid.cols > 0) ? std::uint64_t(grid.rows) * std::uint64_t(grid.cols) : 0;
  if (expected == 0 || expected != grid.cost.size()) {
    set_detail("grid %d x %d (rows x cols) does not match its %zu cells", grid.rows, grid.cols, grid.cost.size());
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "rejected grid seq %u: %s", grid.seq, out_.stop_detail.data());
    reject(StopReason::grid_malformed, state.speed_mps);
    return false;
  }
  if (!std::isfinite(grid.resolution_m) || grid.resolution_m <= 0.0 || !std::isfinite(grid.origin_x_m) ||
      !std::isfinite(grid.origin_y_m)) {
    set_detail("grid resolution %g m / origin (%g, %g) m not finite and positive", grid.resolution_m,
               grid.origin_x_m, grid.origin_y_m);
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "rejected grid seq %u: %s", grid.seq, out_.stop_detail.data());
    reject(StopReason::grid_malformed, state.speed_mps);
    return false;
  }
  const double grid_age_s = double(now_ns - grid.stamp_ns) / kNsPerS;
  out_.diag.grid_age_s = grid_age_s;
  if (grid.stamp_ns <= 0 || grid_age_s > params_.max_grid_age_s || grid_age_s < -params_.max_clock_skew_s) {
    set_detail("grid stamp %lld ns is %.3f s old (accepted: -%.3f .. %.3f s)", static_cast<long long>(grid.stamp_ns),
               grid_age_s, params_.max_clock_skew_s, params_.max_grid_age_s);
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "rejected grid seq %u: %s", grid.seq, out_.stop_detail.data());
    reject(StopReason::grid_stale, state.speed_mps);
    return false;
  }
  if (!std::isfinite(state.speed_mps) || !std::isfinite(state.steering_rad)) {
    set_detail("vehicle state speed %g m/s, steering %g rad not finite", state.speed_mps, state.steering_rad);
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "rejected frame: %s", out_.stop_detail.data());
    reject(StopReason::state_invalid, std::numeric_limits<double>::quiet_NaN());
    return false;
  }
  const double state_age_s = double(now_ns - state.stamp_ns) / kNsPerS;
  if (state.stamp_ns <= 0 || state_age_s > params_.max_state_age_s || state_age_s < -params_.max_clock_skew_s) {
    set_detail("vehicle state is %.3f s old (accepted: -%.3f .. %.3f s)", state_age_s, params_.max_clock_skew_s,
               params_.max_state_age_s);
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "rejected frame: %s", out_.stop_detail.data());
    reject(StopReason::state_stale, state.speed_mps);
    return false;
  }
  return true;
}

void Planner::scan_forward_region(const CostGrid& grid, Cell start) {
  const int r0 = start.row + 1;
  const int r1 = std::min(grid.rows - 1, start.row + params_.expansion.max_expansions);
  const int half = static_cast<int>(std::lround(params_.safety.forward_region_half_width_m / grid.resolution_m));
  const int c0 = std::max(0, start.col - half);
  const int c1 = std::min(grid.cols - 1, start.col + half);
  long total = 0, unknown = 0, bad = 0;
  for (int r = r0; r <= r1; ++r) {
    const std::int8_t* row = grid.cost.data() + std::size_t(r) * grid.cols;
    for (int c = c0; c <= c1; ++c) {
      const std::int8_t v = row[c];
      unknown += (v < 0 || v > 100);
      bad += (v < -1 || v > 100);
    }
    total += c1 - c0 + 1;
  }
  out_.diag.unknown_fraction = total > 0 ? double(unknown) / double(total) : 1.0;
  out_.diag.out_of_range_cells = static_cast<int>(bad);
  // Is any track boundary in view at all? Every other cell of the whole grid is enough to find a blurred cone.
  int max_cost = 0;
  for (int r = 0; r < grid.rows && max_cost < 100; r += 2) {
    const std::int8_t* row = grid.cost.data() + std::size_t(r) * grid.cols;
    for (int c = 0; c < grid.cols; c += 2) max_cost = std::max<int>(max_cost, row[c] <= 100 ? row[c] : 0);
  }
  out_.diag.max_cost = max_cost;
}

void Planner::fill_path(const CostGrid& grid) {
  double arc = 0.0;
  for (std::size_t i = 0; i < path_.cells.size(); ++i) {
    const Cell& c = path_.cells[i];
    const control::PathPoint p{grid.cell_x_m(c.row), grid.cell_y_m(c.col)};
    if (i == 0) {
      arc = std::hypot(p.x_m, p.y_m);
    } else {
      const control::PathPoint& q = out_.path_base.back();
      arc += std::hypot(p.x_m - q.x_m, p.y_m - q.y_m);
    }
    out_.path_cells.push_back(c);
    out_.path_base.push_back(p);
    out_.path_arc_m.push_back(arc);
    path_costs_.push_back(path_.costs[i]);
  }
  out_.goal_cell = path_.goal;
  out_.goal_base = control::PathPoint{path_.goal_x_m, path_.goal_y_m};
  out_.has_path = !path_.cells.empty();
}

void Planner::begin_frame(const CostGrid& grid) {
  PlanDiagnostics& d = out_.diag;
  ++d.frames;
  d.expansions = 0;
  d.reached_grid_edge = false;
  d.ties_equal_deviation = 0;
  d.unknown_fraction = 0.0;
  d.out_of_range_cells = 0;
  d.blocked_index = -1;
  d.blocked_arc_m = 0.0;
  d.stopping_distance_m = 0.0;
  d.grid_age_s = 0.0;
  d.lookahead_m = 0.0;
  d.target_index = -1;
  d.curvature_1pm = 0.0;
  d.steering_saturated = false;
  d.max_abs_path_curvature_1pm = 0.0;
  d.confirmed_arc_m = 0.0;
  d.corridor_confirmed = true;
  d.guard_hit = false;
  d.guard_steered = false;
  d.guard_free_m = 0.0;
  out_.stop_detail[0] = '\0';
  out_.grid_stamp_ns = grid.stamp_ns;
  out_.grid_seq = grid.seq;
  out_.has_path = false;
  out_.path_cells.clear();
  out_.path_base.clear();
  out_.path_arc_m.clear();
  path_costs_.clear();
  // Nothing below is derived from a rejected frame: the steering is held, the speed goes to zero.
  out_.steering_rad = last_steering_rad_;
}

bool Planner::find_start(const CostGrid& grid, double v_meas, Cell& start) {
  start = params_.start_cell == StartCell::grid_centre ? Cell{grid.rows / 2, grid.cols / 2}
                                                       : Cell{grid.row_of(0.0), grid.col_of(0.0)};
  if (grid.inside(start.row, start.col)) return true;
  set_detail("start cell (%d, %d) outside the %d x %d grid", start.row, start.col, grid.rows, grid.cols);
  KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "rejected grid seq %u: %s", grid.seq, out_.stop_detail.data());
  reject(StopReason::grid_malformed, v_meas);
  return false;
}

void Planner::expand(const CostGrid& grid, Cell start) {
  PlanDiagnostics& d = out_.diag;
  scan_forward_region(grid, start);
  if (d.out_of_range_cells > 0) {
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "grid seq %u: %d cells outside -1..100 ahead, treated as unknown",
                          grid.seq, d.out_of_range_cells);
  }
  // The path is planned on every well-formed grid (viewers see it); a command only comes from a clear one.
  if (params_.expansion.follow_turns) turning_expansion_plan(grid, start, params_.expansion, path_);
  else expansion_plan(grid, start, +1, params_.expansion, path_);
  d.expansions = path_.steps;
  d.reached_grid_edge = path_.reached_grid_edge;
  d.ties_equal_deviation = path_.ties_equal_deviation;
  fill_path(grid);
}

// Quality of the grid.
StopReason Planner::grid_quality(const CostGrid& grid) {
  const PlanDiagnostics& d = out_.diag;
  if (grid.quality != GridQuality::ok && grid.quality != GridQuality::empty &&
      grid.quality != GridQuality::degraded) {
    set_detail("grid seq %u has an unknown quality value %d", grid.seq, static_cast<int>(grid.quality));
    return StopReason::grid_malformed;
  }
  if (!params_.safety.grid_checks) return StopReason::none;  // the paper plans on whatever grid comes
  if (grid.quality == GridQuality::empty) {
    set_detail("grid seq %u has quality 'empty'", grid.seq);
    return StopReason::grid_empty;
  }
  if (grid.quality == GridQuality::degraded) {
    set_detail("grid seq %u has quality 'degraded'", grid.seq);
    return StopReason::grid_degraded;
  }
  if (d.unknown_fraction > params_.safety.max_unknown_fraction) {
    set_detail("%.0f %% of the forward region unknown (limit %.0f %%)", 100.0 * d.unknown_fraction,
               100.0 * params_.safety.max_unknown_fraction);
    return StopReason::grid_unknown;
  }
  if (d.max_cost < params_.safety.min_boundary_cost) {
    // A track is bounded by cones: a grid without any is a kart that has lost the track, not a free road.
    set_detail("no track boundary in view (highest cost %d, needs %d)", d.max_cost, params_.safety.min_boundary_cost);
    return StopReason::no_boundary;
  }
  return StopReason::none;
}

// Dead end: the first blocked cell on the path against the stopping distance.
Planner::Clearance Planner::check_clearance(double v_meas) {
  PlanDiagnostics& d = out_.diag;
  Clearance ahead;
  ahead.front_m = vehicle_.length_m - vehicle_.rear_overhang_m;
  // The kart keeps its speed for the controller's response time before the deceleration bites.
  ahead.response_s = vehicle_.speed_lag_s + vehicle_.actuation_delay_s;
  d.stopping_distance_m = v_meas * ahead.response_s + v_meas * v_meas / (2.0 * params_.speed.decel_mps2) +
                          ahead.front_m + params_.safety.stop_margin_m;
  ahead.usable = out_.path_base.size();
  // Without the dead-end stop (the paper) nothing on the path counts as blocked: the kart drives on.
  for (std::size_t i = 0; params_.safety.dead_end_stop && i < path_costs_.size(); ++i) {
    if (path_costs_[i] >= params_.safety.blocked_cost_threshold) {
      d.blocked_index = static_cast<int>(i);
      d.blocked_arc_m = out_.path_arc_m[i];
      ahead.usable = i;
      break;
    }
  }
  ahead.blocked = d.blocked_index >= 0;
  ahead.dead_end = ahead.blocked && d.blocked_arc_m <= d.stopping_distance_m;
  ahead.clear = !ahead.blocked || d.blocked_arc_m > d.stopping_distance_m + params_.safety.resume_margin_m;
  return ahead;
}

GuardResult Planner::steer(const CostGrid& grid, const Clearance& ahead, double v_meas, double steering_meas) {
  PlanDiagnostics& d = out_.diag;
  const std::size_t usable = ahead.usable;
  double steering = last_steering_rad_;
  if (usable > 0) {
    const control::PursuitCommand pc =
        control::pure_pursuit(std::span<const control::PathPoint>(out_.path_base.data(), usable), v_meas,
                              params_.pure_pursuit, vehicle_.wheelbase_m, vehicle_.max_steering_rad);
    steering = pc.steering_rad;
    d.lookahead_m = pc.lookahead_m;
    d.target_index = pc.target_index;
    d.curvature_1pm = pc.curvature_1pm;
    d.steering_saturated = pc.saturated;
  }
  // The body along the steering's arc: where the pursuit's arc would take it onto a cone, the nearest angle that
  // does not, and a speed that stops short of what remains in the way (FootprintGuard).
  GuardResult guard;
  if (params_.guard.enabled && usable > 0) {
    const double needed = v_meas * ahead.response_s + v_meas * v_meas / (2.0 * params_.speed.decel_mps2) +
                          params_.guard.stop_margin_m;
    guard = guard_.check(grid, steering, {steering_meas, last_steering_rad_}, v_meas, d.lookahead_m, needed,
                         vehicle_.max_lat_accel_mps2 * params_.speed.lat_accel_margin);
    d.guard_hit = guard.hit;
    d.guard_steered = guard.steered;
    d.guard_free_m = guard.free_m;
    if (guard.steered) {
      steering = guard.steering_rad;
      d.curvature_1pm = std::tan(steering) / vehicle_.wheelbase_m;
      ++d.guard_steered_frames;
    }
  }
  out_.steering_rad = steering;
  last_steering_rad_ = steering;
  return guard;
}

const PlanOutput& Planner::stop_at_dead_end(const Clearance& ahead, double v_meas) {
  const PlanDiagnostics& d = out_.diag;
  set_detail("path blocked (cost >= %d) %.2f m ahead, stopping distance %.2f m", params_.safety.blocked_cost_threshold,
             d.blocked_arc_m, d.stopping_distance_m);
  KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "stop: %s", out_.stop_detail.data());
  // Brakes for the room that is left (the front stop_margin_m short of the blocked cell, after the response).
  const double room = d.blocked_arc_m - ahead.front_m - params_.safety.stop_margin_m - v_meas * ahead.response_s;
  const double needed = room > 0.0 ? v_meas * v_meas / (2.0 * room) : vehicle_.max_decel_mps2;
  return stop(StopReason::dead_end, v_meas, std::max(needed, params_.speed.decel_mps2));
}

bool Planner::resume(bool clear, double v_meas) {
  PlanDiagnostics& d = out_.diag;
  clear_frames_ = clear ? clear_frames_ + 1 : 0;
  d.clear_frames = clear_frames_;
  if (!stopped_) return true;
  if (clear_frames_ < params_.safety.resume_clear_frames) {
    const StopReason waiting = last_stop_ == StopReason::startup ? StopReason::startup : StopReason::resuming;
    if (clear) {
      set_detail("clear frame %d of %d after '%s'", clear_frames_, params_.safety.resume_clear_frames,
                 to_string(last_stop_));
    } else {
      set_detail("not clear yet after '%s': blocked %.2f m ahead, needs more than %.2f m", to_string(last_stop_),
                 d.blocked_arc_m, d.stopping_distance_m + params_.safety.resume_margin_m);
    }
    stop_output(waiting, v_meas);
    return false;
  }
  KART_LOG_INFO(kLog, "driving again after '%s' (%d clear frames)", to_string(last_stop_), clear_frames_);
  stopped_ = false;
  return true;
}

const PlanOutput& Planner::drive(const CostGrid& grid, const Clearance& ahead, const GuardResult& guard,
                                 double v_meas) {
  PlanDiagnostics& d = out_.diag;
  const std::size_t usable = ahead.usable;
  // Speed from the path up to the first blocked cell (what lies beyond a wall means nothing), with the stop
  // point the kart's front must stay short of.
  control::SpeedLimits limits;
  // Up to the pursuit's lookahead the kart drives the pursuit's arc, not the path's first metres.
  limits.near_arc_m = d.lookahead_m;
  limits.near_curvature_1pm = d.curvature_1pm;
  // Before a blocked cell the kart plans to stand still resume_margin_m shorter than the dead-end stop allows, so
  // that a frame stays clear while it slows for a block it has seen: its measured speed trails the command by the
  // controller's lag, and without the margin every frame of slowing for a wall ahead (the far side of a corner
  // whose continuation is not seen yet) ended just inside the stopping distance, in a dead-end stop and 0.3 s of
  // braking before it could drive again. Only a block that comes closer than planned stops it.
  if (ahead.blocked)
    limits.stop_by_arc_m =
        d.blocked_arc_m - ahead.front_m - params_.safety.stop_margin_m - params_.safety.resume_margin_m;
  if (guard.hit) {
    limits.stop_by_arc_m = std::min(limits.stop_by_arc_m, guard.free_m - params_.guard.stop_margin_m);
    if (guard.free_m <= params_.guard.stop_margin_m)
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog,
                            "footprint guard: the body touches an obstacle or a boundary within %.2f m on every "
                            "arc it may steer; holding until one clears",
                            guard.free_m);
  }
  // Fast mode never outruns what it sees: it can always stop its front short of the end of the seen path, by the
  // same rule as before a blocked cell, so a wall that comes into view at the horizon is no emergency.
  if (params_.speed.mode == control::SpeedMode::fast && params_.speed.brake_for_horizon && usable > 0)
    limits.stop_by_arc_m = std::min(limits.stop_by_arc_m,
                                    out_.path_arc_m[usable - 1] - ahead.front_m - params_.safety.stop_margin_m);
  // Nor what it has not confirmed: it can stop short of the first point where one side shows no boundary.
  if (params_.confirm.enabled && usable > 0) {
    const ConfirmResult cr =
        confirm_corridor(grid, std::span<const control::PathPoint>(out_.path_base.data(), usable),
                         std::span<const double>(out_.path_arc_m.data(), usable), params_.confirm);
    d.confirmed_arc_m = cr.confirmed_arc_m;
    d.corridor_confirmed = cr.all_confirmed;
    if (!cr.all_confirmed)
      limits.stop_by_arc_m =
          std::min(limits.stop_by_arc_m, cr.confirmed_arc_m - ahead.front_m - params_.safety.stop_margin_m);
  }
  const control::PathView view{std::span<const control::PathPoint>(out_.path_base.data(), usable),
                               std::span<const double>(out_.path_arc_m.data(), usable),
                               std::span<const int>(path_costs_.data(), usable)};
  const control::SpeedCommand sc = speed_.compute(view, v_meas, limits);
  d.max_abs_path_curvature_1pm = sc.max_abs_curvature_1pm;
  out_.stop = false;
  out_.stop_reason = StopReason::none;
  out_.stop_reason_text = to_string(StopReason::none);
  out_.speed_mps = sc.speed_mps;
  out_.accel_mps2 = sc.accel_mps2;
  return out_;
}

const PlanOutput& Planner::step(const CostGrid& grid, const VehicleStateInput& state, std::int64_t now_ns) {
  begin_frame(grid);
  // Input checks: a frame that fails one is answered with a stop, and nothing is derived from it.
  if (!validate_input(grid, state, now_ns)) return out_;
  const double v_meas = std::max(0.0, state.speed_mps);
  Cell start;
  if (!find_start(grid, v_meas, start)) return out_;

  // The path, then what stops the kart: the quality of the grid, a blocked cell within the stopping distance (its
  // diagnostics are filled on every well-formed grid, a quality stop too).
  expand(grid, start);
  const StopReason quality_stop = grid_quality(grid);
  const Clearance ahead = check_clearance(v_meas);
  if (quality_stop != StopReason::none) {
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "stop: %s", out_.stop_detail.data());
    return stop(quality_stop, v_meas);
  }
  // Steering: pure pursuit on the path up to the first blocked cell (never towards a goal beyond a wall), and the
  // kart's body along its arc.
  const GuardResult guard = steer(grid, ahead, v_meas, state.steering_rad);
  if (ahead.dead_end) return stop_at_dead_end(ahead, v_meas);
  if (!resume(ahead.clear, v_meas)) return out_;
  return drive(grid, ahead, guard, v_meas);
}

}  // namespace kart::planning
