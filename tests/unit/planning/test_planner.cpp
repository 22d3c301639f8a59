// The per-grid Planner: driving on realistic grids, dead ends, the resume rule, bad input, no allocation.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include "kart/planning/planner.hpp"
#include "track_grids.hpp"

// Counts heap allocations so that the steady-state test can assert none happen.
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }  // NOLINT: pairs with the operator new above
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace kart::planning {
namespace {

constexpr std::int64_t kMs = 1'000'000;

class PlannerTest : public ::testing::Test {
 protected:
  VehicleParams vehicle;
  PlannerParams params;
  CostGrid straight = testing::straight_track(400, 400);
  std::int64_t stamp_ns = straight.stamp_ns;

  /// One frame 50 ms after the grid's stamp with a fresh state at `speed_mps`.
  const PlanOutput& frame(Planner& p, CostGrid& g, double speed_mps) {
    stamp_ns += 100 * kMs;
    g.stamp_ns = stamp_ns;
    ++g.seq;
    const std::int64_t now = stamp_ns + 50 * kMs;
    return p.step(g, VehicleStateInput{speed_mps, 0.0, now - 5 * kMs}, now);
  }
  /// Runs clear frames until the planner drives (the startup rule), returning how many it took.
  int warm_up(Planner& p, double speed_mps) {
    for (int i = 1; i <= 10; ++i) {
      if (!frame(p, straight, speed_mps).stop) return i;
    }
    return -1;
  }
  CostGrid with_wall_at(double x_m) {
    CostGrid g = straight;
    testing::fill_box(g, x_m, x_m + 0.8, -20.0, 20.0, 100);
    return g;
  }
};

TEST_F(PlannerTest, StartupNeedsTheConfiguredNumberOfClearFrames) {
  Planner p(params, vehicle);
  const PlanOutput& first = frame(p, straight, 0.0);
  EXPECT_TRUE(first.stop);
  EXPECT_EQ(first.stop_reason, StopReason::startup);
  EXPECT_TRUE(first.has_path);  // the path is still planned for viewers
  EXPECT_EQ(first.speed_mps, 0.0);
  Planner q(params, vehicle);
  EXPECT_EQ(warm_up(q, 0.0), params.safety.resume_clear_frames);
}

TEST_F(PlannerTest, DrivesStraightDownAStraightTrack) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 6.85), 0);
  const PlanOutput& o = frame(p, straight, 6.85);
  EXPECT_FALSE(o.stop);
  EXPECT_EQ(o.stop_reason, StopReason::none);
  EXPECT_NEAR(o.steering_rad, 0.0, 0.01);
  // Fast mode from 6.85 m/s: the ramp may lead the measured speed by what the speed controller's lag holds back
  // at the acceleration limit, plus one period's acceleration, and no more.
  const double lead = vehicle.max_accel_mps2 * (vehicle.speed_lag_s + vehicle.actuation_delay_s);
  EXPECT_GT(o.speed_mps, 6.85);
  EXPECT_LE(o.speed_mps, 6.85 + lead + vehicle.max_accel_mps2 * params.speed.control_period_s + 1e-9);
  EXPECT_NEAR(o.accel_mps2, vehicle.max_accel_mps2, 1e-6);
  ASSERT_EQ(o.path_cells.size(), static_cast<std::size_t>(params.expansion.max_expansions) + 1);
  EXPECT_EQ(o.path_cells.front(), (Cell{200, 200}));
  EXPECT_EQ(o.goal_cell, o.path_cells.back());
  // The start cell's centre lies 0.6 m ahead of the rear axle (the LiDAR); each expansion adds one 0.1 m row.
  EXPECT_NEAR(o.goal_base.x_m, 0.6 + 0.1 * params.expansion.max_expansions, 1e-9);
  EXPECT_NEAR(o.goal_base.y_m, 0.0, 0.11);
  EXPECT_NEAR(o.path_arc_m.front(), 0.6, 1e-9);
  EXPECT_EQ(o.grid_seq, straight.seq);
  EXPECT_EQ(o.grid_stamp_ns, straight.stamp_ns);
}

