// The LiDAR's mount from the ground (kart/perception/mount.hpp) on the simulator's own revolutions, and the
// pipeline's use of it when the configured mount is far off.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kart/common/vehicle.hpp"
#include "kart/lidar/params.hpp"
#include "kart/lidar/vlp16_decoder.hpp"
#include "kart/perception/mount.hpp"
#include "kart/perception/pipeline.hpp"
#include "kart/sim/lidar_sim.hpp"
#include "kart/sim/track.hpp"
#include "kart/sim/track_generator.hpp"
#include "kart/sim/world.hpp"

namespace kart::perception {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// One revolution of the simulated VLP-16 with its true mount, standing on the built-in track's start among its
// cones (points in the LiDAR frame).
PointCloud revolution(const Eigen::Isometry3d& true_mount, std::uint64_t seed, double t0_s = 0.0) {
  sim::LidarSimParams lp;
  lp.seed = seed;  // the default range noise (2 cm) and reflectivity noise
  sim::LidarSim lidar(lp, true_mount);
  const sim::Track track = sim::builtin_track();
  std::vector<sim::ConeShape> cones;
  for (const auto& c : track.cones) cones.push_back(sim::ConeShape::kart_tall(c.x_m, c.y_m));
  lidar.set_cones(cones);
  const Eigen::Isometry3d T_map_base = sim::base_pose_on_ground(track.start, sim::GroundSurface{});
  std::vector<sim::GeneratedPacket> packets;
  lidar.generate(t0_s, t0_s + lidar.revolution_period_s(), [&](double) { return T_map_base; }, packets);
  lidar::Vlp16Decoder decoder{lidar::LidarParams{}};
  PointCloud cloud;
  cloud.seq = static_cast<std::uint32_t>(seed);
  std::vector<lidar::DecodedPoint> pts;
  for (const auto& g : packets) {
    pts.clear();
    lidar::PacketInfo info;
    EXPECT_TRUE(decoder.decode_data(g.bytes, info, pts));
    for (const auto& p : pts) {
      PointXYZIRT q;
      q.x = p.x_m;
      q.y = p.y_m;
      q.z = p.z_m;
      q.intensity = p.intensity;
      q.ring = p.ring;
      cloud.points.push_back(q);
    }
  }
  return cloud;
}

std::vector<Eigen::Vector3f> xyz(const PointCloud& c) {
  std::vector<Eigen::Vector3f> v;
  for (const auto& q : c.points) v.emplace_back(q.x, q.y, q.z);
  return v;
}

TEST(Mount, RecoversATwoDegreePitchAndRollAndTheHeightFromTheGround) {
  const Eigen::Isometry3d configured = VehicleParams{}.T_base_lidar;  // 0.75 m up, level
  for (double sign : {1.0, -1.0}) {
    sim::MountError err;
    err.pitch_rad = sign * 2.0 * kDeg;
    err.roll_rad = 2.0 * kDeg;
    err.z_m = sign * 0.05;
    const Eigen::Isometry3d truth = err.true_mount(configured);
    const PointCloud cloud = revolution(truth, sign > 0 ? 3 : 4);
    const MountEstimate e = estimate_mount(xyz(cloud), configured);
    ASSERT_TRUE(e.found) << e.reason;
    const Eigen::Vector3d rpy = roll_pitch_yaw(truth.linear());
    EXPECT_NEAR(e.roll_rad, rpy.x(), 0.2 * kDeg);
    EXPECT_NEAR(e.pitch_rad, rpy.y(), 0.2 * kDeg);
    EXPECT_NEAR(e.height_m, truth.translation().z(), 0.02);
    EXPECT_NEAR(e.yaw_rad, 0.0, 1e-9);  // kept from the configuration
    // The corrected mount maps the ground to z = 0 in base and keeps x and y.
    EXPECT_NEAR(e.T_base_lidar.translation().x(), configured.translation().x(), 1e-12);
    const Eigen::Vector3d up = e.T_base_lidar.linear() * e.plane_lidar.head<3>();
    EXPECT_NEAR(up.z(), 1.0, 1e-9);
    std::printf("truth roll %.3f pitch %.3f height %.3f; estimate roll %.3f pitch %.3f height %.3f (%zu inliers, "
                "rms %.3f m)\n",
                rpy.x() / kDeg, rpy.y() / kDeg, truth.translation().z(), e.roll_rad / kDeg, e.pitch_rad / kDeg,
                e.height_m, e.inliers, e.rms_m);
  }
}

TEST(Mount, SaysWhyWhenThereIsNoGround) {
  std::vector<Eigen::Vector3f> wall;
  for (int i = 0; i < 2000; ++i) wall.emplace_back(3.0f, -5.0f + 0.005f * i, -0.5f + 0.0005f * i);  // a vertical wall
  const MountEstimate e = estimate_mount(wall, VehicleParams{}.T_base_lidar);
  EXPECT_FALSE(e.found);
  EXPECT_FALSE(e.reason.empty());
  EXPECT_FALSE(estimate_mount({}, VehicleParams{}.T_base_lidar).found);
}

TEST(Mount, FormatsTheVehicleFileLine) {
  const Eigen::Isometry3d T = Eigen::Translation3d(0.6, 0.0, 0.8) * Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(2.0 * kDeg, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(-1.5 * kDeg, Eigen::Vector3d::UnitX());
  EXPECT_EQ(format_T_base_lidar(T),
            "T_base_lidar: {x_m: 0.600, y_m: 0.000, z_m: 0.800, roll_deg: -1.50, pitch_deg: 2.00, yaw_deg: 0.00}");
}

// The configured mount far from the true one: the pipeline finds the ground anyway, takes the mount from it and
// builds grids in which the ground is not an obstacle.
TEST(Mount, ThePipelineFindsTheGroundWhenTheConfiguredMountIsFarOff) {
  const PerceptionParams params = load_perception_file(std::string(KART_SOURCE_DIR) + "/profiles/kart/perception.yaml");
  const Eigen::Isometry3d truth = VehicleParams{}.T_base_lidar;
  struct Case {
    const char* name;
    double dz_m, pitch_deg, roll_deg;
  };
  for (const Case c : {Case{"configured 0.5 m too low", -0.5, 0.0, 0.0}, Case{"configured 0.5 m too high", 0.5, 0.0, 0.0},
                       Case{"configured 1.5 m too high", 1.5, 0.0, 0.0},
                       Case{"configured pitched 8 deg", 0.0, 8.0, 0.0},
                       Case{"configured rolled 5 deg, 0.4 m low", -0.4, 0.0, 5.0}}) {
    SCOPED_TRACE(c.name);
    sim::MountError off;
    off.z_m = c.dz_m;
    off.pitch_rad = c.pitch_deg * kDeg;
    off.roll_rad = c.roll_deg * kDeg;
    const Eigen::Isometry3d configured = off.true_mount(truth);
    Pipeline pipe(params, configured);
    CostGrid grid;
    FrameStats stats;
    FrameStats nominal_stats;
    Pipeline nominal(params, truth);
    CostGrid nominal_grid;
    for (int k = 0; k < 6; ++k) {
      const PointCloud cloud = revolution(truth, 10 + k, 0.1 * k);
      pipe.process(cloud, grid, stats);
      nominal.process(cloud, nominal_grid, nominal_stats);
    }
    // A height far off needs the search; a tilt within the plane fit's tolerance is the plane the fit finds
    // (reported once it has lasted, see GroundParams::mount_tilt_frames), either way the ground is found.
    if (c.dz_m != 0.0) {
      EXPECT_TRUE(stats.mount_from_ground);
      EXPECT_TRUE(pipe.mount_from_ground());
      EXPECT_NEAR(pipe.T_base_lidar().translation().z(), 0.75, 0.03);
    }
    EXPECT_EQ(grid.quality, GridQuality::ok) << stats.reason;
    EXPECT_TRUE(stats.plane_found);
    EXPECT_NEAR(stats.lidar_height_m, 0.75, 0.03);
    // The ground is ground: as many obstacle points as with the true mount, give or take a tenth.
    EXPECT_NEAR(static_cast<double>(stats.obstacle_points), static_cast<double>(nominal_stats.obstacle_points),
                0.1 * static_cast<double>(nominal_stats.obstacle_points));
    EXPECT_FALSE(nominal_stats.mount_from_ground);
  }
}

}  // namespace
}  // namespace kart::perception
