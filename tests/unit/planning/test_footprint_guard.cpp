#include <gtest/gtest.h>

#include <cmath>

#include "kart/common/config.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/planning/footprint_guard.hpp"
#include "kart/planning/planner_params.hpp"
#include "track_grids.hpp"

using kart::CostGrid;
using kart::VehicleParams;
using namespace kart::planning;

namespace {

/// 30 m ahead, 20 m wide, 0.1 m cells, the base 5 m from the rear edge.
CostGrid empty_grid() { return kart::planning::testing::grid_at(350, 200, -5.0, 10.0); }

/// The saturated core of a blurred cone: cost 100 within `radius` of (x, y) in base.
void cone(CostGrid& g, double x, double y, double radius = 0.25) {
  for (double dx = -radius; dx <= radius + 1e-9; dx += 0.05)
    for (double dy = -radius; dy <= radius + 1e-9; dy += 0.05)
      if (dx * dx + dy * dy <= radius * radius) g.at(g.row_of(x + dx), g.col_of(y + dy)) = 100;
}

VehicleParams kart_vehicle() { return VehicleParams{}; }  // 1.8 x 1.2 m, 0.3 m behind the rear axle, 1.05 m wheelbase

/// The guard's geometry alone: arcs of constant angle (the wheels at the commanded angle at once).
FootprintGuardParams guard_params() {
  FootprintGuardParams p;
  p.clearance_m = 0.05;
  p.steering_dynamics = false;
  return p;
}

FootprintGuardParams dynamics_params() {
  FootprintGuardParams p = guard_params();
  p.steering_dynamics = true;
  return p;
}

}  // namespace

TEST(FootprintGuard, AnEmptyGridIsFreeAtEveryAngle) {
  const CostGrid g = empty_grid();
  const FootprintGuard guard(kart_vehicle(), guard_params());
  for (double steer : {-0.4, -0.1, 0.0, 0.2, 0.43}) EXPECT_DOUBLE_EQ(guard.free_travel(g, steer, 6.0), 6.0) << steer;
  const GuardResult r = guard.check(g, 0.1, {0.1, 0.1}, 5.0, 6.0, 3.0, 6.6);
  EXPECT_FALSE(r.hit);
  EXPECT_FALSE(r.steered);
  EXPECT_DOUBLE_EQ(r.steering_rad, 0.1);
}

TEST(FootprintGuard, AConeAheadStopsTheStraightArcWhereTheFrontMeetsIt) {
  CostGrid g = empty_grid();
  cone(g, 4.0, 0.0);
  const FootprintGuard guard(kart_vehicle(), guard_params());
  // The front (1.5 m ahead of the rear axle, grown by 0.05 m) meets the cone's core 0.25 m before its centre.
  const double expected = 4.0 - 0.25 - 1.55;
  EXPECT_NEAR(guard.free_travel(g, 0.0, 6.0), expected, 0.15);
}

TEST(FootprintGuard, BlurUnderTheBodyFromAConeBesideItIsNoCollision) {
  CostGrid g = empty_grid();
  cone(g, 0.6, -0.85);  // beside the kart: its core reaches 0.05 m under the grown body
  const FootprintGuard guard(kart_vehicle(), guard_params());
  // Straight on, the body slides past it, also when the angle is not exactly 0 (the outline then leaves the
  // body's rectangle by a hair, over the same cells).
  for (double steer : {0.0, 1e-4, -1e-4, -1e-3}) EXPECT_DOUBLE_EQ(guard.free_travel(g, steer, 6.0), 6.0) << steer;
  // Turning right swings the body's right side onto it; turning left takes it away.
  EXPECT_LT(guard.free_travel(g, -0.3, 6.0), 1.0);
  EXPECT_DOUBLE_EQ(guard.free_travel(g, 0.3, 6.0), 6.0);
}