TEST_F(PlannerTest, SteersIntoACurveWithTheRightSign) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 5.0), 0);
  // A 10 m radius turn from the kart on: the valley floor at 3 m (the lookahead at 5 m/s) is 0.46 m to the side;
  // the expansion stays straight while the floor is flat, so the pursuit point lags it.
  CostGrid left = testing::arc_track(400, 400, testing::ArcTrack{10.0, 0.0, true});
  const PlanOutput& o = frame(p, left, 5.0);
  ASSERT_FALSE(o.stop) << o.stop_detail.data();
  EXPECT_NEAR(o.diag.lookahead_m, 3.0, 0.11);
  EXPECT_GT(o.steering_rad, 0.03);
  EXPECT_LT(o.steering_rad, std::atan(1.05 / 10.0) * 1.3);
  CostGrid right = testing::arc_track(400, 400, testing::ArcTrack{10.0, 0.0, false});
  EXPECT_LT(frame(p, right, 5.0).steering_rad, -0.03);
}

TEST_F(PlannerTest, FastModeIsFasterOnStraightsThanInTurns) {
  // Steady state at a given speed: the command on a straight exceeds the command in a 6 m radius turn, which
  // respects the lateral grip limit.
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 8.0), 0);
  const double straight_cmd = frame(p, straight, 8.0).speed_mps;
  CostGrid turn = testing::arc_track(400, 400, testing::ArcTrack{6.0, 0.0, true});
  const double turn_cmd = frame(p, turn, 8.0).speed_mps;
  EXPECT_GT(straight_cmd, 8.0);
  EXPECT_LT(turn_cmd, 8.0 - 0.1);
  EXPECT_LT(turn_cmd, straight_cmd - 1.0);
}

TEST_F(PlannerTest, PerpendicularWallStopsWithinOneFrame) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 6.85), 0);
  CostGrid wall = with_wall_at(5.0);
  const PlanOutput& o = frame(p, wall, 6.85);
  EXPECT_TRUE(o.stop);
  EXPECT_EQ(o.stop_reason, StopReason::dead_end);
  EXPECT_STREQ(o.stop_reason_text, "dead_end");
  EXPECT_EQ(o.speed_mps, 0.0);
  EXPECT_LT(o.accel_mps2, 0.0);
  EXPECT_GE(o.accel_mps2, -vehicle.max_decel_mps2);
  EXPECT_NEAR(o.diag.blocked_arc_m, 5.05, 0.11);
  EXPECT_NE(std::string(o.stop_detail.data()).find("blocked"), std::string::npos);
}

TEST_F(PlannerTest, UpsideDownUStopsWithinOneFrame) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 6.85), 0);
  // Walls left and right closed by a cross wall: a U opening towards the kart.
  CostGrid u = testing::empty_grid(400, 400, 0.1, 0);
  testing::fill_box(u, -1.0, 7.0, 2.0, 2.6, 100);
  testing::fill_box(u, -1.0, 7.0, -2.6, -2.0, 100);
  testing::fill_box(u, 6.4, 7.0, -2.6, 2.6, 100);
  const PlanOutput& o = frame(p, u, 6.85);
  EXPECT_TRUE(o.stop);
  EXPECT_EQ(o.stop_reason, StopReason::dead_end);
  EXPECT_EQ(o.speed_mps, 0.0);
}

TEST_F(PlannerTest, AWallSeenLateGetsTheBrakingItNeedsUpToTheVehicleLimit) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 6.85), 0);
  const double t_r = vehicle.speed_lag_s + vehicle.actuation_delay_s;
  const double v = 6.85, front = vehicle.length_m - vehicle.rear_overhang_m;
  // Inside the stopping distance the planning deceleration is not enough by definition: the stop asks for what
  // stops the front stop_margin_m short of the wall, more the later the wall is seen.
  const double stopping = v * t_r + v * v / (2.0 * params.speed.decel_mps2) + front + params.safety.stop_margin_m;
  double previous = -params.speed.decel_mps2;
  for (const double inside_m : {0.3, 1.0, 1.5}) {
    CostGrid wall = with_wall_at(stopping - inside_m);
    const PlanOutput& o = frame(p, wall, v);
    ASSERT_EQ(o.stop_reason, StopReason::dead_end) << inside_m;
    const double room = o.diag.blocked_arc_m - front - params.safety.stop_margin_m - v * t_r;
    EXPECT_NEAR(o.accel_mps2, -v * v / (2.0 * room), 1e-9) << inside_m;
    EXPECT_LT(o.accel_mps2, previous) << inside_m;
    EXPECT_GT(o.accel_mps2, -vehicle.max_decel_mps2) << inside_m;
    previous = o.accel_mps2;
  }
  // Far too late: the vehicle's limit, never more.
  CostGrid too_late = with_wall_at(3.0);
  EXPECT_DOUBLE_EQ(frame(p, too_late, v).accel_mps2, -vehicle.max_decel_mps2);
  // Standing still in front of it: no braking asked.
  EXPECT_DOUBLE_EQ(frame(p, too_late, 0.0).accel_mps2, 0.0);
}

