#include "kart/common/angles.hpp"
#include "kart/control/stop_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kart/control/pure_pursuit.hpp"

namespace kart::control {
namespace {
constexpr std::int64_t kMaxOdometryGapNs = 500'000'000;
// The kart counts as past the path's end when the nearest remaining point is closer than this ahead of it.
constexpr double kEndReachedM = 0.3;
}  // namespace

void StopPathParams::validate() const {
  const std::string w = "stop_path";
  const auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  config::require_that(in(max_path_age_s, 0.0, 5.0), w, "max_path_age_s", "must be in [0, 5] s");
  config::require_that(in(lookahead_gain_s, 0.0, 5.0), w, "lookahead_gain_s", "must be in [0, 5] s");
  config::require_that(in(min_lookahead_m, 0.1, 50.0), w, "min_lookahead_m", "must be in [0.1, 50] m");
  config::require_that(in(max_lookahead_m, min_lookahead_m, 50.0), w, "max_lookahead_m",
                       "must be in [min_lookahead_m, 50] m");
  config::require_that(in(odometry_history_s, max_path_age_s, 60.0), w, "odometry_history_s",
                       "must be in [max_path_age_s, 60] s (a path must be placeable while it may be followed)");
}

StopPathParams load_stop_path_params(config::Reader& r) {
  StopPathParams p;
  r.get("max_path_age_s", p.max_path_age_s);
  r.get("lookahead_gain_s", p.lookahead_gain_s);
  r.get("min_lookahead_m", p.min_lookahead_m);
  r.get("max_lookahead_m", p.max_lookahead_m);
  r.get("odometry_history_s", p.odometry_history_s);
  r.finish();
  p.validate();
  return p;
}

StopPathFollower::StopPathFollower(const VehicleParams& vehicle, const StopPathParams& params)
    : vehicle_(vehicle), params_(params) {
  params_.validate();
  // The planner's speed-scheduled pursuit, with the stop's own lookahead.
  pursuit_.mode = LookaheadMode::speed_scheduled;
  pursuit_.lookahead_gain_s = params_.lookahead_gain_s;
  pursuit_.min_lookahead_m = params_.min_lookahead_m;
  pursuit_.max_lookahead_m = params_.max_lookahead_m;
}

void StopPathFollower::on_odometry(double speed_mps, double steering_rad, std::int64_t now_ns) {
  if (!std::isfinite(speed_mps) || !std::isfinite(steering_rad)) return;
  if (!have_pose_) {
    pose_ = OdomPose{now_ns, 0.0, 0.0, 0.0};
    have_pose_ = true;
  } else {
    const std::int64_t dt_ns = now_ns - pose_.stamp_ns;
    if (dt_ns <= 0) {
      if (dt_ns < 0) history_.clear();  // the clock went back: what came before cannot be placed any more
      pose_.stamp_ns = now_ns;
    } else if (dt_ns > kMaxOdometryGapNs) {
      history_.clear();  // a gap: the kart's motion over it is unknown
      pose_.stamp_ns = now_ns;
    } else {
      // The speed of the interval: the mean of its ends; heading at the interval's middle.
      const double dt = static_cast<double>(dt_ns) * 1e-9;
      const double v = 0.5 * (speed_mps + speed_mps_);
      const double yaw_rate = v * std::tan(steering_rad) / vehicle_.wheelbase_m;
      const double mid = pose_.yaw_rad + 0.5 * yaw_rate * dt;
      pose_.x_m += v * std::cos(mid) * dt;
      pose_.y_m += v * std::sin(mid) * dt;
      pose_.yaw_rad = wrap_pi(pose_.yaw_rad + yaw_rate * dt);
      pose_.stamp_ns = now_ns;
    }
  }
  speed_mps_ = speed_mps;
  history_.push_back(pose_);
  const auto keep_ns = static_cast<std::int64_t>(params_.odometry_history_s * 1e9);
  while (history_.size() > 1 && history_.front().stamp_ns < now_ns - keep_ns) history_.pop_front();
}

std::optional<OdomPose> StopPathFollower::pose_at(std::int64_t stamp_ns) const {
  if (history_.empty() || stamp_ns < history_.front().stamp_ns) return std::nullopt;
  if (stamp_ns >= history_.back().stamp_ns) return history_.back();  // a cloud newer than the latest feedback
  const auto after = std::lower_bound(history_.begin(), history_.end(), stamp_ns,
                                      [](const OdomPose& p, std::int64_t t) { return p.stamp_ns < t; });
  if (after == history_.begin()) return *after;
  const OdomPose& b = *after;
  const OdomPose& a = *(after - 1);
  const double f = b.stamp_ns == a.stamp_ns
                       ? 1.0
                       : static_cast<double>(stamp_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  OdomPose p;
  p.stamp_ns = stamp_ns;
  p.x_m = a.x_m + f * (b.x_m - a.x_m);
  p.y_m = a.y_m + f * (b.y_m - a.y_m);
  p.yaw_rad = a.yaw_rad + f * wrap_pi(b.yaw_rad - a.yaw_rad);
  return p;
}

bool StopPathFollower::on_path(const std::vector<PathPoint>& points_base, std::int64_t cloud_stamp_ns) {
  if (points_base.empty()) return false;
  const auto at = pose_at(cloud_stamp_ns);
  if (!at) return false;
  const double c = std::cos(at->yaw_rad), s = std::sin(at->yaw_rad);
  std::vector<PathPoint> odom;
  odom.reserve(points_base.size());
  for (const PathPoint& p : points_base) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) return false;
    odom.push_back({at->x_m + c * p.x_m - s * p.y_m, at->y_m + s * p.x_m + c * p.y_m});
  }
  path_odom_ = std::move(odom);
  path_stamp_ns_ = cloud_stamp_ns;
  return true;
}

void StopPathFollower::begin_stop(std::int64_t now_ns, bool follow) {
  stopping_ = true;
  follow_ = follow && !path_odom_.empty() &&
            static_cast<double>(now_ns - path_stamp_ns_) * 1e-9 <= params_.max_path_age_s;
}

void StopPathFollower::end_stop() {
  stopping_ = false;
  follow_ = false;
}

std::optional<double> StopPathFollower::steering() const {
  if (!following()) return std::nullopt;
  // The path in the current `base` frame, from its point nearest the kart on.
  const double c = std::cos(pose_.yaw_rad), s = std::sin(pose_.yaw_rad);
  std::vector<PathPoint> base;
  base.reserve(path_odom_.size());
  std::size_t nearest = 0;
  double nearest_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < path_odom_.size(); ++i) {
    const double dx = path_odom_[i].x_m - pose_.x_m, dy = path_odom_[i].y_m - pose_.y_m;
    const PathPoint b{c * dx + s * dy, -s * dx + c * dy};
    const double d2 = b.x_m * b.x_m + b.y_m * b.y_m;
    if (d2 < nearest_d2) {
      nearest_d2 = d2;
      nearest = i;
    }
    base.push_back(b);
  }
  std::vector<PathPoint> ahead;
  for (std::size_t i = nearest; i < base.size(); ++i)
    if (base[i].x_m > 0.0) ahead.push_back(base[i]);
  if (ahead.empty() || (ahead.size() == 1 && ahead.back().x_m < kEndReachedM)) return std::nullopt;
  const PursuitCommand pc =
      pure_pursuit(ahead, speed_mps_, pursuit_, vehicle_.wheelbase_m, vehicle_.max_steering_rad);
  if (pc.lookahead_m < kEndReachedM) return std::nullopt;
  return pc.steering_rad;
}

}  // namespace kart::control
