#include "kart/sim/track.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kart::sim {

const char* to_string(ConeKind kind) {
  switch (kind) {
    case ConeKind::left: return "blue";
    case ConeKind::right: return "yellow";
    case ConeKind::orange: return "orange";
    case ConeKind::big_orange: return "big_orange";
    case ConeKind::unknown: break;
  }
  return "unknown";
}

namespace {

double seg_len(const CentrelinePoint& a, const CentrelinePoint& b) { return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m); }

struct SegmentHit {
  double dist_sq = std::numeric_limits<double>::infinity();
  std::size_t seg = 0;
  double t = 0.0;
};

}  // namespace

void Track::finalize() {
  if (centreline.size() < 2) throw TrackError(name + ": the centreline needs at least 2 points");
  double s = 0.0;
  centreline[0].s_m = 0.0;
  for (std::size_t i = 1; i < centreline.size(); ++i) {
    s += seg_len(centreline[i - 1], centreline[i]);
    centreline[i].s_m = s;
  }
  if (has_lap) s += seg_len(centreline.back(), centreline.front());
  length_m = s;
}

std::size_t Track::segment_count() const {
  if (centreline.size() < 2) return 0;
  return has_lap ? centreline.size() : centreline.size() - 1;
}

TrackProjection Track::project(double x_m, double y_m, std::optional<std::size_t> hint_segment,
                               std::size_t window) const {
  TrackProjection out;
  const std::size_t n = centreline.size();
  const std::size_t segs = segment_count();
  if (segs == 0) return out;

  auto test = [&](std::size_t i, SegmentHit& best) {
    const CentrelinePoint& a = centreline[i];
    const CentrelinePoint& b = centreline[(i + 1) % n];
    const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
    const double l2 = dx * dx + dy * dy;
    double t = l2 > 0.0 ? ((x_m - a.x_m) * dx + (y_m - a.y_m) * dy) / l2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    const double fx = a.x_m + t * dx - x_m, fy = a.y_m + t * dy - y_m;
    const double d2 = fx * fx + fy * fy;
    if (d2 < best.dist_sq) best = {d2, i, t};
  };

  SegmentHit best;
  bool done = false;
  if (hint_segment && *hint_segment < segs && 2 * window + 1 < segs) {
    const long h = static_cast<long>(*hint_segment);
    const long w = static_cast<long>(window);
    for (long k = h - w; k <= h + w; ++k) {
      long i = k;
      if (has_lap) i = ((k % static_cast<long>(segs)) + static_cast<long>(segs)) % static_cast<long>(segs);
      else if (k < 0 || k >= static_cast<long>(segs)) continue;
      test(static_cast<std::size_t>(i), best);
    }
    // Accept the local answer while the point is plausibly on this branch of the track.
    const CentrelinePoint& c = centreline[best.seg];
    const double reach = std::max(c.width_left_m, c.width_right_m) + 3.0;
    done = best.dist_sq <= reach * reach;
  }
  if (!done) {
    best = SegmentHit{};
    for (std::size_t i = 0; i < segs; ++i) test(i, best);
  }

  const CentrelinePoint& a = centreline[best.seg];
  const CentrelinePoint& b = centreline[(best.seg + 1) % n];
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  const double len = std::hypot(dx, dy);
  out.segment = best.seg;
  out.s_m = a.s_m + best.t * len;
  if (has_lap && out.s_m >= length_m) out.s_m -= length_m;
  out.heading_rad = std::atan2(dy, dx);
  out.width_left_m = a.width_left_m + best.t * (b.width_left_m - a.width_left_m);
  out.width_right_m = a.width_right_m + best.t * (b.width_right_m - a.width_right_m);
  const double cross = len > 0.0 ? (dx * (y_m - a.y_m) - dy * (x_m - a.x_m)) / len : 0.0;
  const bool open_end = !has_lap && ((best.seg == 0 && best.t <= 0.0) || (best.seg + 1 == segs && best.t >= 1.0));
  if (open_end) {
    out.lateral_m = cross;  // beyond an open end: offset from the extended end segment
  } else {
    const double d = std::sqrt(best.dist_sq);
    out.lateral_m = cross >= 0.0 ? d : -d;
  }
  return out;
}

