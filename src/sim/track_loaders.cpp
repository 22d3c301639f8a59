#include "kart/common/angles.hpp"
#include "kart/sim/track_loaders.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace kart::sim {
namespace {

std::string at_line(const std::string& where, std::size_t line, const std::string& reason) {
  return where + ":" + std::to_string(line) + ": " + reason;
}

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(std::string_view(line).substr(start, comma == std::string::npos ? std::string::npos
                                                                                        : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// A finite number, or nothing.
std::optional<double> parse_number(const std::string& text) {
  if (text.empty()) return std::nullopt;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') ++first;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last || !std::isfinite(v)) return std::nullopt;
  return v;
}

/// Positions and widths beyond this are not a track (and would make the resampled polylines absurdly long).
constexpr double kMaxCoordinate_m = 1.0e5;
/// Longest centreline accepted (m).
constexpr double kMaxTrackLength_m = 20000.0;

double number_or_throw(const std::string& text, const std::string& where, std::size_t line, const char* column) {
  const auto v = parse_number(text);
  if (!v) throw TrackError(at_line(where, line, std::string("bad number '") + text + "' in column " + column));
  if (std::abs(*v) > kMaxCoordinate_m)
    throw TrackError(at_line(where, line, std::string("value ") + text + " in column " + column + " is out of range (|v| <= 1e5)"));
  return *v;
}

/// Lines of the text with their 1-based numbers, without blank lines and # comments.
std::vector<std::pair<std::size_t, std::string>> content_lines(const std::string& text) {
  std::vector<std::pair<std::size_t, std::string>> out;
  std::size_t line_no = 0, start = 0;
  while (start <= text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) nl = text.size();
    ++line_no;
    std::string line = trim(std::string_view(text).substr(start, nl - start));
    if (!line.empty() && line[0] != '#') out.emplace_back(line_no, std::move(line));
    start = nl + 1;
  }
  return out;
}

double dist(const Point2& a, const Point2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }
Point2 lerp(const Point2& a, const Point2& b, double t) { return {a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)}; }

struct OrderedSide {
  std::vector<Point2> points;
  bool closed = false;
};

/// Orders one side's cones by a nearest-neighbour walk from the cone nearest the start, heading along the start
/// yaw, with a penalty on turning and a hard limit on the gap; cones the walk skipped are inserted where they
/// lengthen the boundary least.
OrderedSide order_side(const std::vector<Point2>& all_pts, const Pose2& start, const TrackLoadOptions& o,
                       const std::string& where, const char* side) {
  // Duplicates (within 1 cm) would make zero-length boundary segments.
  std::vector<Point2> pts;
  for (const Point2& p : all_pts) {
    bool dup = false;
    for (const Point2& q : pts) dup = dup || dist(p, q) < 0.01;
    if (!dup) pts.push_back(p);
  }
  const std::size_t n = pts.size();
  const Point2 s0{start.x_m, start.y_m};
  std::size_t first = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (dist(pts[i], s0) < dist(pts[first], s0)) first = i;
  std::vector<char> used(n, 0);
  std::vector<std::size_t> order{first};
  used[first] = 1;
  double hx = std::cos(start.yaw_rad), hy = std::sin(start.yaw_rad);
  const double max_turn_cos = std::cos(deg_to_rad(110.0));
  bool closed_by_walk = false;
  auto score_of = [&](const Point2& cur, const Point2& p, double* d_out) {
    const double d = dist(cur, p);
    *d_out = d;
    if (d > o.max_cone_gap_m || d <= 1e-9) return std::numeric_limits<double>::infinity();
    const double c = ((p.x_m - cur.x_m) * hx + (p.y_m - cur.y_m) * hy) / d;
    if (order.size() == 1 ? c <= 0.0 : c < max_turn_cos) return std::numeric_limits<double>::infinity();
    return d * (1.0 + 1.5 * (1.0 - c));
  };
  while (true) {
    const Point2& cur = pts[order.back()];
    double best_score = std::numeric_limits<double>::infinity();
    std::size_t best = n;
    for (std::size_t j = 0; j < n; ++j) {
      if (used[j]) continue;
      double d = 0.0;
      const double score = score_of(cur, pts[j], &d);
      if (score < best_score) {
        best_score = score;
        best = j;
      }
    }
    // Back at the first cone before any other: the side closes on itself, and whatever the walk skipped is
    // inserted below rather than reached by a long jump.
    if (order.size() >= 4) {
      double d = 0.0;
      const double close_score = score_of(cur, pts[first], &d);
      if (close_score < best_score && geometry::polyline_length([&] {
            std::vector<Point2> v;
            for (std::size_t i : order) v.push_back(pts[i]);
            return v;
          }(), false) >= 3.0 * d) {
        closed_by_walk = true;
        break;
      }
    }
    if (best == n) break;
    const double d = dist(cur, pts[best]);
    const double vx = (pts[best].x_m - cur.x_m) / d, vy = (pts[best].y_m - cur.y_m) / d;
    // Blend the heading so one noisy cone does not turn the walk around.
    const double bx = 0.3 * hx + 0.7 * vx, by = 0.3 * hy + 0.7 * vy;
    const double bn = std::hypot(bx, by);
    if (bn > 1e-9) {
      hx = bx / bn;
      hy = by / bn;
    } else {
      hx = vx;
      hy = vy;
    }
    used[best] = 1;
    order.push_back(best);
  }
  if (order.size() < 2)
    throw TrackError(where + ": the " + side + " cones cannot be ordered: no cone ahead of the start within " +
                     std::to_string(o.max_cone_gap_m) + " m of the first one");

  OrderedSide out;
  for (std::size_t i : order) out.points.push_back(pts[i]);
  const std::size_t leftovers = n - order.size();
  if (leftovers * 5 > n)
    throw TrackError(where + ": the " + side + " cones cannot be ordered: " + std::to_string(leftovers) + " of " +
                     std::to_string(n) + " are not reachable along the side (gap over " +
                     std::to_string(o.max_cone_gap_m) + " m or a turn back)");
  const double walked = geometry::polyline_length(out.points, false);
  const double gap = dist(out.points.front(), out.points.back());
  out.closed = closed_by_walk ||
               (out.points.size() >= 4 && gap <= o.closing_gap_m && walked >= 3.0 * gap && walked >= 15.0);
  // Cheapest insertion of the skipped cones.
  for (std::size_t j = 0; j < n; ++j) {
    if (used[j]) continue;
    const Point2& c = pts[j];
    auto& p = out.points;
    double best_cost = dist(c, p.front());  // prepend
    std::size_t best_pos = 0;
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& q : p) nearest = std::min(nearest, dist(q, c));
    if (nearest > o.max_cone_gap_m)
      throw TrackError(where + ": the " + side + " cones cannot be ordered: the cone at (" + std::to_string(c.x_m) +
                       ", " + std::to_string(c.y_m) + ") is " + std::to_string(nearest) + " m from the others");
    if (!out.closed && dist(c, p.back()) < best_cost) {
      best_cost = dist(c, p.back());
      best_pos = p.size();
    }
    const std::size_t segs = out.closed ? p.size() : p.size() - 1;
    for (std::size_t i = 0; i < segs; ++i) {
      const Point2& a = p[i];
      const Point2& b = p[(i + 1) % p.size()];
      const double cost = dist(a, c) + dist(c, b) - dist(a, b);
      if (cost < best_cost) {
        best_cost = cost;
        best_pos = i + 1;
      }
    }
    p.insert(p.begin() + static_cast<long>(best_pos), c);
  }
  return out;
}

