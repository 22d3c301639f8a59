#include "kart/sim/limit_lap.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace kart::sim {
namespace {

/// Curvature at each centreline point from the circle through the points about `half_span_m` before and after it.
std::vector<double> curvature(const Track& t, double half_span_m) {
  const std::size_t n = t.centreline.size();
  std::vector<double> k(n, 0.0);
  const double step = t.length_m / static_cast<double>(t.has_lap ? n : n - 1);
  const std::size_t h = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(half_span_m / std::max(step, 1e-6))));
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t a, b;
    if (t.has_lap) {
      a = (i + n - h % n) % n;
      b = (i + h) % n;
    } else {
      a = i >= h ? i - h : 0;
      b = std::min(n - 1, i + h);
      if (a == i || b == i) continue;  // an end: straight on
    }
    const auto& p0 = t.centreline[a];
    const auto& p1 = t.centreline[i];
    const auto& p2 = t.centreline[b];
    const double ax = p1.x_m - p0.x_m, ay = p1.y_m - p0.y_m, bx = p2.x_m - p1.x_m, by = p2.y_m - p1.y_m;
    const double cx = p2.x_m - p0.x_m, cy = p2.y_m - p0.y_m;
    const double la = std::hypot(ax, ay), lb = std::hypot(bx, by), lc = std::hypot(cx, cy);
    if (la < 1e-9 || lb < 1e-9 || lc < 1e-9) continue;
    k[i] = 2.0 * std::abs(ax * by - ay * bx) / (la * lb * lc);  // 1 / circumradius
  }
  return k;
}

double segment_length(const Track& t, std::size_t i) {
  const std::size_t n = t.centreline.size();
  const auto& a = t.centreline[i];
  const auto& b = t.centreline[(i + 1) % n];
  return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
}

}  // namespace

CentrelineLimit centreline_limit(const Track& track, const VehicleParams& vehicle) {
  const std::size_t n = track.centreline.size();
  if (n < 3) throw std::invalid_argument("centreline limit: the track has fewer than 3 centreline points");
  if (!(vehicle.max_lat_accel_mps2 > 0 && vehicle.max_accel_mps2 > 0 && vehicle.max_decel_mps2 > 0 &&
        vehicle.max_speed_mps > 0))
    throw std::invalid_argument("centreline limit: the vehicle's speed, grip, acceleration and braking limits must be > 0");
  const std::vector<double> k = curvature(track, 1.0);
  std::vector<double> cap(n);
  for (std::size_t i = 0; i < n; ++i)
    cap[i] = k[i] > 1e-9 ? std::min(vehicle.max_speed_mps, std::sqrt(vehicle.max_lat_accel_mps2 / k[i]))
                         : vehicle.max_speed_mps;
  const double a = vehicle.max_accel_mps2, d = vehicle.max_decel_mps2;
  // Along a chain of nodes with speed caps and segment lengths: accelerate forward from the first node's cap,
  // brake backward into the last node's cap.
  auto passes = [&](std::vector<double> v, const std::vector<double>& ds) {
    for (std::size_t i = 0; i + 1 < v.size(); ++i) v[i + 1] = std::min(v[i + 1], std::sqrt(v[i] * v[i] + 2.0 * a * ds[i]));
    for (std::size_t i = v.size() - 1; i-- > 0;) v[i] = std::min(v[i], std::sqrt(v[i + 1] * v[i + 1] + 2.0 * d * ds[i]));
    return v;
  };
  auto lap_time = [](const std::vector<double>& v, const std::vector<double>& ds) {
    double t = 0.0;
    for (std::size_t i = 0; i < ds.size(); ++i) {
      const double mean = 0.5 * (v[i] + v[i + 1]);
      if (mean > 0) t += ds[i] / mean;
    }
    return t;
  };
  CentrelineLimit out;
  std::vector<double> ds;
  for (std::size_t i = 0; i + 1 < n; ++i) ds.push_back(segment_length(track, i));
  if (!track.has_lap) {
    std::vector<double> c = cap;
    c.front() = 0.0;  // from standstill at the start; the end may be crossed at speed
    out.speed_mps = passes(c, ds);
    out.standing_lap_s = out.flying_lap_s = lap_time(out.speed_mps, ds);
  } else {
    ds.push_back(segment_length(track, n - 1));  // the closing segment, back to the line
    // Flying: three laps chained, the middle one taken (the first and last settle the wrap-around).
    std::vector<double> c3, ds3;
    for (int r = 0; r < 3; ++r) {
      c3.insert(c3.end(), cap.begin(), cap.end());
      ds3.insert(ds3.end(), ds.begin(), ds.end());
    }
    c3.push_back(cap[0]);
    const std::vector<double> v3 = passes(c3, ds3);
    std::vector<double> fly(v3.begin() + static_cast<long>(n), v3.begin() + static_cast<long>(2 * n) + 1);
    out.flying_lap_s = lap_time(fly, ds);
    fly.pop_back();
    out.speed_mps = fly;
    // Standing: from rest on the line, across it at the speed the flying profile allows there.
    std::vector<double> c1 = cap;
    c1.front() = 0.0;
    c1.push_back(out.speed_mps[0]);
    out.standing_lap_s = lap_time(passes(c1, ds), ds);
  }
  out.max_speed_mps = *std::max_element(out.speed_mps.begin(), out.speed_mps.end());
  return out;
}

double limit_fraction(const CentrelineLimit& limit, double lap_time_s, bool first_lap) {
  if (!(lap_time_s > 0)) return 0.0;
  return (first_lap ? limit.standing_lap_s : limit.flying_lap_s) / lap_time_s;
}

}  // namespace kart::sim
