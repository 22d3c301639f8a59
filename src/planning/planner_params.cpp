#include "kart/planning/planner_params.hpp"

#include <cmath>

namespace kart::planning {

const char* to_string(StartCell start) { return start == StartCell::grid_centre ? "grid_centre" : "base_origin"; }

void SafetyParams::validate() const {
  const std::string w = "planner.safety";
  config::require_that(blocked_cost_threshold >= 1 && blocked_cost_threshold <= 100, w, "blocked_cost_threshold",
                       "must be in [1, 100]");
  config::require_that(std::isfinite(stop_margin_m) && stop_margin_m >= 0.0 && stop_margin_m <= 10.0, w,
                       "stop_margin_m", "must be in [0, 10] m");
  config::require_that(std::isfinite(resume_margin_m) && resume_margin_m >= 0.0 && resume_margin_m <= 10.0, w,
                       "resume_margin_m", "must be in [0, 10] m");
  config::require_that(resume_clear_frames >= 1 && resume_clear_frames <= 100, w, "resume_clear_frames",
                       "must be in [1, 100] frames");
  config::require_that(min_boundary_cost >= 0 && min_boundary_cost <= 100, w, "min_boundary_cost", "must be in [0, 100]");
  config::require_that(std::isfinite(max_unknown_fraction) && max_unknown_fraction >= 0.0 &&
                           max_unknown_fraction <= 1.0,
                       w, "max_unknown_fraction", "must be in [0, 1]");
  config::require_that(std::isfinite(forward_region_half_width_m) && forward_region_half_width_m >= 0.0 &&
                           forward_region_half_width_m <= 50.0,
                       w, "forward_region_half_width_m", "must be in [0, 50] m");
}

void PlannerParams::validate(const VehicleParams& vehicle) const {
  expansion.validate();
  pure_pursuit.validate();
  speed.validate(vehicle);
  safety.validate();
  confirm.validate();
  guard.validate();
  const std::string w = "planner";
  config::require_that(std::isfinite(max_grid_age_s) && max_grid_age_s > 0.0 && max_grid_age_s <= 5.0, w,
                       "max_grid_age_s", "must be in (0, 5] s");
  config::require_that(std::isfinite(max_state_age_s) && max_state_age_s > 0.0 && max_state_age_s <= 5.0, w,
                       "max_state_age_s", "must be in (0, 5] s");
  config::require_that(std::isfinite(max_clock_skew_s) && max_clock_skew_s >= 0.0 && max_clock_skew_s <= 1.0, w,
                       "max_clock_skew_s", "must be in [0, 1] s");
}

PlannerParams load_planner(config::Reader& r, const VehicleParams& vehicle) {
  PlannerParams p;
  std::string start = to_string(p.start_cell);
  r.get("start_cell", start);
  if (start == "grid_centre") p.start_cell = StartCell::grid_centre;
  else if (start == "base_origin") p.start_cell = StartCell::base_origin;
  else r.fail("start_cell", "must be 'grid_centre' or 'base_origin', got '" + start + "'");
  r.get("max_grid_age_s", p.max_grid_age_s);
  r.get("max_state_age_s", p.max_state_age_s);
  r.get("max_clock_skew_s", p.max_clock_skew_s);
  {
    config::Reader c = r.child("expansion");
    p.expansion = load_expansion(c);
  }
  {
    config::Reader c = r.child("pure_pursuit");
    p.pure_pursuit = control::load_pure_pursuit(c);
  }
  {
    config::Reader c = r.child("speed");
    p.speed = control::load_speed(c);
  }
  {
    config::Reader c = r.child("safety");
    c.get("blocked_cost_threshold", p.safety.blocked_cost_threshold);
    c.get("stop_margin_m", p.safety.stop_margin_m);
    c.get("resume_margin_m", p.safety.resume_margin_m);
    c.get("resume_clear_frames", p.safety.resume_clear_frames);
    c.get("max_unknown_fraction", p.safety.max_unknown_fraction);
    c.get("min_boundary_cost", p.safety.min_boundary_cost);
    c.get("forward_region_half_width_m", p.safety.forward_region_half_width_m);
    c.finish();
  }
  if (r.has("confirm")) {
    config::Reader c = r.child("confirm");
    c.get("enabled", p.confirm.enabled);
    c.get("evidence_cost", p.confirm.evidence_cost);
    c.get("along_m", p.confirm.along_m);
    c.get("lateral_m", p.confirm.lateral_m);
    c.get("min_lateral_m", p.confirm.min_lateral_m);
    c.get("station_step_m", p.confirm.station_step_m);
    c.get("start_arc_m", p.confirm.start_arc_m);
    c.finish();
  }
  if (r.has("footprint_guard")) {
    config::Reader c = r.child("footprint_guard");
    c.get("enabled", p.guard.enabled);
    c.get("obstacle_cost", p.guard.obstacle_cost);
    c.get("clearance_m", p.guard.clearance_m);
    c.get("step_m", p.guard.step_m);
    c.get("min_horizon_m", p.guard.min_horizon_m);
    c.get("steering_candidates", p.guard.steering_candidates);
    c.get("max_deviation_rad", p.guard.max_deviation_rad);
    c.get("stop_margin_m", p.guard.stop_margin_m);
    c.get("steering_dynamics", p.guard.steering_dynamics);
    c.get("min_dynamics_speed_mps", p.guard.min_dynamics_speed_mps);
    c.finish();
  }
  r.finish();
  p.validate(vehicle);
  return p;
}

PlannerParams load_planner_file(const std::string& path, const VehicleParams& vehicle) {
  config::Reader root = config::Reader::from_file(path);
  config::Reader r = root.section("planner");
  PlannerParams p = load_planner(r, vehicle);
  root.finish();
  return p;
}

void PlannerParams::apply(const method::Method& m) {
  using method::Addition;
  if (m.fast) {
    speed.mode = control::SpeedMode::fast;
    return;
  }
  if (!m.has(Addition::turning_expansion)) expansion.follow_turns = false;
  if (!m.has(Addition::speed_lookahead)) pure_pursuit.mode = control::LookaheadMode::goal;
  speed.mode = m.has(Addition::speed_policy) ? control::SpeedMode::fast : control::SpeedMode::paper;
  if (!m.has(Addition::dead_end_stop)) safety.dead_end_stop = false;
  if (!m.has(Addition::grid_checks)) safety.grid_checks = false;
  if (!m.has(Addition::confirmed_corridor)) confirm.enabled = false;
  if (!m.has(Addition::footprint_guard)) guard.enabled = false;
}

}  // namespace kart::planning
