#include "kart/sim/lap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kart/common/log.hpp"

namespace kart::sim {

LapEvaluator::LapEvaluator(const Track& track, const VehicleParams& vehicle, LapEvalParams params)
    : track_(track), vehicle_(vehicle), params_(params), cone_hit_(track.cones.size(), 0) {
  if (track_.cones.empty()) return;
  double max_x = track_.cones[0].x_m, max_y = track_.cones[0].y_m;
  min_x_m_ = max_x;
  min_y_m_ = max_y;
  for (const Cone& c : track_.cones) {
    min_x_m_ = std::min(min_x_m_, c.x_m);
    min_y_m_ = std::min(min_y_m_, c.y_m);
    max_x = std::max(max_x, c.x_m);
    max_y = std::max(max_y, c.y_m);
  }
  // Buckets large enough that the footprint touches at most a 3x3 neighbourhood... or a few more.
  const double cone_extent_m = std::max(params_.cone_radius_m, params_.cone_plate_half_width_m * std::sqrt(2.0));
  bucket_m_ = std::max(2.0, std::hypot(vehicle_.length_m, vehicle_.width_m) / 2.0 + cone_extent_m);
  buckets_x_ = static_cast<int>((max_x - min_x_m_) / bucket_m_) + 1;
  buckets_y_ = static_cast<int>((max_y - min_y_m_) / bucket_m_) + 1;
  buckets_.resize(static_cast<std::size_t>(buckets_x_) * buckets_y_);
  for (std::size_t i = 0; i < track_.cones.size(); ++i) {
    const int bx = static_cast<int>((track_.cones[i].x_m - min_x_m_) / bucket_m_);
    const int by = static_cast<int>((track_.cones[i].y_m - min_y_m_) / bucket_m_);
    buckets_[static_cast<std::size_t>(by) * buckets_x_ + bx].push_back(i);
  }
}

Point2 LapEvaluator::footprint_centre(const Pose2& T_map_base) const {
  const double ahead_m = vehicle_.length_m / 2.0 - vehicle_.rear_overhang_m;
  return {T_map_base.x_m + ahead_m * std::cos(T_map_base.yaw_rad),
          T_map_base.y_m + ahead_m * std::sin(T_map_base.yaw_rad)};
}

bool LapEvaluator::touches(const Pose2& T_map_base, double cone_x_m, double cone_y_m) const {
  const double cy = std::cos(T_map_base.yaw_rad), sy = std::sin(T_map_base.yaw_rad);
  const double x_min = -vehicle_.rear_overhang_m, x_max = vehicle_.length_m - vehicle_.rear_overhang_m;
  const double y_half = vehicle_.width_m / 2.0;
  const double dx = cone_x_m - T_map_base.x_m, dy = cone_y_m - T_map_base.y_m;
  // The body: a circle against the outline, in the base frame (distance from the cone's centre to the rectangle).
  const double px = cy * dx + sy * dy;
  const double py = -sy * dx + cy * dy;
  const double qx = std::max({x_min - px, 0.0, px - x_max});
  const double qy = std::max({-y_half - py, 0.0, py - y_half});
  if (qx * qx + qy * qy <= params_.cone_radius_m * params_.cone_radius_m) return true;
  return touches_square(T_map_base, cone_x_m, cone_y_m, params_.cone_plate_half_width_m);
}

bool LapEvaluator::touches_square(const Pose2& T_map_base, double x_m, double y_m, double h) const {
  if (h <= 0.0) return false;
  const double cy = std::cos(T_map_base.yaw_rad), sy = std::sin(T_map_base.yaw_rad);
  const double x_min = -vehicle_.rear_overhang_m, x_max = vehicle_.length_m - vehicle_.rear_overhang_m;
  const double y_half = vehicle_.width_m / 2.0;
  // A square aligned with the map against the outline, a rectangle turned by the yaw. Two rectangles
  // overlap unless one of their four edge directions separates them.
  const double a = 0.5 * (x_max - x_min), b = y_half;            // the outline's half extents along x and y of base
  const double cx = T_map_base.x_m + cy * (x_min + a), cyy = T_map_base.y_m + sy * (x_min + a);  // its centre
  const double ex = x_m - cx, ey = y_m - cyy;
  const double acy = std::abs(cy), asy = std::abs(sy);
  if (std::abs(ex * cy + ey * sy) > a + h * (acy + asy)) return false;   // the kart's forward axis
  if (std::abs(-ex * sy + ey * cy) > b + h * (asy + acy)) return false;  // the kart's left axis
  if (std::abs(ex) > h + a * acy + b * asy) return false;                 // the map's x axis
  if (std::abs(ey) > h + a * asy + b * acy) return false;                 // the map's y axis
  return true;
}

void LapEvaluator::set_obstacles(std::vector<Obstacle> obstacles) {
  obstacles_ = std::move(obstacles);
  obstacle_hit_.assign(obstacles_.size(), 0);
}

namespace {
double point_segment_m(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
  const double t = l2 > 0.0 ? std::clamp(((px - ax) * dx + (py - ay) * dy) / l2, 0.0, 1.0) : 0.0;
  return std::hypot(px - (ax + t * dx), py - (ay + t * dy));
}
}  // namespace

double LapEvaluator::clearance_m(const Pose2& T_map_base, double cone_x_m, double cone_y_m) const {
  if (touches(T_map_base, cone_x_m, cone_y_m)) return 0.0;
  const double cy = std::cos(T_map_base.yaw_rad), sy = std::sin(T_map_base.yaw_rad);
  const double x_min = -vehicle_.rear_overhang_m, x_max = vehicle_.length_m - vehicle_.rear_overhang_m;
  const double y_half = vehicle_.width_m / 2.0;
  // The outline's corners in the map, counter-clockwise.
  double kx[4], ky[4];
  const double bx[4] = {x_min, x_max, x_max, x_min}, by[4] = {-y_half, -y_half, y_half, y_half};
  for (int i = 0; i < 4; ++i) {
    kx[i] = T_map_base.x_m + cy * bx[i] - sy * by[i];
    ky[i] = T_map_base.y_m + sy * bx[i] + cy * by[i];
  }
  // The body: the distance from the cone's centre to the outline, less the radius.
  double body = 1e300;
  for (int i = 0; i < 4; ++i)
    body = std::min(body, point_segment_m(cone_x_m, cone_y_m, kx[i], ky[i], kx[(i + 1) % 4], ky[(i + 1) % 4]));
  double gap = std::max(0.0, body - params_.cone_radius_m);
  const double h = params_.cone_plate_half_width_m;
  if (h > 0.0) {
    // Two convex outlines apart: the nearest pair is a corner of one and an edge of the other.
    const double px[4] = {cone_x_m - h, cone_x_m + h, cone_x_m + h, cone_x_m - h};
    const double py[4] = {cone_y_m - h, cone_y_m - h, cone_y_m + h, cone_y_m + h};
    for (int i = 0; i < 4; ++i) {
      const int j = (i + 1) % 4;
      for (int k = 0; k < 4; ++k) {
        gap = std::min(gap, point_segment_m(kx[k], ky[k], px[i], py[i], px[j], py[j]));
        gap = std::min(gap, point_segment_m(px[k], py[k], kx[i], ky[i], kx[j], ky[j]));
      }
    }
  }
  return gap;
}

double LapEvaluator::final_cone_clearance_m() const {
  double gap = std::numeric_limits<double>::infinity();
  if (!have_last_) return gap;
  for (const Cone& c : track_.cones) gap = std::min(gap, clearance_m(summary_.final_pose, c.x_m, c.y_m));
  return gap;
}

void LapEvaluator::check_cones(const Pose2& T_map_base) {
  for (std::size_t k = 0; k < obstacles_.size(); ++k) {
    if (obstacle_hit_[k] || !touches_square(T_map_base, obstacles_[k].x_m, obstacles_[k].y_m, obstacles_[k].half_width_m))
      continue;
    obstacle_hit_[k] = 1;
    ++summary_.obstacle_hits;
  }
  if (buckets_.empty()) return;
  const Point2 c = footprint_centre(T_map_base);
  const int bx = static_cast<int>(std::floor((c.x_m - min_x_m_) / bucket_m_));
  const int by = static_cast<int>(std::floor((c.y_m - min_y_m_) / bucket_m_));
  for (int j = by - 1; j <= by + 1; ++j) {
    if (j < 0 || j >= buckets_y_) continue;
    for (int i = bx - 1; i <= bx + 1; ++i) {
      if (i < 0 || i >= buckets_x_) continue;
      for (std::size_t k : buckets_[static_cast<std::size_t>(j) * buckets_x_ + i]) {
        if (cone_hit_[k]) continue;
        const double gap = clearance_m(T_map_base, track_.cones[k].x_m, track_.cones[k].y_m);
        summary_.min_cone_clearance_m = std::min(summary_.min_cone_clearance_m, gap);
        if (gap > 0.0) continue;
        cone_hit_[k] = 1;
        ++summary_.cone_hits;
        summary_.hit_cones.push_back(k);
      }
    }
  }
}

void LapEvaluator::add(double t_s, const Pose2& T_map_base, double speed_mps, double steering_rad) {
  if (!std::isfinite(t_s) || !std::isfinite(T_map_base.x_m) || !std::isfinite(T_map_base.y_m) ||
      !std::isfinite(T_map_base.yaw_rad) || !std::isfinite(speed_mps) || !std::isfinite(steering_rad) ||
      (have_last_ && t_s <= last_t_s_)) {
    ++dropped_;
    KART_LOG_RATE_LIMITED(::kart::log::Level::warn, "sim", "lap evaluation: dropped a sample (t=%.3f s; %zu so far)",
                          t_s, dropped_);
    return;
  }
  const Point2 c = footprint_centre(T_map_base);
  const double L = track_.length_m;
  const TrackProjection proj = track_.project(c.x_m, c.y_m, segment_hint_);
  segment_hint_ = proj.segment;

  if (!have_last_) {
    have_last_ = true;
    first_t_s_ = t_s;
    last_lap_t_s_ = t_s;
    last_s_m_ = proj.s_m;
    summary_.progress_m = (track_.has_lap && proj.s_m > L / 2.0) ? proj.s_m - L : proj.s_m;
  } else {
    const double step_m = std::hypot(c.x_m - last_centre_.x_m, c.y_m - last_centre_.y_m);
    summary_.distance_m += step_m;
    double ds = proj.s_m - last_s_m_;
    if (track_.has_lap) {
      if (ds > L / 2.0) ds -= L;
      if (ds < -L / 2.0) ds += L;
    }
    if (std::abs(ds) > step_m + 5.0) ds = 0.0;  // jumped to another branch of the track: no progress
    last_s_m_ = proj.s_m;
    const double before = summary_.progress_m;
    summary_.progress_m += ds;
    if (track_.has_lap && L > 0.0) {
      const double line_m = (summary_.laps_completed + 1) * L;
      if (summary_.progress_m >= line_m && summary_.distance_m - distance_at_lap_m_ >= params_.lap_fraction * L) {
        double t_cross = t_s;
        if (before < line_m && ds > 0.0) t_cross = last_t_s_ + (line_m - before) / ds * (t_s - last_t_s_);
        summary_.lap_times_s.push_back(t_cross - last_lap_t_s_);
        last_lap_t_s_ = t_cross;
        distance_at_lap_m_ = summary_.distance_m;
        ++summary_.laps_completed;
      }
    }
  }
  last_t_s_ = t_s;
  last_centre_ = c;
  summary_.elapsed_s = t_s - first_t_s_;
  summary_.avg_speed_mps = summary_.elapsed_s > 0.0 ? summary_.distance_m / summary_.elapsed_s : 0.0;

  // Cross-track error against the true centreline, and excursions from the corridor.
  const double e = proj.lateral_m;
  sum_sq_cte_ += e * e;
  ++cte_count_;
  summary_.cross_track_rms_m = std::sqrt(sum_sq_cte_ / static_cast<double>(cte_count_));
  summary_.cross_track_max_m = std::max(summary_.cross_track_max_m, std::abs(e));
  double excess = std::max(e - proj.width_left_m, -e - proj.width_right_m);
  if (!track_.has_lap && track_.centreline.size() >= 2) {
    // Past the far end of an open corridor.
    const auto& a = track_.centreline[track_.centreline.size() - 2];
    const auto& b = track_.centreline.back();
    const double l = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    if (l > 0.0) excess = std::max(excess, ((c.x_m - b.x_m) * (b.x_m - a.x_m) + (c.y_m - b.y_m) * (b.y_m - a.y_m)) / l);
  }
  if (excess > params_.off_track_tolerance_m) {
    if (!summary_.off_track) summary_.off_track_at_m = summary_.distance_m;
    summary_.off_track = true;
    summary_.max_off_track_m = std::max(summary_.max_off_track_m, excess);
  }

  summary_.final_pose = T_map_base;
  summary_.final_cross_track_m = e;
  check_cones(T_map_base);
  summary_.stopped = std::abs(speed_mps) < params_.standstill_speed_mps;

  if (summary_.path.empty() || summary_.distance_m - last_path_distance_m_ >= params_.speed_sample_spacing_m) {
    summary_.path.push_back({t_s, c.x_m, c.y_m, speed_mps, summary_.distance_m, summary_.laps_completed});
    last_path_distance_m_ = summary_.distance_m;
  }
}

}  // namespace kart::sim
