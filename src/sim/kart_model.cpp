#include "kart/common/angles.hpp"
#include "kart/sim/kart_model.hpp"

#include <algorithm>
#include <cmath>

#include "kart/common/log.hpp"

namespace kart::sim {
namespace {



bool finite(const ActuatorCommand& c) {
  return std::isfinite(c.steering_rad) && std::isfinite(c.speed_mps) && std::isfinite(c.brake);
}

}  // namespace

void KartModelParams::validate() const {
  const std::string w = "kart_model";
  config::require_that(substep_s >= 1e-5 && substep_s <= 0.01, w, "substep_s", "must be in [1e-5, 0.01] s");
  config::require_that(slip_relax_s >= substep_s, w, "slip_relax_s", "must be at least substep_s");
  config::require_that(max_slip_rad > 0.0 && max_slip_rad < 1.2, w, "max_slip_rad", "must be in (0, 1.2) rad");
  config::require_that(history_s >= 0.0 && history_s <= 60.0, w, "history_s", "must be in [0, 60] s");
  config::require_that(max_pending_commands >= 1 && max_pending_commands <= 100000, w, "max_pending_commands",
                       "must be in [1, 100000]");
}

KartModelParams load_kart_model_params(config::Reader& r) {
  KartModelParams p;
  r.get("substep_s", p.substep_s);
  r.get("slip_relax_s", p.slip_relax_s);
  r.get_deg_as_rad("max_slip_deg", p.max_slip_rad);
  r.get("history_s", p.history_s);
  r.get("max_pending_commands", p.max_pending_commands);
  r.finish();
  p.validate();
  return p;
}

KartModel::KartModel(const VehicleParams& vehicle, const KartModelParams& params)
    : vehicle_(vehicle), params_(params) {
  vehicle_.validate();
  params_.validate();
  pending_.resize(params_.max_pending_commands);
  history_.resize(static_cast<std::size_t>(std::ceil(params_.history_s / params_.substep_s)) + 2);
  reset(Pose2{}, 0.0, 0.0);
}

void KartModel::reset(const Pose2& pose_map, double speed_mps, double time_s) {
  state_ = KartState{};
  state_.pose_map = pose_map;
  state_.pose_map.yaw_rad = wrap_pi(pose_map.yaw_rad);
  state_.speed_mps = std::clamp(std::isfinite(speed_mps) ? speed_mps : 0.0, 0.0, vehicle_.max_speed_mps);
  state_.time_s = time_s;
  course_rad_ = state_.pose_map.yaw_rad;
  active_ = ActuatorCommand{0.0, state_.speed_mps, 0.0};
  carry_s_ = 0.0;
  substeps_ = 0;
  reset_time_s_ = time_s;
  pending_head_ = 0;
  pending_size_ = 0;
  last_command_s_ = time_s;
  history_head_ = 0;
  history_size_ = 0;
  record_pose();
}

bool KartModel::command(const ActuatorCommand& cmd, double t_s) {
  if (!finite(cmd) || !std::isfinite(t_s)) {
    ++rejected_commands_;
    KART_LOG_RATE_LIMITED(log::Level::warn, "sim", "kart model: dropped a command with a non-finite field (%llu so far)",
                          static_cast<unsigned long long>(rejected_commands_));
    return false;
  }
  const double given_s = std::max({t_s, state_.time_s, last_command_s_});
  last_command_s_ = given_s;
  if (pending_size_ == pending_.size()) {
    // The delay line is full: the oldest command takes effect now rather than being lost.
    active_ = pending_[pending_head_].cmd;
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_size_;
    ++early_applied_;
  }
  pending_[(pending_head_ + pending_size_) % pending_.size()] = Pending{given_s + vehicle_.actuation_delay_s, cmd};
  ++pending_size_;
  return true;
}

void KartModel::step(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s < 0.0) {
    ++rejected_commands_;
    KART_LOG_RATE_LIMITED(log::Level::warn, "sim", "kart model: step(%g) rejected: dt must be finite and >= 0", dt_s);
    return;
  }
  const double h = params_.substep_s;
  const double total_s = carry_s_ + dt_s;
  const auto n = static_cast<std::uint64_t>(std::floor(total_s / h + 1e-6));
  carry_s_ = std::max(0.0, total_s - static_cast<double>(n) * h);
  for (std::uint64_t i = 0; i < n; ++i) substep();
}

