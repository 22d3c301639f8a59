#pragma once
// The run report, written as JSON.
#include <string>
#include <vector>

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
  int laps_requested = 0;
  int laps_completed = 0;
  std::vector<double> lap_times_s;
  double avg_speed_mps = 0.0;
  int cone_hits = 0;
  bool off_track = false;
  bool stopped = false;
  double cross_track_rms_m = 0.0;
  double cross_track_max_m = 0.0;
  double distance_m = 0.0;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  LatencyStats latency;
  long long frames = 0;
  long long frames_dropped = 0;
  std::string result;           ///< short outcome, e.g. "completed", "stopped: dead end", "participant died: planner"
};

/// Copies the lap evaluation into the report (laps, times, speed, hits, off-track, errors, distance, stopped).
void fill_from_summary(RunReport& report, const Track& track, const LapSummary& summary);

/// JSON text (an object, keys in a fixed order, non-finite numbers as null).
std::string to_json(const RunReport& report);
/// Writes to_json() to a file; throws std::runtime_error when it cannot.
void write_report_json(const RunReport& report, const std::string& path);

/// JSON string literal with quotes, escaping quotes, backslashes and control characters.
std::string json_quote(const std::string& text);

}  // namespace kart::sim