TEST_F(PlannerTest, AWallBeyondTheStoppingDistanceCapsTheSpeed) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 6.85), 0);
  // Stopping distance at 6.85 m/s: the response time (speed lag + dead time) at speed, then braking, then the
  // front and the margin: 6.85 * 0.52 + 5.87 + 1.5 + 0.5 = 11.43 m.
  const double t_r = vehicle.speed_lag_s + vehicle.actuation_delay_s;
  const double stopping = 6.85 * t_r + 6.85 * 6.85 / (2.0 * params.speed.decel_mps2) + 1.5 + 0.5;
  CostGrid wall = with_wall_at(stopping + 0.3);
  const PlanOutput& o = frame(p, wall, 6.85);
  // No stop yet, but the kart may only go as fast as lets its front stop 0.5 m short of the wall: below the
  // speed the acceleration limit would allow.
  ASSERT_FALSE(o.stop) << o.stop_detail.data();
  const double room = o.diag.blocked_arc_m - 1.5 - 0.5;
  const double a = params.speed.decel_mps2;
  EXPECT_LE(o.speed_mps, a * (-t_r + std::sqrt(t_r * t_r + 2.0 * room / a)) + 1e-9);
  EXPECT_LT(o.speed_mps, 6.85 + 0.3 - 0.1);
  // Closer, within the stopping distance: the controlled stop.
  CostGrid closer = with_wall_at(stopping - 0.5);
  EXPECT_EQ(frame(p, closer, 6.85).stop_reason, StopReason::dead_end);
}

TEST_F(PlannerTest, EmptyOrDegradedOrUnknownGridStopsWithinOneFrame) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 6.85), 0);
  const double held = frame(p, straight, 6.85).steering_rad;
  CostGrid empty = straight;
  empty.quality = GridQuality::empty;
  const PlanOutput& o = frame(p, empty, 6.85);
  EXPECT_TRUE(o.stop);
  EXPECT_EQ(o.stop_reason, StopReason::grid_empty);
  EXPECT_EQ(o.speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(o.steering_rad, held);

  Planner q(params, vehicle);
  ASSERT_GT(warm_up(q, 6.85), 0);
  CostGrid degraded = straight;
  degraded.quality = GridQuality::degraded;
  EXPECT_EQ(frame(q, degraded, 6.85).stop_reason, StopReason::grid_degraded);

  Planner r(params, vehicle);
  ASSERT_GT(warm_up(r, 6.85), 0);
  CostGrid unknown = testing::empty_grid(400, 400, 0.1, -1);  // quality ok, but nothing known
  const PlanOutput& u = frame(r, unknown, 6.85);
  EXPECT_TRUE(u.stop);
  EXPECT_EQ(u.stop_reason, StopReason::grid_unknown);
  EXPECT_NEAR(u.diag.unknown_fraction, 1.0, 1e-12);
}

