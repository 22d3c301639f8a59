#include "kart/sim/lidar_sim.hpp"

#include <gtest/gtest.h>
#include <pcap/pcap.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

#include "kart/common/vehicle.hpp"
#include "kart/lidar/vlp16_decoder.hpp"
#include "kart/sim/pcap_writer.hpp"

namespace kart::sim {
namespace {

namespace vlp = lidar::vlp16;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// The kart's default LiDAR mount: 0.6 m ahead of the rear axle, 0.75 m up.
Eigen::Isometry3d default_T_base_lidar() { return VehicleParams{}.T_base_lidar; }

/// A decoded return with the sim time of its firing.
struct SimPoint {
  lidar::DecodedPoint p;
  double t_s = 0.0;
};

struct Decoded {
  std::vector<SimPoint> points;
  std::vector<lidar::PacketInfo> infos;
};

Decoded decode_all(const std::vector<GeneratedPacket>& packets) {
  lidar::Vlp16Decoder decoder{lidar::LidarParams{}};
  Decoded out;
  std::vector<lidar::DecodedPoint> pts;
  for (const auto& g : packets) {
    pts.clear();
    lidar::PacketInfo info;
    EXPECT_TRUE(decoder.decode_data(g.bytes, info, pts));
    out.infos.push_back(info);
    for (const auto& p : pts) out.points.push_back(SimPoint{p, g.stamp_s + p.time_offset_us * 1e-6});
  }
  EXPECT_EQ(decoder.stats().bad_total(), 0u);
  return out;
}

LidarSimParams quiet_params() {
  LidarSimParams p;
  p.range_noise_sigma_m = 0.0;
  p.intensity_noise_sigma = 0.0;
  return p;
}

BasePoseFn standing_at(double x_m, double y_m, double yaw_rad = 0.0) {
  return [=](double) {
    return Eigen::Isometry3d(Eigen::Translation3d(x_m, y_m, 0.0) * Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  };
}

double body_radius_at(const ConeShape& c, double z_above_base_m) {
  return c.base_radius_m - (c.base_radius_m - c.top_radius_m) * z_above_base_m / c.height_m;
}

TEST(LidarSimTest, FlatGroundRingsLieAtTheMountHeight) {
  LidarSimParams params = quiet_params();
  params.range_noise_sigma_m = 0.01;
  LidarSim sim(params, default_T_base_lidar());
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.1, standing_at(0.0, 0.0), packets);
  const Decoded d = decode_all(packets);

  std::vector<int> count(vlp::kLasers, 0);
  std::vector<double> sum_err(vlp::kLasers, 0.0);
  for (const auto& sp : d.points) {
    const int l = sp.p.laser;
    const double elev = vlp::elevation_rad(l);
    ASSERT_LT(elev, 0.0) << "upward lasers see nothing on open flat ground";
    const double expected_m = (0.75 + vlp::vertical_offset_m(l)) / std::sin(-elev);
    const double err = sp.p.distance_m - expected_m;
    EXPECT_LT(std::abs(err), 5 * 0.01 + 0.002) << "laser " << l;
    EXPECT_NEAR(sp.p.z_m, -0.75, 0.01 * 5 * std::sin(-elev) + 0.002);
    ++count[l];
    sum_err[l] += err;
  }
  const int firings_per_laser = static_cast<int>(packets.size()) * 24;
  for (int l = 0; l < vlp::kLasers; ++l) {
    if (vlp::elevation_rad(l) >= 0.0) {
      EXPECT_EQ(count[l], 0);
      continue;
    }
    EXPECT_EQ(count[l], firings_per_laser) << "every downward firing hits the ground, laser " << l;
    EXPECT_NEAR(sum_err[l] / count[l], 0.0, 0.002) << "laser " << l;
  }
}

TEST(LidarSimTest, ConeAheadIsSeenAtItsAzimuthAndFrontFace) {
  LidarSimParams params = quiet_params();
  params.range_noise_sigma_m = 0.005;
  LidarSim sim(params, default_T_base_lidar());
  const ConeShape cone = ConeShape::fs_small(5.0, 0.0);
  const ConeShape left = ConeShape::fs_small(0.0, 4.0);  // on the left: azimuth 270 deg (clockwise from +x)
  const std::vector<ConeShape> cones{cone, left};
  sim.set_cones(cones);
  std::vector<GeneratedPacket> packets;
  // The LiDAR sits at the map origin: the base is 0.6 m behind it.
  sim.generate(0.0, 0.1, standing_at(-0.6, 0.0), packets);
  const Decoded d = decode_all(packets);

  int cone_points = 0;
  int left_points = 0;
  double min_x = 1e9;
  double ground_intensity_sum = 0.0;
  int ground_points = 0;
  double cone_intensity_sum = 0.0;
  for (const auto& sp : d.points) {
    const double z_map = sp.p.z_m + 0.75;
    if (z_map < 0.02) {  // the ground
      ground_intensity_sum += sp.p.intensity;
      ++ground_points;
      continue;
    }
    if (sp.p.y_m > 2.0) {
      const double az_left = std::atan2(left.base_radius_m, 3.9) / kDeg + 0.2;
      EXPECT_NEAR(sp.p.azimuth_deg, 270.0, az_left);
      EXPECT_NEAR(std::hypot(sp.p.x_m, sp.p.y_m - 4.0), body_radius_at(left, z_map), 0.02);
      ++left_points;
      continue;
    }
    ++cone_points;
    const double az = sp.p.azimuth_deg > 180.0 ? sp.p.azimuth_deg - 360.0 : sp.p.azimuth_deg;
    EXPECT_LT(std::abs(az), std::atan2(cone.base_radius_m, 4.9) / kDeg + 0.2);
    const double radial = std::hypot(sp.p.x_m - 5.0, sp.p.y_m);
    EXPECT_NEAR(radial, body_radius_at(cone, z_map), 0.02) << "x " << sp.p.x_m << " z " << z_map;
    EXPECT_LE(z_map, cone.height_m + 0.02);
    min_x = std::min(min_x, static_cast<double>(sp.p.x_m));
    cone_intensity_sum += sp.p.intensity;
  }
  // At 5 m the -7 deg laser crosses the cone at z ~ 0.15 m (radius ~ 0.07 m): about 1.6 deg wide, 0.2 deg steps.
  EXPECT_GE(cone_points, 6);
  EXPECT_GE(left_points, 6);
  EXPECT_NEAR(min_x, 5.0 - body_radius_at(cone, 0.15), 0.03);
  ASSERT_GT(ground_points, 0);
  EXPECT_GT(cone_intensity_sum / cone_points, 50.0);
  EXPECT_LT(ground_intensity_sum / ground_points, 30.0);
}

TEST(LidarSimTest, StreamHasTheSensorsPacketRateAndTimestamps) {
  LidarSim sim(quiet_params(), default_T_base_lidar());
  std::vector<GeneratedPacket> packets;
  for (int rev = 0; rev < 10; ++rev) {
    const std::size_t before = packets.size();
    sim.generate(rev * 0.1, (rev + 1) * 0.1, standing_at(0.0, 0.0), packets);
    const std::size_t n = packets.size() - before;
    EXPECT_TRUE(n == 75 || n == 76) << n;
  }
  EXPECT_NEAR(static_cast<double>(packets.size()), 754.0, 1.0);
  const Decoded d = decode_all(packets);
  for (std::size_t i = 1; i < packets.size(); ++i) {
    EXPECT_NEAR(packets[i].stamp_s - packets[i - 1].stamp_s, vlp::kPacketPeriodUs * 1e-6, 1e-9);
    const auto step_us = static_cast<long>(d.infos[i].timestamp_us) - static_cast<long>(d.infos[i - 1].timestamp_us);
    EXPECT_TRUE(step_us == 1327 || step_us == 1328) << step_us;
    // Azimuth advances continuously: 600 rpm = 0.0036 deg/us, 4.78 deg per packet.
    double daz = d.infos[i].group_azimuth_deg[0] - d.infos[i - 1].group_azimuth_deg[0];
    if (daz < 0) daz += 360.0;
    EXPECT_NEAR(daz, 0.0036 * vlp::kPacketPeriodUs, 0.011);
  }
  EXPECT_EQ(sim.packets_generated(), packets.size());
  EXPECT_EQ(sim.packets_skipped(), 0u);
  // Asking again for an interval already produced gives nothing new.
  std::vector<GeneratedPacket> again;
  EXPECT_EQ(sim.generate(0.5, 1.0, standing_at(0.0, 0.0), again), 0u);
}

TEST(LidarSimTest, TimestampsWrapAtTheTopOfTheHour) {
  LidarSimParams params = quiet_params();
  params.sensor_clock_offset_s = 3599.95;
  LidarSim sim(params, default_T_base_lidar());
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.1, standing_at(0.0, 0.0), packets);
  const Decoded d = decode_all(packets);
  int wraps = 0;
  for (std::size_t i = 1; i < d.infos.size(); ++i) {
    ASSERT_LT(d.infos[i].timestamp_us, 3600000000u);
    long step_us = static_cast<long>(d.infos[i].timestamp_us) - static_cast<long>(d.infos[i - 1].timestamp_us);
    if (step_us < 0) {
      ++wraps;
      step_us += 3600000000L;
    }
    EXPECT_TRUE(step_us == 1327 || step_us == 1328) << step_us;
  }
  EXPECT_EQ(wraps, 1);
}

TEST(LidarSimTest, MovingKartSeesAFixedConeWhereThePoseSaysItIs) {
  const double speed_mps = 10.0;
  LidarSimParams params = quiet_params();
  params.range_noise_sigma_m = 0.005;
  params.initial_azimuth_deg = 180.0;  // the cone straight ahead is swept in the middle of each revolution
  const Eigen::Isometry3d T_base_lidar = default_T_base_lidar();
  LidarSim sim(params, T_base_lidar);
  const ConeShape cone = ConeShape::fs_small(9.0, 0.0);
  sim.set_cones(std::span<const ConeShape>(&cone, 1));
  const BasePoseFn T_map_base = [&](double t) {
    return Eigen::Isometry3d(Eigen::Translation3d(speed_mps * t, 0.0, 0.0));
  };
  std::vector<GeneratedPacket> packets;
  std::vector<double> mean_x_lidar;
  for (int rev = 0; rev < 3; ++rev) {
    packets.clear();
    sim.generate(rev * 0.1, (rev + 1) * 0.1, T_map_base, packets);
    const Decoded d = decode_all(packets);
    double sum_x = 0.0;
    int n = 0;
    for (const auto& sp : d.points) {
      if (sp.p.z_m + 0.75 < 0.03) continue;  // ground
      const Eigen::Vector3d p_lidar(sp.p.x_m, sp.p.y_m, sp.p.z_m);
      const Eigen::Vector3d p_map = T_map_base(sp.t_s) * T_base_lidar * p_lidar;
      // Compensated with the pose at its own firing time, every point lies on the cone's surface.
      EXPECT_NEAR(std::hypot(p_map.x() - 9.0, p_map.y()), body_radius_at(cone, p_map.z()), 0.02);
      if (std::abs(vlp::elevation_rad(sp.p.laser) + 5.0 * kDeg) < 1e-6) {  // one laser: one height band
        sum_x += p_lidar.x();
        ++n;
      }
    }
    ASSERT_GE(n, 4) << "revolution " << rev;
    mean_x_lidar.push_back(sum_x / n);
  }
  // In the lidar frame the cone comes 1 m closer per revolution (10 m/s, 0.1 s). The -5 deg laser crosses it
  // higher up each time (a radius a few centimetres smaller), hence the tolerance.
  EXPECT_NEAR(mean_x_lidar[0] - mean_x_lidar[1], speed_mps * 0.1, 0.05);
  EXPECT_NEAR(mean_x_lidar[1] - mean_x_lidar[2], speed_mps * 0.1, 0.05);
}

TEST(LidarSimTest, DropoutsRemoveTheConfiguredShare) {
  LidarSimParams params = quiet_params();
  params.dropout_probability = 0.2;
  LidarSim sim(params, default_T_base_lidar());
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 1.0, standing_at(0.0, 0.0), packets);
  const Decoded d = decode_all(packets);
  const double firings_on_ground = static_cast<double>(packets.size()) * 12 * 2 * 8;  // 8 downward lasers
  const double kept = static_cast<double>(d.points.size()) / firings_on_ground;
  EXPECT_NEAR(kept, 0.8, 0.01);  // 144k firings: the binomial sd is 0.001
}