void KartModel::substep() {
  const double h = params_.substep_s;
  const double now_s = state_.time_s;

  // Delay line: commands whose time has come.
  while (pending_size_ > 0 && pending_[pending_head_].apply_s <= now_s + 1e-9) {
    active_ = pending_[pending_head_].cmd;
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_size_;
  }

  // Steering: first-order lag (exact discretisation), rate and range limits.
  const double delta_max = vehicle_.max_steering_rad;
  const double delta_cmd = std::clamp(active_.steering_rad, -delta_max, delta_max);
  const double delta0 = state_.steering_rad;
  double delta_next = vehicle_.steering_lag_s > 0.0
                          ? delta_cmd + (delta0 - delta_cmd) * std::exp(-h / vehicle_.steering_lag_s)
                          : delta_cmd;
  const double max_ddelta = vehicle_.max_steering_rate_radps * h;
  delta_next = std::clamp(delta_next, delta0 - max_ddelta, delta0 + max_ddelta);
  delta_next = std::clamp(delta_next, -delta_max, delta_max);

  // Speed: first-order lag with acceleration limits, or braking.
  const double v0 = state_.speed_mps;
  double accel = 0.0;
  const double brake = std::clamp(active_.brake, 0.0, 1.0);
  if (brake > 0.0) {
    accel = -brake * vehicle_.max_decel_mps2;
  } else {
    const double v_cmd = std::clamp(active_.speed_mps, 0.0, vehicle_.max_speed_mps);
    const double v_next = vehicle_.speed_lag_s > 0.0 ? v_cmd + (v0 - v_cmd) * std::exp(-h / vehicle_.speed_lag_s)
                                                     : v_cmd;
    accel = std::clamp((v_next - v0) / h, -vehicle_.max_decel_mps2, vehicle_.max_accel_mps2);
  }
  accel = std::max(accel, -v0 / h);  // brakes stop the kart, they do not reverse it
  const double v1 = std::max(0.0, v0 + accel * h);
  const double v_mid = 0.5 * (v0 + v1);

  // Lateral: kinematic yaw rate, grip-limited course rate, bounded slip angle.
  const double delta_mid = 0.5 * (delta0 + delta_next);
  const double yaw_rate_kin = v_mid * std::tan(delta_mid) / vehicle_.wheelbase_m;
  const double beta0 = state_.slip_angle_rad;
  const double course_rate_demand = yaw_rate_kin - beta0 / params_.slip_relax_s;
  const double a_max = vehicle_.max_lat_accel_mps2;
  double course_rate = course_rate_demand;
  bool sliding = false;
  if (std::abs(v_mid * course_rate_demand) > a_max) {
    sliding = true;
    course_rate = std::copysign(a_max / v_mid, course_rate_demand);
  }
  double yaw_rate = yaw_rate_kin;
  double beta1 = beta0 + (course_rate - yaw_rate) * h;
  const double beta_max = params_.max_slip_rad;
  if (std::abs(beta1) > beta_max) {
    beta1 = std::clamp(beta1, -beta_max, beta_max);
    yaw_rate = course_rate - (beta1 - beta0) / h;
  }

  // Position: midpoint rule on the course angle.
  const double course_mid = course_rad_ + 0.5 * course_rate * h;
  state_.pose_map.x_m += v_mid * std::cos(course_mid) * h;
  state_.pose_map.y_m += v_mid * std::sin(course_mid) * h;
  course_rad_ = wrap_pi(course_rad_ + course_rate * h);
  state_.pose_map.yaw_rad = wrap_pi(course_rad_ - beta1);

  state_.speed_mps = v1;
  state_.accel_mps2 = accel;
  state_.steering_rad = delta_next;
  state_.yaw_rate_radps = yaw_rate;
  state_.course_rate_radps = course_rate;
  state_.lat_accel_mps2 = v_mid * course_rate;
  state_.slip_angle_rad = beta1;
  state_.sliding = sliding;
  state_.distance_m += v_mid * h;
  ++substeps_;
  state_.time_s = reset_time_s_ + static_cast<double>(substeps_) * h;
  record_pose();
}

void KartModel::record_pose() {
  if (history_.empty()) return;
  const Sample s{state_.time_s, state_.pose_map};
  if (history_size_ < history_.size()) {
    history_[(history_head_ + history_size_) % history_.size()] = s;
    ++history_size_;
  } else {
    history_[history_head_] = s;
    history_head_ = (history_head_ + 1) % history_.size();
  }
}

Pose2 KartModel::pose_at(double t_s) const {
  if (history_size_ == 0) return state_.pose_map;
  const auto at = [this](std::size_t i) -> const Sample& { return history_[(history_head_ + i) % history_.size()]; };
  const Sample& first = at(0);
  const Sample& last = at(history_size_ - 1);
  if (!(t_s > first.t_s)) return first.pose;
  if (t_s >= last.t_s) return last.pose;
  // Samples are on a uniform grid of substep_s: index directly, then fix rounding.
  const double h = params_.substep_s;
  auto i = static_cast<std::size_t>(std::floor((t_s - first.t_s) / h));
  i = std::min(i, history_size_ - 2);
  while (i > 0 && at(i).t_s > t_s) --i;
  while (i + 2 < history_size_ && at(i + 1).t_s <= t_s) ++i;
  const Sample& a = at(i);
  const Sample& b = at(i + 1);
  const double span = b.t_s - a.t_s;
  const double s = span > 0.0 ? (t_s - a.t_s) / span : 0.0;
  Pose2 p;
  p.x_m = a.pose.x_m + s * (b.pose.x_m - a.pose.x_m);
  p.y_m = a.pose.y_m + s * (b.pose.y_m - a.pose.y_m);
  p.yaw_rad = wrap_pi(a.pose.yaw_rad + s * wrap_pi(b.pose.yaw_rad - a.pose.yaw_rad));
  return p;
}

}  // namespace kart::sim
