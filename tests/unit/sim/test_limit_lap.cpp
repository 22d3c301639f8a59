#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "kart/sim/limit_lap.hpp"
#include "kart/sim/track_generator.hpp"

using namespace kart::sim;

namespace {

Track circle(double radius_m) {
  Track t;
  t.has_lap = true;
  const int n = static_cast<int>(std::lround(2 * M_PI * radius_m / 0.5));
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    CentrelinePoint p;
    p.x_m = radius_m * std::sin(a);
    p.y_m = radius_m * (1 - std::cos(a));
    p.width_left_m = p.width_right_m = 2.0;
    t.centreline.push_back(p);
  }
  t.finalize();
  return t;
}

Track straight(double length_m) {
  Track t;
  t.has_lap = false;
  for (int i = 0; i <= static_cast<int>(length_m / 0.5); ++i) {
    CentrelinePoint p;
    p.x_m = 0.5 * i;
    p.width_left_m = p.width_right_m = 2.0;
    t.centreline.push_back(p);
  }
  t.finalize();
  return t;
}

}  // namespace

TEST(CentrelineLimitTest, ACircleIsDrivenAtTheGripSpeed) {
  kart::VehicleParams v;
  const Track t = circle(10.0);
  const CentrelineLimit l = centreline_limit(t, v);
  const double grip_speed = std::sqrt(v.max_lat_accel_mps2 * 10.0);  // 9.38 m/s, below the 15 m/s top speed
  EXPECT_NEAR(l.max_speed_mps, grip_speed, 0.02 * grip_speed);
  EXPECT_NEAR(l.flying_lap_s, t.length_m / grip_speed, 0.02 * t.length_m / grip_speed);
  // Standing: the acceleration to the grip speed costs v / (2a) more than a flying lap.
  EXPECT_NEAR(l.standing_lap_s - l.flying_lap_s, grip_speed / (2 * v.max_accel_mps2), 0.1);
  EXPECT_DOUBLE_EQ(limit_fraction(l, 2 * l.flying_lap_s, false), 0.5);
  EXPECT_DOUBLE_EQ(limit_fraction(l, l.standing_lap_s, true), 1.0);
  EXPECT_EQ(limit_fraction(l, 0.0, true), 0.0);
}

TEST(CentrelineLimitTest, AStraightFromRestAcceleratesToTopSpeed) {
  kart::VehicleParams v;
  const double L = 100.0;
  const CentrelineLimit l = centreline_limit(straight(L), v);
  // 15 m/s at 3 m/s2: 5 s over 37.5 m, then 62.5 m at 15 m/s.
  const double accel_s = v.max_speed_mps / v.max_accel_mps2;
  const double accel_m = 0.5 * v.max_accel_mps2 * accel_s * accel_s;
  EXPECT_NEAR(l.standing_lap_s, accel_s + (L - accel_m) / v.max_speed_mps, 0.1);
  EXPECT_DOUBLE_EQ(l.max_speed_mps, v.max_speed_mps);
  EXPECT_EQ(l.flying_lap_s, l.standing_lap_s);
}

TEST(CentrelineLimitTest, BrakesBeforeTheHairpinOfTheBuiltInTrack) {
  kart::VehicleParams v;
  const Track t = builtin_track();
  const CentrelineLimit l = centreline_limit(t, v);
  ASSERT_EQ(l.speed_mps.size(), t.centreline.size());
  // The 6 m hairpin caps the speed at sqrt(8.8 * 6) = 7.3 m/s; braking at 6 m/s2 and accelerating at 3 m/s2 bound
  // how fast the profile may change between neighbouring points.
  double slowest = 1e9;
  for (std::size_t i = 0; i < l.speed_mps.size(); ++i) {
    slowest = std::min(slowest, l.speed_mps[i]);
    const std::size_t j = (i + 1) % l.speed_mps.size();
    const double a = l.speed_mps[i], b = l.speed_mps[j];
    const double ds = std::hypot(t.centreline[j].x_m - t.centreline[i].x_m, t.centreline[j].y_m - t.centreline[i].y_m);
    EXPECT_LE(b * b - a * a, 2 * v.max_accel_mps2 * ds + 1e-6);
    EXPECT_LE(a * a - b * b, 2 * v.max_decel_mps2 * ds + 1e-6);
  }
  EXPECT_NEAR(slowest, std::sqrt(v.max_lat_accel_mps2 * 6.0), 0.4);
  EXPECT_GT(l.flying_lap_s, t.length_m / v.max_speed_mps);
  EXPECT_LT(l.flying_lap_s, l.standing_lap_s);
  EXPECT_LT(l.flying_lap_s, 41.8);  // the fast mode's flying laps (README) cannot beat the limit
}

TEST(CentrelineLimitTest, BadInputIsRefused) {
  kart::VehicleParams v;
  Track t;
  EXPECT_THROW(centreline_limit(t, v), std::invalid_argument);
  v.max_lat_accel_mps2 = 0.0;
  EXPECT_THROW(centreline_limit(circle(10.0), v), std::invalid_argument);
}
