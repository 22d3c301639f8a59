// `kart calibrate lidar` as a user runs it: on a recording the simulator made with a LiDAR mounted off the
// configured pose (a real `kart sim` writing a pcap in real time, nothing else running), and on the shared real
// VLP-16 recordings.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>

#include "process.hpp"

namespace {
using namespace std::chrono_literals;

struct Mount {
  double x, y, z, roll, pitch, yaw;
};

// The last `T_base_lidar: {...}` line of the output.
bool parse_mount(const std::string& out, Mount& m) {
  const std::regex re(
      R"(T_base_lidar: \{x_m: (-?[0-9.]+), y_m: (-?[0-9.]+), z_m: (-?[0-9.]+), roll_deg: (-?[0-9.]+), )"
      R"(pitch_deg: (-?[0-9.]+), yaw_deg: (-?[0-9.]+)\})");
  bool found = false;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), re); it != std::sregex_iterator(); ++it) {
    const auto& g = *it;
    m = {std::stod(g[1]), std::stod(g[2]), std::stod(g[3]), std::stod(g[4]), std::stod(g[5]), std::stod(g[6])};
    found = true;
  }
  return found;
}

class CalibrateLidar : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
    dir_ = kart::test::temp_dir("calibrate");
  }
  std::string dir_;
};

TEST_F(CalibrateLidar, RecoversTheMountOfASimulatedRecording) {
  struct Case {
    double pitch_deg, roll_deg, dz_m;
  };
  int port = 46110;
  for (const Case c : {Case{2.0, 2.0, 0.04}, Case{-2.0, -2.0, -0.03}}) {
    SCOPED_TRACE("pitch " + std::to_string(c.pitch_deg) + " roll " + std::to_string(c.roll_deg));
    const std::string pcap = dir_ + "/mount.pcap";
    // Real time, 1.2 s of the kart standing at the start: 11 revolutions. No stack: the packets go to a port
    // nobody reads, the CAN socket binds a port of its own.
    const auto sim = kart::test::run(
        {kart::test::kart_bin(), "sim", "--max-sim-time-s", "1.2", "--pcap", pcap, "--lidar-to",
         "127.0.0.1:" + std::to_string(port), "--can-bind", "127.0.0.1:" + std::to_string(port + 1), "--set",
         "sim.mount.pitch_deg=" + std::to_string(c.pitch_deg), "--set", "sim.mount.roll_deg=" + std::to_string(c.roll_deg),
         "--set", "sim.mount.z_m=" + std::to_string(c.dz_m)},
        60s);
    port += 2;
    ASSERT_EQ(sim.exit_code, 4) << sim.err;  // the sim-time limit: nothing drove
    const auto cal = kart::test::run({kart::test::kart_bin(), "calibrate", "lidar", pcap}, 60s);
    ASSERT_EQ(cal.exit_code, 0) << cal.out << cal.err;
    Mount m{};
    ASSERT_TRUE(parse_mount(cal.out, m)) << cal.out;
    EXPECT_NEAR(m.pitch, c.pitch_deg, 0.2) << cal.out;
    EXPECT_NEAR(m.roll, c.roll_deg, 0.2) << cal.out;
    EXPECT_NEAR(m.z, 0.75 + c.dz_m, 0.02) << cal.out;
    EXPECT_NEAR(m.x, 0.6, 1e-9);  // kept: the ground cannot tell them
    EXPECT_NEAR(m.yaw, 0.0, 1e-9);
  }
}