TEST(FootprintGuard, SteersToTheNearestAngleThatPassesAConeOnTheArc) {
  CostGrid g = empty_grid();
  cone(g, 3.5, -0.5);  // on the straight arc's right half
  const FootprintGuard guard(kart_vehicle(), guard_params());
  const GuardResult r = guard.check(g, 0.0, {0.0, 0.0}, 2.0, 5.0, 1.0, 6.6);
  EXPECT_TRUE(r.hit);
  EXPECT_TRUE(r.steered);
  EXPECT_GT(r.steering_rad, 0.0);  // to the left, away from the cone
  EXPECT_DOUBLE_EQ(r.free_m, 5.0);
  EXPECT_DOUBLE_EQ(guard.free_travel(g, r.steering_rad, 5.0), 5.0);
  // The nearest such angle: the candidate one step nearer the pursuit's angle still touches the cone.
  const double step = 2.0 * kart_vehicle().max_steering_rad / (guard_params().steering_candidates - 1);
  EXPECT_LT(guard.free_travel(g, r.steering_rad - step, 5.0), 5.0);
}

TEST(FootprintGuard, AtSpeedOnlyTheAnglesTheGripAllowsAreTried) {
  CostGrid g = empty_grid();
  for (double y = -2.0; y <= 2.0; y += 0.2) cone(g, 6.0, y, 0.15);  // a wall across, 6 m ahead
  const FootprintGuard guard(kart_vehicle(), guard_params());
  const double v = 10.0, max_lat = 6.6;
  const GuardResult r = guard.check(g, 0.0, {0.0, 0.0}, v, 8.0, 12.0, max_lat);
  EXPECT_TRUE(r.hit);
  EXPECT_LE(v * v * std::fabs(std::tan(r.steering_rad)) / kart_vehicle().wheelbase_m, max_lat + 1e-9);
  EXPECT_LT(r.free_m, 8.0);  // no way past: the speed must stop it short of the wall
  EXPECT_GT(r.free_m, 3.0);
}

TEST(FootprintGuard, RoomToStopOnThePursuitsArcKeepsItsAngleWhenNoArcIsClear) {
  CostGrid g = empty_grid();
  for (double y = -10.0; y <= 10.0; y += 0.2) cone(g, 5.0, y, 0.15);  // a wall across, 5 m ahead
  FootprintGuardParams p = guard_params();
  p.max_deviation_rad = 0.2;  // a tight circle would be free: it leads nowhere
  const FootprintGuard guard(kart_vehicle(), p);
  const GuardResult r = guard.check(g, 0.05, {0.05, 0.05}, 1.0, 8.0, 1.0, 6.6);  // room to stop: 3.3 m, 1 m needed
  EXPECT_TRUE(r.hit);
  EXPECT_FALSE(r.steered);
  EXPECT_DOUBLE_EQ(r.steering_rad, 0.05);
}

TEST(FootprintGuard, WithTheWheelsAlreadyAtTheCommandedAngleTheCurveIsTheConstantArc) {
  CostGrid g = empty_grid();
  cone(g, 4.0, 0.0);
  cone(g, 2.5, 1.6);
  const FootprintGuard arcs(kart_vehicle(), guard_params());
  const FootprintGuard wheels(kart_vehicle(), dynamics_params());
  for (double steer : {-0.3, -0.05, 0.0, 0.1, 0.3})
    for (double v : {0.0, 3.0, 9.0})
      EXPECT_NEAR(wheels.free_travel(g, {steer, steer}, steer, v, 6.0), arcs.free_travel(g, steer, 6.0), 1e-6)
          << steer << " at " << v << " m/s";
}

TEST(FootprintGuard, AtSpeedTheWheelsStillTurnedSweepTheBodyOntoAConeTheCommandedArcPasses) {
  // The wheels at 0.15 rad to the left, straight ahead commanded: until the steering's lag (0.15 s) has brought
  // them back the kart keeps turning left. At 8 m/s that leaves it about 0.2 rad to the left, 0.75 m left of the
  // straight line 5 m on; at walking pace the wheels are straight within a few centimetres.
  CostGrid g = empty_grid();
  cone(g, 5.0, 1.2);  // 0.3 m clear of the straight body's left side
  const FootprintGuard arcs(kart_vehicle(), guard_params());
  const FootprintGuard wheels(kart_vehicle(), dynamics_params());
  EXPECT_DOUBLE_EQ(arcs.free_travel(g, 0.0, 6.0), 6.0);
  EXPECT_DOUBLE_EQ(wheels.free_travel(g, {0.15, 0.15}, 0.0, 0.5, 6.0), 6.0);
  EXPECT_LT(wheels.free_travel(g, {0.15, 0.15}, 0.0, 8.0, 6.0), 4.5);
  // Off, the same sweep is the constant arc again.
  EXPECT_DOUBLE_EQ(arcs.free_travel(g, {0.15, 0.15}, 0.0, 8.0, 6.0), 6.0);
}

