#pragma once
// The VLP-16 data packet format (1206-byte UDP payload, port 2368) and its position packet (512 bytes, port 8308):
// constants, the laser geometry and firing timing, and the packet encoder used by the simulator and the tests.
// The decoder (vlp16_decoder.hpp) reads the same layout.
//
// Data packet: 12 blocks of 100 bytes = [flag 0xFFEE][azimuth, 0.01 deg][32 x (distance 2 mm units, reflectivity)],
// then a 4-byte timestamp (microseconds past the top of the hour), the return-mode byte and the product byte.
// All multi-byte fields are little-endian. Each block holds two firing sequences of the 16 lasers; the second
// sequence's azimuth is not sent and is interpolated. Distance 0 means no return.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace kart::lidar::vlp16 {

inline constexpr std::size_t kDataPacketBytes = 1206;
inline constexpr std::size_t kPositionPacketBytes = 512;
inline constexpr int kBlocksPerPacket = 12;
inline constexpr int kLasers = 16;
inline constexpr int kSequencesPerBlock = 2;
inline constexpr int kChannelsPerBlock = kLasers * kSequencesPerBlock;  // 32
inline constexpr std::uint16_t kBlockFlag = 0xEEFF;                    // bytes FF EE read little-endian
inline constexpr double kDistanceUnitM = 0.002;
inline constexpr double kFiringSequencePeriodUs = 55.296;  // one sequence of 16 lasers
inline constexpr double kLaserPeriodUs = 2.304;            // between consecutive lasers in a sequence
inline constexpr double kBlockPeriodUs = 110.592;          // two sequences
inline constexpr double kPacketPeriodUs = kBlocksPerPacket * kBlockPeriodUs;  // 1327.104 us, about 754 packets/s
inline constexpr std::uint8_t kProductVlp16 = 0x22;

enum class ReturnMode : std::uint8_t { strongest = 0x37, last = 0x38, dual = 0x39 };

/// Elevation of laser `laser` (firing order 0..15) in radians: -15, 1, -13, 3, ... 15 deg.
double elevation_rad(int laser);
/// Vertical offset of laser `laser`'s origin from the sensor's optical centre, metres (manual's correction table).
double vertical_offset_m(int laser);
/// Ring number (0 = lowest beam) of laser `laser` in firing order.
int ring_of_laser(int laser);
/// Firing time of (block, sequence, laser) relative to the packet's timestamp, microseconds:
/// t = 110.592 * block + 55.296 * sequence + 2.304 * laser.
constexpr double firing_offset_us(int block, int sequence, int laser) {
  return kBlockPeriodUs * block + kFiringSequencePeriodUs * sequence + kLaserPeriodUs * laser;
}

/// One return of one firing. distance_m 0 (or below 2 mm) encodes "no return".
struct Return {
  float distance_m = 0.f;
  std::uint8_t reflectivity = 0;
};

/// What one data packet carries, in the order it is sent. In dual mode the blocks come in pairs with the same
/// azimuth: block 2k holds the last returns, block 2k+1 the strongest (or second strongest) returns.
struct PacketContent {
  std::array<double, kBlocksPerPacket> azimuth_deg{};  ///< block azimuths, [0, 360)
  /// returns[block][channel]; channel = sequence * 16 + laser (firing order)
  std::array<std::array<Return, kChannelsPerBlock>, kBlocksPerPacket> returns{};
  std::uint32_t timestamp_us = 0;  ///< microseconds past the top of the hour, [0, 3.6e9)
  ReturnMode mode = ReturnMode::strongest;
  std::uint8_t product = kProductVlp16;
};

using DataPacket = std::array<std::uint8_t, kDataPacketBytes>;

/// Encodes a data packet. Distances are rounded to the 2 mm unit (saturating at 131.07 m), azimuths to 0.01 deg.
void encode(const PacketContent& content, DataPacket& out);
DataPacket encode(const PacketContent& content);

// --- Position packet (512 bytes, UDP port 8308) ---
inline constexpr std::size_t kPositionTimestampOffset = 198;  ///< uint32 LE, microseconds past the hour
inline constexpr std::size_t kPositionPpsOffset = 202;        ///< PPS status byte
inline constexpr std::size_t kPositionNmeaOffset = 206;       ///< NMEA sentence, ASCII, NUL padded
inline constexpr std::size_t kPositionNmeaMaxBytes = 128;
using PositionPacketBytes = std::array<std::uint8_t, kPositionPacketBytes>;

/// PPS status byte values (VLP-16 manual).
enum class PpsStatus : std::uint8_t { absent = 0, synchronizing = 1, locked = 2, error = 3 };

/// Encodes a position packet: timestamp, PPS status and an NMEA sentence (truncated to 128 bytes; empty: none).
PositionPacketBytes encode_position(std::uint32_t timestamp_us, std::uint8_t pps_status, std::span<const char> nmea);

}  // namespace kart::lidar::vlp16
