// VLP-16 packet layout, encoder and decoder: tables, the einride packet's known fields, dual return, round trip,
// interpolation across the wrap, bad packets, position packets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "kart/lidar/vlp16_decoder.hpp"
#include "lidar_test_util.hpp"

namespace kart::lidar {
namespace {

using test::sweep_content;
using test::to_vector;

constexpr double kPi = 3.14159265358979323846;

double wrap360(double a) {
  a = std::fmod(a, 360.0);
  return a < 0 ? a + 360.0 : a;
}
double az_diff_deg(double a, double b) { return std::fabs(std::remainder(a - b, 360.0)); }

TEST(Vlp16PacketTest, LaserTablesFollowTheManual) {
  const double expected_deg[16] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
  std::set<int> rings;
  for (int l = 0; l < vlp16::kLasers; ++l) {
    EXPECT_NEAR(vlp16::elevation_rad(l) * 180.0 / kPi, expected_deg[l], 1e-12) << "laser " << l;
    const int ring = vlp16::ring_of_laser(l);
    rings.insert(ring);
    // Ring orders by elevation: -15 deg is ring 0, +15 deg ring 15, 2 deg apart.
    EXPECT_NEAR(-15.0 + 2.0 * ring, expected_deg[l], 1e-12) << "laser " << l;
    // Lower beams start higher above the optical centre (manual: 11.2 mm at -15 deg, -11.2 mm at +15 deg).
    EXPECT_NEAR(vlp16::vertical_offset_m(l), -expected_deg[l] / 15.0 * 0.0112, 0.0006) << "laser " << l;
  }
  EXPECT_EQ(rings.size(), 16u);
  EXPECT_DOUBLE_EQ(vlp16::vertical_offset_m(0), 0.0112);
  EXPECT_DOUBLE_EQ(vlp16::vertical_offset_m(15), -0.0112);
  EXPECT_THROW(vlp16::elevation_rad(16), std::logic_error);
  EXPECT_DOUBLE_EQ(vlp16::firing_offset_us(11, 1, 15), 11 * 110.592 + 55.296 + 15 * 2.304);
}

TEST(Vlp16PacketTest, EncoderWritesTheWireLayout) {
  vlp16::PacketContent c = sweep_content(359.996, 10.0, 0x9EEA6B9B);
  c.returns[3][7] = {131.5f, 200};   // saturates at 65535 units
  c.returns[3][8] = {0.0009f, 1};    // rounds to 0: no return
  c.returns[3][9] = {1.2345f, 9};    // 617.25 units -> 617
  c.mode = vlp16::ReturnMode::dual;
  c.product = 0x21;
  const vlp16::DataPacket p = vlp16::encode(c);
  for (int b = 0; b < 12; ++b) {
    EXPECT_EQ(p[b * 100], 0xFF);
    EXPECT_EQ(p[b * 100 + 1], 0xEE);
  }
  EXPECT_EQ(p[2] | (p[3] << 8), 0);  // 359.996 rounds to 36000 = 0
  const int b3 = 300 + 4;
  EXPECT_EQ(p[b3 + 7 * 3] | (p[b3 + 7 * 3 + 1] << 8), 65535);
  EXPECT_EQ(p[b3 + 7 * 3 + 2], 200);
  EXPECT_EQ(p[b3 + 8 * 3] | (p[b3 + 8 * 3 + 1] << 8), 0);
  EXPECT_EQ(p[b3 + 9 * 3] | (p[b3 + 9 * 3 + 1] << 8), 617);
  EXPECT_EQ(p[1200], 0x9B);
  EXPECT_EQ(p[1201], 0x6B);
  EXPECT_EQ(p[1202], 0xEA);
  EXPECT_EQ(p[1203], 0x9E);
  EXPECT_EQ(p[1204], 0x39);
  EXPECT_EQ(p[1205], 0x21);
}

TEST(Vlp16DecoderTest, EinridePacketKnownFields) {
  KART_REQUIRE_CAPTURE(path, "einride-packet.bin");
  const auto bytes = test::read_file(path);
  ASSERT_EQ(bytes.size(), 1206u);
  LidarParams params;
  params.min_range_m = 0.0;  // keep every non-zero return
  Vlp16Decoder dec(params);
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  ASSERT_TRUE(dec.decode_data(bytes, info, pts));
  EXPECT_EQ(info.timestamp_us, 0x9EEA6B9Bu);
  EXPECT_EQ(info.mode, vlp16::ReturnMode::strongest);
  EXPECT_EQ(info.product, 0x22);
  EXPECT_EQ(info.groups, 12);
  EXPECT_FLOAT_EQ(info.group_azimuth_deg[0], 0x2866 * 0.01f);
  EXPECT_EQ(dec.stats().product_mismatch, 0u);
  // Block 0, channel 0 is "no return"; channel 1 (sequence 0, laser 1) is 0x2FF units with reflectivity 3.
  ASSERT_FALSE(pts.empty());
  const DecodedPoint& p = pts.front();
  EXPECT_EQ(p.group, 0);
  EXPECT_EQ(p.laser, 1);
  EXPECT_EQ(p.ring, 8);  // +1 deg
  EXPECT_NEAR(p.distance_m, 0x2FF * 0.002, 1e-6);
  EXPECT_EQ(p.intensity, 3);
  EXPECT_NEAR(p.time_offset_us, 2.304, 1e-5);
  // Interpolated: block 0 at 103.42 deg, block 1 at 103.82 deg, laser 1 fires 1/48 of a block later.
  EXPECT_NEAR(p.azimuth_deg, 103.42 + 0.40 / 48.0, 1e-4);
  // The point itself: 1.534 m at +1 deg elevation, 103.43 deg clockwise from forward (right and a bit behind).
  const double xy = p.distance_m * std::cos(kPi / 180.0);
  EXPECT_NEAR(p.x_m, xy * std::cos(p.azimuth_deg * kPi / 180.0), 1e-5);
  EXPECT_NEAR(p.y_m, -xy * std::sin(p.azimuth_deg * kPi / 180.0), 1e-5);
  EXPECT_LT(p.x_m, 0.f);
  EXPECT_LT(p.y_m, 0.f);
  EXPECT_NEAR(p.z_m, p.distance_m * std::sin(kPi / 180.0) - 0.0007, 1e-5);
  // Every emitted point matches its bytes; every non-zero distance is emitted once.
  std::size_t nonzero = 0;
  for (int b = 0; b < 12; ++b)
    for (int ch = 0; ch < 32; ++ch) nonzero += (bytes[b * 100 + 4 + ch * 3] | bytes[b * 100 + 5 + ch * 3]) != 0;
  EXPECT_EQ(pts.size(), nonzero);
  for (const DecodedPoint& q : pts) {
    const int s = q.time_offset_us >= q.group * 110.592f + 55.0f ? 1 : 0;
    const std::size_t off = static_cast<std::size_t>(q.group * 100 + 4 + (s * 16 + q.laser) * 3);
    EXPECT_NEAR(q.distance_m, (bytes[off] | (bytes[off + 1] << 8)) * 0.002, 1e-5);
    EXPECT_EQ(q.intensity, bytes[off + 2]);
  }
}

TEST(Vlp16DecoderTest, DualReturnEmitsLastThenStrongestAndIdenticalPairsOnce) {
  vlp16::PacketContent c;
  c.mode = vlp16::ReturnMode::dual;
  c.timestamp_us = 1000;
  for (int pair = 0; pair < 6; ++pair) {
    const double az = 10.0 + pair * 0.4;
    c.azimuth_deg[2 * pair] = az;
    c.azimuth_deg[2 * pair + 1] = az;
    for (int ch = 0; ch < 32; ++ch) {
      const bool identical = ch % 4 == 0;
      const float last = 20.0f + 0.1f * ch;
      const float strongest = identical ? last : 7.5f + 0.01f * ch;
      c.returns[2 * pair][ch] = {last, static_cast<std::uint8_t>(10 + ch)};
      c.returns[2 * pair + 1][ch] = {strongest, static_cast<std::uint8_t>(100 + ch)};
    }
  }
  c.returns[4][5] = {0.0f, 0};  // pair 2, channel 5: no last return, a strongest one
  Vlp16Decoder dec(LidarParams{});
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  ASSERT_TRUE(dec.decode_data(to_vector(vlp16::encode(c)), info, pts));
  EXPECT_EQ(info.groups, 6);
  EXPECT_NEAR(info.duration_us, 6 * 110.592, 1e-9);
  // 6 pairs x 32 channels: 8 identical -> 1 point, 24 different -> 2 points; minus the one missing last return.
  EXPECT_EQ(pts.size(), 6u * (8 + 24 * 2) - 1);
  EXPECT_EQ(dec.stats().dual_identical, 6u * 8);
  std::size_t i = 0;
  for (int pair = 0; pair < 6; ++pair) {
    for (int ch = 0; ch < 32; ++ch) {
      const int s = ch / 16, l = ch % 16;
      const float last = 20.0f + 0.1f * ch;
      const double t_us = 110.592 * pair + 55.296 * s + 2.304 * l;  // dual: a pair shares one firing time
      auto check = [&](ReturnType type, float dist, int refl) {
        ASSERT_LT(i, pts.size());
        const DecodedPoint& p = pts[i++];
        EXPECT_EQ(p.return_type, type) << "pair " << pair << " ch " << ch;
        EXPECT_NEAR(p.distance_m, dist, 0.0011);
        EXPECT_EQ(p.intensity, refl);
        EXPECT_EQ(p.group, pair);
        EXPECT_NEAR(p.time_offset_us, t_us, 1e-3);
        EXPECT_NEAR(p.azimuth_deg, 10.0 + 0.4 * t_us / 110.592, 0.006);
      };
      if (ch % 4 == 0) {
        check(ReturnType::both, last, 10 + ch);
      } else {
        if (!(pair == 2 && ch == 5)) check(ReturnType::last, last, 10 + ch);
        check(ReturnType::strongest, 7.5f + 0.01f * ch, 100 + ch);
      }
    }
  }
  EXPECT_EQ(i, pts.size());
}

TEST(Vlp16DecoderTest, RoundTripWithin2mmAnd0p01Deg) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> start(0.0, 360.0), rate(5.0, 20.0), dist(0.3, 100.0);
  std::uniform_int_distribution<int> refl(0, 255);
  LidarParams params;
  Vlp16Decoder dec(params);
  for (int trial = 0; trial < 200; ++trial) {
    // Every fifth packet starts just before 360 so that it crosses the wrap.
    const double az0 = trial % 5 == 0 ? 359.0 + 0.9 * start(rng) / 360.0 : start(rng);
    const double hz = rate(rng);
    const double step_deg = 360.0 * hz * 110.592e-6;
    vlp16::PacketContent c = sweep_content(az0, hz, static_cast<std::uint32_t>(trial) * 1327u);
    for (auto& block : c.returns)
      for (auto& r : block) r = {static_cast<float>(dist(rng)), static_cast<std::uint8_t>(refl(rng))};
    PacketInfo info;
    std::vector<DecodedPoint> pts;
    ASSERT_TRUE(dec.decode_data(to_vector(vlp16::encode(c)), info, pts));
    ASSERT_EQ(pts.size(), 384u);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const int b = static_cast<int>(i / 32), ch = static_cast<int>(i % 32), s = ch / 16, l = ch % 16;
      const vlp16::Return& r = c.returns[b][ch];
      const DecodedPoint& p = pts[i];
      EXPECT_NEAR(p.distance_m, r.distance_m, 0.002) << "trial " << trial << " point " << i;
      EXPECT_EQ(p.intensity, r.reflectivity);
      EXPECT_EQ(p.laser, l);
      const double expected_az = wrap360(az0 + step_deg * (b + (55.296 * s + 2.304 * l) / 110.592));
      EXPECT_LT(az_diff_deg(p.azimuth_deg, expected_az), 0.01) << "trial " << trial << " point " << i;
      EXPECT_GE(p.azimuth_deg, 0.f);
      EXPECT_LT(p.azimuth_deg, 360.f);
      // Geometry agrees with range, azimuth and elevation (Velodyne: clockwise, 0 = +x).
      const double w = vlp16::elevation_rad(l), a = expected_az * kPi / 180.0, rr = r.distance_m;
      EXPECT_NEAR(p.x_m, rr * std::cos(w) * std::cos(a), 0.002 + rr * 2e-4);
      EXPECT_NEAR(p.y_m, -rr * std::cos(w) * std::sin(a), 0.002 + rr * 2e-4);
      EXPECT_NEAR(p.z_m, rr * std::sin(w) + vlp16::vertical_offset_m(l), 0.002);
    }
  }
  EXPECT_EQ(dec.stats().bad_total(), 0u);
}