TEST(FootprintGuard, ALaggingSteeringIsAnsweredWithAFirmerAngleThanThePursuits) {
  // The same cone; the pursuit asks for straight ahead. The guard finds a curve that clears it by commanding
  // right of straight, which brings the wheels back sooner, and no more than it needs.
  CostGrid g = empty_grid();
  cone(g, 5.0, 1.2);
  const FootprintGuard wheels(kart_vehicle(), dynamics_params());
  const double v = 8.0;
  const GuardResult r = wheels.check(g, 0.0, {0.15, 0.15}, v, 6.0, 4.0, 8.8);
  EXPECT_TRUE(r.hit);
  EXPECT_TRUE(r.steered);
  EXPECT_LT(r.steering_rad, 0.0);
  EXPECT_DOUBLE_EQ(r.free_m, 6.0);
  EXPECT_DOUBLE_EQ(wheels.free_travel(g, {0.15, 0.15}, r.steering_rad, v, 6.0), 6.0);
  const double step = 2.0 * kart_vehicle().max_steering_rad / (dynamics_params().steering_candidates - 1);
  EXPECT_LT(wheels.free_travel(g, {0.15, 0.15}, r.steering_rad + step, v, 6.0), 6.0);
}

TEST(FootprintGuard, ParametersAreChecked) {
  FootprintGuardParams p;
  p.steering_candidates = 20;  // even: no straight-ahead candidate
  EXPECT_THROW(p.validate(), kart::config::ConfigError);
  p = FootprintGuardParams{};
  p.obstacle_cost = 0;
  EXPECT_THROW(p.validate(), kart::config::ConfigError);
  p = FootprintGuardParams{};
  p.max_deviation_rad = -0.1;
  EXPECT_THROW(p.validate(), kart::config::ConfigError);
  p = FootprintGuardParams{};
  p.step_m = 0.0;
  EXPECT_THROW(p.validate(), kart::config::ConfigError);
  p = FootprintGuardParams{};
  p.min_dynamics_speed_mps = 0.0;
  EXPECT_THROW(p.validate(), kart::config::ConfigError);
}

TEST(FootprintGuard, OnInFastModeOffInThePapersUnlessNamed) {
  PlannerParams fast;
  fast.apply(kart::method::Method::all());
  EXPECT_TRUE(fast.guard.enabled);
  PlannerParams paper;
  paper.apply(kart::method::Method::paper());
  EXPECT_FALSE(paper.guard.enabled);
  PlannerParams with;
  with.apply(kart::method::parse("paper", "footprint-guard"));
  EXPECT_TRUE(with.guard.enabled);
}

TEST(FootprintGuard, TheShippedPlannerFileSetsItAndABadValueIsRefused) {
  const std::string dir = KART_SOURCE_DIR "/profiles/kart/";
  const VehicleParams vehicle = kart::load_vehicle_file(dir + "vehicle.yaml");
  const PlannerParams p = load_planner_file(dir + "planner.yaml", vehicle);
  EXPECT_TRUE(p.guard.enabled);
  EXPECT_EQ(p.guard.obstacle_cost, 100);
  EXPECT_DOUBLE_EQ(p.guard.max_deviation_rad, 1.0);
  EXPECT_FALSE(p.guard.steering_dynamics);  // measured closer to the cones with it (docs/results.md)
  auto bad = kart::config::Reader::from_string("footprint_guard:\n  steering_candidates: 4\n");
  EXPECT_THROW(load_planner(bad, vehicle), kart::config::ConfigError);
  auto unknown = kart::config::Reader::from_string("footprint_guard:\n  clearence_m: 0.1\n");
  EXPECT_THROW(load_planner(unknown, vehicle), kart::config::ConfigError);
}
