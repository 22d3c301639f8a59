#pragma once
// Types shared by the core libraries. Frames (written down once, see README "Frames and units"):
//   map   - fixed world frame of a track (simulator, reports).
//   base  - rear-axle centre of the kart; x forward, y left, z up (on the ground plane).
//   lidar - the VLP-16's own frame; x forward, y left, z up at the optical centre.
// Yaw is counter-clockwise about +z. Transforms name both frames: p_base = T_base_lidar * p_lidar.
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace kart {

/// One LiDAR return, laid out as the points of rt/kart/lidar/points (x, y, z, intensity, ring, time).
struct PointXYZIRT {
  float x = 0.f;          ///< metres, in the cloud's frame
  float y = 0.f;          ///< metres
  float z = 0.f;          ///< metres
  float intensity = 0.f;  ///< calibrated reflectivity 0..255
  std::uint16_t ring = 0; ///< laser index ordered by elevation, 0 = lowest beam
  float time = 0.f;       ///< seconds, firing time relative to the cloud's stamp (<= 0: fired before it)
};

/// A point cloud with its stamps. `stamp_ns` is host wall-clock time (UTC ns) of the revolution's end;
/// `sensor_stamp_ns` is the same instant on the sensor's clock (hour roll-over resolved), 0 if unknown.
struct PointCloud {
  std::int64_t stamp_ns = 0;
  std::int64_t sensor_stamp_ns = 0;
  std::uint32_t seq = 0;        ///< revolution counter of the source
  std::string frame_id = "lidar";
  std::vector<PointXYZIRT> points;
};

/// Quality of a cost grid, so that a planner can stop safely on a grid it must not trust.
enum class GridQuality : std::uint8_t {
  ok = 0,
  degraded = 1,  ///< e.g. ground plane not found, too few points: the grid's known cells are unreliable
  empty = 2,     ///< no usable points at all
};

/// Cost grid in the base frame, row-major (`cost[row * cols + col]`). Cells are named (row, col):
/// the row index grows forward (+x_base), the column index grows to the kart's right (-y_base).
/// Cell (row, col) has its centre at x = origin_x_m + (row + 0.5) * resolution_m,
///                                     y = origin_y_m - (col + 0.5) * resolution_m.
/// Costs are 0..100; -1 is unknown (no information; the planner treats it as not drivable).
/// As a ROS nav_msgs/OccupancyGrid: width = cols, height = rows, data in the same order, and the origin pose
/// is (origin_x_m, origin_y_m) with yaw -90 deg, so RViz2 draws it where it lies in `base`.
struct CostGrid {
  int rows = 0;
  int cols = 0;
  double resolution_m = 0.1;
  double origin_x_m = 0.0;  ///< base x of the rear edge of row 0
  double origin_y_m = 0.0;  ///< base y of the left edge of column 0
  std::vector<std::int8_t> cost;
  GridQuality quality = GridQuality::empty;
  std::int64_t stamp_ns = 0;  ///< stamp of the source cloud
  std::uint32_t seq = 0;      ///< sequence of the source cloud

  std::int8_t at(int row, int col) const { return cost[static_cast<std::size_t>(row) * cols + col]; }
  std::int8_t& at(int row, int col) { return cost[static_cast<std::size_t>(row) * cols + col]; }
  bool inside(int row, int col) const { return row >= 0 && row < rows && col >= 0 && col < cols; }
  double cell_x_m(int row) const { return origin_x_m + (row + 0.5) * resolution_m; }
  double cell_y_m(int col) const { return origin_y_m - (col + 0.5) * resolution_m; }
  /// The cell holding base point (x, y); may be outside the grid.
  int row_of(double x_m) const { return static_cast<int>(std::floor((x_m - origin_x_m) / resolution_m)); }
  int col_of(double y_m) const { return static_cast<int>(std::floor((origin_y_m - y_m) / resolution_m)); }
};

/// A planar pose: position in metres and yaw in radians (counter-clockwise about +z).
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

}  // namespace kart
