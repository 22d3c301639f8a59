#pragma once
// A planned path as the controllers see it: points in the `base` frame (rear-axle centre, x forward, y left)
// with the arc length from the rear axle and the grid cost under each point.
#include <cstddef>
#include <span>

namespace kart::control {

/// One path point in `base`.
struct PathPoint {
  double x_m = 0.0;
  double y_m = 0.0;
};

/// A read-only view of a path. All spans have the same length; `arc_m` is non-decreasing and starts at the
/// distance of the first point from the rear axle; `cost` is the grid cost 0..100 under each point (unknown
/// cells already mapped to the planner's unknown cost).
struct PathView {
  std::span<const PathPoint> points;
  std::span<const double> arc_m;
  std::span<const int> cost;
  std::size_t size() const { return points.size(); }
};

}  // namespace kart::control
