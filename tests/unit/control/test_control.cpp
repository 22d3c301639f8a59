// Pure pursuit against its closed form, and the speed policy on metric paths.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "kart/control/pure_pursuit.hpp"
#include "kart/control/speed_policy.hpp"

namespace kart::control {
namespace {

TEST(PurePursuitTest, CurvatureIsTheArcThroughTheGoalTangentToTheHeading) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> x(0.5, 15.0), y(-6.0, 6.0);
  for (int i = 0; i < 200; ++i) {
    const double gx = x(rng), gy = y(rng);
    const double k = pure_pursuit_curvature(gx, gy);
    EXPECT_NEAR(k, 2.0 * gy / (gx * gx + gy * gy), 1e-12);
    // The circle of radius 1/k centred at (0, 1/k) is tangent to x at the rear axle and passes through the goal.
    if (std::abs(k) > 1e-9) {
      const double r = 1.0 / k;
      EXPECT_NEAR(std::hypot(gx, gy - r), std::abs(r), 1e-9 * std::abs(r));
    }
  }
  EXPECT_DOUBLE_EQ(pure_pursuit_curvature(5.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(pure_pursuit_curvature(0.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(pure_pursuit_curvature(3.0, 4.0), 8.0 / 25.0);
}

TEST(PurePursuitTest, SteeringIsTheBicycleAngleAndSaturates) {
  const double wb = 1.05, max = 0.4363;
  bool sat = true;
  EXPECT_NEAR(steering_from_curvature(0.1, wb, max, &sat), std::atan(0.105), 1e-12);
  EXPECT_FALSE(sat);
  EXPECT_NEAR(steering_from_curvature(-0.1, wb, max, &sat), -std::atan(0.105), 1e-12);
  // A goal at (1, 2): kappa = 0.8, atan(0.84) = 0.70 rad > 25 deg: clamped.
  EXPECT_DOUBLE_EQ(steering_from_curvature(pure_pursuit_curvature(1.0, 2.0), wb, max, &sat), max);
  EXPECT_TRUE(sat);
  EXPECT_DOUBLE_EQ(steering_from_curvature(pure_pursuit_curvature(1.0, -2.0), wb, max, &sat), -max);
  EXPECT_TRUE(sat);
}

std::vector<PathPoint> straight_points(double x0, double x1, double step = 0.1) {
  std::vector<PathPoint> p;
  for (double x = x0; x <= x1 + 1e-9; x += step) p.push_back({x, 0.0});
  return p;
}

TEST(PurePursuitTest, LookaheadIsSpeedScheduledOrTheGoal) {
  PurePursuitParams p;
  EXPECT_DOUBLE_EQ(scheduled_lookahead_m(p, 0.0), p.min_lookahead_m);
  EXPECT_DOUBLE_EQ(scheduled_lookahead_m(p, 6.85), 0.6 * 6.85);
  EXPECT_DOUBLE_EQ(scheduled_lookahead_m(p, 40.0), p.max_lookahead_m);
  // A path curving left: points (x, 0.05 x^2).
  std::vector<PathPoint> path;
  for (int i = 0; i <= 120; ++i) path.push_back({0.6 + 0.1 * i, 0.05 * (0.6 + 0.1 * i) * (0.6 + 0.1 * i)});
  const PursuitCommand c = pure_pursuit(path, 6.85, p, 1.05, 0.4363);
  ASSERT_GE(c.target_index, 1);
  const PathPoint t = path[static_cast<std::size_t>(c.target_index)];
  const PathPoint before = path[static_cast<std::size_t>(c.target_index) - 1];
  EXPECT_GE(std::hypot(t.x_m, t.y_m), 0.6 * 6.85);
  EXPECT_LT(std::hypot(before.x_m, before.y_m), 0.6 * 6.85);
  EXPECT_NEAR(c.curvature_1pm, 2.0 * t.y_m / (t.x_m * t.x_m + t.y_m * t.y_m), 1e-12);
  EXPECT_NEAR(c.steering_rad, std::atan(1.05 * c.curvature_1pm), 1e-12);
  p.mode = LookaheadMode::goal;
  const PursuitCommand g = pure_pursuit(path, 6.85, p, 1.05, 0.4363);
  EXPECT_EQ(g.target_index, 120);
  EXPECT_NEAR(g.lookahead_m, std::hypot(path.back().x_m, path.back().y_m), 1e-12);
  EXPECT_EQ(pure_pursuit({}, 5.0, p, 1.05, 0.4363).target_index, -1);
  EXPECT_EQ(select_pursuit_point(straight_points(0.6, 2.0), 50.0), 14);  // none that far: the last
}

TEST(PurePursuit, APathThatTurnsBackShortOfTheLookaheadIsPursuedToItsFarthestPointNotItsEnd) {
  // 6 m straight ahead, then back and across to 2 m ahead, 1.3 m to the left (a path cut short after it turned
  // back through a gap in the left boundary): at 8.7 m/s the lookahead (9 m) is beyond all of it.
  std::vector<PathPoint> path;
  for (int i = 0; i <= 54; ++i) path.push_back({0.6 + 0.1 * i, 0.0});
  for (int i = 1; i <= 20; ++i) path.push_back({6.0 - 0.2 * i, 0.065 * i});
  PurePursuitParams p;
  p.lookahead_gain_s = 1.0;
  p.max_lookahead_m = 12.0;
  const PursuitCommand c = pure_pursuit(path, 8.7, p, 1.05, 0.4363);
  EXPECT_EQ(c.target_index, 54);  // 6 m straight ahead, the farthest
  EXPECT_NEAR(c.steering_rad, 0.0, 1e-12);
  // The end would have meant a hard left at 8.7 m/s, into the boundary beside the kart.
  const PathPoint& end = path.back();
  EXPECT_GT(std::atan(1.05 * pure_pursuit_curvature(end.x_m, end.y_m)), 0.3);
}

/// A metric path: straight for `straight_m`, then an arc of radius `radius_m` (0: no arc) turning left, sampled
/// every 0.1 m from x = 0.6, with a given cost.
struct TestPath {
  std::vector<PathPoint> pts;
  std::vector<double> arc;
  std::vector<int> cost;
  PathView view() const { return PathView{pts, arc, cost}; }
};
TestPath make_path(double straight_m, double radius_m, double length_m, int cost = 10) {
  TestPath t;
  for (double s = 0.0; s <= length_m + 1e-9; s += 0.1) {
    PathPoint p{0.6 + s, 0.0};
    if (radius_m > 0.0 && s > straight_m) {
      const double a = (s - straight_m) / radius_m;
      p = {0.6 + straight_m + radius_m * std::sin(a), radius_m * (1.0 - std::cos(a))};
    }
    t.pts.push_back(p);
    t.arc.push_back(0.6 + s);
    t.cost.push_back(cost);
  }
  return t;
}

TEST(SpeedPolicyTest, FastModeIsFasterOnStraightsAndSlowsForTurns) {
  const VehicleParams v;
  const SpeedParams p;
  SpeedPolicy sp(p, v, 200);
  const TestPath straight = make_path(14.0, 0.0, 14.0);  // 14 m: room to stop from 8 m/s (response time + braking)
  const TestPath turn = make_path(0.0, 8.0, 12.0);
  // At 8 m/s: on the straight it accelerates (rate-limited), in the 8 m turn it slows to the grip limit.
  const SpeedCommand s = sp.compute(straight.view(), 8.0, {});
  EXPECT_NEAR(s.speed_mps, 8.0 + v.max_accel_mps2 * p.control_period_s, 1e-9);
  const SpeedCommand c = sp.compute(turn.view(), 8.0, {});
  const double v_grip = std::sqrt(v.max_lat_accel_mps2 * p.lat_accel_margin * 8.0);  // 7.0 m/s
  EXPECT_NEAR(c.max_abs_curvature_1pm, 1.0 / 8.0, 0.02);
  EXPECT_LE(c.speed_mps, v_grip * 1.05);
  EXPECT_GT(c.speed_mps, v_grip * 0.85);
  // Every point of the profile respects the lateral limit (within the curvature estimate's error).
  const auto& prof = sp.profile_mps();
  const auto& kap = sp.curvature_1pm();
  for (std::size_t i = 0; i < prof.size(); ++i) {
    if (prof[i] > p.min_turn_speed_mps) {
      EXPECT_LE(prof[i] * prof[i] * std::abs(kap[i]), 8.8 * 0.7 * 1.001);
    }
  }
}

TEST(SpeedPolicyTest, CurvatureOfAGridStaircaseIsCloseToTheArcs) {
  // A path as the expansion planner makes it on a 0.1 m grid: one point per row (x += 0.1 m), y rounded to the
  // cell centres of an arc of radius R. The fitted estimate is within 10 % of 1/R + 0.012 1/m away from the ends.
  const VehicleParams v;
  SpeedPolicy sp(SpeedParams{}, v, 200);
  for (double radius : {6.0, 10.0, 20.0}) {
    for (double sign : {1.0, -1.0}) {
      TestPath t;
      double arc = 0.0;
      for (int i = 0; i <= 100; ++i) {
        const double x = 0.1 * i;
        const double y = sign * std::round((radius - std::sqrt(radius * radius - x * x)) / 0.1) * 0.1;
        if (!t.pts.empty()) arc += std::hypot(x - t.pts.back().x_m, y - t.pts.back().y_m);
        t.pts.push_back({x, y});
        t.arc.push_back(arc);
        t.cost.push_back(0);
        if (x > 0.8 * radius) break;  // stay below about 55 deg of heading
      }
      sp.compute(t.view(), 5.0, {});
      for (std::size_t i = 15; i + 15 < t.pts.size(); ++i)
        EXPECT_NEAR(sp.curvature_1pm()[i], sign / radius, 0.1 / radius + 0.012) << "R " << radius << " point " << i;
    }
  }
}

TEST(SpeedPolicyTest, BrakesInTimeForATurnItSeesAhead) {
  const VehicleParams v;
  const SpeedParams p;
  SpeedPolicy sp(p, v, 200);
  // 10 m/s, a 6 m radius turn starting 5 m ahead: v_turn = sqrt(6.16 * 6) = 6.1 m/s; braking at 4 m/s^2 allows
  // at most sqrt(6.1^2 + 2 * 4 * 4.6) = 8.6 m/s one period from now, so the command must brake. (9.4: the +-2 m
  // curvature fit smears the start of the turn by about a metre.)
  const TestPath path = make_path(5.0, 6.0, 12.0);
  const SpeedCommand c = sp.compute(path.view(), 10.0, {});
  EXPECT_LT(c.speed_mps, 9.4);
  EXPECT_LT(c.accel_mps2, 0.0);
  EXPECT_GE(c.accel_mps2, -v.max_decel_mps2);
  // The backward pass: no pair of points asks for more than decel_mps2.
  const auto& prof = sp.profile_mps();
  for (std::size_t i = 0; i + 1 < prof.size(); ++i) {
    const double ds = path.arc[i + 1] - path.arc[i];
    EXPECT_LE(prof[i] * prof[i] - prof[i + 1] * prof[i + 1], 2.0 * p.decel_mps2 * ds + 1e-9);
    EXPECT_LE(prof[i + 1] * prof[i + 1] - prof[i] * prof[i], 2.0 * v.max_accel_mps2 * ds + 1e-9);
  }
  // The same turn 30 m away would not be seen: a straight path gives no braking.
  EXPECT_GT(sp.compute(make_path(14.0, 0.0, 14.0).view(), 8.0, {}).speed_mps, 8.0);
}

TEST(SpeedPolicyTest, WithinTheLookaheadTheTurnLimitIsTheCurvatureTheSteeringFollows) {
  // A grid path's first metres join the kart to the valley floor: here a 0.5 m step sideways over the first 1 m
  // (five rows of one cell each, then straight on for 15 m). The path's own curvature there brakes the kart; the
  // pursuit steers for a point 9 m ahead and drives an arc of nearly no curvature through it.
  const VehicleParams v;
  SpeedParams p;
  p.curvature_window_m = 5.0;
  TestPath kink;
  double arc = 0.6;
  for (int i = 0; i <= 160; ++i) {
    const PathPoint q{0.6 + 0.1 * i, i < 10 ? 0.05 * i : 0.5};
    if (!kink.pts.empty()) arc += std::hypot(q.x_m - kink.pts.back().x_m, q.y_m - kink.pts.back().y_m);
    kink.pts.push_back(q);
    kink.arc.push_back(arc);
    kink.cost.push_back(10);
  }
  SpeedLimits near;
  near.near_arc_m = 9.0;
  near.near_curvature_1pm = 2.0 * 0.5 / (9.0 * 9.0);  // the pursuit arc through (9, 0.5)
  SpeedPolicy path_only(p, v, 200);
  const double v_path = path_only.compute(kink.view(), 9.0, near).speed_mps;  // the option is off
  p.near_turn_from_steering = true;
  SpeedPolicy steering(p, v, 200);
  const double v_steer = steering.compute(kink.view(), 9.0, near).speed_mps;
  EXPECT_LT(v_path, 8.5) << "the kink should brake the kart when the path's curvature counts";
  EXPECT_NEAR(v_steer, 9.0 + v.max_accel_mps2 * p.control_period_s, 1e-9) << "the pursuit's arc is nearly straight";
  // Beyond the lookahead the path's curvature still counts: a 6 m turn 5 m ahead brakes from 10 m/s.
  SpeedLimits short_near;
  short_near.near_arc_m = 4.0;
  short_near.near_curvature_1pm = 0.0;
  EXPECT_LT(steering.compute(make_path(5.0, 6.0, 12.0).view(), 10.0, short_near).speed_mps, 9.4);
  // Inside the lookahead a tight pursuit arc limits the speed as a tight path would.
  steering.reset();
  SpeedLimits tight;
  tight.near_arc_m = 9.0;
  tight.near_curvature_1pm = 1.0 / 8.0;
  const double v_grip = std::sqrt(v.max_lat_accel_mps2 * p.lat_accel_margin * 8.0);
  EXPECT_LE(steering.compute(make_path(16.0, 0.0, 16.0).view(), 8.0, tight).speed_mps, v_grip * 1.001);
}

TEST(SpeedPolicyTest, RespectsTheAccelerationLimitsFromTheMeasuredSpeed) {
  const VehicleParams v;
  SpeedParams p;
  SpeedPolicy sp(p, v, 200);
  const TestPath straight = make_path(12.0, 0.0, 12.0);
  for (double meas : {0.0, 2.0, 5.0}) {
    const SpeedCommand c = sp.compute(straight.view(), meas, {});
    EXPECT_NEAR(c.speed_mps, meas + v.max_accel_mps2 * p.control_period_s, 1e-9) << meas;
    EXPECT_NEAR(c.accel_mps2, v.max_accel_mps2, 1e-9);
  }
  // Far above what the horizon allows (12.6 m seen: sqrt(2 * 4 * 12.6) = 10 m/s): it brakes, accel clamped.
  const SpeedCommand c = sp.compute(straight.view(), 14.0, {});
  EXPECT_LT(c.speed_mps, 10.1);
  EXPECT_DOUBLE_EQ(c.accel_mps2, -v.max_decel_mps2);
  // Without the horizon rule the straight allows the top speed.
  p.brake_for_horizon = false;
  SpeedPolicy open(p, v, 200);
  EXPECT_NEAR(open.compute(straight.view(), 11.95, {}).speed_mps, p.max_speed_mps, 1e-9);
}

TEST(SpeedPolicyTest, SlowsWhereThePathRunsThroughHighCost) {
  const VehicleParams v;
  SpeedParams p;
  p.brake_for_horizon = false;
  SpeedPolicy sp(p, v, 200);
  const TestPath dear = make_path(12.0, 0.0, 12.0, 80);
  const TestPath mid = make_path(12.0, 0.0, 12.0, 55);
  EXPECT_LE(sp.compute(dear.view(), 11.0, {}).profile_min_mps, p.max_speed_mps * p.slow_cost_speed_factor + 1e-9);
  const double expected_mid = p.max_speed_mps * (1.0 - 0.5 * (1.0 - p.slow_cost_speed_factor));
  EXPECT_NEAR(sp.compute(mid.view(), 11.0, {}).profile_min_mps, expected_mid, 1e-9);
}

TEST(SpeedPolicyTest, PaperModeIsConstantSpeedButStillStopsForAStopPoint) {
  const VehicleParams v;
  SpeedParams p;
  p.mode = SpeedMode::paper;
  SpeedPolicy sp(p, v, 200);
  const TestPath turn = make_path(0.0, 8.0, 12.0);
  EXPECT_DOUBLE_EQ(sp.compute(turn.view(), 6.85, {}).speed_mps, 6.85);
  SpeedLimits limits;
  limits.stop_by_arc_m = 4.0;
  const SpeedCommand c = sp.compute(turn.view(), 6.85, limits);
  EXPECT_LE(c.speed_mps, std::sqrt(2.0 * p.decel_mps2 * (4.0 - 0.6)) + 1e-9);
  limits.stop_by_arc_m = 0.0;
  EXPECT_DOUBLE_EQ(sp.compute(turn.view(), 6.85, limits).speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(sp.compute(PathView{}, 3.0, {}).speed_mps, 0.0);
}

TEST(SpeedPolicyTest, ParamsAreValidatedAgainstTheVehicle) {
  const VehicleParams v;
  SpeedParams p;
  EXPECT_NO_THROW(p.validate(v));
  p.max_speed_mps = 20.0;
  EXPECT_THROW(p.validate(v), config::ConfigError);
  p = SpeedParams{};
  p.decel_mps2 = 7.0;
  EXPECT_THROW(p.validate(v), config::ConfigError);
  p = SpeedParams{};
  p.free_cost = 90;
  EXPECT_THROW(p.validate(v), config::ConfigError);
  auto r = config::Reader::from_string("mode: paper\nconstant_speed_mps: 5.0\n");
  const SpeedParams loaded = load_speed(r);
  EXPECT_EQ(loaded.mode, SpeedMode::paper);
  EXPECT_DOUBLE_EQ(loaded.constant_speed_mps, 5.0);
  auto bad = config::Reader::from_string("speed_mps: 5.0\n");
  EXPECT_THROW(load_speed(bad), config::ConfigError);
  auto pp = config::Reader::from_string("lookahead: goal\n");
  EXPECT_EQ(load_pure_pursuit(pp).mode, LookaheadMode::goal);
  auto ppbad = config::Reader::from_string("lookahead: far\n");
  EXPECT_THROW(load_pure_pursuit(ppbad), config::ConfigError);
}

}  // namespace
}  // namespace kart::control