TEST(Vlp16DecoderTest, LastBlockUsesThePreviousStepAcrossTheWrap) {
  vlp16::PacketContent c = sweep_content(0.0, 10.0, 5);
  // Blocks at 355.6, 356.0, ... : block 10 lands on 359.6 and the last block, block 11, on 0.0 deg.
  for (int b = 0; b < 12; ++b) c.azimuth_deg[b] = wrap360(355.6 + 0.4 * b);
  Vlp16Decoder dec(LidarParams{});
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  ASSERT_TRUE(dec.decode_data(to_vector(vlp16::encode(c)), info, pts));
  ASSERT_EQ(pts.size(), 384u);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const int b = static_cast<int>(i / 32), ch = static_cast<int>(i % 32);
    const double expected = wrap360(355.6 + 0.4 * b + 0.4 * (ch / 16 * 24 + ch % 16) / 48.0);
    EXPECT_LT(az_diff_deg(pts[i].azimuth_deg, expected), 0.001) << "block " << b << " channel " << ch;
  }
  // The last block has no next one: its firings advance by the previous step from 0.0, up to 0.4 * 39/48 deg.
  EXPECT_NEAR(pts.back().azimuth_deg, 0.4 * 39.0 / 48.0, 0.001);
  EXPECT_NEAR(pts[10 * 32 + 31].azimuth_deg, 359.6 + 0.4 * 39.0 / 48.0, 0.001);
}

