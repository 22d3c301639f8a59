#include "kart/common/angles.hpp"
#include "kart/sim/track_generator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kart::sim {
namespace {


/// splitmix64: a small portable generator, so a seed gives the same track with every standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

/// Centreline, widths and cones from a closed polyline sampled at 0.5 m; widths given per point.
Track assemble(const std::vector<Point2>& centre, const std::vector<double>& width_m, double cone_spacing_m) {
  Track t;
  t.has_lap = true;
  const std::size_t n = centre.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& prev = centre[(i + n - 1) % n];
    const Point2& next = centre[(i + 1) % n];
    const double dx = next.x_m - prev.x_m, dy = next.y_m - prev.y_m;
    const double l = std::hypot(dx, dy);
    const double nx = -dy / l, ny = dx / l;
    const double h = width_m[i] / 2.0;
    CentrelinePoint p;
    p.x_m = centre[i].x_m;
    p.y_m = centre[i].y_m;
    p.width_left_m = h;
    p.width_right_m = h;
    t.centreline.push_back(p);
    t.left_boundary.push_back({p.x_m + nx * h, p.y_m + ny * h});
    t.right_boundary.push_back({p.x_m - nx * h, p.y_m - ny * h});
  }
  for (const Point2& p : geometry::resample(t.left_boundary, cone_spacing_m, true))
    t.cones.push_back({p.x_m, p.y_m, ConeKind::left});
  for (const Point2& p : geometry::resample(t.right_boundary, cone_spacing_m, true))
    t.cones.push_back({p.x_m, p.y_m, ConeKind::right});
  t.start = {centre[0].x_m, centre[0].y_m, std::atan2(centre[1].y_m - centre[0].y_m, centre[1].x_m - centre[0].x_m)};
  t.finalize();
  return t;
}

bool boundaries_valid(const Track& t) {
  std::vector<Point2> c;
  for (const auto& p : t.centreline) c.push_back({p.x_m, p.y_m});
  return !geometry::self_intersects(c, true) && !geometry::self_intersects(t.left_boundary, true) &&
         !geometry::self_intersects(t.right_boundary, true) &&
         !geometry::polylines_intersect(t.left_boundary, true, t.right_boundary, true);
}

/// Rotates the closed polyline (and widths) so that it starts in the middle of its straightest stretch.
void start_on_straight(std::vector<Point2>& c, std::vector<double>& w) {
  const std::size_t n = c.size();
  const std::size_t span = 8;  // 4 m either side
  double best = -1.0;
  std::size_t best_i = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = c[(i + n - span) % n];
    const Point2& b = c[(i + span) % n];
    const double chord = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);  // longest chord = straightest
    if (chord > best + 1e-9) {
      best = chord;
      best_i = i;
    }
  }
  std::rotate(c.begin(), c.begin() + static_cast<long>(best_i), c.end());
  std::rotate(w.begin(), w.begin() + static_cast<long>(best_i), w.end());
}

}  // namespace

void TrackGeneratorParams::validate() const {
  const std::string w = "track_generator";
  config::require_that(length_m >= 60.0 && length_m <= 5000.0, w, "length_m", "must be in [60, 5000] m");
  config::require_that(min_width_m >= 2.0 && max_width_m >= min_width_m && max_width_m <= 20.0, w,
                       "min_width_m/max_width_m", "need 2 <= min_width_m <= max_width_m <= 20 m");
  config::require_that(min_radius_m >= 2.5 && min_radius_m >= max_width_m / 2.0 + 0.5, w, "min_radius_m",
                       "must be at least 2.5 m and exceed half the largest width by at least 0.5 m");
  config::require_that(cone_spacing_m >= 0.5 && cone_spacing_m <= 10.0, w, "cone_spacing_m", "must be in [0.5, 10] m");
  config::require_that(cone_spacing_max_m >= cone_spacing_m && cone_spacing_max_m <= 10.0, w, "cone_spacing_max_m",
                       "must be in [cone_spacing_m, 10] m");
  config::require_that(hairpins >= 0 && hairpins <= 8, w, "hairpins", "must be in [0, 8]");
  config::require_that(max_attempts >= 1 && max_attempts <= 100000, w, "max_attempts", "must be in [1, 100000]");
}