// --mode paper: the paper's planner drives into a wall across the track (its own stated limit) and plans on any
// grid; each addition puts one rule back.
TEST_F(PlannerTest, PaperModeHasNoDeadEndStopOrGridChecksUnlessAdded) {
  PlannerParams paper = params;
  paper.apply(method::parse("paper", ""));
  EXPECT_FALSE(paper.expansion.follow_turns);
  EXPECT_EQ(paper.pure_pursuit.mode, control::LookaheadMode::goal);
  EXPECT_EQ(paper.speed.mode, control::SpeedMode::paper);
  EXPECT_FALSE(paper.safety.dead_end_stop);
  EXPECT_FALSE(paper.safety.grid_checks);
  {
    Planner p(paper, vehicle);
    ASSERT_GT(warm_up(p, 6.85), 0);
    CostGrid wall = with_wall_at(5.0);
    const PlanOutput& o = frame(p, wall, 6.85);
    EXPECT_FALSE(o.stop) << o.stop_reason_text;
    EXPECT_NEAR(o.speed_mps, paper.speed.constant_speed_mps, 1e-9);
    CostGrid empty = straight;
    empty.quality = GridQuality::empty;
    EXPECT_FALSE(frame(p, empty, 6.85).stop);
    // A malformed grid is never planned on, whatever the method.
    CostGrid bad = straight;
    bad.cost.resize(10);
    EXPECT_EQ(frame(p, bad, 6.85).stop_reason, StopReason::grid_malformed);
  }
  PlannerParams safe = params;
  safe.apply(method::parse("paper", "dead-end-stop,grid-checks"));
  EXPECT_TRUE(safe.safety.dead_end_stop);
  EXPECT_TRUE(safe.safety.grid_checks);
  EXPECT_EQ(safe.speed.mode, control::SpeedMode::paper);
  Planner q(safe, vehicle);
  ASSERT_GT(warm_up(q, 6.85), 0);
  CostGrid wall = with_wall_at(5.0);
  EXPECT_EQ(frame(q, wall, 6.85).stop_reason, StopReason::dead_end);
  // Fast keeps the configuration as it is.
  PlannerParams fast = params;
  fast.apply(method::parse("fast", ""));
  EXPECT_EQ(fast.expansion.follow_turns, params.expansion.follow_turns);
  EXPECT_EQ(fast.pure_pursuit.mode, params.pure_pursuit.mode);
  EXPECT_TRUE(fast.safety.dead_end_stop);
}

TEST(MethodTest, ParsesNamesAndGroupsAndRefusesWhatMakesNoSense) {
  EXPECT_TRUE(method::parse("fast", "").has(method::Addition::cone_links));
  const auto paper = method::parse("paper", "");
  EXPECT_FALSE(paper.has(method::Addition::dead_end_stop));
  EXPECT_EQ(method::describe(paper), "paper (no addition)");
  const auto safety = method::parse("paper", "safety");
  EXPECT_TRUE(safety.has(method::Addition::dead_end_stop));
  EXPECT_TRUE(safety.has(method::Addition::grid_checks));
  EXPECT_TRUE(safety.has(method::Addition::blind_zone_memory));
  EXPECT_FALSE(safety.has(method::Addition::speed_policy));
  EXPECT_EQ(method::describe(safety), "paper + blind-zone-memory, dead-end-stop, grid-checks");
  EXPECT_THROW(method::parse("paper", "turbo"), std::invalid_argument);
  EXPECT_THROW(method::parse("paper", "dead-end-stop,"), std::invalid_argument);
  EXPECT_THROW(method::parse("fast", "valley"), std::invalid_argument);
  EXPECT_THROW(method::parse("paper", "cone-links"), std::invalid_argument);
  EXPECT_NO_THROW(method::parse("paper", "tuned-blur,cone-links"));
  EXPECT_THROW(method::parse("quick", ""), std::invalid_argument);
}

TEST_F(PlannerTest, DrivesAgainOnlyAfterTheConfiguredClearFrames) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 6.85), 0);
  CostGrid wall = with_wall_at(4.0);
  ASSERT_EQ(frame(p, wall, 6.85).stop_reason, StopReason::dead_end);
  const int n = params.safety.resume_clear_frames;
  for (int i = 1; i < n; ++i) {
    const PlanOutput& o = frame(p, straight, 3.0);
    EXPECT_TRUE(o.stop) << "clear frame " << i;
    EXPECT_EQ(o.stop_reason, StopReason::resuming);
    EXPECT_EQ(o.diag.clear_frames, i);
  }
  // A bad frame in between restarts the count.
  ASSERT_TRUE(frame(p, wall, 3.0).stop);
  for (int i = 1; i < n; ++i) ASSERT_TRUE(frame(p, straight, 2.0).stop);
  const PlanOutput& go = frame(p, straight, 2.0);
  EXPECT_FALSE(go.stop);
  EXPECT_GT(go.speed_mps, 2.0);
}

TEST_F(PlannerTest, StaysStoppedInFrontOfAWallWithinTheResumeMargin) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 0.0), 0);
  // Standing still: stopping distance 1.5 + 0.5 = 2 m. A wall at 2.4 m does not stop a kart that drives
  // (it creeps up to it) but does not count as clear either (needs more than 2 + 1 m).
  CostGrid near = with_wall_at(2.4);
  CostGrid touching = with_wall_at(1.5);
  ASSERT_EQ(frame(p, touching, 0.0).stop_reason, StopReason::dead_end);
  for (int i = 0; i < 10; ++i) {
    const PlanOutput& o = frame(p, near, 0.0);
    EXPECT_TRUE(o.stop);
    EXPECT_EQ(o.diag.clear_frames, 0);
  }
  CostGrid farther = with_wall_at(3.6);
  for (int i = 1; i < params.safety.resume_clear_frames; ++i) ASSERT_TRUE(frame(p, farther, 0.0).stop);
  const PlanOutput& go = frame(p, farther, 0.0);
  EXPECT_FALSE(go.stop);
  EXPECT_LE(go.speed_mps, std::sqrt(2.0 * params.speed.decel_mps2 * (go.diag.blocked_arc_m - 2.0)) + 1e-9);
}

