#include "kart/sim/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "kart/sim/limit_lap.hpp"

namespace kart::sim {
namespace {

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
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

std::string json_quote(const std::string& text) {
  std::string out = "\"";
  for (unsigned char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);  // UTF-8 passes through
        }
    }
  }
  out += '"';
  return out;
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
  std::string o = "{\n";
  auto field = [&](const char* key, const std::string& value, bool last = false) {
    o += "  ";
    o += json_quote(key);
    o += ": ";
    o += value;
    o += last ? "\n" : ",\n";
  };
  auto boolean = [](bool b) { return std::string(b ? "true" : "false"); };
  field("track", json_quote(r.track));
  field("mode", json_quote(r.mode));
  field("lockstep", boolean(r.lockstep));
  field("has_lap", boolean(r.has_lap));
  field("track_length_m", number(r.track_length_m));
  field("track_width_m", "{\"min\": " + number(r.track_width_min_m) + ", \"max\": " + number(r.track_width_max_m) + "}");
  field("cone_spacing_m", number(r.cone_spacing_m));
  field("centreline_limit_lap_s", number(r.centreline_limit_lap_s));
  field("centreline_limit_flying_lap_s", number(r.centreline_limit_flying_lap_s));
  field("laps_requested", std::to_string(r.laps_requested));
  field("laps_completed", std::to_string(r.laps_completed));
  std::string laps = "[";
  for (std::size_t i = 0; i < r.lap_times_s.size(); ++i) laps += (i ? ", " : "") + number(r.lap_times_s[i]);
  laps += "]";
  field("lap_times_s", laps);
  std::string fractions = "[";
  for (std::size_t i = 0; i < r.limit_fractions.size(); ++i) fractions += (i ? ", " : "") + number(r.limit_fractions[i]);
  field("limit_fractions", fractions + "]");
  field("avg_speed_mps", number(r.avg_speed_mps));
  field("cone_hits", std::to_string(r.cone_hits));
  field("obstacle_hits", std::to_string(r.obstacle_hits));
  field("off_track", boolean(r.off_track));
  field("off_track_at_m", r.off_track ? number(r.off_track_at_m) : std::string("null"));
  field("stopped", boolean(r.stopped));
  field("cross_track_rms_m", number(r.cross_track_rms_m));
  field("cross_track_max_m", number(r.cross_track_max_m));
  field("distance_m", number(r.distance_m));
  field("final_pose", "{\"x_m\": " + number(r.final_pose.x_m) + ", \"y_m\": " + number(r.final_pose.y_m) +
                         ", \"yaw_rad\": " + number(r.final_pose.yaw_rad) + "}");
  field("final_cross_track_m", number(r.final_cross_track_m));
  field("final_cone_clearance_m", number(r.final_cone_clearance_m));
  field("sim_time_s", number(r.sim_time_s));
  field("wall_time_s", number(r.wall_time_s));
  field("latency_ms", "{\"p50\": " + number(r.latency.p50_ms) + ", \"p99\": " + number(r.latency.p99_ms) +
                          ", \"samples\": " + std::to_string(r.latency.samples) + "}");
  field("frames", std::to_string(r.frames));
  field("frames_dropped", std::to_string(r.frames_dropped));
  field("result", json_quote(r.result), true);
  o += "}\n";
  return o;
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
  if (r.result == "completed" || r.result == "reached the end of the open track") return RunExit::ok;
  if (r.result == "stopped") return RunExit::stopped;
  if (r.result == "sim time limit" || r.result == "wall-clock limit") return RunExit::limit;
  return RunExit::error;
}

const char* run_exit_help() {
  return "Exit codes: 0 every lap completed (or the open track's end reached) with no cone hit and never off track;\n"
         "  1 error (bad input, a participant died, the kart never armed, interrupted); 2 wrong command line;\n"
         "  3 the kart stopped before finishing; 4 the simulated-time or wall-clock limit ended the run;\n"
         "  5 the kart left the track; 6 the kart touched a cone (and never left the track).";
}

}  // namespace kart::sim
