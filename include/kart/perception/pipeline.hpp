#pragma once
// The perception core: a LiDAR cloud in, a 0..100 cost grid out (no middleware).
// Stages: transform to base and crop -> ground removal (RANSAC) -> flatten obstacles into an occupancy grid
// centred on the LiDAR -> Gaussian blur into the cost grid whose walls join the cones and whose valley follows
// the middle of the track. PCL and OpenCV stay inside the implementation files.
#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <vector>

#include "kart/common/types.hpp"
#include "kart/perception/params.hpp"

namespace kart::perception {

/// What became of one input point.
enum class PointLabel : std::uint8_t {
  invalid = 0,      ///< non-finite or all-zero coordinates (no return)
  cropped = 1,      ///< outside the region of interest or on the kart itself
  ground = 2,       ///< on the ground plane
  obstacle = 3,     ///< above the plane, within the obstacle height band: flattened into the grid
  below_ground = 4, ///< below the plane by more than the threshold (noise, multipath, a ditch)
  above_band = 5,   ///< higher than the obstacle band (overhead)
  skipped = 6,      ///< dropped by the decimation of an oversized cloud
  isolated = 7,     ///< an obstacle return with no neighbour along its ring (rain, dust: RoiParams isolation)
};

/// Per-frame results and timings. `reason` is a static string ("" when the grid is ok).
struct FrameStats {
  std::int64_t crop_ns = 0;
  std::int64_t ground_ns = 0;
  std::int64_t flatten_ns = 0;
  std::int64_t blur_ns = 0;
  std::int64_t total_ns = 0;
  std::size_t input_points = 0;
  std::size_t valid_points = 0;     ///< finite, non-zero points considered
  std::size_t cropped_points = 0;   ///< points handed to ground removal
  std::size_t ground_points = 0;
  std::size_t obstacle_points = 0;
  std::size_t isolated_points = 0;  ///< obstacle returns dropped as isolated (rain, dust)
  bool decimated = false;           ///< input exceeded max_input_points
  bool plane_found = false;
  bool plane_from_previous = false; ///< fast path: the previous frame's plane won the RANSAC
  int local_ground_bins = 0;        ///< bins of the local ground fitted this frame (LocalGroundParams)
  /// Ground plane in base: n . p + d = 0 with |n| = 1, n.z > 0; height above ground = n . p + d.
  Eigen::Vector4d plane_base = Eigen::Vector4d(0, 0, 1, 0);
  double lidar_height_m = 0.0;      ///< height of the LiDAR above the plane
  double plane_tilt_rad = 0.0;      ///< angle of the plane's normal from +z_base
  double sigma_along_m = 0.0;       ///< blur used along the track (grid rows)
  double sigma_across_m = 0.0;      ///< blur used across the track (grid columns)
  double track_width_m = 0.0;       ///< smoothed estimate (auto_tune), else the configured default
  double cone_spacing_m = 0.0;
  int cone_links = 0;               ///< neighbouring cones joined into walls before the blur (fast mode)
  bool blur_measured = false;       ///< the estimates were updated from this frame
  double memory_radius_m = 0.0;     ///< the blind zone's radius round the LiDAR this frame (0: memory off)
  std::size_t remembered_cells = 0; ///< occupied cells carried from earlier frames (in the blind zone, not seen now)
  bool memory_reset = false;        ///< the memory started afresh (no odometry, a gap, a reset)
  /// Scan-to-map registration: remembered points matched with this scan, and the correction applied to the
  /// carried memory (0 when none was taken).
  std::size_t memory_matches = 0;
  double memory_shift_m = 0.0;
  double memory_turn_rad = 0.0;
  /// The mount in use is the one the ground gave (find_mount_after_frames), not the configured T_base_lidar.
  bool mount_from_ground = false;
  GridQuality quality = GridQuality::empty;
  const char* reason = "";
};

/// The kart's motion as its odometry reports it at the time of a cloud (for the blind-zone memory, see
/// MemoryParams). The pipeline integrates it over the time between clouds, which it measures on the sensor's own
/// clock (the span of the points' times per revolution, times the revolutions between the clouds' sequence
/// numbers), so that it holds in lockstep simulation as on the kart. `known = false`: no odometry (the memory is
/// dropped).
struct Odometry {
  bool known = false;
  double speed_mps = 0.0;      ///< along the base's x axis
  double yaw_rate_radps = 0.0; ///< positive turning left
};

class Pipeline {
 public:
  /// Throws config::ConfigError on invalid parameters. T_base_lidar maps lidar points into base.
  explicit Pipeline(const PerceptionParams& params, const Eigen::Isometry3d& T_base_lidar);
  ~Pipeline();
  Pipeline(Pipeline&&) noexcept;
  Pipeline& operator=(Pipeline&&) noexcept;
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Processes one cloud (points in the lidar frame). Never throws. Always fills `grid_out` (size, origin,
  /// stamp and seq of the cloud, quality); returns true when the quality is ok. On bad input the grid is
  /// degraded (plane not found: the nominal plane z_base = 0 or the previous one is used; input decimated) or
  /// empty (all cells -1), `stats.reason` says why, and the event is counted and logged at a limited rate.
  /// After the first frames it allocates only when a cloud is larger than any seen before.
  bool process(const PointCloud& cloud_lidar, CostGrid& grid_out, FrameStats& stats);
  /// The same, with the kart's odometry: obstacles that move into the blind zone round the LiDAR stay in the grid.
  bool process(const PointCloud& cloud_lidar, const Odometry& odometry, CostGrid& grid_out, FrameStats& stats);

  /// The obstacle points of the last frame, in base (frame_id "base"), with their intensity, ring and time.
  const PointCloud& non_ground_base() const;
  /// One label per input point of the last frame (empty when the cloud was decimated).
  const std::vector<PointLabel>& labels() const;
  /// The last frame's occupancy before the blur, 0/1 per cell, same layout as the cost grid.
  const std::vector<std::uint8_t>& occupancy() const;
  /// Obstacle positions (base frame, m) the blind-zone memory holds after the last frame.
  const std::vector<Eigen::Vector2f>& remembered() const;
  /// Forgets the previous plane, the blur estimates and the memory (e.g. after a gap in the data).
  void reset();
  /// The mount in use: the configured T_base_lidar, or the one the ground gave when it was not where that says.
  Eigen::Isometry3d T_base_lidar() const;
  /// Whether the mount in use came from the ground (GroundParams::find_mount_after_frames).
  bool mount_from_ground() const;

  const PerceptionParams& params() const;
  /// Frames whose grid was degraded or empty since construction.
  std::uint64_t bad_frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kart::perception
