#include "kart/common/angles.hpp"
#include "kart/lidar/vlp16_decoder.hpp"

#include <cmath>
#include <cstring>

#include "kart/common/log.hpp"

namespace kart::lidar {
namespace {

constexpr double kCdegToRad = kPi / 18000.0;
constexpr int kFullTurnCdeg = 36000;
constexpr std::uint32_t kHourUs = 3600u * 1000000u;

inline std::uint16_t u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
inline std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's algorithm).
std::int64_t days_from_civil(int y, int m, int d) {
  y -= m <= 2 ? 1 : 0;
  const int era = (y >= 0 ? y : y - 399) / 400;
  const int yoe = y - era * 400;
  const int doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return static_cast<std::int64_t>(era) * 146097 + doe - 719468;
}

// Splits an NMEA sentence body on commas; at most `max` fields.
int split_fields(std::string_view body, std::string_view* fields, int max) {
  int n = 0;
  std::size_t start = 0;
  while (n < max) {
    const std::size_t comma = body.find(',', start);
    fields[n++] = body.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return n;
}

bool parse_digits(std::string_view s, std::size_t pos, std::size_t count, int& value) {
  if (pos + count > s.size()) return false;
  value = 0;
  for (std::size_t i = pos; i < pos + count; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    value = value * 10 + (s[i] - '0');
  }
  return true;
}

// Parses a decimal number like "4916.45" without locale or allocation; false when malformed.
bool parse_decimal(std::string_view s, double& value) {
  if (s.empty()) return false;
  double v = 0.0;
  double scale = 0.0;
  bool digits = false;
  for (char c : s) {
    if (c >= '0' && c <= '9') {
      digits = true;
      if (scale == 0.0) {
        v = v * 10.0 + (c - '0');
      } else {
        v += (c - '0') * scale;
        scale *= 0.1;
      }
    } else if (c == '.' && scale == 0.0) {
      scale = 0.1;
    } else {
      return false;
    }
  }
  value = v;
  return digits;
}

// NMEA ddmm.mmmm (or dddmm.mmmm) into degrees.
bool parse_nmea_angle(std::string_view s, std::string_view hemisphere, char negative, double& deg) {
  double v = 0.0;
  if (!parse_decimal(s, v) || hemisphere.size() != 1) return false;
  const double whole = std::floor(v / 100.0);
  const double minutes = v - whole * 100.0;
  if (minutes >= 60.0) return false;
  deg = whole + minutes / 60.0;
  if (hemisphere[0] == negative) deg = -deg;
  return true;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

std::string_view return_type_name(ReturnType type) {
  switch (type) {
    case ReturnType::strongest: return "strongest";
    case ReturnType::last: return "last";
    case ReturnType::both: return "both";
  }
  return "?";
}

std::string_view bad_packet_name(BadPacket reason) {
  switch (reason) {
    case BadPacket::truncated: return "truncated";
    case BadPacket::oversize: return "oversize";
    case BadPacket::wrong_size: return "wrong_size";
    case BadPacket::bad_flag: return "bad_flag";
    case BadPacket::bad_azimuth: return "bad_azimuth";
    case BadPacket::bad_timestamp: return "bad_timestamp";
    case BadPacket::count_: break;
  }
  return "?";
}

std::uint64_t DecodeStats::bad_total() const {
  std::uint64_t n = 0;
  for (auto v : bad) n += v;
  return n;
}

bool parse_rmc(std::string_view sentence, RmcFix& fix) {
  fix = RmcFix{};
  while (!sentence.empty() && (sentence.back() == '\r' || sentence.back() == '\n')) sentence.remove_suffix(1);
  if (sentence.size() < 7 || sentence[0] != '$') return false;
  std::string_view body = sentence.substr(1);
  const std::size_t star = body.find('*');
  if (star != std::string_view::npos) {
    if (star + 3 != body.size()) return false;
    const int hi = hex_value(body[star + 1]);
    const int lo = hex_value(body[star + 2]);
    if (hi < 0 || lo < 0) return false;
    unsigned sum = 0;
    for (std::size_t i = 0; i < star; ++i) sum ^= static_cast<unsigned char>(body[i]);
    if (sum != static_cast<unsigned>(hi * 16 + lo)) return false;
    body = body.substr(0, star);
  }
  // Talker (GP, GN, GL, ...) then "RMC".
  if (body.size() < 5 || body.substr(2, 3) != "RMC") return false;
  std::string_view f[14];
  const int n = split_fields(body, f, 14);
  // 0 talker+RMC, 1 time, 2 status, 3 lat, 4 N/S, 5 lon, 6 E/W, 7 speed, 8 course, 9 date
  if (n < 10) return false;
  int hh = 0, mm = 0, ss = 0, dd = 0, mo = 0, yy = 0;
  if (!parse_digits(f[1], 0, 2, hh) || !parse_digits(f[1], 2, 2, mm) || !parse_digits(f[1], 4, 2, ss)) return false;
  double frac_s = 0.0;
  if (f[1].size() > 6) {
    if (f[1][6] != '.') return false;
    double v = 0.0;
    if (!parse_decimal(f[1].substr(6), v)) return false;
    frac_s = v;
  }
  if (!parse_digits(f[9], 0, 2, dd) || !parse_digits(f[9], 2, 2, mo) || !parse_digits(f[9], 4, 2, yy) ||
      f[9].size() != 6)
    return false;
  if (hh > 23 || mm > 59 || ss > 60 || dd < 1 || dd > 31 || mo < 1 || mo > 12) return false;
  const int year = yy < 80 ? 2000 + yy : 1900 + yy;
  const std::int64_t days = days_from_civil(year, mo, dd);
  fix.utc_ns = ((days * 86400 + hh * 3600 + mm * 60 + ss) * 1000000000LL) +
               static_cast<std::int64_t>(std::llround(frac_s * 1e9));
  if (!f[3].empty() && !parse_nmea_angle(f[3], f[4], 'S', fix.latitude_deg)) return false;
  if (!f[5].empty() && !parse_nmea_angle(f[5], f[6], 'W', fix.longitude_deg)) return false;
  fix.valid = f[2] == "A";
  return true;
}

Vlp16Decoder::Vlp16Decoder(const LidarParams& params)
    : params_(params),
      min_range_m_(static_cast<float>(params.min_range_m)),
      max_range_m_(static_cast<float>(params.max_range_m)) {
  params_.validate();
  for (int l = 0; l < vlp16::kLasers; ++l) {
    const double w = vlp16::elevation_rad(l);
    cos_elev_[static_cast<std::size_t>(l)] = static_cast<float>(std::cos(w));
    sin_elev_[static_cast<std::size_t>(l)] = static_cast<float>(std::sin(w));
    offset_z_m_[static_cast<std::size_t>(l)] = static_cast<float>(vlp16::vertical_offset_m(l));
    ring_[static_cast<std::size_t>(l)] = static_cast<std::uint8_t>(vlp16::ring_of_laser(l));
  }
}

bool Vlp16Decoder::reject(BadPacket reason, std::size_t size_bytes, int detail) {
  ++stats_.bad[static_cast<std::size_t>(reason)];
  KART_LOG_RATE_LIMITED(log::Level::warn, "lidar", "dropped a %zu-byte packet: %s (detail %d; %llu dropped so far)",
                        size_bytes, bad_packet_name(reason).data(), detail,
                        static_cast<unsigned long long>(stats_.bad_total()));
  return false;
}

void Vlp16Decoder::count_bad(BadPacket reason, std::size_t size_bytes) { reject(reason, size_bytes, 0); }

bool Vlp16Decoder::decode_data(std::span<const std::uint8_t> payload, PacketInfo& info,
                               std::vector<DecodedPoint>& points) {
  using namespace vlp16;
  const std::size_t size = payload.size();
  if (size < kDataPacketBytes) return reject(BadPacket::truncated, size, 0);
  if (size > kDataPacketBytes) return reject(BadPacket::oversize, size, 0);
  const std::uint8_t* p = payload.data();

  std::array<int, kBlocksPerPacket> az{};
  for (int b = 0; b < kBlocksPerPacket; ++b) {
    const std::uint8_t* block = p + static_cast<std::size_t>(b) * 100;
    if (block[0] != 0xFF || block[1] != 0xEE) return reject(BadPacket::bad_flag, size, b);
    az[static_cast<std::size_t>(b)] = u16(block + 2);
    if (az[static_cast<std::size_t>(b)] >= kFullTurnCdeg) return reject(BadPacket::bad_azimuth, size, az[b]);
  }
  const std::uint32_t ts = u32(p + 1200);
  if (ts >= kHourUs) return reject(BadPacket::bad_timestamp, size, static_cast<int>(ts / 1000000u));

  const std::uint8_t mode_byte = p[1204];
  const std::uint8_t product = p[1205];
  ReturnMode mode;
  if (mode_byte == static_cast<std::uint8_t>(ReturnMode::strongest) ||
      mode_byte == static_cast<std::uint8_t>(ReturnMode::last) ||
      mode_byte == static_cast<std::uint8_t>(ReturnMode::dual)) {
    mode = static_cast<ReturnMode>(mode_byte);
  } else {
    // Firmware before the factory bytes: dual packets repeat each azimuth in block pairs.
    bool pairs = true;
    for (int b = 0; b < kBlocksPerPacket; b += 2) pairs = pairs && az[b] == az[b + 1];
    mode = pairs ? ReturnMode::dual : ReturnMode::strongest;
    ++stats_.return_mode_inferred;
    if (!mode_warned_) {
      mode_warned_ = true;
      KART_LOG_WARN("lidar", "return-mode byte 0x%02x is unknown: inferred %s from the block azimuths", mode_byte,
                    pairs ? "dual" : "single return");
    }
  }
  stats_.last_product_byte = product;
  stats_.product_byte_seen = true;
  if (product != kProductVlp16) {
    ++stats_.product_mismatch;
    if (!product_warned_) {
      product_warned_ = true;
      KART_LOG_WARN("lidar",
                    "product byte 0x%02x is not the VLP-16's 0x%02x (older firmware writes 0x21 or none): decoding "
                    "as the configured %s; further packets are only counted",
                    product, kProductVlp16, params_.model.c_str());
    }
  }

  const bool dual = mode == ReturnMode::dual;
  const int groups = dual ? kBlocksPerPacket / 2 : kBlocksPerPacket;
  const int block_stride = dual ? 2 : 1;
  info.timestamp_us = ts;
  info.mode = mode;
  info.product = product;
  info.groups = groups;
  info.duration_us = groups * kBlockPeriodUs;

  // Azimuth step of each group, 0.01 deg: to the next group. The last group has no next one: it takes the mean
  // step of the groups before it (the previous step, averaged over the packet so that the 0.01 deg quantisation
  // of the azimuths is not amplified by extrapolating from a single difference).
  std::array<double, kBlocksPerPacket> step{};
  std::array<bool, kBlocksPerPacket> plausible{};
  double sum = 0.0;
  int n_plausible = 0;
  for (int g = 0; g + 1 < groups; ++g) {
    int d = az[static_cast<std::size_t>((g + 1) * block_stride)] - az[static_cast<std::size_t>(g * block_stride)];
    if (d < 0) d += kFullTurnCdeg;  // across the 0/360 wrap
    step[static_cast<std::size_t>(g)] = d;
    plausible[static_cast<std::size_t>(g)] = d <= kMaxAzimuthStepCdeg;
    if (d <= kMaxAzimuthStepCdeg) {
      sum += d;
      ++n_plausible;
    }
  }
  const auto last = static_cast<std::size_t>(groups - 1);
  plausible[last] = n_plausible > 0 && plausible[last - 1];
  step[last] = plausible[last] ? sum / n_plausible : 0.0;
  for (int g = 0; g < groups; ++g) {
    if (plausible[static_cast<std::size_t>(g)]) continue;
    ++stats_.azimuth_step_fallbacks;
    double replacement = last_step_cdeg_;
    for (int k = 1; k < groups; ++k) {
      if (g - k >= 0 && plausible[static_cast<std::size_t>(g - k)]) {
        replacement = step[static_cast<std::size_t>(g - k)];
        break;
      }
      if (g + k < groups && plausible[static_cast<std::size_t>(g + k)]) {
        replacement = step[static_cast<std::size_t>(g + k)];
        break;
      }
    }
    step[static_cast<std::size_t>(g)] = replacement;
  }
  if (n_plausible > 0) last_step_cdeg_ = sum / n_plausible;

  if (points.capacity() < points.size() + kMaxPointsPerPacket) points.reserve(points.size() + kMaxPointsPerPacket);
  const float min_r = min_range_m_;
  const float max_r = max_range_m_;
  std::uint64_t emitted = 0;
  std::uint64_t no_return = 0;
  std::uint64_t out_of_range = 0;

  for (int g = 0; g < groups; ++g) {
    const int az0 = az[static_cast<std::size_t>(g * block_stride)];
    const double st = step[static_cast<std::size_t>(g)];
    info.group_azimuth_deg[static_cast<std::size_t>(g)] = static_cast<float>(az0 * 0.01);
    const std::uint8_t* first = p + static_cast<std::size_t>(g * block_stride) * 100 + 4;
    const std::uint8_t* second = dual ? first + 100 : nullptr;
    // Rotation by one laser slot (2.304 us = 1/48 of a group) applied by recurrence within a sequence.
    const double d_rad = st / 48.0 * kCdegToRad;
    const double cd = std::cos(d_rad);
    const double sd = std::sin(d_rad);
    for (int s = 0; s < kSequencesPerBlock; ++s) {
      const double seq_cdeg = az0 + st * 0.5 * s;  // 55.296 / 110.592 = 0.5
      double c = std::cos(seq_cdeg * kCdegToRad);
      double sn = std::sin(seq_cdeg * kCdegToRad);
      for (int l = 0; l < kLasers; ++l) {
        const int ch = s * kLasers + l;
        double a_cdeg = seq_cdeg + st * (l / 48.0);
        if (a_cdeg >= kFullTurnCdeg) a_cdeg -= kFullTurnCdeg;
        const std::uint16_t raw_a = u16(first + ch * 3);
        const std::uint8_t refl_a = first[ch * 3 + 2];
        std::uint16_t raw_b = 0;
        std::uint8_t refl_b = 0;
        int returns = 1;
        ReturnType type_a = mode == ReturnMode::last ? ReturnType::last : ReturnType::strongest;
        if (dual) {
          raw_b = u16(second + ch * 3);
          refl_b = second[ch * 3 + 2];
          if (raw_a == raw_b) {
            type_a = ReturnType::both;
            if (raw_a != 0) ++stats_.dual_identical;
          } else {
            type_a = ReturnType::last;
            returns = 2;
          }
        }
        for (int r = 0; r < returns; ++r) {
          const std::uint16_t raw = r == 0 ? raw_a : raw_b;
          if (raw == 0) {
            ++no_return;
            continue;
          }
          const float dist = static_cast<float>(raw) * static_cast<float>(kDistanceUnitM);
          if (dist < min_r || dist > max_r) {
            ++out_of_range;
            continue;
          }
          DecodedPoint pt;
          const float xy = dist * cos_elev_[static_cast<std::size_t>(l)];
          pt.x_m = xy * static_cast<float>(c);
          pt.y_m = -xy * static_cast<float>(sn);
          pt.z_m = dist * sin_elev_[static_cast<std::size_t>(l)] + offset_z_m_[static_cast<std::size_t>(l)];
          pt.distance_m = dist;
          pt.azimuth_deg = static_cast<float>(a_cdeg * 0.01);
          pt.time_offset_us = static_cast<float>(firing_offset_us(g, s, l));
          pt.intensity = r == 0 ? refl_a : refl_b;
          pt.laser = static_cast<std::uint8_t>(l);
          pt.ring = ring_[static_cast<std::size_t>(l)];
          pt.group = static_cast<std::uint8_t>(g);
          pt.return_type = r == 0 ? type_a : ReturnType::strongest;
          points.push_back(pt);
          ++emitted;
        }
        const double c_next = c * cd - sn * sd;
        sn = sn * cd + c * sd;
        c = c_next;
      }
    }
  }
  ++stats_.data_packets;
  stats_.points += emitted;
  stats_.no_return += no_return;
  stats_.out_of_range += out_of_range;
  return true;
}

bool Vlp16Decoder::decode_position(std::span<const std::uint8_t> payload, PositionPacket& out) {
  using namespace vlp16;
  const std::size_t size = payload.size();
  if (size < kPositionPacketBytes) return reject(BadPacket::truncated, size, 1);
  if (size > kPositionPacketBytes) return reject(BadPacket::wrong_size, size, 1);
  const std::uint8_t* p = payload.data();
  const std::uint32_t ts = u32(p + kPositionTimestampOffset);
  if (ts >= kHourUs) return reject(BadPacket::bad_timestamp, size, static_cast<int>(ts / 1000000u));
  out = PositionPacket{};
  out.timestamp_us = ts;
  out.pps_status = p[kPositionPpsOffset];
  std::size_t n = 0;
  while (n < kPositionNmeaMaxBytes && p[kPositionNmeaOffset + n] != 0) ++n;
  std::memcpy(out.nmea.data(), p + kPositionNmeaOffset, n);
  while (n > 0 && (out.nmea[n - 1] == '\r' || out.nmea[n - 1] == '\n')) --n;
  out.nmea[n] = '\0';
  out.has_nmea = n > 0;
  if (out.has_nmea) {
    out.has_rmc = parse_rmc(std::string_view(out.nmea.data(), n), out.rmc);
    if (!out.has_rmc) {
      ++stats_.nmea_invalid;
      KART_LOG_RATE_LIMITED(log::Level::warn, "lidar", "position packet: NMEA sentence is not a valid RMC: %.40s",
                            out.nmea.data());
    }
  }
  ++stats_.position_packets;
  return true;
}

}  // namespace kart::lidar
