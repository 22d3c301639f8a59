// Perception parameters (strict loading) and the offline cloud readers.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "kart/perception/cloud_io.hpp"
#include "kart/perception/costmap_image.hpp"
#include "kart/perception/params.hpp"

namespace kart::perception {
namespace {

std::string tmp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("kart_perception_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(PerceptionParams, ShippedProfileLoadsAndMatchesTheDocumentedDefaults) {
  const PerceptionParams p = load_perception_file(std::string(KART_SOURCE_DIR) + "/profiles/kart/perception.yaml");
  const PerceptionParams d;
  EXPECT_EQ(p.mode, Mode::fast);
  EXPECT_EQ(p.rows(), 401);  // 40.1 m x 20.1 m at 0.1 m: odd counts put the LiDAR in the centre cell
  EXPECT_EQ(p.cols(), 201);
  EXPECT_DOUBLE_EQ(p.ground.distance_threshold_m, d.ground.distance_threshold_m);
  EXPECT_NEAR(p.ground.axis_tolerance_rad, d.ground.axis_tolerance_rad, 1e-12);
  EXPECT_DOUBLE_EQ(p.blur.sigma_m, d.blur.sigma_m);
  EXPECT_EQ(p.blur.auto_tune, d.blur.auto_tune);
  EXPECT_EQ(p.max_input_points, d.max_input_points);
  EXPECT_NE(describe(p).find("mode: fast"), std::string::npos);
}

// --mode paper: none of perception's additions; --with puts back the ones it names; fast has them all.
TEST(PerceptionParams, PaperModeUsesOnlyTheAdditionsItNames) {
  using method::Addition;
  PerceptionParams p;
  p.apply(method::parse("paper", ""));
  for (Addition a : {Addition::fast_ground, Addition::tuned_blur, Addition::cone_normalise, Addition::cone_links,
                     Addition::valley, Addition::blind_zone_memory})
    EXPECT_FALSE(p.uses(a)) << method::name(a);
  EXPECT_NE(describe(p).find("additions in use: none (the paper's pipeline)"), std::string::npos) << describe(p);
  p.apply(method::parse("paper", "blind-zone-memory,tuned-blur"));
  EXPECT_TRUE(p.uses(Addition::blind_zone_memory));
  EXPECT_TRUE(p.uses(Addition::tuned_blur));
  EXPECT_FALSE(p.uses(Addition::fast_ground));
  EXPECT_NE(describe(p).find("additions in use: tuned-blur, blind-zone-memory"), std::string::npos) << describe(p);
  p.apply(method::parse("fast", ""));
  EXPECT_TRUE(p.uses(Addition::fast_ground));
  EXPECT_TRUE(p.uses(Addition::cone_links));
}

TEST(PerceptionParams, InlineConfigOverridesAndConvertsDegrees) {
  config::Reader r = config::Reader::from_string(
      "mode: paper\nground: {axis_tolerance_deg: 5.0, max_iterations: 50}\ngrid: {length_m: 40, width_m: 30}\n");
  const PerceptionParams p = load_perception(r);
  EXPECT_EQ(p.mode, Mode::paper);
  EXPECT_NEAR(p.ground.axis_tolerance_rad, 5.0 * 3.14159265358979323846 / 180.0, 1e-12);
  EXPECT_EQ(p.ground.max_iterations, 50);
  EXPECT_EQ(p.rows(), 400);
  EXPECT_EQ(p.cols(), 300);
}

TEST(PerceptionParams, UnknownKeyIsRejectedNamingIt) {
  config::Reader r = config::Reader::from_string("grid: {resolution_m: 0.1, resolutoin_m: 0.2}\n");
  try {
    load_perception(r);
    FAIL() << "expected ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("resolutoin_m"), std::string::npos) << e.what();
  }
}

TEST(PerceptionParams, OutOfRangeValuesAreRejected) {
  for (const char* text : {"grid: {resolution_m: -0.1}", "grid: {length_m: 20.05}", "mode: slow",
                           "blur: {width_gain: 0.6}", "ground: {axis_tolerance_deg: 60}",
                           "grid: {length_m: 1000, resolution_m: 0.1}", "blur: {sigma_m: 0.1}",
                           "ground: {distance_threshold_m: 0}"}) {
    config::Reader r = config::Reader::from_string(text);
    EXPECT_THROW(load_perception(r), config::ConfigError) << text;
  }
}

TEST(PerceptionCloudIo, DecodedCsvPicksTheFirstFullRevolution) {
  const std::string path = tmp_path("rev.csv");
  {
    std::ofstream out(path);
    out << "revolution,x,y,z,intensity,ring,azimuth_deg,time_s,return\n";
    for (int a = 300; a < 360; ++a) out << "0,1,0,0,5,0," << a << ",-0.01,0\n";  // partial
    for (int a = 0; a < 360; ++a) out << "1," << 2 + a * 0.001 << ",0.5,-0.5,7,3," << a + 0.5 << ",-0.05,strongest\n";
    for (int a = 0; a < 360; ++a) out << "2,3,0,0,9,1," << a << ",-0.05,0\n";
  }
  PointCloud c = read_decoded_csv(path);
  EXPECT_EQ(c.seq, 1u);
  ASSERT_EQ(c.points.size(), 360u);
  EXPECT_FLOAT_EQ(c.points[0].x, 2.f);
  EXPECT_FLOAT_EQ(c.points[0].z, -0.5f);
  EXPECT_EQ(c.points[0].ring, 3);
  EXPECT_EQ(read_decoded_csv(path, 2).seq, 2u);
  EXPECT_THROW(read_decoded_csv(path, 7), CloudFileError);
  std::filesystem::remove(path);
}

TEST(PerceptionCloudIo, MalformedCsvIsRejectedWithTheLine) {
  const std::string path = tmp_path("bad.csv");
  {
    std::ofstream out(path);
    out << "revolution,x,y,z,intensity,ring,azimuth_deg,time_s,return\n0,1,2\n";
  }
  try {
    read_decoded_csv(path);
    FAIL();
  } catch (const CloudFileError& e) {
    EXPECT_NE(std::string(e.what()).find(":2:"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW(read_decoded_csv(tmp_path("missing.csv")), CloudFileError);
}

TEST(PerceptionCloudIo, AsciiPcdIsRead) {
  const std::string path = tmp_path("c.pcd");
  {
    std::ofstream out(path);
    out << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
           "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3 4\n5 6 7 8\n";
  }
  const PointCloud c = read_pcd(path);
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_FLOAT_EQ(c.points[1].y, 6.f);
  EXPECT_FLOAT_EQ(c.points[1].intensity, 8.f);
  std::filesystem::remove(path);
  EXPECT_THROW(read_pcd(tmp_path("missing.pcd")), CloudFileError);
}

TEST(PerceptionCostmapImage, WritesAPngAndRejectsAMalformedGrid) {
  CostGrid g;
  g.rows = 10;
  g.cols = 8;
  g.cost.assign(80, 0);
  g.at(9, 0) = 100;
  const std::string path = tmp_path("g.png");
  write_costmap_image(g, path, ImageOptions{2, true});
  write_costmap_image(g, path);
  EXPECT_GT(std::filesystem::file_size(path), 50u);
  std::filesystem::remove(path);
  g.cost.resize(3);
  EXPECT_THROW(write_costmap_image(g, path), std::runtime_error);
}

}  // namespace
}  // namespace kart::perception