/// Index window search: the nearest point of `pl` to `p` among indices hint-w..hint+w (wrapping when closed).
struct NearHit {
  double d = std::numeric_limits<double>::infinity();
  std::size_t index = 0;  ///< segment start
  Point2 foot;
};

NearHit nearest_in_window(const std::vector<Point2>& pl, bool closed, const Point2& p, long hint, long w) {
  NearHit hit;
  const long n = static_cast<long>(pl.size());
  const long segs = closed ? n : n - 1;
  if (segs <= 0) return hit;
  const bool whole = 2 * w + 1 >= segs;
  const long lo = whole ? 0 : hint - w;
  const long hi = whole ? segs - 1 : hint + w;
  for (long k = lo; k <= hi; ++k) {
    long i = k;
    if (closed) i = ((k % segs) + segs) % segs;
    else if (i < 0 || i >= segs) continue;
    const Point2& a = pl[static_cast<std::size_t>(i)];
    const Point2& b = pl[static_cast<std::size_t>((i + 1) % n)];
    const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
    const double l2 = dx * dx + dy * dy;
    const double t = l2 > 0 ? std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / l2, 0.0, 1.0) : 0.0;
    const Point2 f{a.x_m + t * dx, a.y_m + t * dy};
    const double d = dist(f, p);
    if (d < hit.d) hit = {d, static_cast<std::size_t>(i), f};
  }
  return hit;
}

