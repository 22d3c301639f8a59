#include "kart/sim/ground.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "kart/common/config.hpp"

namespace kart::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

GroundSurface hilly() {
  GroundSurface g;
  g.height_m = 0.2;
  g.slope_x = 0.04;
  g.slope_y = std::tan(3.0 * kDeg);
  g.hill_height_m = 1.0;
  g.hill_diameter_m = 30.0;
  g.hill_x_m = 10.0;
  g.hill_y_m = -5.0;
  g.bump_height_m = 0.03;
  g.bump_wavelength_m = 2.0;
  return g;
}

TEST(GroundSurface, TheHillRisesToItsHeightAtItsCentreAndVanishesAtItsEdge) {
  GroundSurface g;
  g.hill_height_m = 1.0;
  g.hill_diameter_m = 30.0;
  g.hill_x_m = 10.0;
  EXPECT_NEAR(g.height_at(10.0, 0.0), 1.0, 1e-12);
  EXPECT_NEAR(g.height_at(17.5, 0.0), 0.5, 1e-12);  // half way out: half the height
  EXPECT_NEAR(g.height_at(25.0, 0.0), 0.0, 1e-12);
  EXPECT_NEAR(g.height_at(40.0, 3.0), 0.0, 1e-12);
  g.hill_height_m = -0.5;  // a dip
  EXPECT_NEAR(g.height_at(10.0, 0.0), -0.5, 1e-12);
}

TEST(GroundSurface, BumpsSpanTheirHeightFromTroughToTop) {
  GroundSurface g;
  g.bump_height_m = 0.03;
  g.bump_wavelength_m = 2.0;
  EXPECT_NEAR(g.height_at(0.5, 0.5), 0.015, 1e-12);    // both sines at +1
  EXPECT_NEAR(g.height_at(1.5, 1.5), -0.015, 1e-12);   // both at -1
  EXPECT_NEAR(g.height_at(0.5, 4.5), 0.015, 1e-12);    // one wavelength on: the same
  EXPECT_NEAR(g.max_relief_m() - g.min_relief_m(), 0.03, 1e-12);
}

TEST(GroundSurface, TheGradientIsTheHeightsDerivative) {
  const GroundSurface g = hilly();
  const double e = 1e-5;
  for (double x = -10.0; x <= 30.0; x += 1.37) {
    for (double y = -20.0; y <= 10.0; y += 1.91) {
      const Eigen::Vector2d grad = g.gradient_at(x, y);
      EXPECT_NEAR(grad.x(), (g.height_at(x + e, y) - g.height_at(x - e, y)) / (2 * e), 1e-6) << x << "," << y;
      EXPECT_NEAR(grad.y(), (g.height_at(x, y + e) - g.height_at(x, y - e)) / (2 * e), 1e-6) << x << "," << y;
      // The relief's slope never exceeds its stated bound (the ray-caster's step depends on it).
      EXPECT_LE((grad - Eigen::Vector2d(g.slope_x, g.slope_y)).norm(), g.max_relief_slope() + 1e-9);
    }
  }
}

TEST(GroundSurface, AKartOnAGradePitchesWithItAndStandsOnIt) {
  GroundSurface g;
  g.slope_x = 0.04;                      // 4 % uphill along +x
  g.slope_y = std::tan(3.0 * kDeg);      // banked 3 deg
  const Pose2 pose{5.0, 2.0, 0.0};
  const Eigen::Isometry3d T = base_pose_on_ground(pose, g);
  EXPECT_NEAR(T.translation().z(), g.height_at(5.0, 2.0), 1e-12);
  const Eigen::Vector3d x_axis = T.linear().col(0);
  EXPECT_NEAR(std::atan2(x_axis.z(), x_axis.head<2>().norm()), std::atan(0.04), 1e-9);  // nose up
  // On a plane the body's up axis is the plane's normal.
  EXPECT_NEAR(T.linear().col(2).dot(g.normal_at(5.0, 2.0)), 1.0, 1e-9);
  // Turned to face the banking: the banking is now its pitch.
  const Eigen::Isometry3d T2 = base_pose_on_ground(Pose2{5.0, 2.0, 3.14159265358979323846 / 2}, g);
  const Eigen::Vector3d x2 = T2.linear().col(0);
  EXPECT_NEAR(std::atan2(x2.z(), x2.head<2>().norm()), 3.0 * kDeg, 1e-9);
  EXPECT_NEAR(T2.linear().determinant(), 1.0, 1e-12);
}

TEST(GroundSurface, AKartClimbingTheCrestPitchesNoseUpByTheSlopeUnderItsWheels) {
  GroundSurface g;
  g.hill_height_m = 1.0;
  g.hill_diameter_m = 30.0;
  // Half way up the crest's rising side: the slope there is about pi * H / D = 0.105.
  const Pose2 pose{-7.5 - 0.525, 0.0, 0.0};
  const Eigen::Isometry3d T = base_pose_on_ground(pose, g, {1.05, 0.95});
  const double pitch = std::atan2(T.linear()(2, 0), T.linear().col(0).head<2>().norm());
  EXPECT_NEAR(std::tan(pitch), 3.14159265358979323846 / 30.0, 0.002);
  // At the top the kart stands level.
  const Eigen::Isometry3d top = base_pose_on_ground(Pose2{-0.525, 0.0, 0.0}, g, {1.05, 0.95});
  EXPECT_NEAR(top.linear()(2, 0), 0.0, 1e-9);
  EXPECT_NEAR(top.translation().z(), g.height_at(-0.525, 0.475), 1e-12);  // under the rear wheels
}

std::string load_error(const std::string& yaml) {
  try {
    config::Reader r = config::Reader::from_string(yaml, "sim.yaml");
    auto g = r.child("ground");
    double at = 0.0;
    load_ground(g, at);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(GroundSurface, LoadsAHillByItsPlaceOnTheTrackAndRejectsWhatNoKartDrivesOn) {
  config::Reader r = config::Reader::from_string(
      "ground:\n  slope_x_deg: 2.29\n  hill: {height_m: 1.0, diameter_m: 30.0, at_m: 120.0}\n"
      "  bumps: {height_m: 0.03, wavelength_m: 2.0}\n",
      "sim.yaml");
  auto node = r.child("ground");
  double at = 0.0;
  const GroundSurface g = load_ground(node, at);
  EXPECT_NEAR(g.slope_x, 0.04, 1e-4);
  EXPECT_DOUBLE_EQ(g.hill_height_m, 1.0);
  EXPECT_DOUBLE_EQ(at, 120.0);
  EXPECT_DOUBLE_EQ(g.bump_height_m, 0.03);

  EXPECT_NE(load_error("ground:\n  hill: {height_m: 1.0, at_m: 10.0, x_m: 3.0}\n").find("at_m"), std::string::npos);
  EXPECT_NE(load_error("ground:\n  hill: {height_m: 5.0, diameter_m: 10.0}\n").find("steepest"), std::string::npos);
  EXPECT_NE(load_error("ground:\n  bumps: {height_m: -0.1}\n").find("bumps.height_m"), std::string::npos);
  EXPECT_NE(load_error("ground:\n  bumps: {wavelength_m: 0.0}\n").find("wavelength"), std::string::npos);
  EXPECT_NE(load_error("ground:\n  slope_x_deg: 40\n").find("slope_x_deg"), std::string::npos);
  EXPECT_NE(load_error("ground:\n  hill: {heigth_m: 1.0}\n").find("heigth_m"), std::string::npos);
}

}  // namespace
}  // namespace kart::sim
