// The steering of a controlled stop along the last planned path, driven on the simulator's kart model (steering
// lag and rate, speed lag, actuation delay, grip limit): the stop the watchdog makes when commands stop coming.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "kart/common/vehicle.hpp"
#include "kart/control/stop_path.hpp"
#include "kart/sim/kart_model.hpp"

namespace kart::control {
namespace {

constexpr std::int64_t kTickNs = 20'000'000;  // the driver's 50 Hz

// A corridor centreline in the map frame: `straight_m` along +x from the origin, then a left arc of `radius_m`
// turning by `turn_rad`, sampled every 0.1 m.
std::vector<PathPoint> corner(double straight_m, double radius_m, double turn_rad) {
  std::vector<PathPoint> p;
  for (double s = 0.0; s <= straight_m; s += 0.1) p.push_back({s, 0.0});
  for (double a = 0.1 / radius_m; a <= turn_rad; a += 0.1 / radius_m)
    p.push_back({straight_m + radius_m * std::sin(a), radius_m * (1.0 - std::cos(a))});
  return p;
}

double distance_to(const std::vector<PathPoint>& path, double x, double y) {
  double best = 1e9;
  for (const auto& p : path) best = std::min(best, std::hypot(p.x_m - x, p.y_m - y));
  return best;
}

// The path as the planner publishes it: in `base` at the kart's pose then.
std::vector<PathPoint> in_base(const std::vector<PathPoint>& map, const Pose2& kart) {
  std::vector<PathPoint> out;
  const double c = std::cos(kart.yaw_rad), s = std::sin(kart.yaw_rad);
  for (const auto& p : map) {
    const double dx = p.x_m - kart.x_m, dy = p.y_m - kart.y_m;
    const double x = c * dx + s * dy, y = -s * dx + c * dy;
    if (x >= 0.0) out.push_back({x, y});
  }
  return out;
}

struct StopRun {
  double worst_off_m = 0.0;  // largest distance from the centreline until the standstill
  double stop_m = 0.0;       // driven from the trip to the standstill
  int followed_ticks = 0;    // ticks with a steering from the path
};

// The kart drives straight at `speed_mps` towards the corner; the last path comes from a cloud taken
// `path_age_ns` before the trip (the kart moved on since); then the watchdog's stop: full brake, steering from
// `follower` when it has one, else held.
StopRun stop_before_the_corner(double speed_mps, std::int64_t path_age_ns, bool use_follower) {
  VehicleParams v;
  sim::KartModel kart(v);
  const auto centreline = corner(4.0, 15.0, M_PI / 2);
  kart.reset({-2.0, 0.0, 0.0}, speed_mps, 0.0);
  StopPathFollower follower(v);
  std::int64_t now = 1'000'000'000'000;
  sim::ActuatorCommand drive{0.0, speed_mps, 0.0};
  // Half a second of driving with odometry, the path planned from a cloud `path_age_ns` before the trip.
  const std::int64_t trip_ns = now + 500'000'000;
  std::optional<Pose2> pose_at_cloud;
  for (; now < trip_ns; now += kTickNs) {
    kart.command(drive);
    kart.step(1e-9 * kTickNs);
    follower.on_odometry(kart.state().speed_mps, kart.state().steering_rad, now);
    if (!pose_at_cloud && now >= trip_ns - path_age_ns) {
      pose_at_cloud = kart.state().pose_map;
      EXPECT_TRUE(follower.on_path(in_base(centreline, *pose_at_cloud), now));
    }
  }
  follower.begin_stop(now);
  StopRun r;
  const double start_m = kart.state().distance_m;
  for (int i = 0; i < 500 && kart.state().speed_mps > 0.05; ++i, now += kTickNs) {
    sim::ActuatorCommand stop{0.0, 0.0, 1.0};
    const auto s = use_follower ? follower.steering() : std::nullopt;
    if (s) ++r.followed_ticks;
    stop.steering_rad = s.value_or(0.0);  // held: the straight the kart drove
    kart.command(stop);
    kart.step(1e-9 * kTickNs);
    follower.on_odometry(kart.state().speed_mps, kart.state().steering_rad, now + kTickNs);
    r.worst_off_m = std::max(r.worst_off_m, distance_to(centreline, kart.state().pose_map.x_m,
                                                        kart.state().pose_map.y_m));
  }
  r.stop_m = kart.state().distance_m - start_m;
  return r;
}

TEST(StopPathTest, AStopEnteringACornerFollowsThePathWhereHoldingTheSteeringLeavesIt) {
  // 10 m/s, 2.5 m before a 15 m left turn; the last path from a cloud 100 ms before the trip.
  const StopRun held = stop_before_the_corner(10.0, 100'000'000, false);
  const StopRun followed = stop_before_the_corner(10.0, 100'000'000, true);
  std::printf("stop from 10 m/s into a 15 m corner: %.1f m; off the centreline by %.2f m held, %.2f m followed\n",
              followed.stop_m, held.worst_off_m, followed.worst_off_m);
  EXPECT_GT(followed.stop_m, 6.0);  // long enough to reach well into the corner
  // Holding the straight leaves a 4-7 m corridor's half width; following stays near its centre.
  EXPECT_GT(held.worst_off_m, 1.0);
  EXPECT_LT(followed.worst_off_m, 0.3);
  EXPECT_GT(followed.followed_ticks, 20);
}

TEST(StopPathTest, DeadReckoningClosesACircle) {
  VehicleParams v;
  StopPathFollower f(v);
  // 5 m/s at a fixed road-wheel angle: radius wheelbase / tan(angle); one full turn comes back to the start.
  const double delta = 0.2, speed = 5.0;
  const double radius = v.wheelbase_m / std::tan(delta);
  const double period_s = 2.0 * M_PI * radius / speed;
  std::int64_t t = 0;
  for (; t <= static_cast<std::int64_t>(period_s * 1e9); t += kTickNs) f.on_odometry(speed, delta, t);
  const double overshoot_m = speed * (1e-9 * static_cast<double>(t - kTickNs) - period_s);
  EXPECT_LT(std::hypot(f.pose().x_m, f.pose().y_m), std::abs(overshoot_m) + 0.05);
  // Halfway round it was at (0, 2 r).
  StopPathFollower g(v);
  for (std::int64_t u = 0; u <= static_cast<std::int64_t>(period_s * 0.5e9); u += 1'000'000) g.on_odometry(speed, delta, u);
  EXPECT_NEAR(g.pose().y_m, 2.0 * radius, 0.05);
  EXPECT_NEAR(std::abs(g.pose().x_m), 0.0, 0.05);
}

TEST(StopPathTest, NoPathOrAStaleOneHoldsTheSteering) {
  VehicleParams v;
  StopPathParams p;
  p.max_path_age_s = 0.5;
  StopPathFollower f(v, p);
  for (std::int64_t t = 0; t <= 2'000'000'000; t += kTickNs) f.on_odometry(8.0, 0.0, t);
  EXPECT_FALSE(f.steering()) << "no stop yet";
  f.begin_stop(2'000'000'000);
  EXPECT_FALSE(f.steering()) << "no path was ever received";
  f.end_stop();
  ASSERT_TRUE(f.on_path(corner(10.0, 10.0, 1.0), 1'200'000'000));
  f.begin_stop(2'000'000'000);  // the path is 0.8 s old
  EXPECT_FALSE(f.following());
  EXPECT_FALSE(f.steering());
  f.end_stop();
  ASSERT_TRUE(f.on_path(corner(10.0, 10.0, 1.0), 1'800'000'000));
  f.begin_stop(2'000'000'000);
  EXPECT_TRUE(f.following());
  ASSERT_TRUE(f.steering());
  // Re-armed: it says nothing until the next stop.
  f.end_stop();
  EXPECT_FALSE(f.steering());
  // A stop that must hold the steering (one the planner asked for) does not follow even a fresh path.
  f.begin_stop(2'000'000'000, false);
  EXPECT_TRUE(f.stopping());
  EXPECT_FALSE(f.steering());
}

TEST(StopPathTest, APathFromBeforeTheOdometryOrWithBadPointsIsRefused) {
  VehicleParams v;
  StopPathFollower f(v);
  EXPECT_FALSE(f.on_path({{1.0, 0.0}}, 0)) << "no odometry yet";
  for (std::int64_t t = 5'000'000'000; t <= 8'000'000'000; t += kTickNs) f.on_odometry(3.0, 0.0, t);
  EXPECT_FALSE(f.on_path({{1.0, 0.0}}, 5'000'000'000)) << "older than the 2 s of odometry kept";
  EXPECT_FALSE(f.on_path({}, 7'900'000'000));
  EXPECT_FALSE(f.on_path({{1.0, 0.0}, {NAN, 0.0}}, 7'900'000'000));
  EXPECT_TRUE(f.path_odom().empty());
  EXPECT_TRUE(f.on_path({{1.0, 0.0}, {2.0, 0.0}}, 7'900'000'000));
  // Placed with the pose at the cloud's time: 0.3 m before the latest pose, straight along x.
  ASSERT_EQ(f.path_odom().size(), 2u);
  EXPECT_NEAR(f.path_odom()[0].x_m, f.pose().x_m - 0.3 + 1.0, 1e-6);
}

TEST(StopPathTest, PastThePathsEndTheSteeringIsHeld) {
  VehicleParams v;
  StopPathFollower f(v);
  std::int64_t t = 0;
  f.on_odometry(5.0, 0.0, t);
  ASSERT_TRUE(f.on_path({{0.5, 0.0}, {1.0, 0.1}, {1.5, 0.2}}, t));
  f.begin_stop(t);
  EXPECT_TRUE(f.steering());
  for (t = kTickNs; t <= 600'000'000; t += kTickNs) f.on_odometry(5.0, 0.0, t);  // 3 m on: past the end
  EXPECT_TRUE(f.following());
  EXPECT_FALSE(f.steering());
}

}  // namespace
}  // namespace kart::control