Point2 at_fraction(const std::vector<Point2>& pl, bool closed, double f) {
  // pl is resampled uniformly, so the fraction maps to an index.
  const std::size_t n = pl.size();
  const double x = f * static_cast<double>(closed ? n : n - 1);
  std::size_t i = static_cast<std::size_t>(std::floor(x));
  double t = x - static_cast<double>(i);
  if (!closed && i + 1 >= n) return pl.back();
  return lerp(pl[i % n], pl[(i + 1) % n], t);
}

void smooth(std::vector<Point2>& pl, bool closed, int passes) {
  const std::size_t n = pl.size();
  if (n < 3) return;
  for (int k = 0; k < passes; ++k) {
    std::vector<Point2> out = pl;
    for (std::size_t i = 0; i < n; ++i) {
      if (!closed && (i == 0 || i + 1 == n)) continue;
      const Point2& a = pl[(i + n - 1) % n];
      const Point2& b = pl[(i + 1) % n];
      out[i] = {0.25 * a.x_m + 0.5 * pl[i].x_m + 0.25 * b.x_m, 0.25 * a.y_m + 0.5 * pl[i].y_m + 0.25 * b.y_m};
    }
    pl.swap(out);
  }
}

/// Assigns orange and unknown cones to a side: left of the nearest blue-yellow pair's midpoint, or of the start.
bool is_left_side(const Point2& c, const std::vector<Point2>& left, const std::vector<Point2>& right,
                  const Pose2& start) {
  auto nearest = [&](const std::vector<Point2>& v) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < v.size(); ++i)
      if (dist(v[i], c) < dist(v[best], c)) best = i;
    return v[best];
  };
  if (!left.empty() && !right.empty()) {
    const Point2 b = nearest(left), y = nearest(right);
    const Point2 m{(b.x_m + y.x_m) / 2, (b.y_m + y.y_m) / 2};
    return (c.x_m - m.x_m) * (b.x_m - y.x_m) + (c.y_m - m.y_m) * (b.y_m - y.y_m) > 0.0;
  }
  return -std::sin(start.yaw_rad) * (c.x_m - start.x_m) + std::cos(start.yaw_rad) * (c.y_m - start.y_m) > 0.0;
}

}  // namespace

void TrackLoadOptions::validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw TrackError("track options: " + what);
  };
  need(max_cone_gap_m > 0.5 && max_cone_gap_m < 200.0, "max_cone_gap_m must be in (0.5, 200) m");
  need(resample_step_m >= 0.05 && resample_step_m <= 5.0, "resample_step_m must be in [0.05, 5] m");
  need(smoothing_passes >= 0 && smoothing_passes <= 100, "smoothing_passes must be in [0, 100]");
  need(closing_gap_m > 0.0, "closing_gap_m must be positive");
  need(scale > 0.0 && std::isfinite(scale), "scale must be positive");
  need(cone_spacing_m >= 0.5 && cone_spacing_m <= 50.0, "cone_spacing_m must be in [0.5, 50] m");
  need(closed >= -1 && closed <= 1, "closed must be -1 (auto), 0 or 1");
}

