#include "kart/sim/kart_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace kart::sim {
namespace {

VehicleParams kart_vehicle() { return VehicleParams{}; }  // the shipped defaults: 1.05 m, 25 deg, 0.15 s, 0.5 s ...

/// Least-squares circle through 2D points (algebraic fit): returns the radius.
double fit_circle_radius(const std::vector<Eigen::Vector2d>& pts) {
  // Solve x^2 + y^2 + D x + E y + F = 0 in the least-squares sense.
  Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    A(r, 0) = pts[i].x();
    A(r, 1) = pts[i].y();
    A(r, 2) = 1.0;
    b(r) = -(pts[i].squaredNorm());
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  return std::sqrt(0.25 * (s(0) * s(0) + s(1) * s(1)) - s(2));
}

/// Drives at constant command (steering, speed) starting at `speed_mps`, lets it settle for `settle_s`, then
/// records the path for `record_s` and returns the fitted radius.
double steady_circle_radius(KartModel& model, double steering_rad, double speed_mps, double settle_s,
                            double record_s) {
  model.reset(Pose2{}, speed_mps);
  model.command(ActuatorCommand{steering_rad, speed_mps, 0.0});
  model.step(settle_s);
  std::vector<Eigen::Vector2d> pts;
  const int n = static_cast<int>(record_s / 0.01);
  for (int i = 0; i < n; ++i) {
    model.step(0.01);
    pts.emplace_back(model.state().pose_map.x_m, model.state().pose_map.y_m);
  }
  return fit_circle_radius(pts);
}

TEST(KartModelTest, SpeedFollowsFirstOrderLagAfterTheDelay) {
  const VehicleParams v = kart_vehicle();
  KartModel model(v);
  // 1 m/s: the lag's initial demand (2 m/s^2) stays under the 3 m/s^2 limit, so the response is purely first order.
  model.command(ActuatorCommand{0.0, 1.0, 0.0});
  model.step(v.actuation_delay_s + v.speed_lag_s);
  EXPECT_NEAR(model.state().speed_mps, 1.0 - std::exp(-1.0), 0.01);  // 63 % at one time constant
  model.step(5.0 * v.speed_lag_s);
  EXPECT_NEAR(model.state().speed_mps, 1.0, 0.01);
  EXPECT_NEAR(model.state().pose_map.y_m, 0.0, 1e-12);
  EXPECT_GT(model.state().pose_map.x_m, 2.0);
}

TEST(KartModelTest, AccelerationIsCappedOnALargeSpeedStep) {
  const VehicleParams v = kart_vehicle();
  KartModel model(v);
  model.command(ActuatorCommand{0.0, 12.0, 0.0});
  double max_accel = 0.0;
  for (int i = 0; i < 1000; ++i) {
    model.step(0.001);
    max_accel = std::max(max_accel, model.state().accel_mps2);
  }
  EXPECT_LE(max_accel, v.max_accel_mps2 + 1e-9);
  EXPECT_NEAR(max_accel, v.max_accel_mps2, 1e-6);
  // Accelerating at the limit from the end of the delay: v = a (t - delay).
  EXPECT_NEAR(model.state().speed_mps, v.max_accel_mps2 * (1.0 - v.actuation_delay_s), 0.01);
}

TEST(KartModelTest, FullBrakeStopsAtTheDecelerationLimitWithoutReversing) {
  const VehicleParams v = kart_vehicle();
  KartModel model(v);
  model.reset(Pose2{}, 9.0);
  model.command(ActuatorCommand{0.0, 9.0, 1.0});
  const double stop_s = v.actuation_delay_s + 9.0 / v.max_decel_mps2;
  model.step(stop_s - 0.05);
  EXPECT_NEAR(model.state().speed_mps, 0.05 * v.max_decel_mps2, 0.01);
  model.step(0.5);
  EXPECT_EQ(model.state().speed_mps, 0.0);
  // Distance: delay at 9 m/s, then v^2 / (2 a).
  EXPECT_NEAR(model.state().distance_m, 9.0 * v.actuation_delay_s + 81.0 / (2.0 * v.max_decel_mps2), 0.02);
}

TEST(KartModelTest, SteeringFollowsItsLagForSmallSteps) {
  const VehicleParams v = kart_vehicle();
  KartModel model(v);
  // 0.05 rad: lag demand 0.33 rad/s, well under the rate limit.
  model.command(ActuatorCommand{0.05, 0.0, 0.0});
  model.step(v.actuation_delay_s + v.steering_lag_s);
  EXPECT_NEAR(model.state().steering_rad, 0.05 * (1.0 - std::exp(-1.0)), 5e-4);
}

TEST(KartModelTest, SteeringRateAndRangeAreLimited) {
  const VehicleParams v = kart_vehicle();
  KartModel model(v);
  model.command(ActuatorCommand{1.0, 0.0, 0.0});  // beyond the 25 deg lock
  double prev = 0.0;
  double max_rate = 0.0;
  double max_angle = 0.0;
  for (int i = 0; i < 1500; ++i) {
    model.step(0.001);
    max_rate = std::max(max_rate, (model.state().steering_rad - prev) / 0.001);
    prev = model.state().steering_rad;
    max_angle = std::max(max_angle, model.state().steering_rad);
  }
  EXPECT_LE(max_rate, v.max_steering_rate_radps * (1.0 + 1e-9));
  EXPECT_GT(max_rate, 0.99 * v.max_steering_rate_radps);  // the step is big enough to saturate the rate
  // The command is clamped to the lock, which the lag then approaches from below.
  EXPECT_LE(max_angle, v.max_steering_rad);
  EXPECT_NEAR(model.state().steering_rad, v.max_steering_rad, 1e-4);
}

TEST(KartModelTest, NothingMovesBeforeTheActuationDelay) {
  VehicleParams v = kart_vehicle();
  v.actuation_delay_s = 0.1;
  KartModel model(v);
  model.command(ActuatorCommand{0.3, 5.0, 0.0});
  model.step(0.099);
  EXPECT_EQ(model.state().speed_mps, 0.0);
  EXPECT_EQ(model.state().steering_rad, 0.0);
  model.step(0.005);
  EXPECT_GT(model.state().speed_mps, 0.0);
  EXPECT_GT(model.state().steering_rad, 0.0);
  // A later command takes effect only after its own delay; the earlier one rules until then.
  model.command(ActuatorCommand{-0.3, 0.0, 0.0});
  const double steering_then = model.state().steering_rad;
  model.step(0.09);
  EXPECT_GT(model.state().steering_rad, steering_then);
  model.step(0.2);
  EXPECT_LT(model.state().steering_rad, 0.0);
}

TEST(KartModelTest, LowSpeedCircleHasTheKinematicRadius) {
  KartModel model(kart_vehicle());
  const double steering_rad = 0.3;
  const double radius_m = steady_circle_radius(model, steering_rad, 1.5, 2.0, 12.0);
  EXPECT_NEAR(radius_m, 1.05 / std::tan(steering_rad), 0.005 * radius_m);
  EXPECT_FALSE(model.state().sliding);
  EXPECT_NEAR(model.state().slip_angle_rad, 0.0, 1e-9);
  EXPECT_NEAR(model.state().lat_accel_mps2, 1.5 * 1.5 * std::tan(steering_rad) / 1.05, 0.01);
}

TEST(KartModelTest, PastTheGripLimitTheKartSlidesWide) {
  const VehicleParams v = kart_vehicle();
  KartModel model(v);
  const double steering_rad = 0.3;
  const double speed_mps = 8.0;  // kinematic lateral accel would be 8^2 * tan(0.3) / 1.05 = 18.8 m/s^2
  KartModel probe(v);
  probe.reset(Pose2{}, speed_mps);
  probe.command(ActuatorCommand{steering_rad, speed_mps, 0.0});
  double max_lat = 0.0;
  bool slid = false;
  for (int i = 0; i < 3000; ++i) {
    probe.step(0.001);
    max_lat = std::max(max_lat, std::abs(probe.state().lat_accel_mps2));
    slid = slid || probe.state().sliding;
  }
  EXPECT_TRUE(slid);
  EXPECT_LE(max_lat, v.max_lat_accel_mps2 + 1e-9);
  EXPECT_NEAR(max_lat, v.max_lat_accel_mps2, 1e-6);
  // The heading points inside the path (slip angle negative in a left turn) by at most max_slip_rad.
  EXPECT_LT(probe.state().slip_angle_rad, -0.1);
  EXPECT_GE(probe.state().slip_angle_rad, -model.params().max_slip_rad - 1e-12);
  // Steady state: the kart yaws with its path at a_max / v.
  EXPECT_NEAR(probe.state().yaw_rate_radps, v.max_lat_accel_mps2 / speed_mps, 1e-6);

  const double radius_m = steady_circle_radius(model, steering_rad, speed_mps, 2.0, 6.0);
  EXPECT_NEAR(radius_m, speed_mps * speed_mps / v.max_lat_accel_mps2, 0.01 * radius_m);
  EXPECT_GT(radius_m, 2.0 * 1.05 / std::tan(steering_rad));
}

TEST(KartModelTest, GripReturnsWhenTheSteeringEases) {
  const VehicleParams v = kart_vehicle();
  KartModel model(v);
  model.reset(Pose2{}, 8.0);
  model.command(ActuatorCommand{0.3, 8.0, 0.0});
  model.step(2.0);
  ASSERT_TRUE(model.state().sliding);
  model.command(ActuatorCommand{0.0, 8.0, 0.0});
  model.step(2.0);
  EXPECT_FALSE(model.state().sliding);
  EXPECT_NEAR(model.state().slip_angle_rad, 0.0, 1e-3);
  EXPECT_NEAR(model.state().yaw_rate_radps, 0.0, 1e-3);
}

TEST(KartModelTest, SameCommandsGiveBitIdenticalRuns) {
  const auto run = [] {
    KartModel model(kart_vehicle());
    for (int i = 0; i < 400; ++i) {
      const double t = i * 0.0137;
      model.command(ActuatorCommand{0.35 * std::sin(1.3 * t), 6.0 + 3.0 * std::sin(0.7 * t), i % 97 == 0 ? 0.5 : 0.0});
      model.step(0.0137);  // not a multiple of the substep: the remainder carries over
    }
    return model.state();
  };
  const KartState a = run();
  const KartState b = run();
  EXPECT_EQ(a.pose_map.x_m, b.pose_map.x_m);
  EXPECT_EQ(a.pose_map.y_m, b.pose_map.y_m);
  EXPECT_EQ(a.pose_map.yaw_rad, b.pose_map.yaw_rad);
  EXPECT_EQ(a.speed_mps, b.speed_mps);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_NEAR(a.time_s, 400 * 0.0137, 0.001);
}

TEST(KartModelTest, PoseAtInterpolatesTheRecentPath) {
  KartModel model(kart_vehicle());
  model.reset(Pose2{1.0, 2.0, 0.5}, 10.0);
  model.command(ActuatorCommand{0.0, 10.0, 0.0});
  model.step(0.5);
  for (double t : {0.0, 0.1234, 0.25, 0.4999}) {
    const Pose2 p = model.pose_at(t);
    EXPECT_NEAR(p.x_m, 1.0 + 10.0 * t * std::cos(0.5), 1e-9) << t;
    EXPECT_NEAR(p.y_m, 2.0 + 10.0 * t * std::sin(0.5), 1e-9) << t;
    EXPECT_NEAR(p.yaw_rad, 0.5, 1e-12);
  }
  const Pose2 later = model.pose_at(9.0);  // beyond the present: the newest pose
  EXPECT_NEAR(later.x_m, model.state().pose_map.x_m, 1e-12);
}

TEST(KartModelTest, NonFiniteCommandsAndStepsAreDroppedAndCounted) {
  KartModel model(kart_vehicle());
  EXPECT_FALSE(model.command(ActuatorCommand{std::numeric_limits<double>::quiet_NaN(), 3.0, 0.0}));
  EXPECT_FALSE(model.command(ActuatorCommand{0.0, std::numeric_limits<double>::infinity(), 0.0}));
  model.step(-1.0);
  model.step(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(model.rejected_commands(), 4u);
  model.step(1.0);
  EXPECT_EQ(model.state().speed_mps, 0.0);
  EXPECT_NEAR(model.time_s(), 1.0, 1e-9);
}

TEST(KartModelTest, InvalidParametersAreRejected) {
  VehicleParams v = kart_vehicle();
  v.wheelbase_m = -1.0;
  EXPECT_THROW(KartModel{v}, config::ConfigError);
  KartModelParams p;
  p.substep_s = 0.5;
  EXPECT_THROW((KartModel{kart_vehicle(), p}), config::ConfigError);
  auto reader = config::Reader::from_string("substep_s: 0.002\nmax_slip_deg: 10\nbogus_key: 1\n");
  EXPECT_THROW(load_kart_model_params(reader), config::ConfigError);
  auto good = config::Reader::from_string("substep_s: 0.002\nmax_slip_deg: 10\n");
  const KartModelParams loaded = load_kart_model_params(good);
  EXPECT_DOUBLE_EQ(loaded.substep_s, 0.002);
  EXPECT_NEAR(loaded.max_slip_rad, 10.0 * std::numbers::pi / 180.0, 1e-12);
}

}  // namespace
}  // namespace kart::sim
