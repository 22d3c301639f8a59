#pragma once
// The run report, written as JSON.
#include <string>
#include <vector>

#include "kart/common/vehicle.hpp"
#include "kart/sim/lap.hpp"

namespace kart::sim {

struct LatencyStats {
  double p50_ms = 0.0;
  double p99_ms = 0.0;
  std::size_t samples = 0;
};

/// Percentiles of sensor-to-command latencies (ms); zeros for an empty list.
LatencyStats latency_stats(std::vector<double> latencies_ms);

struct RunReport {
  std::string track;            ///< track name or file
  std::string mode;             ///< driving mode, e.g. "paper" or "fast"
  bool lockstep = false;
  bool has_lap = false;
  double track_length_m = 0.0;
  double track_width_min_m = 0.0;  ///< narrowest and widest corridor along the centreline
  double track_width_max_m = 0.0;
  double cone_spacing_m = 0.0;     ///< median distance from a boundary cone to the nearest cone of its kind
  double centreline_limit_lap_s = 0.0;         ///< the vehicle's limits along the centreline, from standstill
  double centreline_limit_flying_lap_s = 0.0;  ///< the same, a flying lap (closed tracks)
  std::vector<double> limit_fractions;         ///< per completed lap: limit lap time / lap time (1 = at the limit)
  int laps_requested = 0;
  int laps_completed = 0;
  std::vector<double> lap_times_s;
  double avg_speed_mps = 0.0;
  int cone_hits = 0;
  int obstacle_hits = 0;  ///< stationary obstacles (sim.yaml obstacle:) touched
  bool off_track = false;
  double off_track_at_m = -1.0;  ///< driven distance when it first left the track; -1 (null in JSON): never
  bool stopped = false;
  double cross_track_rms_m = 0.0;
  double cross_track_max_m = 0.0;
  double distance_m = 0.0;
  Pose2 final_pose;                  ///< T_map_base where the run ended
  double final_cross_track_m = 0.0;  ///< signed cross-track error there (left +)
  double min_cone_clearance_m = 0.0;    ///< LapSummary::min_cone_clearance_m: how close the run came to a cone
  double final_cone_clearance_m = 0.0;  ///< gap from the kart's outline to the nearest cone's footprint there
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  LatencyStats latency;
  long long frames = 0;
  long long frames_dropped = 0;
  std::string result;           ///< short outcome, e.g. "completed", "stopped: dead end", "participant died: planner"
};

/// Copies the lap evaluation into the report (laps, times, speed, hits, off-track, errors, distance, stopped).
void fill_from_summary(RunReport& report, const Track& track, const LapSummary& summary);

/// The track's widths and cone spacing, its centreline limit for this vehicle and each lap's fraction of it
/// (call after fill_from_summary).
void fill_track_and_limit(RunReport& report, const Track& track, const VehicleParams& vehicle);
/// JSON text (an object, keys in a fixed order, numbers to six significant digits, non-finite ones as null).
std::string to_json(const RunReport& report);
/// Writes to_json() to a file; throws std::runtime_error when it cannot.
void write_report_json(const RunReport& report, const std::string& path);

/// The exit codes of `kart sim` and `kart up --sim`: a script can trust 0 to mean a clean run.
enum class RunExit : int {
  ok = 0,            ///< every lap asked for completed (or the open track's end reached), no cone hit, never off track
  error = 1,         ///< bad input, a participant died, the stack never armed the kart, interrupted
  usage = 2,         ///< the command line was wrong (CLI11)
  stopped = 3,       ///< the kart came to a standstill before finishing (a dead end, a stop it could not resume from)
  limit = 4,         ///< the simulated-time or wall-clock limit ended the run before it finished
  off_track = 5,     ///< the kart left the track at some point (whatever else happened)
  cone_hits = 6,     ///< the kart touched at least one cone or obstacle, never off track (whatever else happened)
};
/// The exit code of a run: off track, then cone hits, then the result (completed, stopped, limit, other).
RunExit run_exit(const RunReport& report);
/// The exit codes as lines for --help.
const char* run_exit_help();

}  // namespace kart::sim