TrackFormat parse_track_format(const std::string& name) {
  if (name == "auto") return TrackFormat::automatic;
  if (name == "cones") return TrackFormat::cone_csv;
  if (name == "fssim") return TrackFormat::fssim_yaml;
  if (name == "centreline") return TrackFormat::centreline_csv;
  throw TrackError("unknown track format '" + name + "' (auto, cones, fssim, centreline)");
}

void recover_geometry(Track& track, const TrackLoadOptions& o, const std::string& where) {
  std::vector<Point2> left, right;
  for (const Cone& c : track.cones) {
    if (c.kind == ConeKind::left) left.push_back({c.x_m, c.y_m});
    else if (c.kind == ConeKind::right) right.push_back({c.x_m, c.y_m});
  }
  const std::vector<Point2> blue = left, yellow = right;
  for (const Cone& c : track.cones) {
    if (c.kind == ConeKind::left || c.kind == ConeKind::right) continue;
    const Point2 p{c.x_m, c.y_m};
    (is_left_side(p, blue, yellow, track.start) ? left : right).push_back(p);
  }
  if (left.size() < 3 || right.size() < 3)
    throw TrackError(where + ": too few cones: " + std::to_string(left.size()) + " left and " +
                     std::to_string(right.size()) + " right (at least 3 per side)");

  OrderedSide l = order_side(left, track.start, o, where, "left");
  OrderedSide r = order_side(right, track.start, o, where, "right");
  const bool closed = l.closed && r.closed;
  track.has_lap = closed;
  track.left_boundary = l.points;
  track.right_boundary = r.points;

  const double step = o.resample_step_m;
  for (const auto* side : {&l.points, &r.points})
    if (!(geometry::polyline_length(*side, closed) <= kMaxTrackLength_m))
      throw TrackError(where + ": a side is over 20 km long");
  const std::vector<Point2> lr = geometry::resample(l.points, step, closed);
  const std::vector<Point2> rr = geometry::resample(r.points, step, closed);
  const double mean_len = 0.5 * (geometry::polyline_length(lr, closed) + geometry::polyline_length(rr, closed));
  if (!(mean_len <= kMaxTrackLength_m))
    throw TrackError(where + ": the track is " + std::to_string(mean_len) + " m long (at most 20 km)");
  const std::size_t count = std::max<std::size_t>(4, static_cast<std::size_t>(std::lround(mean_len / step)));

  // Initial centreline: both sides at the same fraction of their length.
  std::vector<Point2> centre(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double f = static_cast<double>(k) / static_cast<double>(closed ? count : count - 1);
    const Point2 a = at_fraction(lr, closed, f), b = at_fraction(rr, closed, f);
    centre[k] = lerp(a, b, 0.5);
  }
  // Refine: each point moves to the middle of its nearest boundary points, searched near the previous match
  // so the track's other branches (across a hairpin) are not taken.
  const long window = 40;
  for (int iter = 0; iter < 3; ++iter) {
    long hl = 0, hr = 0;
    {
      const NearHit a = nearest_in_window(lr, closed, centre[0], 0, static_cast<long>(lr.size()) / 8 + 1);
      const NearHit b = nearest_in_window(rr, closed, centre[0], 0, static_cast<long>(rr.size()) / 8 + 1);
      hl = static_cast<long>(a.index);
      hr = static_cast<long>(b.index);
    }
    std::vector<Point2> next = centre;
    const std::size_t m = centre.size();
    for (std::size_t k = 0; k < m; ++k) {
      const NearHit a = nearest_in_window(lr, closed, centre[k], hl, window);
      const NearHit b = nearest_in_window(rr, closed, centre[k], hr, window);
      hl = static_cast<long>(a.index);
      hr = static_cast<long>(b.index);
      if (!closed && (k == 0 || k + 1 == m)) continue;  // open ends stay between the end cones
      next[k] = lerp(a.foot, b.foot, 0.5);
    }
    centre = geometry::resample(next, step, closed);
  }
  smooth(centre, closed, o.smoothing_passes);
  centre = geometry::resample(centre, step, closed);
  if (centre.size() < 3) throw TrackError(where + ": the track is too short to have a centreline");

  if (closed) {
    // Start the centreline at the point nearest the start pose.
    std::size_t first = 0;
    const Point2 s0{track.start.x_m, track.start.y_m};
    for (std::size_t i = 1; i < centre.size(); ++i)
      if (dist(centre[i], s0) < dist(centre[first], s0)) first = i;
    std::rotate(centre.begin(), centre.begin() + static_cast<long>(first), centre.end());
  }

  track.centreline.clear();
  long hl = static_cast<long>(nearest_in_window(lr, closed, centre[0], 0, static_cast<long>(lr.size())).index);
  long hr = static_cast<long>(nearest_in_window(rr, closed, centre[0], 0, static_cast<long>(rr.size())).index);
  for (const Point2& c : centre) {
    const NearHit a = nearest_in_window(lr, closed, c, hl, window);
    const NearHit b = nearest_in_window(rr, closed, c, hr, window);
    hl = static_cast<long>(a.index);
    hr = static_cast<long>(b.index);
    CentrelinePoint p;
    p.x_m = c.x_m;
    p.y_m = c.y_m;
    p.width_left_m = a.d;
    p.width_right_m = b.d;
    track.centreline.push_back(p);
  }
  // One corridor only: sides that cross each other or a centreline that crosses itself (a figure-eight such
  // as a skidpad) cannot be driven as one lap.
  if (geometry::polylines_intersect(lr, closed, rr, closed))
    throw TrackError(where + ": the left and right sides cross each other (not a single corridor, e.g. a skidpad)");
  if (geometry::self_intersects(centre, closed))
    throw TrackError(where + ": the recovered centreline crosses itself (not a single corridor)");
  track.finalize();
}

