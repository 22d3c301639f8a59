#pragma once
// VLP-16 decoding: data packets (1206 bytes, strongest / last / dual return) into points in the lidar frame,
// and position packets (512 bytes) into timestamp, PPS state and the NMEA RMC sentence.
//
// Frames and angles. The lidar frame is x forward, y left, z up at the optical centre. Velodyne's azimuth is
// measured clockwise seen from above (the head spins clockwise, so azimuth grows with time), 0 = forward = +x,
// 90 deg = right = -y. A return at range r, elevation w, azimuth a is therefore
//   x = r cos(w) cos(a),   y = -r cos(w) sin(a),   z = r sin(w) + vertical_offset(laser).
//
// Azimuth interpolation. Only the first firing sequence of a block carries an azimuth. A firing at time t after
// the block's start has azimuth  a_block + step * t / 110.592 us, where step is the (modulo 360 deg) difference
// to the next block's azimuth; the last block, which has no next one, uses the previous steps (their mean over the
// packet: extrapolating from one 0.01 deg-quantised difference would add up to 0.008 deg). The result wraps into
// [0, 360). In dual mode the blocks come in pairs with the same azimuth and firing time; "next block" is then the
// next pair. A step larger than kMaxAzimuthStepCdeg (a head spinning faster than 25 Hz, or not spinning) cannot be
// real: the nearest plausible step of the packet is used instead, else the last one seen (counted).
//
// Bad packets (wrong size, a 64 KB datagram, a wrong block flag, an azimuth over 35999, a timestamp past the
// hour) are counted by reason in DecodeStats, logged at a limited rate and dropped. decode_data() never throws
// and, once `points` has capacity for one packet (kMaxPointsPerPacket), never allocates.
#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "kart/lidar/params.hpp"
#include "kart/lidar/vlp16_packet.hpp"

namespace kart::lidar {

/// Which return of a firing a point is. In dual mode `strongest` is the strongest return, or the second
/// strongest when the strongest is also the last; `both` is a firing whose last and strongest blocks hold the
/// same distance: one physical return, emitted once.
enum class ReturnType : std::uint8_t { strongest = 0, last = 1, both = 2 };
/// "strongest", "last" or "both" (the names used in the CSV `return` column).
std::string_view return_type_name(ReturnType type);

/// One return, decoded.
struct DecodedPoint {
  float x_m = 0.f;  ///< lidar frame
  float y_m = 0.f;
  float z_m = 0.f;
  float distance_m = 0.f;      ///< measured range
  float azimuth_deg = 0.f;     ///< interpolated azimuth of the firing, [0, 360), Velodyne convention
  float time_offset_us = 0.f;  ///< firing time after the packet's timestamp
  std::uint8_t intensity = 0;  ///< calibrated reflectivity
  std::uint8_t laser = 0;      ///< firing order 0..15
  std::uint8_t ring = 0;       ///< 0 = lowest beam
  std::uint8_t group = 0;      ///< firing group of the packet: block (single return) or block pair (dual)
  ReturnType return_type = ReturnType::strongest;
};

inline constexpr std::size_t kMaxPointsPerPacket = vlp16::kBlocksPerPacket * vlp16::kChannelsPerBlock;  // 384
/// Largest believable azimuth step between consecutive firing groups, 0.01 deg: 25 Hz (the VLP-16 spins at 5-20).
inline constexpr int kMaxAzimuthStepCdeg = 100;

/// Header facts of one accepted data packet.
struct PacketInfo {
  std::uint32_t timestamp_us = 0;  ///< microseconds past the hour, first firing of the packet
  vlp16::ReturnMode mode = vlp16::ReturnMode::strongest;
  std::uint8_t product = 0;        ///< the byte as sent (not trusted)
  int groups = 12;                 ///< firing groups: 12 (single return) or 6 (dual)
  /// Azimuth of each group's first firing, degrees [0, 360); entries [groups, 12) unused.
  std::array<float, vlp16::kBlocksPerPacket> group_azimuth_deg{};
  /// Acquisition time the packet covers, microseconds: 1327.104 (single) or 663.552 (dual).
  double duration_us = vlp16::kPacketPeriodUs;
};

/// Why a packet was dropped.
enum class BadPacket : std::uint8_t {
  truncated = 0,    ///< shorter than its format (1206 data, 512 position)
  oversize,         ///< longer than 1206 bytes (e.g. a 64 KB datagram)
  wrong_size,       ///< neither size (between 512 and 1206 is counted as truncated data)
  bad_flag,         ///< a block does not start with FF EE
  bad_azimuth,      ///< a block azimuth over 35999
  bad_timestamp,    ///< timestamp of 3.6e9 us or more (past the hour)
  count_
};
inline constexpr std::size_t kBadPacketReasons = static_cast<std::size_t>(BadPacket::count_);
std::string_view bad_packet_name(BadPacket reason);

struct DecodeStats {
  std::uint64_t data_packets = 0;      ///< data packets decoded
  std::uint64_t position_packets = 0;  ///< position packets parsed
  std::array<std::uint64_t, kBadPacketReasons> bad{};  ///< dropped packets, indexed by BadPacket
  std::uint64_t points = 0;                ///< points emitted
  std::uint64_t no_return = 0;             ///< channels with distance 0
  std::uint64_t out_of_range = 0;          ///< returns outside [min_range_m, max_range_m]
  std::uint64_t dual_identical = 0;        ///< dual pairs with equal distance, emitted once as `both`
  std::uint64_t product_mismatch = 0;      ///< packets whose product byte is not the configured model's
  std::uint8_t last_product_byte = 0;      ///< product byte of the last data packet
  bool product_byte_seen = false;          ///< a data packet was decoded (last_product_byte is valid)
  std::uint64_t return_mode_inferred = 0;  ///< unknown return-mode byte; mode inferred from the block azimuths
  std::uint64_t azimuth_step_fallbacks = 0;  ///< implausible azimuth steps replaced (see the header comment)
  std::uint64_t nmea_invalid = 0;          ///< position packets with an NMEA sentence that does not parse

