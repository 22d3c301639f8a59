#include "kart/control/pure_pursuit.hpp"

#include <algorithm>
#include <cmath>

namespace kart::control {

void PurePursuitParams::validate() const {
  const std::string w = "planner.pure_pursuit";
  config::require_that(std::isfinite(lookahead_gain_s) && lookahead_gain_s >= 0.0 && lookahead_gain_s <= 5.0, w,
                       "lookahead_gain_s", "must be in [0, 5] s");
  config::require_that(std::isfinite(min_lookahead_m) && min_lookahead_m > 0.0, w, "min_lookahead_m",
                       "must be positive");
  config::require_that(std::isfinite(max_lookahead_m) && max_lookahead_m >= min_lookahead_m, w, "max_lookahead_m",
                       "must be at least min_lookahead_m");
}

const char* to_string(LookaheadMode mode) {
  return mode == LookaheadMode::goal ? "goal" : "speed_scheduled";
}

PurePursuitParams load_pure_pursuit(config::Reader& r) {
  PurePursuitParams p;
  std::string mode = to_string(p.mode);
  r.get("lookahead", mode);
  if (mode == "goal") p.mode = LookaheadMode::goal;
  else if (mode == "speed_scheduled") p.mode = LookaheadMode::speed_scheduled;
  else r.fail("lookahead", "must be 'goal' or 'speed_scheduled', got '" + mode + "'");
  r.get("lookahead_gain_s", p.lookahead_gain_s);
  r.get("min_lookahead_m", p.min_lookahead_m);
  r.get("max_lookahead_m", p.max_lookahead_m);
  r.finish();
  p.validate();
  return p;
}

double pure_pursuit_curvature(double x_m, double y_m) {
  const double l2 = x_m * x_m + y_m * y_m;
  if (!(l2 > 1e-12)) return 0.0;
  return 2.0 * y_m / l2;
}

double steering_from_curvature(double curvature_1pm, double wheelbase_m, double max_steering_rad, bool* saturated) {
  const double raw = std::atan(wheelbase_m * curvature_1pm);
  const double out = std::clamp(raw, -max_steering_rad, max_steering_rad);
  if (saturated) *saturated = out != raw;
  return out;
}

double scheduled_lookahead_m(const PurePursuitParams& params, double speed_mps) {
  const double v = std::isfinite(speed_mps) ? std::abs(speed_mps) : 0.0;
  return std::clamp(params.lookahead_gain_s * v, params.min_lookahead_m, params.max_lookahead_m);
}

int select_pursuit_point(std::span<const PathPoint> points, double lookahead_m) {
  if (points.empty()) return -1;
  const double l2 = lookahead_m * lookahead_m;
  std::size_t farthest = 0;
  double farthest_d2 = -1.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d2 = points[i].x_m * points[i].x_m + points[i].y_m * points[i].y_m;
    if (d2 >= l2) return static_cast<int>(i);
    if (d2 > farthest_d2) farthest = i, farthest_d2 = d2;
  }
  return static_cast<int>(farthest);
}

PursuitCommand pure_pursuit(std::span<const PathPoint> points, double speed_mps, const PurePursuitParams& params,
                            double wheelbase_m, double max_steering_rad) {
  PursuitCommand c;
  if (points.empty()) return c;
  c.target_index = params.mode == LookaheadMode::goal
                       ? static_cast<int>(points.size()) - 1
                       : select_pursuit_point(points, scheduled_lookahead_m(params, speed_mps));
  const PathPoint& t = points[static_cast<std::size_t>(c.target_index)];
  c.lookahead_m = std::hypot(t.x_m, t.y_m);
  c.curvature_1pm = pure_pursuit_curvature(t.x_m, t.y_m);
  c.steering_rad = steering_from_curvature(c.curvature_1pm, wheelbase_m, max_steering_rad, &c.saturated);
  return c;
}

}  // namespace kart::control