TEST(LidarSimTest, RangeNoiseHasTheConfiguredSigma) {
  LidarSimParams params = quiet_params();
  params.range_noise_sigma_m = 0.02;
  LidarSim sim(params, default_T_base_lidar());
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.5, standing_at(0.0, 0.0), packets);
  const Decoded d = decode_all(packets);
  double sum2 = 0.0;
  for (const auto& sp : d.points) {
    const int l = sp.p.laser;
    const double expected_m = (0.75 + vlp::vertical_offset_m(l)) / std::sin(-vlp::elevation_rad(l));
    sum2 += std::pow(sp.p.distance_m - expected_m, 2);
  }
  ASSERT_GT(d.points.size(), 10000u);
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(d.points.size())), 0.02, 0.001);
}

TEST(LidarSimTest, SlopedGroundPointsLieOnThePlane) {
  LidarSimParams params = quiet_params();
  params.range_noise_sigma_m = 0.01;
  LidarSim sim(params, default_T_base_lidar());
  GroundSurface ground;
  ground.height_m = 0.3;
  ground.slope_x = 0.06;   // 6 % uphill ahead
  ground.slope_y = -0.02;
  sim.set_ground(ground);
  const Pose2 pose{2.0, -1.0, 0.7};
  const Eigen::Isometry3d T_map_base = base_pose_on_ground(pose, ground);
  EXPECT_NEAR(T_map_base.translation().z(), ground.height_at(2.0, -1.0), 1e-12);
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.1, [&](double) { return T_map_base; }, packets);
  const Decoded d = decode_all(packets);
  ASSERT_GT(d.points.size(), 10000u);
  const Eigen::Isometry3d T_map_lidar = T_map_base * default_T_base_lidar();
  for (const auto& sp : d.points) {
    const Eigen::Vector3d p = T_map_lidar * Eigen::Vector3d(sp.p.x_m, sp.p.y_m, sp.p.z_m);
    // Range noise of 1 cm moves a point along its ray: at most 5 sigma vertically plus the 2 mm unit.
    EXPECT_NEAR(p.z(), ground.height_at(p.x(), p.y()), 0.052);
  }
}