bool Track::inside(double x_m, double y_m, double tolerance_m) const {
  if (segment_count() == 0) return false;
  const TrackProjection p = project(x_m, y_m);
  return p.lateral_m <= p.width_left_m + tolerance_m && p.lateral_m >= -(p.width_right_m + tolerance_m);
}

double Track::cross_track_error_m(double x_m, double y_m) const { return project(x_m, y_m).lateral_m; }

std::optional<std::size_t> Track::nearest_cone(double x_m, double y_m) const {
  std::optional<std::size_t> best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < cones.size(); ++i) {
    const double dx = cones[i].x_m - x_m, dy = cones[i].y_m - y_m;
    const double d2 = dx * dx + dy * dy;
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  return best;
}

Pose2 Track::pose_at(double s_m) const {
  Pose2 pose;
  const std::size_t n = centreline.size();
  if (n < 2) {
    if (n == 1) pose = {centreline[0].x_m, centreline[0].y_m, 0.0};
    return pose;
  }
  if (has_lap && length_m > 0.0) {
    s_m = std::fmod(s_m, length_m);
    if (s_m < 0.0) s_m += length_m;
  } else {
    s_m = std::clamp(s_m, 0.0, length_m);
  }
  // Binary search for the segment holding s.
  auto it = std::upper_bound(centreline.begin(), centreline.end(), s_m,
                             [](double s, const CentrelinePoint& p) { return s < p.s_m; });
  std::size_t i = static_cast<std::size_t>(std::max<long>(0, (it - centreline.begin()) - 1));
  if (!has_lap && i + 1 >= n) i = n - 2;
  const CentrelinePoint& a = centreline[i];
  const CentrelinePoint& b = centreline[(i + 1) % n];
  const double len = seg_len(a, b);
  const double t = len > 0.0 ? std::clamp((s_m - a.s_m) / len, 0.0, 1.0) : 0.0;
  pose.x_m = a.x_m + t * (b.x_m - a.x_m);
  pose.y_m = a.y_m + t * (b.y_m - a.y_m);
  pose.yaw_rad = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
  return pose;
}

double Track::min_width_m() const {
  double w = std::numeric_limits<double>::infinity();
  for (const auto& c : centreline) w = std::min(w, c.width_left_m + c.width_right_m);
  return centreline.empty() ? 0.0 : w;
}

double Track::max_width_m() const {
  double w = 0.0;
  for (const auto& c : centreline) w = std::max(w, c.width_left_m + c.width_right_m);
  return w;
}

double Track::median_cone_spacing_m() const {
  std::vector<double> nearest;
  for (std::size_t i = 0; i < cones.size(); ++i) {
    const Cone& a = cones[i];
    if (a.kind != ConeKind::left && a.kind != ConeKind::right) continue;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < cones.size(); ++k)
      if (k != i && cones[k].kind == a.kind)
        best = std::min(best, std::hypot(cones[k].x_m - a.x_m, cones[k].y_m - a.y_m));
    if (std::isfinite(best)) nearest.push_back(best);
  }
  if (nearest.empty()) return 0.0;
  std::nth_element(nearest.begin(), nearest.begin() + static_cast<long>(nearest.size() / 2), nearest.end());
  return nearest[nearest.size() / 2];
}

namespace geometry {

double polyline_length(const std::vector<Point2>& pl, bool closed) {
  double l = 0.0;
  for (std::size_t i = 1; i < pl.size(); ++i) l += std::hypot(pl[i].x_m - pl[i - 1].x_m, pl[i].y_m - pl[i - 1].y_m);
  if (closed && pl.size() > 2) l += std::hypot(pl.front().x_m - pl.back().x_m, pl.front().y_m - pl.back().y_m);
  return l;
}

std::vector<Point2> resample(const std::vector<Point2>& pl, double step_m, bool closed) {
  std::vector<Point2> out;
  if (pl.size() < 2 || !(step_m > 0.0)) return pl;
  std::vector<Point2> pts = pl;
  if (closed) pts.push_back(pl.front());
  const double total = polyline_length(pts, false);
  if (!(total > 0.0)) return {pl.front()};
  const std::size_t count = std::max<std::size_t>(closed ? 3 : 2, static_cast<std::size_t>(std::lround(total / step_m)));
  const double step = total / static_cast<double>(closed ? count : count - 1);
  out.reserve(count);
  std::size_t seg = 0;
  double seg_start = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    const double s = std::min(total, k * step);
    while (seg + 2 < pts.size()) {
      const double l = std::hypot(pts[seg + 1].x_m - pts[seg].x_m, pts[seg + 1].y_m - pts[seg].y_m);
      if (seg_start + l >= s) break;
      seg_start += l;
      ++seg;
    }
    const Point2& a = pts[seg];
    const Point2& b = pts[seg + 1];
    const double l = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    const double t = l > 0.0 ? std::clamp((s - seg_start) / l, 0.0, 1.0) : 0.0;
    out.push_back({a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)});
  }
  return out;
}