Track parse_cone_csv(const std::string& text, const TrackLoadOptions& o, const std::string& where) {
  o.validate();
  Track track;
  bool have_start = false;
  static const char* kColumns[] = {"tag", "x", "y", "direction", "x_variance", "y_variance", "xy_covariance"};
  for (const auto& [line_no, line] : content_lines(text)) {
    const std::vector<std::string> f = split_csv(line);
    if (lower(f[0]) == "tag") {
      // The header row. Several published EUFS layouts repeat it further down (files joined together): a row
      // that names the columns in their order is a header wherever it stands; any other row starting "tag" is not.
      bool header = f.size() <= 7;
      for (std::size_t i = 0; header && i < f.size(); ++i) header = lower(f[i]) == kColumns[i];
      if (!header)
        throw TrackError(at_line(where, line_no, "a header row whose columns are not tag,x,y[,direction,...]"));
      continue;
    }
    if (f.size() < 3)
      throw TrackError(at_line(where, line_no, "missing column: expected tag,x,y[,direction,...], got " +
                                                   std::to_string(f.size()) + " column(s)"));
    if (f.size() > 7) throw TrackError(at_line(where, line_no, "too many columns (" + std::to_string(f.size()) + ", at most 7)"));
    std::vector<double> v(f.size(), 0.0);
    for (std::size_t i = 1; i < f.size(); ++i) v[i] = number_or_throw(f[i], where, line_no, kColumns[i]);
    const std::string tag = lower(f[0]);
    if (tag == "car_start") {
      if (have_start) throw TrackError(at_line(where, line_no, "a second car_start row"));
      have_start = true;
      track.start = {v[1], v[2], f.size() > 3 ? v[3] : 0.0};
      continue;
    }
    Cone c{v[1], v[2], ConeKind::unknown};
    if (tag == "blue") c.kind = ConeKind::left;
    else if (tag == "yellow") c.kind = ConeKind::right;
    else if (tag == "orange") c.kind = ConeKind::orange;
    else if (tag == "big_orange") c.kind = ConeKind::big_orange;
    else throw TrackError(at_line(where, line_no, "unknown tag '" + f[0] + "' (blue, yellow, orange, big_orange, car_start)"));
    track.cones.push_back(c);
  }
  recover_geometry(track, o, where);
  return track;
}

