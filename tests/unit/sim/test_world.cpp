// The simulated world where it differs from the stack's configuration: the LiDAR's true mount, the body's
// attitude, the CAN feedback's errors, the sensor's blocked sector and spurious returns, and the overrides
// (`kart sim --set` / `--plant-set`) that set them.
#include "kart/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "kart/common/vehicle.hpp"
#include "kart/lidar/vlp16_decoder.hpp"
#include "kart/sim/lidar_sim.hpp"
#include "kart/sim/track_generator.hpp"

namespace kart::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TEST(MountError, PitchTiltsTheSensorNoseDownAndOffsetsMoveItInTheBaseFrame) {
  const Eigen::Isometry3d configured = VehicleParams{}.T_base_lidar;  // 0.6 m ahead, 0.75 m up
  MountError e;
  e.pitch_rad = 2.0 * kDeg;
  e.z_m = -0.05;
  const Eigen::Isometry3d t = e.true_mount(configured);
  // The sensor's forward axis points 2 deg below the horizon.
  EXPECT_NEAR(t.linear().col(0).z(), -std::sin(2.0 * kDeg), 1e-9);
  EXPECT_NEAR(t.translation().z(), configured.translation().z() - 0.05, 1e-12);
  EXPECT_NEAR(t.translation().x(), configured.translation().x(), 1e-12);
  // Yaw turns the forward axis to the left, roll lifts the left axis.
  MountError y;
  y.yaw_rad = 1.5 * kDeg;
  EXPECT_NEAR(y.true_mount(configured).linear().col(0).y(), std::sin(1.5 * kDeg), 1e-9);
  MountError r;
  r.roll_rad = 2.0 * kDeg;
  EXPECT_NEAR(r.true_mount(configured).linear().col(1).z(), std::sin(2.0 * kDeg), 1e-9);
  // No error: the configured mount exactly.
  EXPECT_TRUE(MountError{}.true_mount(configured).isApprox(configured, 1e-15));
}

TEST(BodyAttitude, PitchesNoseDownUnderBrakingAndRollsOutOfATurnWithItsLag) {
  BodyMotionParams p;
  p.pitch_rad_per_mps2 = 0.5 * kDeg;
  p.roll_rad_per_mps2 = 0.3 * kDeg;
  p.time_constant_s = 0.15;
  BodyAttitude body(p);
  // After one time constant of braking at 6 m/s2 in a left turn of 8 m/s2: 63 % of the way.
  for (int i = 0; i < 150; ++i) body.step(0.001, -6.0, 8.0);
  EXPECT_NEAR(body.pitch_rad(), (1.0 - std::exp(-1.0)) * 3.0 * kDeg, 1e-6);
  EXPECT_NEAR(body.roll_rad(), (1.0 - std::exp(-1.0)) * 2.4 * kDeg, 1e-6);
  for (int i = 0; i < 3000; ++i) body.step(0.001, -6.0, 8.0);
  EXPECT_NEAR(body.pitch_rad(), 3.0 * kDeg, 1e-6);
  // The nose goes down: the body's forward axis points below the horizon; the left side rises.
  EXPECT_LT(body.rotation().col(0).z(), 0.0);
  EXPECT_GT(body.rotation().col(1).z(), 0.0);
  BodyAttitude still;
  still.step(0.01, -6.0, 8.0);
  EXPECT_EQ(still.pitch_rad(), 0.0) << "no coefficients, no motion";
}

TEST(FeedbackErrors, ScaleNoiseAndOffsetAsAWheelSensorAndAMisalignedActuatorGiveThem) {
  FeedbackErrorParams p;
  p.speed_scale = 1.05;
  p.speed_noise_sigma_mps = 0.1;
  p.steering_noise_sigma_rad = 0.5 * kDeg;
  p.steering_offset_rad = 1.0 * kDeg;
  FeedbackErrors f(p);
  const int n = 20000;
  double sum = 0, sum2 = 0, ssum = 0, ssum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double v = f.reported_speed(10.0);
    sum += v;
    sum2 += v * v;
    const double d = f.reported_steering(f.wheel_angle(0.1));  // what the sensor reads back of a command
    ssum += d;
    ssum2 += d * d;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 10.5, 0.01);
  EXPECT_NEAR(sd, 0.1, 0.005);
  const double smean = ssum / n, ssd = std::sqrt(ssum2 / n - smean * smean);
  EXPECT_NEAR(smean, 0.1, 1e-3) << "the sensor reads the actuator, not the offset wheels";
  EXPECT_NEAR(ssd, 0.5 * kDeg, 0.05 * kDeg);
  EXPECT_NEAR(f.wheel_angle(0.1), 0.1 + 1.0 * kDeg, 1e-12);
  EXPECT_EQ(f.reported_speed(0.0), 0.0) << "a wheel standing still gives no pulses, noise or not";
  EXPECT_EQ(f.reported_speed(0.03), 0.0);
}

