#include "kart/planning/footprint_guard.hpp"

#include <algorithm>
#include <cmath>

#include "kart/common/config.hpp"

namespace kart::planning {

void FootprintGuardParams::validate() const {
  const std::string w = "planner.footprint_guard";
  config::require_that(obstacle_cost >= 1 && obstacle_cost <= 100, w, "obstacle_cost", "must be in [1, 100]");
  config::require_that(clearance_m >= 0.0 && clearance_m <= 1.0, w, "clearance_m", "must be in [0, 1] m");
  config::require_that(step_m >= 0.02 && step_m <= 0.5, w, "step_m", "must be in [0.02, 0.5] m");
  config::require_that(min_horizon_m >= 0.0 && min_horizon_m <= 20.0, w, "min_horizon_m", "must be in [0, 20] m");
  config::require_that(steering_candidates >= 3 && steering_candidates <= 101 && steering_candidates % 2 == 1, w,
                       "steering_candidates", "must be odd, in [3, 101]");
  config::require_that(max_deviation_rad >= 0.0 && max_deviation_rad <= 1.0, w, "max_deviation_rad",
                       "must be in [0, 1] rad");
  config::require_that(stop_margin_m >= 0.0 && stop_margin_m <= 2.0, w, "stop_margin_m", "must be in [0, 2] m");
  config::require_that(min_dynamics_speed_mps >= 0.1 && min_dynamics_speed_mps <= 5.0, w, "min_dynamics_speed_mps",
                       "must be in [0.1, 5] m/s");
}

FootprintGuard::FootprintGuard(const VehicleParams& vehicle, const FootprintGuardParams& params)
    : vehicle_(vehicle), params_(params) {
  params_.validate();
  x_min_ = -vehicle.rear_overhang_m - params.clearance_m;
  x_max_ = vehicle.length_m - vehicle.rear_overhang_m + params.clearance_m;
  half_width_ = vehicle.width_m / 2.0 + params.clearance_m;
  // The outline, corners included, at most step_m apart.
  const auto edge = [&](double x0, double y0, double x1, double y1) {
    const int n = std::max(1, static_cast<int>(std::ceil(std::hypot(x1 - x0, y1 - y0) / params.step_m)));
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / n;
      outline_x_.push_back(x0 + t * (x1 - x0));
      outline_y_.push_back(y0 + t * (y1 - y0));
    }
  };
  edge(x_max_, half_width_, x_max_, -half_width_);  // the front first: it meets things first
  edge(x_max_, -half_width_, x_min_, -half_width_);
  edge(x_min_, -half_width_, x_min_, half_width_);
  edge(x_min_, half_width_, x_max_, half_width_);
}

bool FootprintGuard::touches(const CostGrid& grid, double px, double py, double th) const {
  const double c = std::cos(th), sn = std::sin(th);
  const double half = 0.5 * grid.resolution_m;
  for (std::size_t i = 0; i < outline_x_.size(); ++i) {
    const double x = px + outline_x_[i] * c - outline_y_[i] * sn;
    const double y = py + outline_x_[i] * sn + outline_y_[i] * c;
    const int row = grid.row_of(x), col = grid.col_of(y);
    if (!grid.inside(row, col)) continue;
    // A cell the body covers where it stands (its centre within half a cell of the body): the same cell, not a
    // new one, however slightly the outline has turned.
    const double cx = grid.cell_x_m(row), cy = grid.cell_y_m(col);
    if (cx >= x_min_ - half && cx <= x_max_ + half && std::fabs(cy) <= half_width_ + half) continue;
    if (grid.at(row, col) >= params_.obstacle_cost) return true;
  }
  return false;
}

double FootprintGuard::free_travel(const CostGrid& grid, double steering_rad, double horizon_m) const {
  const double curvature = std::tan(steering_rad) / vehicle_.wheelbase_m;
  const double eps = 1e-9;
  for (double s = params_.step_m; s <= horizon_m + eps; s += params_.step_m) {
    // The rear axle's pose after s along the circle (a straight line for a zero angle).
    const double th = curvature * s;
    const double px = std::fabs(curvature) < 1e-9 ? s : std::sin(th) / curvature;
    const double py = std::fabs(curvature) < 1e-9 ? 0.0 : (1.0 - std::cos(th)) / curvature;
    if (touches(grid, px, py, th)) return std::max(0.0, s - params_.step_m);
  }
  return horizon_m;
}