TEST_F(PlannerTest, RejectsMalformedGridsAndDerivesNothingFromThem) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 5.0), 0);
  CostGrid left = testing::arc_track(400, 400, testing::ArcTrack{10.0, 0.0, true});
  const double held = frame(p, left, 5.0).steering_rad;
  ASSERT_GT(held, 0.02);
  std::uint64_t rejected = 0;
  auto expect_rejected = [&](CostGrid g, StopReason reason, const char* what) {
    const PlanOutput& o = frame(p, g, 5.0);
    EXPECT_TRUE(o.stop) << what;
    EXPECT_EQ(o.stop_reason, reason) << what;
    EXPECT_FALSE(o.has_path) << what;
    EXPECT_TRUE(o.path_cells.empty()) << what;
    EXPECT_EQ(o.speed_mps, 0.0) << what;
    EXPECT_DOUBLE_EQ(o.steering_rad, held) << what;
    EXPECT_EQ(o.diag.rejected_frames, ++rejected) << what;
    EXPECT_GT(std::string(o.stop_detail.data()).size(), 10u) << what;
  };
  CostGrid g = left;
  g.cost.pop_back();
  expect_rejected(g, StopReason::grid_malformed, "short data");
  g = left;
  g.cols = 399;
  expect_rejected(g, StopReason::grid_malformed, "cols x rows != size");
  g = left;
  g.rows = 0;
  g.cols = 0;
  g.cost.clear();
  expect_rejected(g, StopReason::grid_malformed, "empty");
  g = left;
  g.resolution_m = 0.0;
  expect_rejected(g, StopReason::grid_malformed, "zero resolution");
  g.resolution_m = -0.1;
  expect_rejected(g, StopReason::grid_malformed, "negative resolution");
  g.resolution_m = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(g, StopReason::grid_malformed, "NaN resolution");
  g = left;
  g.origin_x_m = std::numeric_limits<double>::infinity();
  expect_rejected(g, StopReason::grid_malformed, "infinite origin");
  g = left;
  g.origin_x_m = 50.0;  // grid entirely ahead of the kart: fine for grid_centre, but base_origin is outside
  Planner b([&] {
    PlannerParams q = params;
    q.start_cell = StartCell::base_origin;
    return q;
  }(), vehicle);
  EXPECT_EQ(frame(b, g, 0.0).stop_reason, StopReason::grid_malformed);
}

TEST_F(PlannerTest, RejectsStaleOrFutureGridsAndBadVehicleStates) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 5.0), 0);
  const std::int64_t now = straight.stamp_ns + 50 * kMs;
  const VehicleStateInput fresh{5.0, 0.0, now};
  CostGrid g = straight;
  g.stamp_ns = now - 260 * kMs;  // max_grid_age_s = 0.25
  EXPECT_EQ(p.step(g, fresh, now).stop_reason, StopReason::grid_stale);
  g.stamp_ns = now + 60 * kMs;  // 60 ms in the future, skew limit 50 ms
  EXPECT_EQ(p.step(g, fresh, now).stop_reason, StopReason::grid_stale);
  g.stamp_ns = 0;
  EXPECT_EQ(p.step(g, fresh, now).stop_reason, StopReason::grid_stale);
  g.stamp_ns = now - 240 * kMs;  // just young enough: the grid is accepted (counting as a clear frame)
  const PlanOutput& ok = p.step(g, fresh, now);
  EXPECT_NE(ok.stop_reason, StopReason::grid_stale);
  EXPECT_TRUE(ok.has_path);

  g.stamp_ns = now - 50 * kMs;
  const PlanOutput& nan_speed = p.step(g, VehicleStateInput{std::nan(""), 0.0, now}, now);
  EXPECT_EQ(nan_speed.stop_reason, StopReason::state_invalid);
  EXPECT_EQ(nan_speed.speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(nan_speed.accel_mps2, -params.speed.decel_mps2);
  EXPECT_EQ(p.step(g, VehicleStateInput{5.0, std::numeric_limits<double>::infinity(), now}, now).stop_reason,
            StopReason::state_invalid);
  EXPECT_EQ(p.step(g, VehicleStateInput{5.0, 0.0, now - 300 * kMs}, now).stop_reason, StopReason::state_stale);
  EXPECT_EQ(p.step(g, VehicleStateInput{5.0, 0.0, 0}, now).stop_reason, StopReason::state_stale);
  // After bad input the resume rule applies again.
  EXPECT_TRUE(p.step(g, fresh, now).stop);
}

