// Perception on real VLP-16 captures (../shared/data/vlp16) through the lidar module's decoder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "kart/lidar/params.hpp"
#include "kart/lidar/revolution.hpp"
#include "kart/lidar/sources.hpp"
#include "kart/perception/pipeline.hpp"

namespace kart::perception {
namespace {

std::string data_dir() {
  const char* env = std::getenv("KART_DATA_DIR");
  return env && *env ? env : KART_DATA_DIR_DEFAULT;
}

// The first complete revolution of a raw payload file or pcap capture (false when there is none).
bool first_revolution(const std::string& path, PointCloud& cloud) {
  lidar::RevolutionBuilder builder{lidar::LidarParams{}};
  auto feed = [&](const lidar::Datagram& d, std::int64_t host_ns) {
    return d.size_bytes == d.payload.size() && builder.add_packet(d.payload, host_ns, cloud) &&
           builder.last_info().complete;
  };
  if (lidar::is_pcap_file(path)) {
    lidar::PcapReader reader(path);
    while (auto d = reader.next())
      if (feed(*d, d->host_receive_ns)) return true;
  } else {
    lidar::RawPayloadReader reader(path);
    std::int64_t n = 0;
    while (auto d = reader.next())
      if (feed(*d, n++ * 1327104)) return true;
  }
  return false;
}

TEST(PerceptionRealCapture, EinrideRecordingFindsAPlausibleGroundPlane) {
  const std::string path = data_dir() + "/vlp16/einride-recording.bin";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "capture not found: " << path << " (set KART_DATA_DIR)";
  PointCloud cloud;
  ASSERT_TRUE(first_revolution(path, cloud));
  ASSERT_GT(cloud.points.size(), 10000u);
  // The recording (indoor, walls at 1-12 m) was made with the VLP-16 standing on a surface: its two lowest beams
  // (-15 and -13 deg) return nothing, i.e. they meet that surface inside the 0.3 m minimum range, so the surface
  // is at most 0.3 * sin(13 deg) = 0.067 m below the optical centre, and the -1 deg ring meets it all round at
  // 1-3 m. Base is put at the sensor's origin (no kart here: no self box); the rest is the shipped config.
  PerceptionParams p = load_perception_file(std::string(KART_SOURCE_DIR) + "/profiles/kart/perception.yaml");
  p.roi.self_x_min_m = p.roi.self_x_max_m = 0.0;
  p.roi.self_y_half_m = 0.0;
  for (Mode mode : {Mode::paper, Mode::fast}) {
    p.mode = mode;
    Pipeline pipe(p, Eigen::Isometry3d::Identity());
    CostGrid grid;
    FrameStats stats;
    const bool ok = pipe.process(cloud, grid, stats);
    SCOPED_TRACE(std::string(to_string(mode)) + ": " + stats.reason);
    EXPECT_TRUE(ok);
    EXPECT_TRUE(stats.plane_found);
    EXPECT_EQ(grid.quality, GridQuality::ok);
    EXPECT_GE(stats.lidar_height_m, -0.01);
    EXPECT_LE(stats.lidar_height_m, 0.07);
    EXPECT_LT(stats.plane_tilt_rad, 10.0 * 3.14159265358979323846 / 180.0);
    EXPECT_GT(stats.ground_points, 1000u);
    EXPECT_GT(stats.obstacle_points, 100u);
    std::printf("%s: %zu points, %zu ground, %zu obstacles, lidar %.3f m above the plane, tilt %.2f deg\n",
                to_string(mode), cloud.points.size(), stats.ground_points, stats.obstacle_points, stats.lidar_height_m,
                stats.plane_tilt_rad * 180.0 / 3.14159265358979323846);
  }
}

}  // namespace
}  // namespace kart::perception
