#pragma once
// The LiDAR's mount from the ground it sees: roll, pitch and height above the ground from the ground plane, with
// the configured x, y and yaw kept (the ground cannot tell them). Used by `kart calibrate lidar` on recordings or
// live data, and by the perception pipeline when the ground is not where the configured T_base_lidar puts it.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace kart::perception {

struct MountSearchParams {
  /// Largest angle between the ground's normal and the configured up axis, rad: the mount's tilt error plus the
  /// ground's own slope. 15 deg covers a mount 10 deg off on a 5 deg slope.
  double max_tilt_rad = 0.2617993877991494;
  /// The LiDAR's height above the ground must lie in this range, m (a sensor standing on the ground: a few cm).
  double min_height_m = 0.02;
  double max_height_m = 4.0;
  /// A point within this distance of the plane is ground, m.
  double distance_threshold_m = 0.05;
  /// Only points within this horizontal distance of the LiDAR are used, m: the ground near the kart.
  double max_range_m = 15.0;
  int iterations = 200;         ///< RANSAC hypotheses
  int sample_points = 4096;     ///< points drawn (evenly strided) for scoring hypotheses
  std::size_t min_inliers = 300;
  std::uint64_t seed = 0x9e3779b97f4a7c15ull;
};

struct MountEstimate {
  bool found = false;
  /// The ground in the LiDAR frame: n . p + d = 0, |n| = 1, the LiDAR above it (d > 0 is its height).
  Eigen::Vector4d plane_lidar = Eigen::Vector4d(0, 0, 1, 0);
  double height_m = 0.0;   ///< the LiDAR's height above the ground
  double roll_rad = 0.0;   ///< of T_base_lidar: about x, then pitch about y (+ = nose down), then the yaw kept
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;    ///< kept from the configured mount
  std::size_t inliers = 0;
  std::size_t points = 0;  ///< points considered (within max_range_m)
  double rms_m = 0.0;      ///< inliers' distance from the plane
  /// The corrected T_base_lidar: configured x, y and yaw; roll, pitch and height from the ground.
  Eigen::Isometry3d T_base_lidar = Eigen::Isometry3d::Identity();
  /// Why nothing was found (empty when found).
  std::string reason;
};

/// Finds the ground among `points_lidar` (a revolution or more) and derives the mount from it. The search is
/// wide: any plane within max_tilt_rad of the configured up axis and at a plausible height, the one with the most
/// inliers, refined by least squares.
MountEstimate estimate_mount(std::span<const Eigen::Vector3f> points_lidar, const Eigen::Isometry3d& configured,
                             const MountSearchParams& params = {});

/// Roll, pitch and yaw (rad) of a rotation built as yaw about z, then pitch about y, then roll about x.
Eigen::Vector3d roll_pitch_yaw(const Eigen::Matrix3d& r);

/// The vehicle.yaml line for a mount: `T_base_lidar: {x_m: ..., roll_deg: ...}`.
std::string format_T_base_lidar(const Eigen::Isometry3d& T_base_lidar);

}  // namespace kart::perception