TEST(LidarSimTest, GroundPointsLieOnACrestAndOnBumps) {
  LidarSimParams params = quiet_params();
  LidarSim sim(params, default_T_base_lidar());
  GroundSurface ground;
  ground.slope_x = 0.04;
  ground.hill_height_m = 1.0;    // a crest 1 m high, 30 m across, its top 12 m ahead
  ground.hill_diameter_m = 30.0;
  ground.hill_x_m = 12.0;
  ground.bump_height_m = 0.03;
  ground.bump_wavelength_m = 2.0;
  sim.set_ground(ground);
  const ConeShape cone = ConeShape::kart_tall(12.0, 2.0);  // a cone on the crest's top
  sim.set_cones(std::span<const ConeShape>(&cone, 1));
  const Eigen::Isometry3d T_map_base = base_pose_on_ground(Pose2{0.0, 0.0, 0.0}, ground);
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.1, [&](double) { return T_map_base; }, packets);
  const Decoded d = decode_all(packets);
  ASSERT_GT(d.points.size(), 10000u);
  const Eigen::Isometry3d T_map_lidar = T_map_base * default_T_base_lidar();
  std::size_t on_ground = 0, on_cone = 0, checked = 0;
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    const auto& sp = d.points[i];
    const Eigen::Vector3d p = T_map_lidar * Eigen::Vector3d(sp.p.x_m, sp.p.y_m, sp.p.z_m);
    const double above = p.z() - ground.height_at(p.x(), p.y());
    if (std::hypot(p.x() - 12.0, p.y() - 2.0) < 0.4) {
      ++on_cone;  // the cone stands on the crest: its points lie between its base and its top
      EXPECT_GT(above, -0.01);
      EXPECT_LT(above, 0.71);
      continue;
    }
    // Every other return lies on the surface (the 2 mm distance unit along a grazing ray: a few mm vertically).
    EXPECT_NEAR(above, 0.0, 0.01) << p.transpose();
    ++on_ground;
    if (i % 25 != 0) continue;
    // The first surface along the ray: walked in 5 cm steps from the laser, the ray stays above the ground.
    const Eigen::Vector3d origin = T_map_lidar * Eigen::Vector3d(0.0, 0.0, vlp::vertical_offset_m(sp.p.laser));
    const Eigen::Vector3d dir = (p - origin).normalized();
    const double len = (p - origin).norm();
    for (double t = 0.05; t < len - 0.05; t += 0.05) {
      const Eigen::Vector3d q = origin + t * dir;
      ASSERT_GT(q.z() - ground.height_at(q.x(), q.y()), -0.002) << "passed through the ground at " << t << " m of "
                                                              << len << " m";
    }
    ++checked;
  }
  EXPECT_GT(on_ground, 10000u);
  EXPECT_GE(on_cone, 5u);  // two rings on a 0.3 m wide cone 12 m away
  EXPECT_GT(checked, 400u);
}

