#include "kart/common/angles.hpp"
#include "kart/lidar/vlp16_packet.hpp"

#include <cmath>

#include "kart/common/check.hpp"

namespace kart::lidar::vlp16 {
namespace {


// VLP-16 user manual, laser firing order with elevation (deg) and vertical correction (mm). The correction is the
// height of the laser's origin above the optical centre: it is added to z. Lower beams start higher, so that the
// beams cross near the optical centre.
constexpr std::array<double, kLasers> kElevationDeg = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
constexpr std::array<double, kLasers> kVerticalOffsetMm = {11.2, -0.7, 9.7, -2.2, 8.1, -3.7, 6.6, -5.1,
                                                           5.1,  -6.6, 3.7, -8.1, 2.2, -9.7, 0.7, -11.2};

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}

}  // namespace

double elevation_rad(int laser) {
  KART_CHECK(laser >= 0 && laser < kLasers, "laser " << laser << " out of 0.." << kLasers - 1);
  return kElevationDeg[static_cast<std::size_t>(laser)] * kDegToRad;
}

double vertical_offset_m(int laser) {
  KART_CHECK(laser >= 0 && laser < kLasers, "laser " << laser << " out of 0.." << kLasers - 1);
  return kVerticalOffsetMm[static_cast<std::size_t>(laser)] * 1e-3;
}

int ring_of_laser(int laser) {
  KART_CHECK(laser >= 0 && laser < kLasers, "laser " << laser << " out of 0.." << kLasers - 1);
  // Even lasers are the lower half (-15, -13, ... -1 deg), odd ones the upper half (1, 3, ... 15 deg).
  return (laser % 2 == 0) ? laser / 2 : kLasers / 2 + laser / 2;
}

void encode(const PacketContent& content, DataPacket& out) {
  out.fill(0);
  for (int b = 0; b < kBlocksPerPacket; ++b) {
    std::uint8_t* block = out.data() + static_cast<std::size_t>(b) * 100;
    block[0] = 0xFF;
    block[1] = 0xEE;
    double az = std::fmod(content.azimuth_deg[static_cast<std::size_t>(b)], 360.0);
    if (az < 0.0) az += 360.0;
    long az_cdeg = std::lround(az * 100.0);
    if (az_cdeg >= 36000) az_cdeg -= 36000;
    put_u16(block + 2, static_cast<std::uint16_t>(az_cdeg));
    for (int c = 0; c < kChannelsPerBlock; ++c) {
      const Return& r = content.returns[static_cast<std::size_t>(b)][static_cast<std::size_t>(c)];
      double units = std::round(static_cast<double>(r.distance_m) / kDistanceUnitM);
      if (!(units > 0.0)) units = 0.0;  // also maps NaN to "no return"
      if (units > 65535.0) units = 65535.0;
      std::uint8_t* ch = block + 4 + static_cast<std::size_t>(c) * 3;
      put_u16(ch, static_cast<std::uint16_t>(units));
      ch[2] = r.reflectivity;
    }
  }
  std::uint8_t* tail = out.data() + 1200;
  const std::uint32_t ts = content.timestamp_us;
  tail[0] = static_cast<std::uint8_t>(ts & 0xFF);
  tail[1] = static_cast<std::uint8_t>((ts >> 8) & 0xFF);
  tail[2] = static_cast<std::uint8_t>((ts >> 16) & 0xFF);
  tail[3] = static_cast<std::uint8_t>((ts >> 24) & 0xFF);
  tail[4] = static_cast<std::uint8_t>(content.mode);
  tail[5] = content.product;
}

DataPacket encode(const PacketContent& content) {
  DataPacket out;
  encode(content, out);
  return out;
}

}  // namespace kart::lidar::vlp16

namespace kart::lidar::vlp16 {

PositionPacketBytes encode_position(std::uint32_t timestamp_us, std::uint8_t pps_status, std::span<const char> nmea) {
  PositionPacketBytes out{};
  std::uint8_t* ts = out.data() + kPositionTimestampOffset;
  ts[0] = static_cast<std::uint8_t>(timestamp_us & 0xFF);
  ts[1] = static_cast<std::uint8_t>((timestamp_us >> 8) & 0xFF);
  ts[2] = static_cast<std::uint8_t>((timestamp_us >> 16) & 0xFF);
  ts[3] = static_cast<std::uint8_t>((timestamp_us >> 24) & 0xFF);
  out[kPositionPpsOffset] = pps_status;
  const std::size_t n = nmea.size() < kPositionNmeaMaxBytes ? nmea.size() : kPositionNmeaMaxBytes;
  for (std::size_t i = 0; i < n; ++i) out[kPositionNmeaOffset + i] = static_cast<std::uint8_t>(nmea[i]);
  return out;
}

}  // namespace kart::lidar::vlp16