TEST(Vlp16DecoderTest, ImplausibleStepFallsBackToANeighbour) {
  vlp16::PacketContent c = sweep_content(100.0, 10.0, 5);
  c.azimuth_deg[6] = 200.0;  // a corrupted azimuth: the steps into and out of block 6 are not believable
  Vlp16Decoder dec(LidarParams{});
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  ASSERT_TRUE(dec.decode_data(to_vector(vlp16::encode(c)), info, pts));
  EXPECT_GT(dec.stats().azimuth_step_fallbacks, 0u);
  // Block 5 keeps the neighbours' 0.4 deg step: laser slots 1/48 of it apart, the sequences 9/48 apart
  // (instead of 98 deg / 48 = 2 deg with the corrupted step).
  for (std::size_t i = 5 * 32; i + 1 < 6 * 32; ++i) {
    const double d = pts[i + 1].azimuth_deg - pts[i].azimuth_deg;
    EXPECT_NEAR(d, (i % 32 == 15) ? 0.4 * 9 / 48 : 0.4 / 48, 0.0005) << i;
  }
}

TEST(Vlp16DecoderTest, RangeLimitsDropReturns) {
  vlp16::PacketContent c = sweep_content(0.0, 10.0, 5, 50.0f);
  c.returns[0][0].distance_m = 0.25f;  // below 0.3
  c.returns[0][1].distance_m = 0.31f;
  c.returns[0][2].distance_m = 120.0f;  // beyond 100
  Vlp16Decoder dec(LidarParams{});
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  ASSERT_TRUE(dec.decode_data(to_vector(vlp16::encode(c)), info, pts));
  EXPECT_EQ(pts.size(), 382u);
  EXPECT_EQ(dec.stats().out_of_range, 2u);
  EXPECT_NEAR(pts[0].distance_m, 0.31, 0.001);
}

