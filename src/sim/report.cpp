#include "kart/sim/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "kart/sim/limit_lap.hpp"

namespace kart::sim {
namespace {

using Json = nlohmann::ordered_json;

// A figure of the report, to six significant digits as it has always been shown; null when it is not finite.
Json figure(double v) {
  if (!std::isfinite(v)) return nullptr;
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

Json figures(const std::vector<double>& values) {
  Json out = Json::array();
  for (double v : values) out.push_back(figure(v));
  return out;
}

}  // namespace

LatencyStats latency_stats(std::vector<double> latencies_ms) {
  LatencyStats s;
  latencies_ms.erase(std::remove_if(latencies_ms.begin(), latencies_ms.end(), [](double v) { return !std::isfinite(v); }),
                     latencies_ms.end());
  s.samples = latencies_ms.size();
  if (latencies_ms.empty()) return s;
  std::sort(latencies_ms.begin(), latencies_ms.end());
  // Nearest-rank percentiles.
  auto rank = [&](double p) {
    const std::size_t n = latencies_ms.size();
    std::size_t k = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(n)));
    return latencies_ms[std::clamp<std::size_t>(k, 1, n) - 1];
  };
  s.p50_ms = rank(50.0);
  s.p99_ms = rank(99.0);
  return s;
}

void fill_from_summary(RunReport& r, const Track& track, const LapSummary& s) {
  r.has_lap = track.has_lap;
  r.track_length_m = track.length_m;
  r.laps_completed = s.laps_completed;
  r.lap_times_s = s.lap_times_s;
  r.avg_speed_mps = s.avg_speed_mps;
  r.cone_hits = s.cone_hits;
  r.min_cone_clearance_m = s.min_cone_clearance_m;
  r.obstacle_hits = s.obstacle_hits;
  r.off_track = s.off_track;
  r.off_track_at_m = s.off_track_at_m;
  r.stopped = s.stopped;
  r.cross_track_rms_m = s.cross_track_rms_m;
  r.cross_track_max_m = s.cross_track_max_m;
  r.distance_m = s.distance_m;
  r.final_pose = s.final_pose;
  r.final_cross_track_m = s.final_cross_track_m;
  if (r.track.empty()) r.track = track.name;
}

void fill_track_and_limit(RunReport& r, const Track& track, const VehicleParams& vehicle) {
  r.track_width_min_m = track.min_width_m();
  r.track_width_max_m = track.max_width_m();
  r.cone_spacing_m = track.median_cone_spacing_m();
  const CentrelineLimit limit = centreline_limit(track, vehicle);
  r.centreline_limit_lap_s = limit.standing_lap_s;
  r.centreline_limit_flying_lap_s = limit.flying_lap_s;
  r.limit_fractions.clear();
  for (std::size_t i = 0; i < r.lap_times_s.size(); ++i)
    r.limit_fractions.push_back(limit_fraction(limit, r.lap_times_s[i], i == 0));
}

std::string to_json(const RunReport& r) {
  Json o = Json::object();
  o["track"] = r.track;
  o["mode"] = r.mode;
  o["lockstep"] = r.lockstep;
  o["has_lap"] = r.has_lap;
  o["track_length_m"] = figure(r.track_length_m);
  o["track_width_m"] = {{"min", figure(r.track_width_min_m)}, {"max", figure(r.track_width_max_m)}};
  o["cone_spacing_m"] = figure(r.cone_spacing_m);
  o["centreline_limit_lap_s"] = figure(r.centreline_limit_lap_s);
  o["centreline_limit_flying_lap_s"] = figure(r.centreline_limit_flying_lap_s);
  o["laps_requested"] = r.laps_requested;
  o["laps_completed"] = r.laps_completed;
  o["lap_times_s"] = figures(r.lap_times_s);
  o["limit_fractions"] = figures(r.limit_fractions);
  o["avg_speed_mps"] = figure(r.avg_speed_mps);
  o["cone_hits"] = r.cone_hits;
  o["obstacle_hits"] = r.obstacle_hits;
  o["off_track"] = r.off_track;
  o["off_track_at_m"] = r.off_track ? figure(r.off_track_at_m) : Json(nullptr);
  o["stopped"] = r.stopped;
  o["cross_track_rms_m"] = figure(r.cross_track_rms_m);
  o["cross_track_max_m"] = figure(r.cross_track_max_m);
  o["distance_m"] = figure(r.distance_m);
  o["final_pose"] = {{"x_m", figure(r.final_pose.x_m)},
                     {"y_m", figure(r.final_pose.y_m)},
                     {"yaw_rad", figure(r.final_pose.yaw_rad)}};
  o["final_cross_track_m"] = figure(r.final_cross_track_m);
  o["min_cone_clearance_m"] = figure(r.min_cone_clearance_m);
  o["final_cone_clearance_m"] = figure(r.final_cone_clearance_m);
  o["sim_time_s"] = figure(r.sim_time_s);
  o["wall_time_s"] = figure(r.wall_time_s);
  o["latency_ms"] = {{"p50", figure(r.latency.p50_ms)},
                     {"p99", figure(r.latency.p99_ms)},
                     {"samples", r.latency.samples}};
  o["frames"] = r.frames;
  o["frames_dropped"] = r.frames_dropped;
  o["result"] = r.result;
  // Bytes that are not UTF-8 (a track file's name can hold any) become U+FFFD rather than failing the report.
  return o.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

void write_report_json(const RunReport& report, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot open the report for writing");
  out << to_json(report);
  out.flush();
  if (!out) throw std::runtime_error(path + ": cannot write the report");
}

RunExit run_exit(const RunReport& r) {
  if (r.off_track) return RunExit::off_track;
  if (r.cone_hits > 0 || r.obstacle_hits > 0) return RunExit::cone_hits;
  if (r.result == "completed" || r.result == "reached the end of the open track" ||
      r.result == "stopped after the finish line")
    return RunExit::ok;
  if (r.result == "stopped") return RunExit::stopped;
  if (r.result == "sim time limit" || r.result == "wall-clock limit") return RunExit::limit;
  return RunExit::error;
}

const char* run_exit_help() {
  return "Exit codes: 0 every lap completed (or the open track's end reached, or the kart stopped after its finish\n"
         "  line) with no cone hit and never off track;\n"
         "  1 error (bad input, a participant died, the kart never armed, interrupted); 2 wrong command line;\n"
         "  3 the kart stopped before finishing; 4 the simulated-time or wall-clock limit ended the run;\n"
         "  5 the kart left the track; 6 the kart touched a cone (and never left the track).";
}

}  // namespace kart::sim
