#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "kart/sim/track_generator.hpp"
#include "kart/sim/track_loaders.hpp"

using namespace kart::sim;

namespace {

std::vector<Point2> centre_points(const Track& t) {
  std::vector<Point2> c;
  for (const auto& p : t.centreline) c.push_back({p.x_m, p.y_m});
  return c;
}

/// Distances between successive cones of one kind, in boundary order (they are written in that order).
std::vector<double> cone_gaps(const Track& t, ConeKind kind) {
  std::vector<Point2> pts;
  for (const Cone& c : t.cones)
    if (c.kind == kind) pts.push_back({c.x_m, c.y_m});
  std::vector<double> gaps;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Point2& a = pts[i];
    const Point2& b = pts[(i + 1) % pts.size()];
    gaps.push_back(std::hypot(b.x_m - a.x_m, b.y_m - a.y_m));
  }
  return gaps;
}

}  // namespace

TEST(TrackGeneratorTest, TwentySeedsMeetTheConstraints) {
  for (std::uint64_t seed = 1001; seed < 1021; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    TrackGeneratorParams p;
    p.cone_spacing_m = 2.0 + static_cast<double>(seed % 3);  // 2, 3, 4 m
    p.cone_spacing_max_m = p.cone_spacing_m;
    p.hairpins = static_cast<int>(seed % 4);
    const Track t = generate_track(p, seed);
    EXPECT_TRUE(t.has_lap);
    EXPECT_NEAR(t.length_m, p.length_m, 1.0);
    EXPECT_GE(t.min_width_m(), p.min_width_m - 1e-9);
    EXPECT_LE(t.max_width_m(), p.max_width_m + 1e-9);
    EXPECT_GE(geometry::min_radius_m(centre_points(t), true, 2), p.min_radius_m);
    EXPECT_FALSE(geometry::self_intersects(centre_points(t), true));
    EXPECT_FALSE(geometry::self_intersects(t.left_boundary, true));
    EXPECT_FALSE(geometry::self_intersects(t.right_boundary, true));
    EXPECT_FALSE(geometry::polylines_intersect(t.left_boundary, true, t.right_boundary, true));
    for (ConeKind k : {ConeKind::left, ConeKind::right})
      for (double g : cone_gaps(t, k)) {
        EXPECT_GT(g, 0.85 * p.cone_spacing_m);
        EXPECT_LT(g, 1.1 * p.cone_spacing_m);
      }
    // The cones alone give back the same corridor.
    const Track back = load_track_text(to_cone_csv(t), TrackFormat::cone_csv, {}, "generated");
    EXPECT_TRUE(back.has_lap);
    EXPECT_NEAR(back.length_m, t.length_m, 0.02 * t.length_m);
    double worst = 0.0;
    for (const auto& c : back.centreline)
      worst = std::max(worst, geometry::distance_to_polyline(centre_points(t), {c.x_m, c.y_m}, true));
    EXPECT_LT(worst, 0.15 + 0.1 * p.cone_spacing_m);  // sparser cones cut tight corners more
  }
}

TEST(TrackGeneratorTest, FamiliesFollowTheirRules) {
  for (TrackFamily family : {TrackFamily::kart, TrackFamily::formula_student}) {
    const TrackGeneratorParams p = track_family_defaults(family);
    const bool fs = family == TrackFamily::formula_student;
    SCOPED_TRACE(fs ? "formula student" : "kart");
    // Formula Student: at least 3 m wide, cones at most 5 m apart, hairpins of at least 9 m outer diameter.
    if (fs) {
      EXPECT_EQ(p.min_width_m, 3.0);
      EXPECT_EQ(p.cone_spacing_max_m, 5.0);
      EXPECT_GE(2 * (p.min_radius_m + p.min_width_m / 2), 9.0);
    } else {
      EXPECT_EQ(p.cone_spacing_m, 2.0);
      EXPECT_EQ(p.cone_spacing_max_m, 5.0);
    }
    double sparsest = 0.0, densest = 1e9;
    for (std::uint64_t seed = 500; seed < 520; ++seed) {
      SCOPED_TRACE("seed " + std::to_string(seed));
      const Track t = generate_track(p, seed);
      EXPECT_GE(t.min_width_m(), p.min_width_m - 1e-9);
      EXPECT_LE(t.max_width_m(), p.max_width_m + 1e-9);
      EXPECT_GE(geometry::min_radius_m(centre_points(t), true, 2), p.min_radius_m);
      EXPECT_FALSE(geometry::polylines_intersect(t.left_boundary, true, t.right_boundary, true));
      // One spacing per track, inside the family's range (the resampling of a closed boundary rounds it).
      std::vector<double> g = cone_gaps(t, ConeKind::left);
      std::sort(g.begin(), g.end());
      const double median = g[g.size() / 2];
      EXPECT_GE(median, 0.97 * p.cone_spacing_m);
      EXPECT_LE(g.back(), 1.03 * p.cone_spacing_max_m);
      sparsest = std::max(sparsest, median);
      densest = std::min(densest, median);
    }
    // Twenty tracks spread over the range.
    EXPECT_GT(sparsest - densest, 0.5 * (p.cone_spacing_max_m - p.cone_spacing_m));
  }
}