TEST(WorldParams, ReadFromTheSimMapInDegreesAndRefusedOutOfRangeOrUnknown) {
  auto r = config::Reader::from_string(
      "mount: {pitch_deg: 2, z_m: -0.05}\nbody: {roll_deg_per_mps2: 0.3}\nfeedback: {steering_offset_deg: 1}\n");
  WorldParams w;
  load_world_params(r, w);
  r.finish();
  EXPECT_NEAR(w.mount.pitch_rad, 2.0 * kDeg, 1e-12);
  EXPECT_NEAR(w.mount.z_m, -0.05, 1e-12);
  EXPECT_NEAR(w.body.roll_rad_per_mps2, 0.3 * kDeg, 1e-12);
  EXPECT_NEAR(w.feedback.steering_offset_rad, 1.0 * kDeg, 1e-12);
  EXPECT_EQ(w.feedback.speed_scale, 1.0);

  auto bad_key = config::Reader::from_string("mount: {pitch: 2}\n");
  WorldParams w2;
  EXPECT_THROW(load_world_params(bad_key, w2), config::ConfigError);
  auto too_far = config::Reader::from_string("mount: {pitch_deg: 45}\n");
  try {
    load_world_params(too_far, w2);
    ADD_FAILURE() << "a 45 deg mount error was accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("pitch_deg"), std::string::npos) << e.what();
  }
  auto scale = config::Reader::from_string("feedback: {speed_scale: 3}\n");
  EXPECT_THROW(load_world_params(scale, w2), config::ConfigError);
}

TEST(Obstacle, PlacedByItsDistanceAlongTheTrackAndItsOffsetAndRefusedOutsideTheTrack) {
  const Track track = builtin_track();
  auto r = config::Reader::from_string("obstacle: {size_m: 0.5, height_m: 0.5, at_m: 80, offset_m: 0.6}\n");
  ObstacleSpec spec;
  load_obstacle(r, spec);
  r.finish();
  ASSERT_FALSE(spec.none());
  const BoxShape box = place_obstacle(track, spec);
  const Pose2 p = track.pose_at(80.0);
  // 0.6 m to the left of the centreline's heading there.
  EXPECT_NEAR(box.x_m, p.x_m - 0.6 * std::sin(p.yaw_rad), 1e-9);
  EXPECT_NEAR(box.y_m, p.y_m + 0.6 * std::cos(p.yaw_rad), 1e-9);
  EXPECT_NEAR(box.half_width_m, 0.25, 1e-12);
  EXPECT_NEAR(box.height_m, 0.5, 1e-12);
  EXPECT_TRUE(track.inside(box.x_m, box.y_m, -box.half_width_m));
  // Without the section, no obstacle.
  auto none = config::Reader::from_string("mount: {z_m: 0}\n");
  ObstacleSpec absent;
  load_obstacle(none, absent);
  EXPECT_TRUE(absent.none());
  // Off the track (20 m from the centreline of a track 5-6.6 m wide), out of range, an unknown key: refused.
  ObstacleSpec off = spec;
  off.offset_m = 20.0;
  EXPECT_THROW(place_obstacle(track, off), config::ConfigError);
  for (const char* text : {"obstacle: {size_m: 6}\n", "obstacle: {size_m: 0.5, height_m: 0}\n",
                           "obstacle: {size_m: 0.5, at_m: -1}\n", "obstacle: {size_m: 0.5, offset_m: 25}\n",
                           "obstacle: {size: 0.5}\n"}) {
    auto bad = config::Reader::from_string(text);
    ObstacleSpec b;
    EXPECT_THROW(load_obstacle(bad, b), config::ConfigError) << text;
  }
}

// --- the sensor ---------------------------------------------------------------------------------------------------

std::vector<lidar::DecodedPoint> one_revolution(const LidarSimParams& params, std::size_t* firings = nullptr) {
  LidarSim sim(params, VehicleParams{}.T_base_lidar);
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.1, [](double) { return Eigen::Isometry3d::Identity(); }, packets);
  if (firings) *firings = packets.size() * lidar::kMaxPointsPerPacket;
  lidar::Vlp16Decoder decoder{lidar::LidarParams{}};
  std::vector<lidar::DecodedPoint> all, pts;
  for (const auto& g : packets) {
    pts.clear();
    lidar::PacketInfo info;
    EXPECT_TRUE(decoder.decode_data(g.bytes, info, pts));
    all.insert(all.end(), pts.begin(), pts.end());
  }
  return all;
}

