#pragma once
// The simulated ground: a plane (height, grade along x, banking along y) with, optionally, a round hill or hollow
// (a crest or a dip the kart drives over) and bumps. The LiDAR ray-caster intersects rays with it, cones stand
// on it, and the kart rests on it by its four wheels, so it pitches and rolls with the ground.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "kart/common/config.hpp"
#include "kart/common/types.hpp"

namespace kart::sim {

struct GroundSurface {
  // The plane z = height_m + slope_x * x + slope_y * y (slopes are grades, dz/dx and dz/dy).
  double height_m = 0.0;
  double slope_x = 0.0;
  double slope_y = 0.0;
  /// A round hill (height_m > 0: a crest) or hollow (< 0: a dip) on the plane, with a raised-cosine profile:
  /// h(r) = height_m * (1 + cos(2 pi r / diameter_m)) / 2 within diameter_m / 2 of its centre, 0 beyond.
  double hill_height_m = 0.0;
  double hill_diameter_m = 30.0;
  double hill_x_m = 0.0;
  double hill_y_m = 0.0;
  /// Bumps over the whole ground: h = bump_height_m / 4 * (sin(2 pi x / L) + sin(2 pi y / L)), L the wavelength;
  /// bump_height_m is the height from the lowest trough to the highest top.
  double bump_height_m = 0.0;
  double bump_wavelength_m = 2.0;
  std::uint8_t reflectivity = 20;  ///< asphalt: low

  /// True when the ground is the plane alone.
  bool planar() const { return hill_height_m == 0.0 && bump_height_m == 0.0; }
  double plane_height_at(double x_m, double y_m) const { return height_m + slope_x * x_m + slope_y * y_m; }
  double height_at(double x_m, double y_m) const;
  /// dz/dx and dz/dy at a point.
  Eigen::Vector2d gradient_at(double x_m, double y_m) const;
  /// Unit upward normal at a point.
  Eigen::Vector3d normal_at(double x_m, double y_m) const;
  /// Bounds of the height above the plane, and of the slope of the hill and bumps (what the plane does not
  /// account for): the ray-caster's step.
  double min_relief_m() const;
  double max_relief_m() const;
  double max_relief_slope() const;
  /// Throws config::ConfigError naming the field.
  void validate() const;
};

/// Where the kart's wheels touch the ground, in the base frame (base under the rear axle's centre).
struct WheelContacts {
  double wheelbase_m = 1.05;
  double track_m = 0.95;
};

/// T_map_base of a kart standing at `pose_map` on `ground`, resting on its four wheels: the base's height is that
/// of the ground under the rear wheels, its pitch and roll those of the plane through the four contact points.
Eigen::Isometry3d base_pose_on_ground(const Pose2& pose_map, const GroundSurface& ground,
                                      const WheelContacts& wheels = {});

/// Reads a `ground:` map: height_m, slope_x_deg (grade along map x, degrees), slope_y_deg (banking),
/// hill: {height_m, diameter_m, at_m (arc length along the track's centreline) or x_m/y_m}, bumps: {height_m,
/// wavelength_m}. `hill_at` receives at_m when given (the caller places it on the track); NaN otherwise.
GroundSurface load_ground(config::Reader& reader, double& hill_at_m);

}  // namespace kart::sim
