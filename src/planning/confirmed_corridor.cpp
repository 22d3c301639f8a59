#include "kart/planning/confirmed_corridor.hpp"

#include <algorithm>
#include <cmath>

#include "kart/common/config.hpp"

namespace kart::planning {

void ConfirmParams::validate() const {
  const std::string w = "planner.confirm";
  config::require_that(evidence_cost >= 1 && evidence_cost <= 100, w, "evidence_cost", "must be in [1, 100]");
  config::require_that(along_m > 0.0 && along_m <= 10.0, w, "along_m", "must be in (0, 10] m");
  config::require_that(min_lateral_m >= 0.0 && lateral_m > min_lateral_m && lateral_m <= 20.0, w,
                       "lateral_m/min_lateral_m", "need 0 <= min_lateral_m < lateral_m <= 20 m");
  config::require_that(station_step_m >= 0.05 && station_step_m <= 2.0, w, "station_step_m", "must be in [0.05, 2] m");
  config::require_that(start_arc_m >= 0.0 && start_arc_m <= 10.0, w, "start_arc_m", "must be in [0, 10] m");
}

namespace {

/// Direction of the path at index i (from its neighbours about 0.5 m away), unit length.
control::PathPoint tangent(std::span<const control::PathPoint> path, std::span<const double> arc, std::size_t i) {
  std::size_t a = i, b = i;
  while (a > 0 && arc[i] - arc[a] < 0.5) --a;
  while (b + 1 < path.size() && arc[b] - arc[i] < 0.5) ++b;
  double dx = path[b].x_m - path[a].x_m, dy = path[b].y_m - path[a].y_m;
  const double l = std::hypot(dx, dy);
  if (l < 1e-9) return {1.0, 0.0};
  return {dx / l, dy / l};
}

/// Whether the rectangle beside a station (along +-along_m, lateral min..max on one side) holds evidence.
bool side_has_boundary(const CostGrid& g, control::PathPoint p, control::PathPoint t, int side, const ConfirmParams& c) {
  const double n_x = -t.y_m * side, n_y = t.x_m * side;  // the side's normal (left: +1)
  // Samples one cell apart across and two along: the evidence is a cone's core (cost 70 and more within 0.85 sigma
  // of it: 0.25 m and more) or a link drawn 1 m and more thick.
  const double across = g.resolution_m, along = 2.0 * g.resolution_m;
  // In cells: row = (x - origin_x) / res, col = (origin_y - y) / res; stepped incrementally, floor by an offset
  // that keeps the values positive.
  const double inv = 1.0 / g.resolution_m, off = 1 << 20;
  const double r_t = t.x_m * along * inv, c_t = -t.y_m * along * inv;  // one along step
  const double r_n = n_x * across * inv, c_n = -n_y * across * inv;    // one lateral step
  const int n_along = static_cast<int>(std::floor(2.0 * c.along_m / along + 1e-9)) + 1;
  const int n_lat = static_cast<int>(std::floor((c.lateral_m - c.min_lateral_m) / across + 1e-9)) + 1;
  const double r_base = (p.x_m - g.origin_x_m) * inv + off, c_base = (g.origin_y_m - p.y_m) * inv + off;
  const double a0 = -c.along_m / along, l0 = c.min_lateral_m / across;
  // Nearest lateral offsets first: a boundary is usually found within the first metres.
  for (int li = 0; li < n_lat; ++li) {
    const double l = l0 + li;
    double r = r_base + a0 * r_t + l * r_n, col = c_base + a0 * c_t + l * c_n;
    for (int ai = 0; ai < n_along; ++ai, r += r_t, col += c_t) {
      const int ri = static_cast<int>(r) - (1 << 20), ci = static_cast<int>(col) - (1 << 20);
      if (static_cast<unsigned>(ri) >= static_cast<unsigned>(g.rows) ||
          static_cast<unsigned>(ci) >= static_cast<unsigned>(g.cols))
        continue;
      if (g.cost[static_cast<std::size_t>(ri) * g.cols + ci] >= c.evidence_cost) return true;
    }
  }
  return false;
}

}  // namespace

ConfirmResult confirm_corridor(const CostGrid& grid, std::span<const control::PathPoint> path,
                               std::span<const double> arc_m, const ConfirmParams& params) {
  ConfirmResult r;
  if (path.empty()) return r;
  r.confirmed_arc_m = arc_m.back();
  if (!params.enabled) return r;
  double next = params.start_arc_m;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (arc_m[i] < next) continue;
    next = arc_m[i] + params.station_step_m;
    const control::PathPoint t = tangent(path, arc_m, i);
    for (int side : {+1, -1}) {
      if (side_has_boundary(grid, path[i], t, side, params)) continue;
      r.confirmed_arc_m = arc_m[i];
      r.all_confirmed = false;
      r.unconfirmed_side = side;
      return r;
    }
  }
  return r;
}

}  // namespace kart::planning