TEST_F(PlannerTest, OutOfRangeCellsCountAsUnknown) {
  Planner p(params, vehicle);
  ASSERT_GT(warm_up(p, 5.0), 0);
  CostGrid g = straight;
  testing::fill_box(g, 1.0, 8.0, -3.0, 3.0, 120);
  const PlanOutput& o = frame(p, g, 5.0);
  EXPECT_GT(o.diag.out_of_range_cells, 1000);
  EXPECT_TRUE(o.stop);
}

// A cone on the straight, just right of where the kart drives: the pursuit's arc would put the body's right side
// on it; the footprint guard steers to an arc the body passes on, and with the guard off the same frame drives
// onto it.
TEST_F(PlannerTest, TheFootprintGuardSteersTheBodyPastAConeThePursuitsArcWouldTouch) {
  CostGrid g = straight;
  testing::fill_box(g, 3.2, 3.6, -0.55, -0.15, 100);
  auto run = [&](bool guard_on) {
    PlannerParams p = params;
    p.guard.enabled = guard_on;
    Planner planner(p, vehicle);
    EXPECT_GT(warm_up(planner, 3.0), 0);
    const PlanOutput& o = frame(planner, g, 3.0);
    EXPECT_FALSE(o.stop) << o.stop_detail.data();
    if (guard_on) {
      // Stops its body stop_margin_m short of where the arc touches, after the controller's response.
      const double room = o.diag.guard_free_m - p.guard.stop_margin_m;
      const double response = vehicle.speed_lag_s + vehicle.actuation_delay_s;
      EXPECT_LE(o.speed_mps * response + o.speed_mps * o.speed_mps / (2.0 * p.speed.decel_mps2), room)
          << "speed " << o.speed_mps << ", room " << room;
    }
    return std::make_pair(o.steering_rad, o.diag);
  };
  const FootprintGuard body(vehicle, params.guard);
  const auto [off_steering, off_diag] = run(false);
  const double horizon = std::max(off_diag.lookahead_m, params.guard.min_horizon_m);
  // The guard sweeps the curve the wheels follow from where they are (straight ahead, measured) at 3 m/s.
  const auto sweep = [&](double steering, double horizon_m) { return body.free_travel(g, {0.0, 0.0}, steering, 3.0, horizon_m); };
  ASSERT_LT(sweep(off_steering, horizon), horizon) << "the scenario must put the cone on the arc";
  const auto [on_steering, on_diag] = run(true);
  EXPECT_TRUE(on_diag.guard_hit);
  EXPECT_TRUE(on_diag.guard_steered);
  EXPECT_GT(on_steering, off_steering);  // to the left, away from the cone
  // More room on the arc driven than on the pursuit's, and the speed stops short of what is left in the way.
  const double on_horizon = std::max(on_diag.lookahead_m, params.guard.min_horizon_m);
  EXPECT_GT(sweep(on_steering, on_horizon), sweep(off_steering, on_horizon) + 0.3);
  EXPECT_DOUBLE_EQ(on_diag.guard_free_m, sweep(on_steering, on_horizon));
}