TEST(LidarSimTest, ABoxOnTheGroundIsHitOnItsFacesAndTop) {
  LidarSim sim(quiet_params(), default_T_base_lidar());
  BoxShape box;
  box.x_m = 4.0;
  box.y_m = 0.0;
  box.half_width_m = 0.25;
  box.height_m = 0.5;
  sim.set_boxes(std::span<const BoxShape>(&box, 1));
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.1, standing_at(-0.6, 0.0), packets);  // the LiDAR 4 m behind the box's centre
  const Decoded d = decode_all(packets);
  std::size_t front = 0;
  for (const auto& sp : d.points) {
    const Eigen::Vector3d p(sp.p.x_m + 0.0, sp.p.y_m, sp.p.z_m + 0.75);  // lidar at (0, 0, 0.75) in map
    if (p.z() < 0.02) continue;  // the ground
    // Nothing else stands here: every other return is on the box.
    EXPECT_NEAR(std::max(std::abs(p.x() - 4.0), std::abs(p.y())), 0.25, 0.01) << p.transpose();
    EXPECT_LT(p.z(), 0.51);
    front += std::abs(p.x() - 3.75) < 0.01;
  }
  EXPECT_GT(front, 20u);
  BoxShape bad = box;
  bad.half_width_m = 0.0;
  EXPECT_THROW(sim.set_boxes(std::span<const BoxShape>(&bad, 1)), config::ConfigError);
}