double distance_to_polyline(const std::vector<Point2>& pl, Point2 p, bool closed) {
  double best = std::numeric_limits<double>::infinity();
  if (pl.size() == 1) return std::hypot(p.x_m - pl[0].x_m, p.y_m - pl[0].y_m);
  const std::size_t segs = closed ? pl.size() : pl.size() - 1;
  for (std::size_t i = 0; i < segs && pl.size() > 1; ++i) {
    const Point2& a = pl[i];
    const Point2& b = pl[(i + 1) % pl.size()];
    const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
    const double l2 = dx * dx + dy * dy;
    const double t = l2 > 0.0 ? std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(a.x_m + t * dx - p.x_m, a.y_m + t * dy - p.y_m));
  }
  return best;
}

namespace {
double orient(const Point2& a, const Point2& b, const Point2& c) {
  return (b.x_m - a.x_m) * (c.y_m - a.y_m) - (b.y_m - a.y_m) * (c.x_m - a.x_m);
}
bool segments_cross(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  if (std::max(a.x_m, b.x_m) < std::min(c.x_m, d.x_m) || std::max(c.x_m, d.x_m) < std::min(a.x_m, b.x_m) ||
      std::max(a.y_m, b.y_m) < std::min(c.y_m, d.y_m) || std::max(c.y_m, d.y_m) < std::min(a.y_m, b.y_m))
    return false;
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  return ((o1 > 0) != (o2 > 0)) && ((o3 > 0) != (o4 > 0)) && o1 != 0 && o2 != 0 && o3 != 0 && o4 != 0;
}
}  // namespace

bool self_intersects(const std::vector<Point2>& pl, bool closed) {
  const std::size_t n = pl.size();
  if (n < 4) return false;
  const std::size_t segs = closed ? n : n - 1;
  for (std::size_t i = 0; i < segs; ++i) {
    for (std::size_t j = i + 2; j < segs; ++j) {
      if (closed && i == 0 && j == segs - 1) continue;  // neighbours through the closing point
      if (segments_cross(pl[i], pl[(i + 1) % n], pl[j], pl[(j + 1) % n])) return true;
    }
  }
  return false;
}

bool polylines_intersect(const std::vector<Point2>& a, bool a_closed, const std::vector<Point2>& b, bool b_closed) {
  if (a.size() < 2 || b.size() < 2) return false;
  const std::size_t sa = a_closed ? a.size() : a.size() - 1;
  const std::size_t sb = b_closed ? b.size() : b.size() - 1;
  for (std::size_t i = 0; i < sa; ++i)
    for (std::size_t j = 0; j < sb; ++j)
      if (segments_cross(a[i], a[(i + 1) % a.size()], b[j], b[(j + 1) % b.size()])) return true;
  return false;
}

double min_radius_m(const std::vector<Point2>& pl, bool closed, std::size_t span) {
  const std::size_t n = pl.size();
  double best = std::numeric_limits<double>::infinity();
  if (n < 2 * span + 1 || span == 0) return best;
  const std::size_t first = closed ? 0 : span;
  const std::size_t last = closed ? n : n - span;
  for (std::size_t i = first; i < last; ++i) {
    const Point2& a = pl[(i + n - span) % n];
    const Point2& b = pl[i];
    const Point2& c = pl[(i + span) % n];
    const double ab = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    const double bc = std::hypot(c.x_m - b.x_m, c.y_m - b.y_m);
    const double ca = std::hypot(a.x_m - c.x_m, a.y_m - c.y_m);
    const double area2 = std::abs(orient(a, b, c));
    if (area2 <= 1e-12) continue;
    best = std::min(best, ab * bc * ca / (2.0 * area2));
  }
  return best;
}

}  // namespace geometry

}  // namespace kart::sim
