#pragma once
// Helpers shared by the lidar unit tests: where the reference captures are, temp dirs, file I/O, synthetic packets.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "kart/lidar/vlp16_packet.hpp"

namespace kart::lidar::test {

/// The VLP-16 captures folder: $KART_DATA_DIR/vlp16, else the build's default.
inline std::filesystem::path vlp16_dir() {
  const char* env = std::getenv("KART_DATA_DIR");
  const std::string base = (env && *env) ? env : KART_DATA_DIR_DEFAULT;
  return std::filesystem::path(base) / "vlp16";
}

/// Path of a capture, or an empty path when it is absent (the caller skips).
inline std::filesystem::path capture(const std::string& name) {
  auto p = vlp16_dir() / name;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

#define KART_REQUIRE_CAPTURE(var, name)                                                                  \
  const std::filesystem::path var = ::kart::lidar::test::capture(name);                                \
  if (var.empty()) GTEST_SKIP() << "reference capture " << name << " not found under "                  \
                                << ::kart::lidar::test::vlp16_dir() << " (set KART_DATA_DIR)"

inline std::vector<std::uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void write_file(const std::filesystem::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

/// A fresh directory under the system temp dir, removed when the object goes.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("kart_lidar_" + std::string(info ? info->name() : "test") + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Single-return packet content of a head at `rate_hz`: block b's azimuth is start + b * step, every channel
/// returns `distance_m` (reflectivity = laser index).
inline vlp16::PacketContent sweep_content(double start_az_deg, double rate_hz, std::uint32_t timestamp_us,
                                          float distance_m = 5.0f) {
  vlp16::PacketContent c;
  const double step_deg = 360.0 * rate_hz * vlp16::kBlockPeriodUs * 1e-6;
  for (int b = 0; b < vlp16::kBlocksPerPacket; ++b) {
    double a = start_az_deg + b * step_deg;
    while (a >= 360.0) a -= 360.0;
    c.azimuth_deg[static_cast<std::size_t>(b)] = a;
    for (int ch = 0; ch < vlp16::kChannelsPerBlock; ++ch)
      c.returns[static_cast<std::size_t>(b)][static_cast<std::size_t>(ch)] = {distance_m,
                                                                              static_cast<std::uint8_t>(ch % 16)};
  }
  c.timestamp_us = timestamp_us;
  return c;
}

inline std::vector<std::uint8_t> to_vector(const vlp16::DataPacket& p) { return {p.begin(), p.end()}; }

}  // namespace kart::lidar::test
