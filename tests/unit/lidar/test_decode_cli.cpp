// `kart decode` run as a process (path from KART_BIN): CSV and PCD outputs and a user error.
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "lidar_test_util.hpp"

namespace kart::lidar {
namespace {

using test::TempDir;

struct RunResult {
  int exit_code = -1;
  std::string output;
};

RunResult run(const std::string& args) {
  RunResult r;
  const std::string cmd = "\"" + std::string(std::getenv("KART_BIN")) + "\" " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

#define KART_REQUIRE_BIN()                                                               \
  if (!std::getenv("KART_BIN") || !std::filesystem::exists(std::getenv("KART_BIN")))     \
  GTEST_SKIP() << "KART_BIN is not set to the kart program"

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) f.push_back(item);
  return f;
}

// Checks every row of a decode CSV; returns the number of rows.
std::size_t check_csv(const std::filesystem::path& path, double max_range_m) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "revolution,x,y,z,intensity,ring,azimuth_deg,time_s,return");
  std::size_t rows = 0;
  long prev_rev = 0;
  while (std::getline(in, line)) {
    const auto f = split(line);
    if (f.size() != 9u) {
      ADD_FAILURE() << "row " << rows << ": " << line;
      break;
    }
    const long rev = std::stol(f[0]);
    const double x = std::stod(f[1]), y = std::stod(f[2]), z = std::stod(f[3]);
    const double range = std::sqrt(x * x + y * y + z * z);
    const int ring = std::stoi(f[5]);
    const double az = std::stod(f[6]), t = std::stod(f[7]);
    EXPECT_GE(rev, prev_rev);
    prev_rev = rev;
    EXPECT_GT(range, 0.28) << line;
    EXPECT_LT(range, max_range_m + 0.02) << line;
    EXPECT_GE(std::stod(f[4]), 0.0);
    EXPECT_LE(std::stod(f[4]), 255.0);
    EXPECT_GE(ring, 0);
    EXPECT_LE(ring, 15);
    EXPECT_GE(az, 0.0);
    EXPECT_LT(az, 360.0);
    EXPECT_LE(t, 0.0);
    EXPECT_GT(t, -0.2);
    EXPECT_EQ(f[8], "strongest");
    // The azimuth column agrees with the point (Velodyne: clockwise from +x) where the point is not too close.
    if (std::hypot(x, y) > 1.0) {
      EXPECT_LT(std::fabs(std::remainder(std::atan2(-y, x) * 180.0 / 3.14159265358979323846 - az, 360.0)), 0.02);
    }
    if (::testing::Test::HasFailure()) break;
    ++rows;
  }
  return rows;
}

TEST(DecodeCommandTest, WritesCsvFromEncoderMadePackets) {
  KART_REQUIRE_BIN();
  TempDir tmp;
  std::vector<std::uint8_t> bytes;
  for (int k = 0; k < 200; ++k) {  // about 2.6 turns at 10 Hz
    const auto p = vlp16::encode(test::sweep_content(std::fmod(4.7775 * k, 360.0), 10.0, 1000u + 1327u * k, 7.0f));
    bytes.insert(bytes.end(), p.begin(), p.end());
  }
  test::write_file(tmp.path() / "synthetic.bin", bytes);
  const auto csv = tmp.path() / "out.csv";
  const RunResult r = run("decode " + (tmp.path() / "synthetic.bin").string() + " --output " + csv.string() +
                          " --per-revolution " + (tmp.path() / "revs").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("packets: 200 data"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("points: 76800"), std::string::npos) << r.output;
  EXPECT_EQ(check_csv(csv, 100.0), 200u * 384);
  EXPECT_TRUE(std::filesystem::exists(tmp.path() / "revs" / "rev_000000.csv"));
}

TEST(DecodeCommandTest, DecodesTheRecordingToCsvAndPcd) {
  KART_REQUIRE_BIN();
  KART_REQUIRE_CAPTURE(path, "einride-recording.bin");
  TempDir tmp;
  const auto csv = tmp.path() / "rec.csv";
  RunResult r = run("decode " + path.string() + " --output " + csv.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("packets: 1000 data, 0 position, 0 bad"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("product byte: 0x22"), std::string::npos) << r.output;
  EXPECT_EQ(check_csv(csv, 15.0), 203034u);  // indoor: every return within 15 m

  const auto pcd = tmp.path() / "rec.pcd";
  r = run("decode " + path.string() + " --output " + pcd.string() + " --complete-only --cut-azimuth-deg 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("12 complete, 0 partial"), std::string::npos) << r.output;
  std::ifstream in(pcd, std::ios::binary);
  std::string line, header;
  std::size_t points = 0;
  while (std::getline(in, line)) {
    header += line + "\n";
    if (line.rfind("POINTS ", 0) == 0) points = std::stoul(line.substr(7));
    if (line == "DATA binary") break;
  }
  EXPECT_NE(header.find("FIELDS x y z intensity ring time"), std::string::npos) << header;
  EXPECT_GT(points, 12u * 15245);
  EXPECT_LT(points, 12u * 15365 + 1);
  const auto body_start = static_cast<std::uintmax_t>(in.tellg());
  EXPECT_EQ(std::filesystem::file_size(pcd) - body_start, points * 22);
}

TEST(DecodeCommandTest, UserErrorsExitWithOneLine) {
  KART_REQUIRE_BIN();
  TempDir tmp;
  RunResult r = run("decode " + (tmp.path() / "absent.pcap").string() + " --output " +
                    (tmp.path() / "x.csv").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no such file"), std::string::npos) << r.output;
  test::write_file(tmp.path() / "in.bin", std::vector<std::uint8_t>(1206, 0));
  r = run("decode " + (tmp.path() / "in.bin").string() + " --output " + (tmp.path() / "x.txt").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(".csv or .pcd"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace kart::lidar