// Live: `kart sim` in real time sends its packets to a loopback port, `kart calibrate lidar --live` reads them there
// (a lidar file naming that port), as it would read the sensor on the kart.
TEST_F(CalibrateLidar, MeasuresTheMountLiveFromTheSensorsPackets) {
  const int port = 46130;
  const std::string lidar_yaml = dir_ + "/lidar.yaml";
  {
    std::FILE* f = std::fopen(lidar_yaml.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f, "lidar:\n  udp:\n    address: 127.0.0.1\n    port: %d\n    position_port: 0\n", port);
    std::fclose(f);
  }
  kart::test::Process cal({kart::test::kart_bin(), "calibrate", "lidar", "--live", "--lidar-config", lidar_yaml,
                           "--revolutions", "8", "--timeout", "30"});
  // The sim starts once the receiver is bound (calibrate says so).
  ASSERT_TRUE(cal.wait_for_text("listening on 127.0.0.1:" + std::to_string(port), 30s)) << cal.err_text();
  const auto sim = kart::test::run(
      {kart::test::kart_bin(), "sim", "--max-sim-time-s", "1.5", "--lidar-to", "127.0.0.1:" + std::to_string(port),
       "--can-bind", "127.0.0.1:" + std::to_string(port + 1), "--set", "sim.mount.pitch_deg=-1.5", "--set",
       "sim.mount.roll_deg=1.0"},
      60s);
  ASSERT_EQ(sim.exit_code, 4) << sim.err;
  const auto code = cal.wait(60s);
  ASSERT_TRUE(code.has_value());
  std::string out;
  for (const auto& l : cal.out_lines()) out += l + "\n";
  ASSERT_EQ(*code, 0) << out << cal.err_text();
  Mount m{};
  ASSERT_TRUE(parse_mount(out, m)) << out;
  EXPECT_NEAR(m.pitch, -1.5, 0.2) << out;
  EXPECT_NEAR(m.roll, 1.0, 0.2) << out;
  EXPECT_NEAR(m.z, 0.75, 0.02) << out;
}

TEST_F(CalibrateLidar, PrintsAPlaneForTheSharedRealRecordings) {
  const std::string data = kart::test::data_dir();
  if (data.empty()) GTEST_SKIP() << "no shared data (KART_DATA_DIR)";
  struct Case {
    const char* file;
    double min_height_m, max_height_m;
  };
  // einride-recording.bin: the sensor stands on a surface indoors (its two lowest beams return nothing within
  // 0.3 m): at most 0.067 m above it. The pcaps hold less than a turn each; what they show is reported, within
  // the bounds of a LiDAR on a vehicle.
  for (const Case c : {Case{"einride-recording.bin", 0.0, 0.12}, Case{"velodyne-vlp16-2014.pcap", 0.02, 4.0},
                       Case{"velodyne-vlp16-2018.pcap", 0.02, 4.0}}) {
    SCOPED_TRACE(c.file);
    const std::string path = data + "/vlp16/" + c.file;
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    const auto cal = kart::test::run({kart::test::kart_bin(), "calibrate", "lidar", path, "--quiet"}, 60s);
    ASSERT_EQ(cal.exit_code, 0) << cal.out << cal.err;
    Mount m{};
    ASSERT_TRUE(parse_mount(cal.out, m)) << cal.out;
    EXPECT_GE(m.z, c.min_height_m);
    EXPECT_LE(m.z, c.max_height_m);
    EXPECT_LE(std::abs(m.roll), 15.0);
    EXPECT_LE(std::abs(m.pitch), 15.0);
    std::printf("%s:\n%s", c.file, cal.out.c_str());
  }
}

TEST_F(CalibrateLidar, BadInputGetsAClearError) {
  auto r = kart::test::run({kart::test::kart_bin(), "calibrate", "lidar"}, 30s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("give a recording (INPUT) or --live"), std::string::npos) << r.err;
  r = kart::test::run({kart::test::kart_bin(), "calibrate", "lidar", dir_ + "/none.pcap"}, 30s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no such file"), std::string::npos) << r.err;
  r = kart::test::run({kart::test::kart_bin(), "calibrate", "lidar", "--live", "--timeout", "0.5",
                       "--lidar-config", dir_ + "/lidar.yaml"},
                      30s);
  EXPECT_EQ(r.exit_code, 1);  // the lidar file does not exist
  {
    std::FILE* f = std::fopen((dir_ + "/junk.bin").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fputs("not a capture", f);
    std::fclose(f);
  }
  r = kart::test::run({kart::test::kart_bin(), "calibrate", "lidar", dir_ + "/junk.bin"}, 30s);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(r.err.empty() && r.out.find("no complete revolution") == std::string::npos) << r.out << r.err;
}

}  // namespace