TrackGeneratorParams track_family_defaults(TrackFamily family) {
  TrackGeneratorParams p;
  if (family == TrackFamily::kart) {
    p.cone_spacing_m = 2.0;
    p.cone_spacing_max_m = 5.0;
    return p;
  }
  // Formula Student: tracks at least 3 m wide, cones at most 5 m apart along a boundary, hairpins of at least 9 m
  // outer diameter (a 3 m wide hairpin around a 3 m centreline radius).
  p.length_m = 350.0;
  p.min_width_m = 3.0;
  p.max_width_m = 5.0;
  p.min_radius_m = 3.0;
  p.cone_spacing_m = 3.0;
  p.cone_spacing_max_m = 5.0;
  p.hairpins = 2;
  return p;
}

TrackGeneratorParams load_track_generator_params(config::Reader& r, TrackGeneratorParams defaults) {
  TrackGeneratorParams p = defaults;
  r.get("length_m", p.length_m);
  r.get("min_width_m", p.min_width_m);
  r.get("max_width_m", p.max_width_m);
  r.get("min_radius_m", p.min_radius_m);
  r.get("cone_spacing_m", p.cone_spacing_m);
  r.get("cone_spacing_max_m", p.cone_spacing_max_m);
  r.get("hairpins", p.hairpins);
  r.get("max_attempts", p.max_attempts);
  r.finish();
  p.validate();
  return p;
}

Track generate_track(const TrackGeneratorParams& params, std::uint64_t seed) {
  params.validate();
  constexpr std::size_t kSamples = 2048;
  for (int attempt = 0; attempt < params.max_attempts; ++attempt) {
    Rng rng(seed * 1000003ull + static_cast<std::uint64_t>(attempt));
    // Radius as a function of angle: a unit circle, gentle Fourier terms, and one narrow lobe per hairpin
    // (a von Mises bump: the track runs out along the lobe, turns round its tip and comes back).
    struct Term {
      int k;
      double a, phase;
    };
    std::vector<Term> terms;
    for (int k = 2; k <= 5; ++k) terms.push_back({k, rng.uniform(0.0, 0.10) / k, rng.uniform(0.0, kTwoPi)});
    struct Lobe {
      double centre, height, sharpness;
    };
    std::vector<Lobe> lobes;
    const double offset = rng.uniform(0.0, kTwoPi);
    for (int h = 0; h < params.hairpins; ++h) {
      const double centre = offset + kTwoPi * (h + rng.uniform(-0.15, 0.15)) / params.hairpins;
      lobes.push_back({centre, rng.uniform(0.4, 0.9), rng.uniform(40.0, 160.0)});
    }
    double soften = 1.0;  // shrinks the perturbation when the tightest corner is too tight
    for (int relax = 0; relax < 8; ++relax, soften *= 0.8) {
      std::vector<Point2> raw;
      raw.reserve(kSamples);
      for (std::size_t i = 0; i < kSamples; ++i) {
        const double th = kTwoPi * static_cast<double>(i) / kSamples;
        double r = 1.0;
        for (const Term& t : terms) r += soften * t.a * std::cos(t.k * th + t.phase);
        for (const Lobe& l : lobes) r += soften * l.height * std::exp(l.sharpness * soften * (std::cos(th - l.centre) - 1.0));
        raw.push_back({r * std::cos(th), r * std::sin(th)});
      }
      const double unit_len = geometry::polyline_length(raw, true);
      const double k = params.length_m / unit_len;
      for (Point2& p : raw) p = {p.x_m * k, p.y_m * k};
      std::vector<Point2> centre = geometry::resample(raw, 0.5, true);
      if (geometry::min_radius_m(centre, true, 2) < params.min_radius_m) continue;
      // Width: a smooth random profile inside [min, max].
      const double p1 = rng.uniform(0.0, kTwoPi), p2 = rng.uniform(0.0, kTwoPi);
      const int m1 = 1 + static_cast<int>(rng.uniform(0.0, 3.0)), m2 = 3 + static_cast<int>(rng.uniform(0.0, 4.0));
      std::vector<double> width(centre.size());
      const double mid = 0.5 * (params.min_width_m + params.max_width_m);
      const double half = 0.5 * (params.max_width_m - params.min_width_m);
      for (std::size_t i = 0; i < centre.size(); ++i) {
        const double x = kTwoPi * static_cast<double>(i) / static_cast<double>(centre.size());
        width[i] = mid + half * (0.65 * std::sin(m1 * x + p1) + 0.35 * std::sin(m2 * x + p2));
      }
      start_on_straight(centre, width);
      const double spacing = rng.uniform(params.cone_spacing_m, params.cone_spacing_max_m);
      Track t = assemble(centre, width, spacing);
      if (!boundaries_valid(t)) break;  // crossing: a new sub-seed rather than a softer copy
      t.name = "generated-" + std::to_string(seed);
      return t;
    }
  }
  throw TrackError("track generator: no valid track after " + std::to_string(params.max_attempts) +
                   " attempts (seed " + std::to_string(seed) + "); relax min_radius_m or the width range");
}

