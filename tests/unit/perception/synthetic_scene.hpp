#pragma once
// VLP-16-like synthetic clouds with known truth, for the perception tests and benchmarks: rays from a sensor
// on the kart intersected with a (possibly sloped) ground plane and traffic cones (vertical frustums).
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

#include "kart/common/types.hpp"

namespace kart::perception::synthetic {

struct Cone {
  double x_m = 0.0;  ///< base frame
  double y_m = 0.0;
  double height_m = 0.70;       ///< evGrandPrix 28" traffic cone
  double base_radius_m = 0.16;
  double top_radius_m = 0.03;
};

/// Small Formula Student cone (228 x 325 mm).
inline Cone fs_cone(double x_m, double y_m) { return Cone{x_m, y_m, 0.325, 0.114, 0.025}; }

struct SceneSpec {
  int beams = 16;                     ///< evenly spaced from min to max elevation
  double min_elevation_deg = -15.0;
  double max_elevation_deg = 15.0;
  double azimuth_step_deg = 0.2;      ///< 1800 firings per revolution at 10 Hz
  Eigen::Isometry3d T_base_lidar = Eigen::Translation3d(0.6, 0.0, 0.75) * Eigen::Isometry3d::Identity();
  bool ground = true;
  double slope_rad = 0.0;             ///< ground rises by tan(slope) per metre along slope_direction
  double slope_direction_rad = 0.0;   ///< direction of steepest ascent in base (0 = forward)
  std::vector<Cone> cones;
  /// Surroundings (buildings, trees) as a vertical cylinder around the sensor that catches the upward beams, as
  /// outdoors where a VLP-16 returns about 29k points per revolution; 0 = open sky.
  double surround_radius_m = 35.0;
  double surround_height_m = 15.0;
  double range_noise_m = 0.02;        ///< 1 sigma, along the ray
  double dropout = 0.03;              ///< probability that a return is lost
  double max_range_m = 100.0;
  /// Cone returns lower than this above the ground are labelled cone_base: no ground filter can tell them from
  /// the ground under the sensor's noise; the metrics leave them out.
  double dont_care_height_m = 0.06;
  std::uint64_t seed = 1;
};

enum class Truth : std::uint8_t { ground, cone, cone_base, surround };

struct Scene {
  PointCloud cloud_lidar;
  std::vector<Truth> truth;        ///< per point
  std::vector<int> cone_of_point;  ///< per point, -1 for ground
  std::vector<int> hits_per_cone;  ///< returns above the don't-care height per cone
};

/// Ground height at base (x, y) for the spec's plane.
double ground_z(const SceneSpec& spec, double x_m, double y_m);

Scene render(const SceneSpec& spec);

/// Straight track along +x_base centred on y = 0: cones every spacing from x_from to x_to on y = +-width/2.
std::vector<Cone> straight_track(double width_m, double spacing_m, double x_from_m, double x_to_m, bool fs_cones);
/// Circular track tangent to +x_base at the base origin. radius_m > 0 turns left (centre at (0, radius)),
/// < 0 turns right. Cones every spacing along each edge, from arc length s_from to s_to of the centreline.
std::vector<Cone> arc_track(double radius_m, double width_m, double spacing_m, double s_from_m, double s_to_m,
                            bool fs_cones);
/// Lateral position (y_base) of the arc track's centreline at base x (|x| < |radius|).
double arc_centre_y(double radius_m, double x_m);

}  // namespace kart::perception::synthetic