Track parse_fssim_yaml(const std::string& text, const TrackLoadOptions& o, const std::string& where) {
  o.validate();
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw TrackError(at_line(where, static_cast<std::size_t>(e.mark.line + 1), "YAML does not parse: " + e.msg));
  }
  if (!root || !root.IsMap()) throw TrackError(where + ":1: expected a map with cones_left and cones_right");
  Track track;
  auto line_of = [](const YAML::Node& n) { return static_cast<std::size_t>(std::max(0, n.Mark().line) + 1); };
  auto scalar = [&](const YAML::Node& n) -> double {
    if (!n.IsScalar()) throw TrackError(at_line(where, line_of(n), "expected a number"));
    const auto v = parse_number(trim(n.Scalar()));
    if (!v) throw TrackError(at_line(where, line_of(n), "bad number '" + n.Scalar() + "'"));
    if (std::abs(*v) > kMaxCoordinate_m)
      throw TrackError(at_line(where, line_of(n), "value " + n.Scalar() + " is out of range (|v| <= 1e5)"));
    return *v;
  };
  // A key's list of [x, y] (a third value, as some files carry, is ignored); an absent or null list is empty.
  const auto points = [&](const std::string& key, const YAML::Node& value, const char* element) {
    std::vector<Point2> out;
    if (value.IsNull()) return out;
    if (!value.IsSequence()) throw TrackError(at_line(where, line_of(value), key + " must be a list of [x, y]"));
    for (const auto& p : value) {
      if (!p.IsSequence() || p.size() < 2 || p.size() > 3)
        throw TrackError(at_line(where, line_of(p), std::string("a ") + element + " must be [x, y]"));
      out.push_back({scalar(p[0]), scalar(p[1])});
    }
    return out;
  };
  std::vector<Point2> timekeeping;
  bool have_left = false, have_right = false;
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) throw TrackError(at_line(where, line_of(kv.first), "expected a key"));
    const std::string key = kv.first.Scalar();
    const YAML::Node& value = kv.second;
    ConeKind kind = ConeKind::unknown;
    if (key == "cones_left") kind = ConeKind::left, have_left = true;
    else if (key == "cones_right") kind = ConeKind::right, have_right = true;
    else if (key == "cones_orange") kind = ConeKind::orange;
    else if (key == "cones_orange_big") kind = ConeKind::big_orange;
    else if (key == "starting_pose_front_wing") {
      if (!value.IsSequence() || value.size() != 3)
        throw TrackError(at_line(where, line_of(value.IsNull() ? kv.first : value),
                                 "starting_pose_front_wing must be [x, y, yaw]"));
      track.start = {scalar(value[0]), scalar(value[1]), scalar(value[2])};
      continue;
    } else if (key == "tk_device") {
      // Timekeeping photocells: not part of the corridor; on an open track the last line is the finish.
      const std::vector<Point2> cells = points(key, value, "tk_device");
      timekeeping.insert(timekeeping.end(), cells.begin(), cells.end());
      continue;
    } else {
      throw TrackError(at_line(where, line_of(kv.first), "unknown key '" + key + "'"));
    }
    for (const Point2& p : points(key, value, "cone")) track.cones.push_back({p.x_m, p.y_m, kind});
  }
  if (!have_left || !have_right) throw TrackError(where + ":1: cones_left and cones_right are required");
  recover_geometry(track, o, where);
  if (!track.has_lap) {
    for (const Point2& p : timekeeping) {
      const double s_m = track.project(p.x_m, p.y_m).s_m;
      // A photocell at the very end or past it marks no braking zone: the end stays the finish.
      if (s_m > 0.0 && s_m < track.length_m - 1.0) track.finish_s_m = std::max(track.finish_s_m, s_m);
    }
  }
  return track;
}