TEST(LidarSimTest, TallConeWithPlateIsHitOnBodyAndPlate) {
  LidarSim sim(quiet_params(), default_T_base_lidar());
  const ConeShape cone = ConeShape::kart_tall(3.0, 0.0);
  sim.set_cones(std::span<const ConeShape>(&cone, 1));
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.1, standing_at(-0.6, 0.0), packets);
  const Decoded d = decode_all(packets);
  int body = 0;
  int plate = 0;
  for (const auto& sp : d.points) {
    const double z = sp.p.z_m + 0.75;
    if (z < 1e-3) continue;
    if (z <= cone.plate_height_m + 1e-3) {
      // On the plate: its front face (x = 3 - 0.19) or its top (z = 0.03), within its square footprint.
      const bool front = std::abs(sp.p.x_m - (3.0 - cone.plate_half_width_m)) < 0.003;
      const bool top = std::abs(z - cone.plate_height_m) < 0.003;
      EXPECT_TRUE(front || top) << "x " << sp.p.x_m << " z " << z;
      EXPECT_LE(std::abs(sp.p.x_m - 3.0), cone.plate_half_width_m + 0.003);
      EXPECT_LE(std::abs(sp.p.y_m), cone.plate_half_width_m + 0.003);
      ++plate;
    } else {
      EXPECT_NEAR(std::hypot(sp.p.x_m - 3.0, sp.p.y_m), body_radius_at(cone, z), 0.003);
      EXPECT_LE(z, cone.height_m + 1e-3);
      ++body;
    }
  }
  EXPECT_GT(body, 20);  // several lasers cross a 0.7 m cone at 3 m
  EXPECT_GT(plate, 5);  // the -13 deg laser crosses the plate's top
}

