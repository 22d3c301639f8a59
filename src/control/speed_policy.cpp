#include "kart/control/speed_policy.hpp"

#include <algorithm>
#include <cmath>

namespace kart::control {

const char* to_string(SpeedMode mode) { return mode == SpeedMode::paper ? "paper" : "fast"; }

void SpeedParams::validate(const VehicleParams& vehicle) const {
  const std::string w = "planner.speed";
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  config::require_that(finite_pos(constant_speed_mps) && constant_speed_mps <= vehicle.max_speed_mps, w,
                       "constant_speed_mps", "must be in (0, vehicle.max_speed_mps]");
  config::require_that(finite_pos(max_speed_mps) && max_speed_mps <= vehicle.max_speed_mps, w, "max_speed_mps",
                       "must be in (0, vehicle.max_speed_mps]");
  config::require_that(finite_pos(lat_accel_margin) && lat_accel_margin <= 1.0, w, "lat_accel_margin",
                       "must be in (0, 1]");
  config::require_that(std::isfinite(min_turn_speed_mps) && min_turn_speed_mps >= 0.0 &&
                           min_turn_speed_mps <= max_speed_mps,
                       w, "min_turn_speed_mps", "must be in [0, max_speed_mps]");
  config::require_that(finite_pos(curvature_window_m) && curvature_window_m <= 10.0, w, "curvature_window_m",
                       "must be in (0, 10] m");
  config::require_that(free_cost >= 0 && free_cost < slow_cost && slow_cost <= 100, w, "free_cost/slow_cost",
                       "must satisfy 0 <= free_cost < slow_cost <= 100");
  config::require_that(finite_pos(slow_cost_speed_factor) && slow_cost_speed_factor <= 1.0, w,
                       "slow_cost_speed_factor", "must be in (0, 1]");
  config::require_that(finite_pos(decel_mps2) && decel_mps2 <= vehicle.max_decel_mps2, w, "decel_mps2",
                       "must be in (0, vehicle.max_decel_mps2]");
  config::require_that(finite_pos(control_period_s) && control_period_s <= 1.0, w, "control_period_s",
                       "must be in (0, 1] s");
}

SpeedParams load_speed(config::Reader& r) {
  SpeedParams p;
  std::string mode = to_string(p.mode);
  r.get("mode", mode);
  if (mode == "paper") p.mode = SpeedMode::paper;
  else if (mode == "fast") p.mode = SpeedMode::fast;
  else r.fail("mode", "must be 'paper' or 'fast', got '" + mode + "'");
  r.get("constant_speed_mps", p.constant_speed_mps);
  r.get("max_speed_mps", p.max_speed_mps);
  r.get("lat_accel_margin", p.lat_accel_margin);
  r.get("min_turn_speed_mps", p.min_turn_speed_mps);
  r.get("curvature_window_m", p.curvature_window_m);
  r.get("free_cost", p.free_cost);
  r.get("slow_cost", p.slow_cost);
  r.get("slow_cost_speed_factor", p.slow_cost_speed_factor);
  r.get("decel_mps2", p.decel_mps2);
  r.get("control_period_s", p.control_period_s);
  r.get("brake_for_horizon", p.brake_for_horizon);
  r.get("near_turn_from_steering", p.near_turn_from_steering);
  r.finish();
  return p;
}

SpeedPolicy::SpeedPolicy(SpeedParams params, VehicleParams vehicle, std::size_t capacity)
    : params_(params), vehicle_(std::move(vehicle)) {
  params_.validate(vehicle_);
  kappa_.reserve(capacity);
  profile_.reserve(capacity);
}

void SpeedPolicy::estimate_curvature(const PathView& path) {
  // At each point, a least-squares quadratic fit of x(s) and y(s) over the points within +-w of arc length
  // (s centred on the point); kappa = (x' y'' - y' x'') / (x'^2 + y'^2)^1.5 from the fitted coefficients.
  // A fit over +-2 m (about 40 rows) averages out the 0.1 m staircase of a grid path, which a three-point
  // estimate would turn into curvature noise of several 1/m.
  const std::size_t n = path.size();
  kappa_.assign(n, 0.0);
  if (n < 5) return;
  const double w = params_.curvature_window_m;
  // Running power sums over the sliding window [lo, hi) in absolute arc length (P_m = sum s^m,
  // X_m = sum x s^m, Y_m = sum y s^m), shifted to t = s - s0 by the binomial expansion: O(n) for the whole path.
  double P[5] = {0, 0, 0, 0, 0}, QX[3] = {0, 0, 0}, QY[3] = {0, 0, 0};
  auto add = [&](std::size_t j, double sign) {
    const double sj = path.arc_m[j];
    double pw = 1.0;
    for (int m = 0; m < 5; ++m) {
      P[m] += sign * pw;
      if (m < 3) {
        QX[m] += sign * path.points[j].x_m * pw;
        QY[m] += sign * path.points[j].y_m * pw;
      }
      pw *= sj;
    }
  };
  std::size_t lo = 0, hi = 0;  // window [lo, hi)
  for (std::size_t i = 0; i < n; ++i) {
    const double s0 = path.arc_m[i];
    while (hi < n && path.arc_m[hi] <= s0 + w) add(hi++, 1.0);
    while (lo < i && path.arc_m[lo] < s0 - w) add(lo++, -1.0);
    if (hi - lo < 5) continue;
    const double a1 = s0, a2 = s0 * s0, a3 = a2 * s0, a4 = a2 * a2;
    const double S0 = P[0];
    const double S1 = P[1] - a1 * P[0];
    const double S2 = P[2] - 2 * a1 * P[1] + a2 * P[0];
    const double S3 = P[3] - 3 * a1 * P[2] + 3 * a2 * P[1] - a3 * P[0];
    const double S4 = P[4] - 4 * a1 * P[3] + 6 * a2 * P[2] - 4 * a3 * P[1] + a4 * P[0];
    // Sums of (x - x_i) t^k for k = 0..2 (the offset x_i keeps the numbers small; it does not change the fit's
    // t and t^2 coefficients).
    const double xi = path.points[i].x_m, yi = path.points[i].y_m;
    const double X0 = QX[0] - xi * S0;
    const double X1 = (QX[1] - a1 * QX[0]) - xi * S1;
    const double X2 = (QX[2] - 2 * a1 * QX[1] + a2 * QX[0]) - xi * S2;
    const double Y0 = QY[0] - yi * S0;
    const double Y1 = (QY[1] - a1 * QY[0]) - yi * S1;
    const double Y2 = (QY[2] - 2 * a1 * QY[1] + a2 * QY[0]) - yi * S2;
    // Solve [[S0 S1 S2][S1 S2 S3][S2 S3 S4]] c = rhs by Cramer's rule for the t and t^2 coefficients.
    const double det = S0 * (S2 * S4 - S3 * S3) - S1 * (S1 * S4 - S2 * S3) + S2 * (S1 * S3 - S2 * S2);
    if (!(std::abs(det) > 1e-12)) continue;
    auto coeffs = [&](double R0, double R1, double R2, double& c1, double& c2) {
      c1 = (S0 * (R1 * S4 - S3 * R2) - R0 * (S1 * S4 - S2 * S3) + S2 * (S1 * R2 - R1 * S2)) / det;
      c2 = (S0 * (S2 * R2 - R1 * S3) - S1 * (S1 * R2 - R1 * S2) + R0 * (S1 * S3 - S2 * S2)) / det;
    };
    double bx, cx, by, cy;
    coeffs(X0, X1, X2, bx, cx);
    coeffs(Y0, Y1, Y2, by, cy);
    const double speed2 = bx * bx + by * by;
    if (speed2 > 1e-12) kappa_[i] = (bx * 2.0 * cy - by * 2.0 * cx) / (speed2 * std::sqrt(speed2));
  }
}

SpeedCommand SpeedPolicy::compute(const PathView& path, double measured_speed_mps, const SpeedLimits& limits) {
  SpeedCommand out;
  const std::size_t n = path.size();
  const double v_meas = std::max(0.0, measured_speed_mps);
  const double T = params_.control_period_s;
  const double a_acc = vehicle_.max_accel_mps2;
  const double a_dec = params_.decel_mps2;
  const double t_r = vehicle_.speed_lag_s + vehicle_.actuation_delay_s;
  profile_.assign(n, 0.0);
  kappa_.assign(n, 0.0);

  const double v_top = params_.mode == SpeedMode::paper ? params_.constant_speed_mps : params_.max_speed_mps;
  if (n == 0) {
    out.speed_mps = 0.0;
    out.accel_mps2 = std::clamp((0.0 - v_meas) / T, -vehicle_.max_decel_mps2, a_acc);
    return out;
  }
  if (params_.mode == SpeedMode::fast) estimate_curvature(path);

  // Pointwise limits.
  const double a_lat = vehicle_.max_lat_accel_mps2 * params_.lat_accel_margin;
  for (std::size_t i = 0; i < n; ++i) {
    double v = v_top;
    if (params_.mode == SpeedMode::fast) {
      const bool near = params_.near_turn_from_steering && path.arc_m[i] < limits.near_arc_m;
      const double k = near ? std::abs(limits.near_curvature_1pm) : std::abs(kappa_[i]);
      out.max_abs_curvature_1pm = std::max(out.max_abs_curvature_1pm, k);
      if (k > 1e-6) v = std::min(v, std::max(params_.min_turn_speed_mps, std::sqrt(a_lat / k)));
      const int c = path.cost[i];
      if (c > params_.free_cost) {
        const double t = std::min(1.0, double(c - params_.free_cost) / double(params_.slow_cost - params_.free_cost));
        v = std::min(v, params_.max_speed_mps * (1.0 - t * (1.0 - params_.slow_cost_speed_factor)));
      }
    }
    // Stop points: the kart must stand still by stop_by_arc_m and, optionally, by the end of the path.
    double stop_by = limits.stop_by_arc_m;
    // (The paper's mode keeps its constant speed up to the seen horizon: only blocked cells stop it.)
    if (params_.brake_for_horizon && params_.mode == SpeedMode::fast) stop_by = std::min(stop_by, path.arc_m[n - 1]);
    // Standing still within `room` from speed v takes v t_r + v^2 / (2 a) (t_r: the controller's response).
    const double room = stop_by - path.arc_m[i];
    v = std::min(v, room > 0.0 ? a_dec * (-t_r + std::sqrt(t_r * t_r + 2.0 * room / a_dec)) : 0.0);
    profile_[i] = v;
  }
  // Backward pass: brake in time for what lies ahead.
  for (std::size_t i = n - 1; i-- > 0;) {
    const double ds = std::max(0.0, path.arc_m[i + 1] - path.arc_m[i]);
    profile_[i] = std::min(profile_[i], std::sqrt(profile_[i + 1] * profile_[i + 1] + 2.0 * a_dec * ds));
  }
  // The command, from the limits and the backward pass: the lowest allowed speed over the distance covered in
  // one period when accelerating from the measured speed (v T + a T^2 / 2; the first point always counts),
  // and at most the rate limit v + a T.
  const double s_T = v_meas * T + 0.5 * a_acc * T * T;
  // The ramp continues from the previous command, which may lead the measurement by what the controller's lag
  // holds back at the acceleration limit, and never trails it.
  const double lead_mps = a_acc * (vehicle_.speed_lag_s + vehicle_.actuation_delay_s);
  const double v_ref = std::clamp(last_command_mps_, v_meas, v_meas + lead_mps);
  double v_cmd = std::min(v_top, v_ref + a_acc * T);
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 || path.arc_m[i] <= s_T) v_cmd = std::min(v_cmd, profile_[i]);
  }
  // Forward pass from the measured speed at the rear axle (arc 0) with the acceleration limit: the profile the
  // kart can actually follow (diagnostics and viewers).
  double v_prev = v_meas, s_prev = 0.0, v_min = profile_[0];
  for (std::size_t i = 0; i < n; ++i) {
    const double ds = std::max(0.0, path.arc_m[i] - s_prev);
    profile_[i] = std::min(profile_[i], std::sqrt(v_prev * v_prev + 2.0 * a_acc * ds));
    v_prev = profile_[i];
    s_prev = path.arc_m[i];
    v_min = std::min(v_min, profile_[i]);
  }
  out.profile_min_mps = v_min;
  out.speed_mps = std::max(0.0, v_cmd);
  last_command_mps_ = out.speed_mps;
  out.accel_mps2 = std::clamp((out.speed_mps - v_meas) / T, -vehicle_.max_decel_mps2, a_acc);
  return out;
}

}  // namespace kart::control