TEST(TrackGeneratorTest, SameSeedSameTrackOtherSeedOtherTrack) {
  const TrackGeneratorParams p;
  const Track a = generate_track(p, 7), b = generate_track(p, 7), c = generate_track(p, 8);
  ASSERT_EQ(a.cones.size(), b.cones.size());
  for (std::size_t i = 0; i < a.cones.size(); ++i) {
    EXPECT_EQ(a.cones[i].x_m, b.cones[i].x_m);
    EXPECT_EQ(a.cones[i].y_m, b.cones[i].y_m);
  }
  double diff = 0.0;
  for (std::size_t i = 0; i < std::min(a.centreline.size(), c.centreline.size()); ++i)
    diff = std::max(diff, std::hypot(a.centreline[i].x_m - c.centreline[i].x_m, a.centreline[i].y_m - c.centreline[i].y_m));
  EXPECT_GT(diff, 5.0);
}

TEST(TrackGeneratorTest, BadParamsAreRejected) {
  TrackGeneratorParams p;
  p.min_radius_m = 3.0;  // below half of the 7 m width plus margin
  EXPECT_THROW(generate_track(p, 1), kart::config::ConfigError);
  p = {};
  p.max_width_m = 3.0;
  EXPECT_THROW(p.validate(), kart::config::ConfigError);
  p = {};
  p.cone_spacing_max_m = p.cone_spacing_m - 0.5;  // a range upside down
  EXPECT_THROW(p.validate(), kart::config::ConfigError);
  auto r = kart::config::Reader::from_string("length_m: 300\nhairpins: 3\ncone_spacing_m: 2.5\n");
  const TrackGeneratorParams q = load_track_generator_params(r);
  EXPECT_EQ(q.length_m, 300.0);
  EXPECT_EQ(q.hairpins, 3);
  auto bad = kart::config::Reader::from_string("length_m: 300\nlenght_m: 2\n");
  EXPECT_THROW(load_track_generator_params(bad), kart::config::ConfigError);
}

TEST(TrackGeneratorTest, BuiltinTrackIsThePapersKartLap) {
  const Track t = builtin_track();
  EXPECT_TRUE(t.has_lap);
  EXPECT_NEAR(t.length_m, 434.0, 15.0);
  EXPECT_GE(t.min_width_m(), 5.0 - 1e-6);
  EXPECT_LE(t.max_width_m(), 6.6 + 1e-6);
  const double r = geometry::min_radius_m(centre_points(t), true, 2);
  EXPECT_GT(r, 5.5);
  EXPECT_LT(r, 6.5);  // the tight hairpin
  for (ConeKind k : {ConeKind::left, ConeKind::right})
    for (double g : cone_gaps(t, k)) EXPECT_NEAR(g, 2.0, 0.25);
  EXPECT_FALSE(geometry::polylines_intersect(t.left_boundary, true, t.right_boundary, true));
  const Track again = builtin_track();
  EXPECT_EQ(again.cones.size(), t.cones.size());
  EXPECT_EQ(again.centreline.back().x_m, t.centreline.back().x_m);
  // The start is on the main straight, facing along it.
  const TrackProjection p = t.project(t.start.x_m, t.start.y_m);
  EXPECT_NEAR(p.lateral_m, 0.0, 1e-6);
  EXPECT_NEAR(std::cos(p.heading_rad - t.start.yaw_rad), 1.0, 1e-3);
}