TEST(LidarSimTest, DualModeSendsLastAndStrongestInBlockPairs) {
  LidarSimParams params = quiet_params();
  params.return_mode = vlp::ReturnMode::dual;
  params.dual_beam_offset_rad = 0.002;
  LidarSim sim(params, default_T_base_lidar());
  EXPECT_NEAR(sim.packet_period_s(), vlp::kPacketPeriodUs * 0.5e-6, 1e-12);
  std::vector<ConeShape> cones;
  for (int i = 0; i < 12; ++i) cones.push_back(ConeShape::fs_small(4.0 + 0.8 * i, -3.0 + 0.5 * i));
  sim.set_cones(cones);
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.5, standing_at(0.0, 0.0), packets);
  EXPECT_NEAR(static_cast<double>(packets.size()), 0.5 / (vlp::kPacketPeriodUs * 0.5e-6), 1.0);
  int differing = 0;
  for (const auto& g : packets) {
    ASSERT_EQ(g.bytes[1204], static_cast<std::uint8_t>(vlp::ReturnMode::dual));
    for (int pair = 0; pair < 6; ++pair) {
      const std::uint8_t* last = &g.bytes[static_cast<std::size_t>(2 * pair) * 100];
      const std::uint8_t* strongest = last + 100;
      ASSERT_EQ(last[2], strongest[2]);  // same azimuth
      ASSERT_EQ(last[3], strongest[3]);
      for (int ch = 0; ch < 32; ++ch) {
        const int dl = last[4 + 3 * ch] | (last[5 + 3 * ch] << 8);
        const int ds = strongest[4 + 3 * ch] | (strongest[5 + 3 * ch] << 8);
        if (dl == ds) continue;
        ++differing;
        EXPECT_GT(dl, ds);  // the last return is the farther one (ground behind a cone's edge)
        EXPECT_GE(strongest[6 + 3 * ch], last[6 + 3 * ch]);
      }
    }
  }
  EXPECT_GT(differing, 10);
  // The shared decoder reads the same stream.
  const Decoded d = decode_all(packets);
  EXPECT_EQ(d.infos.front().groups, 6);
}

TEST(LidarSimTest, SameSeedSameBytesOtherSeedOtherBytes) {
  LidarSimParams params;
  params.dropout_probability = 0.05;
  std::vector<ConeShape> cones;
  for (int i = 0; i < 40; ++i) cones.push_back(ConeShape::fs_small(3.0 + i, (i % 2 ? 2.0 : -2.0)));
  const auto run = [&](std::uint64_t seed) {
    LidarSimParams p = params;
    p.seed = seed;
    LidarSim sim(p, default_T_base_lidar());
    sim.set_cones(cones);
    std::vector<GeneratedPacket> packets;
    const BasePoseFn moving = [](double t) { return Eigen::Isometry3d(Eigen::Translation3d(7.0 * t, 0.1 * t, 0.0)); };
    sim.generate(0.0, 0.05, moving, packets);
    sim.generate(0.05, 0.2, moving, packets);
    return packets;
  };
  const auto a = run(7);
  const auto b = run(7);
  const auto c = run(8);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  bool all_same = true;
  bool any_diff = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    all_same = all_same && a[i].bytes == b[i].bytes;
    any_diff = any_diff || a[i].bytes != c[i].bytes;
  }
  EXPECT_TRUE(all_same);
  EXPECT_TRUE(any_diff);
}

TEST(LidarSimTest, CullingGivesTheSameReturnsAsTestingEveryCone) {
  // Cones all around a kart that drives and turns, generated in short and in long intervals (tight and loose
  // culling bounds): the bytes must equal those of a cast that tests every cone on every ray.
  std::vector<ConeShape> cones;
  for (int i = 0; i < 300; ++i) {
    const double a = i * 0.37;
    const double r = 1.0 + 0.1 * i;
    cones.push_back(ConeShape::fs_small(r * std::cos(a), r * std::sin(a)));
  }
  cones.push_back(ConeShape::kart_tall(1.2, 0.4));
  const BasePoseFn T_map_base = [](double t) {
    return Eigen::Isometry3d(Eigen::Translation3d(8.0 * t, 1.0 * t * t, 0.0) *
                             Eigen::AngleAxisd(0.8 * t, Eigen::Vector3d::UnitZ()));
  };
  const auto run = [&](double chunk_s, bool cull) {
    LidarSimParams p = quiet_params();
    p.cull_cones = cull;
    LidarSim sim(p, default_T_base_lidar());
    sim.set_cones(cones);
    std::vector<GeneratedPacket> packets;
    for (int i = 0; i * chunk_s < 0.3 - 1e-9; ++i) sim.generate(i * chunk_s, (i + 1) * chunk_s, T_map_base, packets);
    return packets;
  };
  const auto reference = run(0.3, false);
  const auto fine = run(0.002, true);
  const auto coarse = run(0.1, true);
  ASSERT_EQ(fine.size(), reference.size());
  ASSERT_EQ(coarse.size(), reference.size());
  for (std::size_t i = 0; i < reference.size(); ++i) {
    ASSERT_EQ(fine[i].bytes, reference[i].bytes) << "packet " << i;
    ASSERT_EQ(coarse[i].bytes, reference[i].bytes) << "packet " << i;
  }
  const Decoded d = decode_all(reference);
  std::size_t cone_returns = 0;
  for (const auto& sp : d.points) cone_returns += sp.p.z_m + 0.75 > 0.03 ? 1 : 0;
  EXPECT_GT(cone_returns, 500u);
}