Track parse_centreline_csv(const std::string& text, const TrackLoadOptions& o, const std::string& where) {
  o.validate();
  struct Row {
    Point2 p;
    double wr, wl;
  };
  std::vector<Row> rows;
  static const char* kColumns[] = {"x_m", "y_m", "w_tr_right_m", "w_tr_left_m"};
  bool first = true;
  for (const auto& [line_no, line] : content_lines(text)) {
    const std::vector<std::string> f = split_csv(line);
    if (first && !parse_number(f[0])) {  // a header without '#'
      first = false;
      if (lower(f[0]) == "x_m" || lower(f[0]) == "x") continue;
    }
    first = false;
    if (f.size() != 4)
      throw TrackError(at_line(where, line_no, (f.size() < 4 ? "missing column" : "too many columns") +
                                                   std::string(": expected x_m,y_m,w_tr_right_m,w_tr_left_m")));
    double v[4];
    for (int i = 0; i < 4; ++i) v[i] = number_or_throw(f[static_cast<std::size_t>(i)], where, line_no, kColumns[i]);
    if (v[2] <= 0.0 || v[3] <= 0.0) throw TrackError(at_line(where, line_no, "widths must be positive"));
    if (!rows.empty() && std::hypot(v[0] * o.scale - rows.back().p.x_m, v[1] * o.scale - rows.back().p.y_m) < 1e-6)
      throw TrackError(at_line(where, line_no, "repeats the previous point"));
    rows.push_back({{v[0] * o.scale, v[1] * o.scale}, v[2] * o.scale, v[3] * o.scale});
  }
  {
    std::vector<Point2> raw;
    for (const Row& r : rows) raw.push_back(r.p);
    if (!(geometry::polyline_length(raw, true) <= kMaxTrackLength_m))
      throw TrackError(where + ": the centreline is over 20 km long");
  }
  if (rows.size() < 3) throw TrackError(where + ": too few points: " + std::to_string(rows.size()) + " (at least 3)");
  bool closed = o.closed == 1;
  if (o.closed == -1) {
    const double gap = dist(rows.front().p, rows.back().p);
    closed = gap <= o.closing_gap_m && gap > 1e-6;
    if (gap <= 1e-6) {  // the file repeats its first point at the end
      rows.pop_back();
      closed = true;
    }
  }
  Track track;
  track.has_lap = closed;
  // Resample positions and widths together.
  std::vector<Point2> pts;
  for (const Row& r : rows) pts.push_back(r.p);
  const std::vector<Point2> c = geometry::resample(pts, o.resample_step_m, closed);
  if (c.size() < 3) throw TrackError(where + ": the centreline is too short");
  long hint = 0;
  for (const Point2& p : c) {
    const NearHit h = nearest_in_window(pts, closed, p, hint, 8);
    hint = static_cast<long>(h.index);
    const Row& a = rows[h.index];
    const Row& b = rows[(h.index + 1) % rows.size()];
    const double l = dist(a.p, b.p);
    const double t = l > 0 ? std::clamp(dist(a.p, h.foot) / l, 0.0, 1.0) : 0.0;
    CentrelinePoint cp;
    cp.x_m = p.x_m;
    cp.y_m = p.y_m;
    cp.width_right_m = a.wr + t * (b.wr - a.wr);
    cp.width_left_m = a.wl + t * (b.wl - a.wl);
    track.centreline.push_back(cp);
  }
  const std::size_t n = track.centreline.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& prev = track.centreline[closed ? (i + n - 1) % n : (i == 0 ? 0 : i - 1)];
    const auto& next = track.centreline[closed ? (i + 1) % n : std::min(n - 1, i + 1)];
    const double dx = next.x_m - prev.x_m, dy = next.y_m - prev.y_m;
    const double l = std::hypot(dx, dy);
    const double nx = l > 0 ? -dy / l : 0.0, ny = l > 0 ? dx / l : 1.0;
    const auto& cp = track.centreline[i];
    track.left_boundary.push_back({cp.x_m + nx * cp.width_left_m, cp.y_m + ny * cp.width_left_m});
    track.right_boundary.push_back({cp.x_m - nx * cp.width_right_m, cp.y_m - ny * cp.width_right_m});
  }
  for (const Point2& p : geometry::resample(track.left_boundary, o.cone_spacing_m, closed))
    track.cones.push_back({p.x_m, p.y_m, ConeKind::left});
  for (const Point2& p : geometry::resample(track.right_boundary, o.cone_spacing_m, closed))
    track.cones.push_back({p.x_m, p.y_m, ConeKind::right});
  const auto& c0 = track.centreline[0];
  const auto& c1 = track.centreline[1];
  track.start = {c0.x_m, c0.y_m, std::atan2(c1.y_m - c0.y_m, c1.x_m - c0.x_m)};
  track.finalize();
  return track;
}

