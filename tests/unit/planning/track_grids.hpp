#pragma once
// Realistic synthetic cost grids for the planning tests: cones every 2 m along both borders of a track, each
// inflated by a Gaussian like the perception's blur, so the grid has walls and a cost valley along the middle.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "kart/common/types.hpp"

namespace kart::planning::testing {

/// A grid of `fill` whose rear-left corner is at base (origin_x_m, origin_y_m).
inline CostGrid grid_at(int rows, int cols, double origin_x_m, double origin_y_m, double resolution_m = 0.1,
                        std::int8_t fill = 0) {
  CostGrid g;
  g.rows = rows;
  g.cols = cols;
  g.resolution_m = resolution_m;
  g.origin_x_m = origin_x_m;
  g.origin_y_m = origin_y_m;
  g.cost.assign(static_cast<std::size_t>(rows) * cols, fill);
  g.quality = GridQuality::ok;
  g.stamp_ns = 1'700'000'000'000'000'000LL;
  g.seq = 1;
  return g;
}

/// A grid with the base origin at its centre cell's rear-left corner offset so that cell (rows/2, cols/2) is at
/// base (lidar_x_m, 0): like a perception grid centred on the LiDAR.
inline CostGrid empty_grid(int rows, int cols, double resolution_m = 0.1, std::int8_t fill = 0,
                           double lidar_x_m = 0.6) {
  return grid_at(rows, cols, lidar_x_m - (rows / 2 + 0.5) * resolution_m, (cols / 2 + 0.5) * resolution_m,
                 resolution_m, fill);
}

struct Cone {
  double x_m, y_m;
};

/// Adds cones (Gaussian bumps of peak 100 and sigma `sigma_m`, summed and clamped to 100) to the grid.
inline void add_cones(CostGrid& g, const std::vector<Cone>& cones, double sigma_m) {
  std::vector<double> acc(g.cost.size(), 0.0);
  const double reach_m = 4.0 * sigma_m;
  const int reach = static_cast<int>(std::ceil(reach_m / g.resolution_m));
  for (const Cone& c : cones) {
    const int r0 = g.row_of(c.x_m), c0 = g.col_of(c.y_m);
    for (int r = r0 - reach; r <= r0 + reach; ++r) {
      for (int col = c0 - reach; col <= c0 + reach; ++col) {
        if (!g.inside(r, col)) continue;
        const double dx = g.cell_x_m(r) - c.x_m, dy = g.cell_y_m(col) - c.y_m;
        acc[static_cast<std::size_t>(r) * g.cols + col] += std::exp(-(dx * dx + dy * dy) / (2.0 * sigma_m * sigma_m));
      }
    }
  }
  for (std::size_t i = 0; i < acc.size(); ++i) {
    const int v = std::max<int>(g.cost[i], static_cast<int>(std::lround(std::min(1.0, acc[i]) * 100.0)));
    g.cost[i] = static_cast<std::int8_t>(v);
  }
}

/// Cones along both borders of a track whose centreline is given as a function of arc length s (metres,
/// starting behind the kart) returning the centre point and the unit heading.
struct CentrelinePoint {
  double x_m, y_m, heading_rad;
};
inline std::vector<Cone> border_cones(const std::function<CentrelinePoint(double)>& centre, double s0_m, double s1_m,
                                      double half_width_m, double spacing_m = 2.0) {
  std::vector<Cone> cones;
  for (double s = s0_m; s <= s1_m; s += spacing_m) {
    const CentrelinePoint p = centre(s);
    const double nx = -std::sin(p.heading_rad), ny = std::cos(p.heading_rad);  // left normal
    cones.push_back({p.x_m + half_width_m * nx, p.y_m + half_width_m * ny});
    cones.push_back({p.x_m - half_width_m * nx, p.y_m - half_width_m * ny});
  }
  return cones;
}

/// A straight track along +x with its centreline at y = offset_y_m.
inline CostGrid straight_track(int rows, int cols, double offset_y_m = 0.0, double half_width_m = 2.3,
                               double sigma_m = 1.0) {
  CostGrid g = empty_grid(rows, cols);
  const double len = rows * g.resolution_m;
  add_cones(g,
            border_cones([&](double s) { return CentrelinePoint{s, offset_y_m, 0.0}; }, -len, len, half_width_m),
            sigma_m);
  return g;
}

/// A track that runs straight from behind the kart and turns on a circle of radius `radius_m` from x = turn_x_m;
/// `left` turns left (+y). Returns the grid; `centre_of` gives the centreline for checks.
struct ArcTrack {
  double radius_m;
  double turn_x_m;
  bool left;
  CentrelinePoint at(double s) const {
    if (s <= turn_x_m) return {s, 0.0, 0.0};
    const double a = (s - turn_x_m) / radius_m;
    const double sign = left ? 1.0 : -1.0;
    return {turn_x_m + radius_m * std::sin(a), sign * radius_m * (1.0 - std::cos(a)), sign * a};
  }
  /// Distance of a base point from the centreline (the straight part or the arc, whichever applies).
  double distance_m(double x_m, double y_m) const {
    if (x_m <= turn_x_m) return std::abs(y_m);
    const double cy = left ? radius_m : -radius_m;
    return std::abs(std::hypot(x_m - turn_x_m, y_m - cy) - radius_m);
  }
};
inline CostGrid arc_track(int rows, int cols, const ArcTrack& track, double half_width_m = 2.3,
                          double sigma_m = 1.0) {
  CostGrid g = empty_grid(rows, cols);
  add_cones(g,
            border_cones([&](double s) { return track.at(s); }, -rows * g.resolution_m,
                         track.turn_x_m + 1.6 * track.radius_m, half_width_m),
            sigma_m);
  return g;
}

/// Sets every cell whose centre lies in the base box to `cost`.
inline void fill_box(CostGrid& g, double x0_m, double x1_m, double y0_m, double y1_m, std::int8_t cost) {
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const double x = g.cell_x_m(r), y = g.cell_y_m(c);
      if (x >= x0_m && x <= x1_m && y >= y0_m && y <= y1_m) g.at(r, c) = cost;
    }
  }
}

}  // namespace kart::planning::testing