TEST(LidarSimTest, PcapWriterFramesEachPacketAsAVlp16Datagram) {
  LidarSim sim(quiet_params(), default_T_base_lidar());
  std::vector<GeneratedPacket> packets;
  sim.generate(0.0, 0.004, standing_at(0.0, 0.0), packets);
  ASSERT_EQ(packets.size(), 4u);
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "kart_test_lidar_sim.pcap";
  {
    PcapWriter writer(path.string());
    for (const auto& g : packets) EXPECT_TRUE(writer.write(g.bytes, 1700000000.0 + g.stamp_s));
    EXPECT_FALSE(writer.write_udp(std::vector<std::uint8_t>(70000), 1.0));
    EXPECT_EQ(writer.packets_written(), 4u);
    EXPECT_EQ(writer.packets_rejected(), 1u);
  }
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove(path);
  const std::size_t record = 16 + 14 + 20 + 8 + 1206;
  ASSERT_EQ(bytes.size(), 24 + 4 * record);
  EXPECT_EQ(bytes[0], 0xd4);
  EXPECT_EQ(bytes[3], 0xa1);
  EXPECT_EQ(bytes[20], 1);  // Ethernet
  const auto le32 = [&](std::size_t o) {
    return static_cast<std::uint32_t>(bytes[o] | (bytes[o + 1] << 8) | (bytes[o + 2] << 16) | (bytes[o + 3] << 24));
  };
  const auto be16 = [&](std::size_t o) { return static_cast<unsigned>((bytes[o] << 8) | bytes[o + 1]); };
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t r = 24 + i * record;
    EXPECT_EQ(le32(r + 0), 1700000000u);
    EXPECT_NEAR(le32(r + 4), packets[i].stamp_s * 1e6, 1.0);
    EXPECT_EQ(le32(r + 8), record - 16);
    EXPECT_EQ(le32(r + 12), record - 16);
    const std::size_t ip = r + 16 + 14;
    EXPECT_EQ(be16(r + 16 + 12), 0x0800u);
    EXPECT_EQ(bytes[ip], 0x45);
    EXPECT_EQ(be16(ip + 2), 20u + 8u + 1206u);
    EXPECT_EQ(bytes[ip + 9], 17);
    std::uint32_t sum = 0;
    for (std::size_t k = 0; k < 20; k += 2) sum += be16(ip + k);
    while (sum >> 16) sum = (sum & 0xffff) + (sum >> 16);
    EXPECT_EQ(sum, 0xffffu) << "IPv4 header checksum";
    EXPECT_EQ(be16(ip + 20 + 2), 2368u);
    EXPECT_EQ(be16(ip + 20 + 4), 8u + 1206u);
    EXPECT_EQ(be16(ip + 20 + 6), 0u);
    EXPECT_TRUE(std::equal(packets[i].bytes.begin(), packets[i].bytes.end(), bytes.begin() + (ip + 28)));
  }
}