Track load_track_text(const std::string& text, TrackFormat format, const TrackLoadOptions& options,
                      const std::string& where) {
  if (format == TrackFormat::automatic) {
    // Text alone: YAML when it names FSSIM keys, centreline CSV when rows start with numbers, else cone CSV.
    if (text.find("cones_left") != std::string::npos) format = TrackFormat::fssim_yaml;
    else {
      const auto lines = content_lines(text);
      const bool numeric = !lines.empty() && parse_number(split_csv(lines.front().second)[0]).has_value();
      const bool header = !lines.empty() && lower(split_csv(lines.front().second)[0]) == "x_m";
      format = (numeric || header) ? TrackFormat::centreline_csv : TrackFormat::cone_csv;
    }
  }
  switch (format) {
    case TrackFormat::cone_csv: return parse_cone_csv(text, options, where);
    case TrackFormat::fssim_yaml: return parse_fssim_yaml(text, options, where);
    case TrackFormat::centreline_csv: return parse_centreline_csv(text, options, where);
    case TrackFormat::automatic: break;
  }
  throw TrackError(where + ": unknown track format");
}

Track load_track_file(const std::string& path, const TrackLoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TrackError(path + ": cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  TrackFormat format = options.format;
  const std::size_t dot = path.find_last_of('.');
  const std::string ext = dot == std::string::npos ? "" : lower(path.substr(dot + 1));
  if (format == TrackFormat::automatic && (ext == "yaml" || ext == "yml")) format = TrackFormat::fssim_yaml;
  Track track = load_track_text(text, format, options, path);
  const std::size_t slash = path.find_last_of('/');
  std::string stem = path.substr(slash == std::string::npos ? 0 : slash + 1);
  const std::size_t sdot = stem.find_last_of('.');
  if (sdot != std::string::npos && sdot > 0) stem = stem.substr(0, sdot);
  track.name = stem;
  return track;
}

std::string to_cone_csv(const Track& track) {
  std::ostringstream out;
  out.precision(10);
  out << "tag,x,y,direction,x_variance,y_variance,xy_covariance\n";
  for (const Cone& c : track.cones) out << to_string(c.kind) << ',' << c.x_m << ',' << c.y_m << ",0,0.01,0.01,0\n";
  out << "car_start," << track.start.x_m << ',' << track.start.y_m << ',' << track.start.yaw_rad << ",0,0,0\n";
  return out.str();
}

}  // namespace kart::sim
