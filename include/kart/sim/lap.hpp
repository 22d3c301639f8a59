#pragma once
// Lap evaluation: fed with the kart's pose at each simulation step, it counts laps, cone contacts, excursions
// from the corridor and the cross-track error against the true centreline.
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "kart/common/types.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/sim/track.hpp"

namespace kart::sim {

struct LapEvalParams {
  /// A cone's footprint on the ground: its body's radius at the ground and, for cones that stand on one, a square
  /// base plate (half its side; 0: none) aligned with the map, as the simulated cone is (sim::ConeShape). The kart
  /// touches the cone when its outline touches either. The defaults are the 0.7 m kart cone on its 0.38 m plate.
  double cone_radius_m = 0.15;
  double cone_plate_half_width_m = 0.19;
  double off_track_tolerance_m = 0.5;   ///< the kart's centre may pass a boundary by this much (m)
  double lap_fraction = 0.8;            ///< share of the length to drive before a start-line crossing counts
  double standstill_speed_mps = 0.05;   ///< |speed| below this at the end: stopped
  double speed_sample_spacing_m = 0.25; ///< path and speed are kept every this many metres (plot)
};

/// One point of the kart's path (the centre of its footprint), for plotting.
struct PathSample {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double speed_mps = 0.0;
  double distance_m = 0.0;  ///< driven distance up to here
  int lap = 0;              ///< laps completed when this sample was taken
};

struct LapSummary {
  int laps_completed = 0;
  std::vector<double> lap_times_s;   ///< lap 1 from the first sample, then start line to start line
  double distance_m = 0.0;           ///< driven distance (footprint centre)
  double elapsed_s = 0.0;            ///< first to last sample
  double avg_speed_mps = 0.0;        ///< distance / elapsed
  int cone_hits = 0;                 ///< distinct cones touched
  /// Smallest gap from the body's outline to a cone's footprint over the run, among the cones near the body (within
  /// about 2 m); 0 where one was touched, infinite where none came near. How close the lap came to a hit.
  double min_cone_clearance_m = std::numeric_limits<double>::infinity();
  std::vector<std::size_t> hit_cones;  ///< their indices in Track::cones
  int obstacle_hits = 0;             ///< distinct obstacles (set_obstacles) touched
  bool off_track = false;
  double max_off_track_m = 0.0;      ///< deepest excursion past a boundary (0 when always inside)
  double off_track_at_m = -1.0;      ///< driven distance when the kart first left the track (-1: never)
  double cross_track_rms_m = 0.0;
  double cross_track_max_m = 0.0;    ///< largest |cross-track error|
  bool stopped = false;              ///< at a standstill at the last sample
  double progress_m = 0.0;           ///< net progress along the centreline from the start
  Pose2 final_pose;                  ///< T_map_base at the last sample
  double final_cross_track_m = 0.0;  ///< signed cross-track error (left +) at the last sample
  std::vector<PathSample> path;
};

class LapEvaluator {
 public:
  /// Keeps a reference to `track`, which must outlive the evaluator.
  LapEvaluator(const Track& track, const VehicleParams& vehicle, LapEvalParams params = {});

  /// One simulation step: time, T_map_base, speed and steering. Samples with non-increasing time or
  /// non-finite values are counted and dropped.
  void add(double t_s, const Pose2& T_map_base, double speed_mps, double steering_rad);

  /// Stationary obstacles on the track (square footprints aligned with the map), checked like cones.
  struct Obstacle {
    double x_m = 0.0, y_m = 0.0, half_width_m = 0.25;
  };
  void set_obstacles(std::vector<Obstacle> obstacles);

  const LapSummary& summary() const { return summary_; }
  /// m. Gap between the kart's outline at the last sample and the nearest cone's footprint (body or plate);
  /// 0 when touching, infinity without cones or samples.
  double final_cone_clearance_m() const;
  /// m. Gap between the kart's outline at T_map_base and the footprint of the cone at (x, y); 0 when touching.
  double clearance_m(const Pose2& T_map_base, double cone_x_m, double cone_y_m) const;
  std::size_t dropped_samples() const { return dropped_; }
  /// Centre of the footprint for a base pose.
  Point2 footprint_centre(const Pose2& T_map_base) const;

 private:
  void check_cones(const Pose2& T_map_base);
  /// Whether the kart's outline at T_map_base touches the footprint of the cone at (x, y).
  bool touches(const Pose2& T_map_base, double cone_x_m, double cone_y_m) const;
  /// Whether the outline touches a square of half side h aligned with the map, centred at (x, y).
  bool touches_square(const Pose2& T_map_base, double x_m, double y_m, double h) const;

  const Track& track_;
  VehicleParams vehicle_;
  LapEvalParams params_;
  LapSummary summary_;
  std::vector<char> cone_hit_;
  std::vector<Obstacle> obstacles_;
  std::vector<char> obstacle_hit_;
  // Spatial hash of cones: cells of bucket_m.
  double bucket_m_ = 2.0;
  double min_x_m_ = 0.0, min_y_m_ = 0.0;
  int buckets_x_ = 0, buckets_y_ = 0;
  std::vector<std::vector<std::size_t>> buckets_;
  bool have_last_ = false;
  double last_t_s_ = 0.0;
  Point2 last_centre_;
  double first_t_s_ = 0.0;
  double last_lap_t_s_ = 0.0;
  double last_s_m_ = 0.0;
  double distance_at_lap_m_ = 0.0;
  double sum_sq_cte_ = 0.0;
  std::size_t cte_count_ = 0;
  double last_path_distance_m_ = -1e9;
  std::optional<std::size_t> segment_hint_;
  std::size_t dropped_ = 0;
};

}  // namespace kart::sim