TEST(Vlp16DecoderTest, BadPacketsAreCountedByReasonAndDropped) {
  Vlp16Decoder dec(LidarParams{});
  const auto good = to_vector(vlp16::encode(sweep_content(10.0, 10.0, 777)));
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  auto expect_dropped = [&](const std::vector<std::uint8_t>& bytes, BadPacket reason) {
    const auto before = dec.stats().bad_count(reason);
    pts.clear();
    EXPECT_FALSE(dec.decode_data(bytes, info, pts)) << bad_packet_name(reason);
    EXPECT_TRUE(pts.empty());
    EXPECT_EQ(dec.stats().bad_count(reason), before + 1) << bad_packet_name(reason);
    pts.clear();
    EXPECT_TRUE(dec.decode_data(good, info, pts));  // the next good packet still decodes
    EXPECT_EQ(pts.size(), 384u);
  };
  expect_dropped({good.begin(), good.begin() + 1205}, BadPacket::truncated);
  expect_dropped({good.begin(), good.begin() + 100}, BadPacket::truncated);
  expect_dropped({}, BadPacket::truncated);
  std::vector<std::uint8_t> big(65000, 0xAB);
  std::copy(good.begin(), good.end(), big.begin());
  expect_dropped(big, BadPacket::oversize);
  auto flag = good;
  flag[500] = 0xDD;  // block 5's flag
  expect_dropped(flag, BadPacket::bad_flag);
  auto az = good;
  az[702] = 0xA0;  // block 7 azimuth 36000
  az[703] = 0x8C;
  expect_dropped(az, BadPacket::bad_azimuth);
  auto ts = good;
  ts[1200] = 0x00;  // 0xD693A400 = 3.6e9 us
  ts[1201] = 0xA4;
  ts[1202] = 0x93;
  ts[1203] = 0xD6;
  expect_dropped(ts, BadPacket::bad_timestamp);
  EXPECT_EQ(dec.stats().bad_total(), 7u);
  EXPECT_EQ(dec.stats().data_packets, 7u);
}