TEST(LidarSimTest, PcapWriterFilesReadBackThroughLibpcap) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "kart_test_lidar_sim_libpcap.pcap";
  std::vector<std::vector<std::uint8_t>> payloads(3);
  payloads[0].resize(vlp::kDataPacketBytes);
  for (std::size_t i = 0; i < payloads[0].size(); ++i) payloads[0][i] = static_cast<std::uint8_t>(i * 7 + 3);
  payloads[1].assign(vlp::kPositionPacketBytes, 0x5a);
  // payloads[2]: an empty datagram
  const double stamps[3] = {1700000000.25, 1700000001.0000004, 12.9999996};  // the last rounds up to 13 s
  const std::uint16_t ports[3] = {kVlp16DataPort, kVlp16PositionPort, 9000};
  {
    PcapWriter writer(path.string());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer.write_udp(payloads[i], stamps[i], ports[i]));
    writer.flush();
    EXPECT_EQ(writer.packets_written(), 3u);
  }
  char err[PCAP_ERRBUF_SIZE] = {};
  pcap_t* in = pcap_open_offline(path.string().c_str(), err);
  ASSERT_NE(in, nullptr) << err;
  EXPECT_EQ(pcap_datalink(in), DLT_EN10MB);
  EXPECT_EQ(pcap_snapshot(in), 65535);
  EXPECT_EQ(pcap_major_version(in), 2);
  EXPECT_EQ(pcap_minor_version(in), 4);
  const long long want_sec[3] = {1700000000, 1700000001, 13};
  const long long want_usec[3] = {250000, 0, 0};
  int count = 0;
  pcap_pkthdr* hdr = nullptr;
  const u_char* data = nullptr;
  int r = 0;
  while ((r = pcap_next_ex(in, &hdr, &data)) == 1) {
    ASSERT_LT(count, 3) << "more records than datagrams written";
    const auto& payload = payloads[static_cast<std::size_t>(count)];
    EXPECT_EQ(hdr->ts.tv_sec, want_sec[count]) << "record " << count;
    EXPECT_EQ(hdr->ts.tv_usec, want_usec[count]) << "record " << count;
    ASSERT_EQ(hdr->caplen, 14u + 20u + 8u + payload.size()) << "record " << count;
    EXPECT_EQ(hdr->len, hdr->caplen);
    EXPECT_EQ((data[36] << 8) | data[37], ports[count]) << "UDP destination port, record " << count;
    EXPECT_TRUE(std::equal(payload.begin(), payload.end(), data + 42)) << "payload of record " << count;
    ++count;
  }
  EXPECT_EQ(r, PCAP_ERROR_BREAK) << pcap_geterr(in);  // the end of the file, not an error
  EXPECT_EQ(count, 3);
  pcap_close(in);
  std::filesystem::remove(path);
}

TEST(LidarSimTest, PcapWriterSaysWhyItCannotCreateTheFile) {
  const std::string path = (std::filesystem::temp_directory_path() / "kart_no_such_dir" / "x.pcap").string();
  try {
    PcapWriter writer(path);
    ADD_FAILURE() << "created " << path;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
}

TEST(LidarSimTest, BadInputIsRejected) {
  LidarSimParams p;
  p.rpm = 50.0;
  EXPECT_THROW(LidarSim(p, default_T_base_lidar()), config::ConfigError);
  p = LidarSimParams{};
  p.dropout_probability = 1.5;
  EXPECT_THROW(LidarSim(p, default_T_base_lidar()), config::ConfigError);

  LidarSim sim(LidarSimParams{}, default_T_base_lidar());
  ConeShape bad = ConeShape::fs_small(1.0, 1.0);
  bad.base_radius_m = -0.1;
  EXPECT_THROW(sim.set_cones(std::span<const ConeShape>(&bad, 1)), config::ConfigError);
  bad = ConeShape::fs_small(std::numeric_limits<double>::quiet_NaN(), 0.0);
  EXPECT_THROW(sim.set_cones(std::span<const ConeShape>(&bad, 1)), config::ConfigError);

  auto unknown = config::Reader::from_string("rpm: 600\nrange_noise_m: 0.02\n");
  EXPECT_THROW(load_lidar_sim_params(unknown), config::ConfigError);
  auto bad_mode = config::Reader::from_string("return_mode: first\n");
  EXPECT_THROW(load_lidar_sim_params(bad_mode), config::ConfigError);
  auto good = config::Reader::from_string("rpm: 1200\nreturn_mode: dual\ndual_beam_offset_deg: 0.1\nseed: 3\n");
  const LidarSimParams loaded = load_lidar_sim_params(good);
  EXPECT_EQ(loaded.return_mode, vlp::ReturnMode::dual);
  EXPECT_NEAR(loaded.dual_beam_offset_rad, 0.1 * kDeg, 1e-12);

  // A pose callback that returns garbage: the packets still come, with no returns in them.
  std::vector<GeneratedPacket> packets;
  const BasePoseFn broken = [](double) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation().x() = std::numeric_limits<double>::quiet_NaN();
    return T;
  };
  EXPECT_EQ(sim.generate(0.0, 0.01, broken, packets), 8u);
  const Decoded d = decode_all(packets);
  EXPECT_TRUE(d.points.empty());
  // Empty or reversed intervals give nothing.
  EXPECT_EQ(sim.generate(0.2, 0.1, standing_at(0, 0), packets), 0u);
  EXPECT_EQ(sim.generate(0.2, std::numeric_limits<double>::quiet_NaN(), standing_at(0, 0), packets), 0u);
}

}  // namespace
}  // namespace kart::sim