double FootprintGuard::free_travel(const CostGrid& grid, Wheels wheels, double target_rad, double speed_mps,
                                   double horizon_m) const {
  if (!params_.steering_dynamics) return free_travel(grid, target_rad, horizon_m);
  const double max_steer = vehicle_.max_steering_rad;
  const double target = std::clamp(target_rad, -max_steer, max_steer);
  const double in_effect = std::clamp(wheels.commanded_rad, -max_steer, max_steer);
  double delta = std::clamp(wheels.measured_rad, -max_steer, max_steer);
  const double ds = params_.step_m;
  const double dt = ds / std::max(speed_mps, params_.min_dynamics_speed_mps);
  const double max_ddelta = vehicle_.max_steering_rate_radps * dt;
  const double decay = vehicle_.steering_lag_s > 0.0 ? std::exp(-dt / vehicle_.steering_lag_s) : 0.0;
  const double eps = 1e-9;
  double px = 0.0, py = 0.0, th = 0.0, t = 0.0;
  for (double s = ds; s <= horizon_m + eps; s += ds) {
    // The wheels over this step (the same first-order lag and rate limit as the simulated kart's), then the rear
    // axle along the arc of the step's mean angle.
    const double before = delta;
    const double towards = t + 0.5 * dt >= vehicle_.actuation_delay_s ? target : in_effect;
    const double lagged = towards + (delta - towards) * decay;
    delta += std::clamp(lagged - delta, -max_ddelta, max_ddelta);
    t += dt;
    const double k = std::tan(0.5 * (before + delta)) / vehicle_.wheelbase_m;
    const double dth = k * ds;
    const double chord = std::fabs(dth) < 1e-9 ? ds : 2.0 * std::sin(0.5 * dth) / k;
    px += chord * std::cos(th + 0.5 * dth);
    py += chord * std::sin(th + 0.5 * dth);
    th += dth;
    if (touches(grid, px, py, th)) return std::max(0.0, s - ds);
  }
  return horizon_m;
}

GuardResult FootprintGuard::check(const CostGrid& grid, double pursuit_steering_rad, Wheels wheels, double speed_mps,
                                  double horizon_m, double needed_m, double max_lat_accel_mps2) const {
  GuardResult r;
  r.steering_rad = pursuit_steering_rad;
  const double horizon = std::max(horizon_m, params_.min_horizon_m);
  r.pursuit_free_m = free_travel(grid, wheels, pursuit_steering_rad, speed_mps, horizon);
  r.free_m = r.pursuit_free_m;
  if (r.pursuit_free_m >= horizon) return r;
  r.hit = true;
  // The angle nearest the pursuit's whose arc is free for the whole horizon; else the nearest with room to stop;
  // else the one with the most room.
  const double need = std::min(horizon, std::max(needed_m, params_.step_m));
  const double v2 = speed_mps * speed_mps;
  const double max_steer = vehicle_.max_steering_rad;
  const int n = params_.steering_candidates;
  double clear_angle = 0.0, clear_dev = 1e9, room_angle = 0.0, room_dev = 1e9, room_free = 0.0;
  double most = r.pursuit_free_m, most_angle = pursuit_steering_rad, most_dev = 0.0;
  for (int k = 0; k < n; ++k) {
    const double delta = -max_steer + 2.0 * max_steer * k / (n - 1);
    // Within the grip: an angle the kart cannot take at this speed is no way out.
    if (v2 * std::fabs(std::tan(delta)) / vehicle_.wheelbase_m > max_lat_accel_mps2) continue;
    const double dev = std::fabs(delta - pursuit_steering_rad);
    if (dev > params_.max_deviation_rad) continue;
    const double free = free_travel(grid, wheels, delta, speed_mps, horizon);
    if (free >= horizon && dev < clear_dev) clear_angle = delta, clear_dev = dev;
    if (free >= need && dev < room_dev) room_angle = delta, room_dev = dev, room_free = free;
    if (free > most + 1e-9 || (std::fabs(free - most) <= 1e-9 && dev < most_dev))
      most = free, most_angle = delta, most_dev = dev;
  }
  if (clear_dev < 1e9) {
    r.steering_rad = clear_angle;
    r.free_m = horizon;
  } else if (r.pursuit_free_m >= need) {
    return r;  // room to stop on the pursuit's own arc, and no clear way: the speed sees to the rest
  } else if (room_dev < 1e9) {
    r.steering_rad = room_angle;
    r.free_m = room_free;
  } else {
    r.steering_rad = most_angle;
    r.free_m = most;
  }
  r.steered = r.steering_rad != pursuit_steering_rad;
  return r;
}

}  // namespace kart::planning