TEST(Vlp16DecoderTest, ProductByteIsCountedNotTrusted) {
  Vlp16Decoder dec(LidarParams{});
  for (std::uint8_t product : {std::uint8_t{0x21}, std::uint8_t{0x00}, std::uint8_t{0x22}}) {
    vlp16::PacketContent c = sweep_content(10.0, 10.0, 777);
    c.product = product;
    PacketInfo info;
    std::vector<DecodedPoint> pts;
    ASSERT_TRUE(dec.decode_data(to_vector(vlp16::encode(c)), info, pts));
    EXPECT_EQ(pts.size(), 384u);  // decoded as the configured VLP-16 regardless
    EXPECT_EQ(pts[17].ring, vlp16::ring_of_laser(1));
  }
  EXPECT_EQ(dec.stats().product_mismatch, 2u);
  EXPECT_EQ(dec.stats().last_product_byte, 0x22);
}

TEST(Vlp16DecoderTest, UnknownReturnModeIsInferredFromTheAzimuths) {
  Vlp16Decoder dec(LidarParams{});
  vlp16::PacketContent c = sweep_content(10.0, 10.0, 777);
  auto bytes = to_vector(vlp16::encode(c));
  bytes[1204] = 0x00;
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  ASSERT_TRUE(dec.decode_data(bytes, info, pts));
  EXPECT_EQ(info.mode, vlp16::ReturnMode::strongest);
  for (int pair = 0; pair < 6; ++pair) c.azimuth_deg[2 * pair + 1] = c.azimuth_deg[2 * pair];
  bytes = to_vector(vlp16::encode(c));
  bytes[1204] = 0x00;
  ASSERT_TRUE(dec.decode_data(bytes, info, pts));
  EXPECT_EQ(info.mode, vlp16::ReturnMode::dual);
  EXPECT_EQ(dec.stats().return_mode_inferred, 2u);
}

std::string with_checksum(const std::string& body) {
  unsigned sum = 0;
  for (char ch : body) sum ^= static_cast<unsigned char>(ch);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X\r\n", sum);
  std::string sentence = "$";
  sentence += body;
  sentence += tail;
  return sentence;
}

TEST(Vlp16DecoderTest, PositionPacketWithRmcParses) {
  const std::string rmc = with_checksum("GPRMC,123519.50,A,4807.038,N,01131.000,W,022.4,084.4,230394,003.1,W");
  const auto pkt = vlp16::encode_position(1234567, 2, std::span<const char>(rmc.data(), rmc.size()));
  Vlp16Decoder dec(LidarParams{});
  PositionPacket pos;
  ASSERT_TRUE(dec.decode_position(pkt, pos));
  EXPECT_EQ(pos.timestamp_us, 1234567u);
  EXPECT_EQ(pos.pps_status, 2);
  EXPECT_TRUE(pos.has_nmea);
  ASSERT_TRUE(pos.has_rmc);
  EXPECT_TRUE(pos.rmc.valid);
  EXPECT_NEAR(pos.rmc.latitude_deg, 48.0 + 7.038 / 60.0, 1e-9);
  EXPECT_NEAR(pos.rmc.longitude_deg, -(11.0 + 31.0 / 60.0), 1e-9);
  // 1994-03-23 12:35:19.5 UTC
  EXPECT_EQ(pos.rmc.utc_ns, 764426119500000000LL);
  EXPECT_EQ(std::string(pos.nmea.data()), rmc.substr(0, rmc.size() - 2));

  std::string corrupted = rmc;
  corrupted[10] = '9';  // checksum no longer matches
  PositionPacket bad;
  ASSERT_TRUE(dec.decode_position(vlp16::encode_position(5, 0, {corrupted.data(), corrupted.size()}), bad));
  EXPECT_TRUE(bad.has_nmea);
  EXPECT_FALSE(bad.has_rmc);
  EXPECT_EQ(dec.stats().nmea_invalid, 1u);

  PositionPacket none;
  ASSERT_TRUE(dec.decode_position(vlp16::encode_position(5, 0, {}), none));
  EXPECT_FALSE(none.has_nmea);
  EXPECT_FALSE(dec.decode_position(std::vector<std::uint8_t>(511, 0), none));
  EXPECT_EQ(dec.stats().bad_count(BadPacket::truncated), 1u);
  EXPECT_EQ(dec.stats().position_packets, 3u);
}

TEST(Vlp16DecoderTest, RejectsInvalidParams) {
  LidarParams p;
  p.model = "HDL-32E";
  EXPECT_THROW(Vlp16Decoder{p}, config::ConfigError);
  p = LidarParams{};
  p.max_range_m = 0.1;
  EXPECT_THROW(Vlp16Decoder{p}, config::ConfigError);
}

}  // namespace
}  // namespace kart::lidar