Track builtin_track() {
  // Straights and arcs, driven counter-clockwise. Two straights are solved for so the loop closes, and one for
  // the length: the result is the paper's lap length.
  struct Seg {
    double length_m;   // straight length, or 0 for an arc
    double radius_m;   // arc radius
    double turn_rad;   // arc turn, positive left
  };
  constexpr double kDeg = kDegToRad;
  auto layout = [&](double a_m, double e_m, double b_m) {
    return std::vector<Seg>{
        {a_m, 0, 0},          // main straight, east
        {0, 15.0, 90 * kDeg},  // left, now north
        {20.0, 0, 0},
        {0, 12.0, -45 * kDeg},  // S-bend
        {0, 12.0, 45 * kDeg},
        {e_m, 0, 0},           // back straight, north
        {0, 6.0, 180 * kDeg},  // tight hairpin, now south
        {15.0, 0, 0},
        {0, 10.0, -90 * kDeg},  // right, now west
        {e_m, 0, 0},
        {0, 9.0, 90 * kDeg},   // left, now south
        {b_m, 0, 0},
        {0, 16.0, 90 * kDeg},  // left onto the main straight
    };
  };
  auto trace = [](const std::vector<Seg>& segs, std::vector<Point2>* out) {
    double x = 0, y = 0, yaw = 0;
    const double step = 0.05;
    for (const Seg& s : segs) {
      const double len = s.length_m > 0 ? s.length_m : s.radius_m * std::abs(s.turn_rad);
      const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
      const double kappa = s.length_m > 0 ? 0.0 : (s.turn_rad > 0 ? 1.0 : -1.0) / s.radius_m;
      for (int i = 0; i < n; ++i) {
        if (out) out->push_back({x, y});
        const double ds = len / n;
        const double mid = yaw + 0.5 * kappa * ds;
        x += ds * std::cos(mid);
        y += ds * std::sin(mid);
        yaw += kappa * ds;
      }
    }
    return Point2{x, y};
  };
  const double target_m = 434.2;
  double a = 40, e = 30, b = 40;
  for (int it = 0; it < 4; ++it) {
    // The closure error is linear in a (east) and b (south); the length is then linear in e (the north and
    // west straights, each matched by b or a).
    const Point2 end = trace(layout(a, e, b), nullptr);
    a -= end.x_m;
    b += end.y_m;
    double len = 0;
    for (const Seg& s : layout(a, e, b)) len += s.length_m > 0 ? s.length_m : s.radius_m * std::abs(s.turn_rad);
    e += (target_m - len) / 4.0;
  }
  std::vector<Point2> dense;
  trace(layout(a, e, b), &dense);
  std::vector<Point2> centre = geometry::resample(dense, 0.5, true);
  // Start in the middle of the main straight.
  const std::size_t first = static_cast<std::size_t>(std::lround(a / 2.0 / 0.5)) % centre.size();
  std::rotate(centre.begin(), centre.begin() + static_cast<long>(first), centre.end());
  std::vector<double> width(centre.size());
  for (std::size_t i = 0; i < centre.size(); ++i) {
    const double x = kTwoPi * static_cast<double>(i) / static_cast<double>(centre.size());
    width[i] = 5.8 + 0.8 * std::sin(2.0 * x + 0.7);  // 5.0 to 6.6 m
  }
  Track t = assemble(centre, width, 2.0);
  t.name = "builtin";
  return t;
}

}  // namespace kart::sim