LidarSimParams flat_and_quiet() {
  LidarSimParams p;
  p.range_noise_sigma_m = 0.0;
  p.intensity_noise_sigma = 0.0;
  return p;
}

TEST(SensorErrors, ABlockedSectorReturnsNothingAndTheRestIsUntouched) {
  const auto open = one_revolution(flat_and_quiet());
  LidarSimParams p = flat_and_quiet();
  p.blocked_from_deg = 30.0;
  p.blocked_to_deg = 60.0;
  const auto blocked = one_revolution(p);
  std::size_t inside = 0, open_inside = 0;
  for (const auto& q : blocked)
    if (q.azimuth_deg >= 30.5f && q.azimuth_deg < 59.5f) ++inside;
  for (const auto& q : open)
    if (q.azimuth_deg >= 30.5f && q.azimuth_deg < 59.5f) ++open_inside;
  EXPECT_GT(open_inside, 500u) << "the open sensor sees the ground there";
  EXPECT_EQ(inside, 0u);
  // About 30 / 360 of the returns are gone, no more.
  const double lost = 1.0 - static_cast<double>(blocked.size()) / open.size();
  EXPECT_NEAR(lost, 30.0 / 360.0, 0.01);
  // A sector through 0 deg.
  p.blocked_from_deg = 350.0;
  p.blocked_to_deg = 10.0;
  for (const auto& q : one_revolution(p)) EXPECT_FALSE(q.azimuth_deg > 350.5f || q.azimuth_deg < 9.5f) << q.azimuth_deg;
}

TEST(SensorErrors, SpuriousReturnsAreTheirShareOfTheFiringsAndLieWithinTheirRange) {
  LidarSimParams p = flat_and_quiet();
  p.spurious_fraction = 0.05;
  p.spurious_max_range_m = 3.0;
  const auto open = one_revolution(flat_and_quiet());
  std::size_t firings = 0;
  const auto rain = one_revolution(p, &firings);
  // The open sensor's returns on flat ground are all beyond 2.7 m (the lowest beam from 0.75 m at -15 deg),
  // so the returns closer than that are the particles.
  std::size_t close_open = 0, close_rain = 0;
  for (const auto& q : open) close_open += q.distance_m < 2.7f;
  for (const auto& q : rain) {
    close_rain += q.distance_m < 2.7f;
    EXPECT_GE(q.distance_m, static_cast<float>(p.min_range_m) - 0.01f);
  }
  EXPECT_EQ(close_open, 0u);
  // 5 % of the firings (about 29k in a revolution) land uniformly in [0.3, 3] m; 2.4 / 2.7 of them below 2.7 m.
  ASSERT_GT(firings, 25000u);
  EXPECT_NEAR(static_cast<double>(close_rain) / static_cast<double>(firings), 0.05 * (2.7 - 0.3) / (3.0 - 0.3), 0.004);
  p.spurious_fraction = 0.8;
  EXPECT_THROW(one_revolution(p), config::ConfigError);
}

// --- overrides ----------------------------------------------------------------------------------------------------

TEST(ConfigOverrides, SetNestedKeysAsIfTheFileSaidSoAndRefuseMalformedOnes) {
  const auto path = std::filesystem::temp_directory_path() / "kart_test_world_overrides.yaml";
  {
    std::ofstream f(path);
    f << "sim:\n  step_s: 0.005\n  lidar: {rpm: 600}\n";
  }
  auto r = config::Reader::from_file(path.string(), {"sim.lidar.rpm=1200", "sim.mount.pitch_deg=2"});
  auto sim = r.child("sim");
  auto lidar = sim.child("lidar");
  EXPECT_EQ(lidar.require<double>("rpm"), 1200.0);
  auto mount = sim.child("mount");
  EXPECT_EQ(mount.require<double>("pitch_deg"), 2.0) << "a section the file lacks is created";
  EXPECT_EQ(sim.require<double>("step_s"), 0.005) << "what is not overridden stays";
  EXPECT_THROW(config::Reader::from_file(path.string(), {"sim.lidar.rpm"}), config::ConfigError) << "no '='";
  EXPECT_THROW(config::Reader::from_file(path.string(), {"=3"}), config::ConfigError);
  EXPECT_THROW(config::Reader::from_file(path.string(), {"sim..rpm=3"}), config::ConfigError);
  EXPECT_THROW(config::Reader::from_file(path.string(), {"sim.step_s.x=3"}), config::ConfigError)
      << "step_s is a value, not a map";
  EXPECT_THROW(config::Reader::from_file(path.string(), {"sim.lidar.rpm=[1"}), config::ConfigError)
      << "the value does not parse";
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace kart::sim