  std::uint64_t bad_count(BadPacket reason) const { return bad[static_cast<std::size_t>(reason)]; }
  std::uint64_t bad_total() const;
};

/// The NMEA RMC sentence of a position packet, parsed.
struct RmcFix {
  bool valid = false;          ///< status 'A' (active) and a date/time that parse
  std::int64_t utc_ns = 0;     ///< date and time of the fix, ns since the Unix epoch (UTC)
  double latitude_deg = 0.0;   ///< north positive
  double longitude_deg = 0.0;  ///< east positive
};

struct PositionPacket {
  std::uint32_t timestamp_us = 0;  ///< microseconds past the hour, same clock as the data packets
  std::uint8_t pps_status = 0;     ///< see vlp16::PpsStatus
  bool has_nmea = false;           ///< an NMEA sentence is present (non-NUL bytes from offset 206)
  std::array<char, vlp16::kPositionNmeaMaxBytes + 1> nmea{};  ///< NUL-terminated sentence, CR/LF stripped
  bool has_rmc = false;            ///< the sentence is an RMC sentence ($GPRMC, $GNRMC ...) with a good checksum
  RmcFix rmc;
};

/// Parses an NMEA RMC sentence ("$GPRMC,hhmmss.ss,A,llll.ll,N,yyyyy.yy,E,...,ddmmyy,...*hh"). The checksum is
/// checked when present. Returns false when the text is not an RMC sentence or does not parse.
bool parse_rmc(std::string_view sentence, RmcFix& fix);

class Vlp16Decoder {
 public:
  /// Throws config::ConfigError for invalid params.
  explicit Vlp16Decoder(const LidarParams& params);

  /// Decodes one data packet, appending its returns to `points` in firing order (group, sequence, laser; in dual
  /// mode last before strongest). Returns false (and appends nothing) when the packet is dropped.
  bool decode_data(std::span<const std::uint8_t> payload, PacketInfo& info, std::vector<DecodedPoint>& points);
  /// Parses a 512-byte position packet. Returns false when dropped (wrong size).
  bool decode_position(std::span<const std::uint8_t> payload, PositionPacket& out);
  /// Counts and logs a packet rejected before decoding (e.g. by size at the receiver).
  void count_bad(BadPacket reason, std::size_t size_bytes);

  const DecodeStats& stats() const { return stats_; }
  const LidarParams& params() const { return params_; }

 private:
  bool reject(BadPacket reason, std::size_t size_bytes, int detail);
  LidarParams params_;
  DecodeStats stats_;
  float min_range_m_;
  float max_range_m_;
  double last_step_cdeg_ = 0.0;
  bool product_warned_ = false;
  bool mode_warned_ = false;
  std::array<float, vlp16::kLasers> cos_elev_{};
  std::array<float, vlp16::kLasers> sin_elev_{};
  std::array<float, vlp16::kLasers> offset_z_m_{};
  std::array<std::uint8_t, vlp16::kLasers> ring_{};
};

}  // namespace kart::lidar