TEST_F(PlannerTest, SteadyStateStepDoesNotAllocate) {
  Planner p(params, vehicle);
  CostGrid curve = testing::arc_track(400, 400, testing::ArcTrack{8.0, 1.0, true});
  CostGrid wall = with_wall_at(4.0);
  CostGrid bad = straight;
  bad.resolution_m = 0.0;
  for (int i = 0; i < 5; ++i) frame(p, straight, 5.0);  // first log lines, lazy statics
  frame(p, wall, 5.0);
  frame(p, bad, 5.0);
  const long before = g_allocations.load();
  for (int i = 0; i < 20; ++i) {
    frame(p, i % 3 == 0 ? curve : straight, 5.0);
    if (i == 10) frame(p, wall, 5.0);
    if (i == 15) frame(p, bad, 5.0);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST_F(PlannerTest, ShippedProfileLoadsAndMatchesTheDefaults) {
  const std::string dir = KART_SOURCE_DIR "/profiles/kart/";
  const VehicleParams v = load_vehicle_file(dir + "vehicle.yaml");
  const PlannerParams loaded = load_planner_file(dir + "planner.yaml", v);
  const PlannerParams d;
  EXPECT_EQ(loaded.expansion.check_width_cells, d.expansion.check_width_cells);
  EXPECT_EQ(loaded.expansion.max_expansions, d.expansion.max_expansions);
  EXPECT_EQ(loaded.expansion.tie_rule, d.expansion.tie_rule);
  EXPECT_EQ(loaded.speed.mode, d.speed.mode);
  EXPECT_DOUBLE_EQ(loaded.speed.constant_speed_mps, 6.85);
  EXPECT_EQ(loaded.pure_pursuit.mode, d.pure_pursuit.mode);
  EXPECT_EQ(loaded.safety.resume_clear_frames, d.safety.resume_clear_frames);
  EXPECT_DOUBLE_EQ(loaded.max_grid_age_s, d.max_grid_age_s);
  EXPECT_NO_THROW(Planner(loaded, v));
}

TEST_F(PlannerTest, ConfigRejectsUnknownKeysAndBadValues) {
  auto load = [&](const std::string& text) {
    auto root = config::Reader::from_string(text);
    auto r = root.child("planner");
    return load_planner(r, vehicle);
  };
  EXPECT_NO_THROW(load("planner:\n  speed: {mode: paper}\n"));
  EXPECT_EQ(load("planner:\n  speed: {mode: paper}\n").speed.mode, control::SpeedMode::paper);
  EXPECT_THROW(load("planner:\n  max_grid_age: 0.2\n"), config::ConfigError);
  EXPECT_THROW(load("planner:\n  safety: {resume_frames: 3}\n"), config::ConfigError);
  EXPECT_THROW(load("planner:\n  speed: {decel_mps2: 9.0}\n"), config::ConfigError);  // above vehicle max 6
  EXPECT_THROW(load("planner:\n  speed: {mode: reckless}\n"), config::ConfigError);
  EXPECT_THROW(load("planner:\n  safety: {resume_clear_frames: 0}\n"), config::ConfigError);
  EXPECT_THROW(load("planner:\n  max_grid_age_s: -1\n"), config::ConfigError);
  EXPECT_THROW(load("planner:\n  pure_pursuit: {min_lookahead_m: 5, max_lookahead_m: 2}\n"), config::ConfigError);
}

}  // namespace
}  // namespace kart::planning

namespace kart::planning {
namespace {
TEST(PlannerBoundaryTest, AGridWithoutAnyBoundaryStopsTheKart) {
  // Off the track (or before any cone is in view) the grid is known and free everywhere: no walls, no valley.
  // That is a lost kart, not an open road: a controlled stop, never a drive into the void.
  const VehicleParams vehicle;
  PlannerParams params;
  Planner p(params, vehicle);
  CostGrid free = testing::empty_grid(401, 201, 0.1, 0);
  free.quality = GridQuality::ok;
  VehicleStateInput s;
  s.speed_mps = 5.0;
  const std::int64_t now = 1'700'000'000'000'000'000LL;
  s.stamp_ns = now;
  free.stamp_ns = now;
  const PlanOutput& o = p.step(free, s, now);
  EXPECT_TRUE(o.stop);
  EXPECT_EQ(o.stop_reason, StopReason::no_boundary) << o.stop_detail.data();
  EXPECT_EQ(o.speed_mps, 0.0);
  EXPECT_LT(o.accel_mps2, 0.0);
  // One wall in view is enough to plan again (after the resume rule's clear frames).
  testing::fill_box(free, -1.0, 15.0, 2.5, 2.8, 100);
  for (int i = 0; i < params.safety.resume_clear_frames + 1; ++i) {
    free.stamp_ns = s.stamp_ns = now + (i + 1) * 100'000'000LL;
    p.step(free, s, free.stamp_ns);
  }
  EXPECT_NE(p.step(free, s, free.stamp_ns).stop_reason, StopReason::no_boundary);
}
}  // namespace
}  // namespace kart::planning
