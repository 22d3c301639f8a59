// Revolution assembly on real captures and on encoder-made streams: the cut, stamps, roll-over, gaps.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "kart/lidar/revolution.hpp"
#include "kart/lidar/sources.hpp"
#include "lidar_test_util.hpp"

namespace kart::lidar {
namespace {

// A head spinning at `rate_hz` from azimuth `az0_deg` at sensor time `t0_us`: packet k, every return at 5 m.
struct SyntheticHead {
  double rate_hz = 10.0;
  double az0_deg = 0.0;
  double t0_us = 1000.0;
  std::vector<std::uint8_t> packet(int k, float distance_m = 5.0f) const {
    const double t_us = t0_us + k * vlp16::kPacketPeriodUs;
    vlp16::PacketContent c = test::sweep_content(az0_deg + 360.0 * rate_hz * (t_us - t0_us) * 1e-6, rate_hz,
                                                 static_cast<std::uint32_t>(std::llround(std::fmod(t_us, 3.6e9))),
                                                 distance_m);
    return test::to_vector(vlp16::encode(c));
  }
};

// Azimuth from the cut, computed in float like the builder so that both agree on which side a firing is.
float rel_deg(float az, double cut) {
  float r = az - static_cast<float>(cut);
  if (r < 0.f) r += 360.f;
  return r;
}

struct Collected {
  std::vector<PointCloud> clouds;
  std::vector<std::vector<DecodedPoint>> decoded;
  std::vector<RevolutionInfo> info;
};

Collected run(RevolutionBuilder& builder, const SyntheticHead& head, int packets, bool flush = false) {
  Collected c;
  PointCloud out;
  builder.keep_decoded_points(true);
  for (int k = 0; k < packets; ++k) {
    if (builder.add_packet(head.packet(k), 1'000'000'000LL + k, out)) {
      c.clouds.push_back(out);
      c.decoded.push_back(builder.decoded_points());
      c.info.push_back(builder.last_info());
    }
  }
  if (flush && builder.flush(out)) {
    c.clouds.push_back(out);
    c.decoded.push_back(builder.decoded_points());
    c.info.push_back(builder.last_info());
  }
  return c;
}

TEST(RevolutionBuilderTest, CutSplitsPacketsPerFiringWithoutLossOrDuplication) {
  for (double cut : {90.0, 0.0, 47.13, 359.9}) {
    LidarParams p;
    p.cut_azimuth_deg = cut;
    p.publish_partial_revolutions = true;
    RevolutionBuilder builder(p);
    SyntheticHead head;
    head.az0_deg = 123.4;
    const int packets = 400;  // about 5.3 turns
    Collected c = run(builder, head, packets, /*flush=*/true);
    ASSERT_GE(c.clouds.size(), 6u) << "cut " << cut;
    std::size_t total = 0;
    for (const auto& cl : c.clouds) total += cl.points.size();
    EXPECT_EQ(total, static_cast<std::size_t>(packets) * 384) << "cut " << cut;  // nothing lost, nothing twice
    EXPECT_EQ(builder.stats().points, total);
    for (std::size_t r = 0; r < c.clouds.size(); ++r) {
      const auto& cl = c.clouds[r];
      const auto& dec = c.decoded[r];
      ASSERT_EQ(dec.size(), cl.points.size());
      EXPECT_EQ(cl.seq, r);
      EXPECT_EQ(cl.frame_id, "lidar");
      EXPECT_EQ(c.info[r].complete, r != 0 && r + 1 != c.clouds.size()) << "cut " << cut << " rev " << r;
      // Within a revolution: azimuth measured from the cut never goes back, times grow and are <= 0.
      for (std::size_t i = 0; i < cl.points.size(); ++i) {
        EXPECT_LE(cl.points[i].time, 0.f);
        if (i == 0) continue;
        EXPECT_GE(rel_deg(dec[i].azimuth_deg, cut) + 1e-3f, rel_deg(dec[i - 1].azimuth_deg, cut))
            << "cut " << cut << " rev " << r << " point " << i;
        EXPECT_GT(cl.points[i].time, cl.points[i - 1].time);
      }
      if (!c.info[r].complete) continue;
      // A complete revolution runs from the cut round to the cut, about 100 ms at 10 Hz. At 10 Hz firings are
      // 0.0083 deg apart within a sequence and 0.075 deg across the idle time between sequences, plus up to
      // 0.01 deg from the 0.01 deg quantisation of the block azimuths: the cut lies in one such gap.
      const float first = rel_deg(dec.front().azimuth_deg, cut), last = rel_deg(dec.back().azimuth_deg, cut);
      EXPECT_LT(first, 0.086f) << "cut " << cut << " rev " << r;
      EXPECT_GT(last, 359.914f) << "cut " << cut << " rev " << r;
      EXPECT_LT(first + (360.f - last), 0.086f) << "cut " << cut << " rev " << r;
      EXPECT_NEAR(cl.points.front().time - cl.points.back().time, -0.1, 0.0002);
      EXPECT_NEAR(static_cast<double>(cl.points.size()), 0.1 / 55.296e-6 * 16, 20.0);
    }
    // Consecutive revolutions meet at adjacent firings: on the sensor clock the first firing of one follows the
    // last firing of the previous by one laser slot (2.304 us) or a sequence's idle tail (at most 20.736 us).
    for (std::size_t r = 1; r < c.clouds.size(); ++r) {
      const double last_s = c.clouds[r - 1].sensor_stamp_ns * 1e-9 + c.clouds[r - 1].points.back().time;
      const double first_s = c.clouds[r].sensor_stamp_ns * 1e-9 + c.clouds[r].points.front().time;
      EXPECT_GT(first_s - last_s, 2.0e-6) << "cut " << cut << " rev " << r;
      EXPECT_LT(first_s - last_s, 23.1e-6) << "cut " << cut << " rev " << r;
    }
  }
}

TEST(RevolutionBuilderTest, DefaultCutMakesTheForwardSectorFreshest) {
  LidarParams p;  // cut_azimuth_deg 90 by default
  EXPECT_DOUBLE_EQ(p.cut_azimuth_deg, 90.0);
  RevolutionBuilder builder(p);
  SyntheticHead head;
  Collected c = run(builder, head, 300);
  ASSERT_GE(c.clouds.size(), 2u);
  for (std::size_t r = 0; r < c.clouds.size(); ++r) {
    ASSERT_TRUE(c.info[r].complete);  // partial ones are not published by default
    float forward_oldest = 0.f, rear_freshest = -1.f;
    for (std::size_t i = 0; i < c.clouds[r].points.size(); ++i) {
      const float az = c.decoded[r][i].azimuth_deg, t = c.clouds[r].points[i].time;
      if (az >= 315.f || az <= 45.f) forward_oldest = std::min(forward_oldest, t);
      if (az >= 135.f && az <= 225.f) rear_freshest = std::max(rear_freshest, t);
      if (std::fabs(az - 0.f) < 0.05f) {
        EXPECT_NEAR(t, -0.025, 0.0015);  // straight ahead: a quarter turn old
      }
    }
    EXPECT_GT(forward_oldest, rear_freshest);
    // The +-45 deg sector is at most 3/8 of a turn old, plus up to a packet (the stamp is the completing packet's end).
    EXPECT_GT(forward_oldest, -(0.0375f + 0.00133f));
  }
  EXPECT_EQ(builder.revolution_stats().partial_dropped, 1u);  // the start-up revolution
}

TEST(RevolutionBuilderTest, StampsCarryHostAndSensorClocksAcrossTheHourRollOver) {
  LidarParams p;
  RevolutionBuilder builder(p);
  SyntheticHead head;
  head.t0_us = 3.6e9 - 150000.0;  // 150 ms before the top of the hour
  Collected c = run(builder, head, 500);
  ASSERT_GE(c.clouds.size(), 4u);
  EXPECT_EQ(builder.revolution_stats().hour_rollovers, 1u);
  for (std::size_t r = 1; r < c.clouds.size(); ++r) {
    EXPECT_NEAR((c.clouds[r].sensor_stamp_ns - c.clouds[r - 1].sensor_stamp_ns) * 1e-9, 0.1, 0.0015);
    EXPECT_GT(c.clouds[r].stamp_ns, c.clouds[r - 1].stamp_ns);
    EXPECT_EQ(c.clouds[r].seq, c.clouds[r - 1].seq + 1);
  }
  // No UTC fix: the sensor timeline counts from the top of the hour before the first packet.
  EXPECT_GT(c.clouds.back().sensor_stamp_ns, 3600LL * 1'000'000'000LL);
  EXPECT_FALSE(builder.revolution_stats().utc_anchored);
}

TEST(RevolutionBuilderTest, GpsRmcAnchorsTheSensorClockToUtc) {
  LidarParams p;
  RevolutionBuilder builder(p);
  SyntheticHead head;
  head.t0_us = (12 * 60 + 30) * 1e6;  // 10:12:30 on the sensor's hour
  const std::string rmc = "$GPRMC,101230.00,A,4807.038,N,01131.000,E,0.0,0.0,110624,,,A*5D";
  PointCloud out;
  // Top of the hour 2024-06-11 10:00:00 UTC.
  const std::int64_t top_ns = 1718100000LL * 1'000'000'000LL;
  auto pos = vlp16::encode_position(static_cast<std::uint32_t>(head.t0_us), 2, {rmc.data(), rmc.size()});
  int k = 0;
  builder.add_packet(head.packet(k++), 5, out);
  EXPECT_FALSE(builder.add_packet(pos, 6, out));
  ASSERT_TRUE(builder.last_position().has_rmc) << builder.last_position().nmea.data();
  EXPECT_TRUE(builder.revolution_stats().utc_anchored);
  int clouds = 0;
  while (k < 200) {
    if (builder.add_packet(head.packet(k), 7 + k, out)) {
      ++clouds;
      const double since_top_s = (out.sensor_stamp_ns - top_ns) * 1e-9;
      const double packet_end_s = (head.t0_us + (k + 1) * vlp16::kPacketPeriodUs) * 1e-6;
      EXPECT_NEAR(since_top_s, packet_end_s, 2e-6);
      EXPECT_LE(out.points.back().time, 0.f);
      EXPECT_GT(out.points.front().time, -0.102f);
    }
    ++k;
  }
  EXPECT_GE(clouds, 1);
}

// Found by the decoder fuzzer: a GPS fix that anchors the clock in the middle of a revolution, then a clock jump that
// ends it. The revolution was stamped with its last packet's end on the old clock while its points counted from the
// new one, so every point time came out hours after the stamp.
TEST(RevolutionBuilderTest, AnchoringMidRevolutionKeepsPointTimesBeforeTheStamp) {
  LidarParams p;
  p.publish_partial_revolutions = true;
  RevolutionBuilder builder(p);
  SyntheticHead head;
  head.t0_us = (12 * 60 + 30) * 1e6;
  const std::string rmc = "$GPRMC,101230.00,A,4807.038,N,01131.000,E,0.0,0.0,110624,,,A*5D";
  PointCloud out;
  int k = 0;
  for (; k < 20; ++k) builder.add_packet(head.packet(k), k, out);
  const auto pos = vlp16::encode_position(static_cast<std::uint32_t>(head.t0_us + k * vlp16::kPacketPeriodUs), 2,
                                          {rmc.data(), rmc.size()});
  EXPECT_FALSE(builder.add_packet(pos, k, out));
  ASSERT_TRUE(builder.revolution_stats().utc_anchored);
  SyntheticHead later = head;
  later.t0_us += 2e6;  // then the sensor clock jumps: the revolution in progress goes out as partial
  ASSERT_TRUE(builder.add_packet(later.packet(k), k, out));
  ASSERT_FALSE(out.points.empty());
  for (const auto& pt : out.points) {
    ASSERT_LE(pt.time, 0.f);
    ASSERT_GT(pt.time, -0.102f);
  }
}

TEST(RevolutionBuilderTest, ReorderedPacketsAreDroppedAndJumpsRestart) {
  LidarParams p;
  p.publish_partial_revolutions = true;
  RevolutionBuilder builder(p);
  SyntheticHead head;
  PointCloud out;
  std::size_t points = 0;
  for (int k = 0; k < 50; ++k) {
    if (builder.add_packet(head.packet(k), k, out)) points += out.points.size();
    if (k == 20) {
      EXPECT_FALSE(builder.add_packet(head.packet(19), k, out));  // a late duplicate
    }
  }
  EXPECT_EQ(builder.revolution_stats().out_of_order, 1u);
  SyntheticHead later = head;
  later.t0_us += 2e6;  // the sensor clock jumps 2 s (link lost)
  bool restarted_cloud = false;
  for (int k = 0; k < 10; ++k) {
    const bool done = builder.add_packet(later.packet(k), 100 + k, out);
    if (k == 0) {
      restarted_cloud = done;
      // Stamped with the last packet before the jump (packet 49, host time 49), not the one after it.
      EXPECT_EQ(out.stamp_ns, 49);
      EXPECT_NEAR(out.sensor_stamp_ns * 1e-3, head.t0_us + 50 * vlp16::kPacketPeriodUs, 1.0);
      EXPECT_LE(out.points.back().time, 0.f);
      EXPECT_GT(out.points.front().time, -0.1f);
    }
    if (done) points += out.points.size();
  }
  EXPECT_TRUE(restarted_cloud);  // the revolution before the jump goes out as partial
  EXPECT_FALSE(builder.last_info().complete);
  EXPECT_EQ(builder.revolution_stats().restarts, 1u);
  if (builder.flush(out)) points += out.points.size();
  EXPECT_EQ(points, 60u * 384);
}

TEST(RevolutionBuilderTest, BadPacketsBetweenGoodOnesAreDroppedAndTheRestDecodes) {
  LidarParams p;
  p.publish_partial_revolutions = true;
  RevolutionBuilder builder(p);
  SyntheticHead head;
  PointCloud out;
  std::size_t points = 0;
  for (int k = 0; k < 20; ++k) {
    auto good = head.packet(k);
    if (builder.add_packet(good, k, out)) points += out.points.size();
    auto bad = good;
    bad[100] = 0x00;  // block 1 flag
    EXPECT_FALSE(builder.add_packet(bad, k, out));
    EXPECT_FALSE(builder.add_packet(std::span<const std::uint8_t>(good.data(), 600), k, out));
  }
  if (builder.flush(out)) points += out.points.size();
  EXPECT_EQ(points, 20u * 384);
  EXPECT_EQ(builder.stats().bad_count(BadPacket::bad_flag), 20u);
  EXPECT_EQ(builder.stats().bad_count(BadPacket::truncated), 20u);
  EXPECT_EQ(builder.stats().data_packets, 20u);
}

TEST(RevolutionBuilderTest, StoppedHeadIsCutAtThePointLimit) {
  LidarParams p;
  p.publish_partial_revolutions = true;
  RevolutionBuilder builder(p);
  SyntheticHead head;
  head.rate_hz = 0.0;  // azimuth never advances
  PointCloud out;
  const int packets = static_cast<int>(kMaxRevolutionPoints / 384) + 10;
  int clouds = 0;
  for (int k = 0; k < packets; ++k) clouds += builder.add_packet(head.packet(k), k, out);
  EXPECT_EQ(clouds, 1);
  EXPECT_EQ(out.points.size(), kMaxRevolutionPoints);
  EXPECT_EQ(builder.revolution_stats().overflow_cuts, 1u);
}

TEST(RevolutionBuilderTest, StalledHeadWithFewReturnsIsCutAfterHalfASecond) {
  // A head that stopped turning and sees little (a return every 100th packet) never reaches the point limit:
  // the time limit cuts it, so no cloud spans more than kMaxRevolutionNs and every point time stays exact.
  LidarParams p;
  p.publish_partial_revolutions = true;
  RevolutionBuilder builder(p);
  SyntheticHead head;
  head.rate_hz = 0.0;
  PointCloud out;
  std::vector<PointCloud> clouds;
  for (int k = 0; k < 1000; ++k)  // 1.33 s
    if (builder.add_packet(head.packet(k, k % 100 == 0 ? 5.0f : 0.0f), k, out)) clouds.push_back(out);
  ASSERT_EQ(clouds.size(), 2u);
  EXPECT_EQ(builder.revolution_stats().stall_cuts, 2u);
  // The last packet before the cut starts within the limit and ends one packet period later.
  const double limit_s = static_cast<double>(kMaxRevolutionNs) * 1e-9 + vlp16::kPacketPeriodUs * 1e-6;
  for (const PointCloud& c : clouds) {
    EXPECT_EQ(c.points.size(), 4u * 384);  // packets 0, 100, 200, 300 (then 400, 500, 600, 700)
    for (const auto& pt : c.points) {
      ASSERT_LE(pt.time, 0.f);
      ASSERT_GE(pt.time, -limit_s);
    }
  }
  EXPECT_FALSE(builder.last_info().complete);
  EXPECT_LT(clouds[1].sensor_stamp_ns - clouds[0].sensor_stamp_ns, kMaxRevolutionNs + 2'000'000);
}

// --- real captures ---------------------------------------------------------------------------------------------

TEST(RevolutionBuilderTest, EinrideRecordingGivesTheMeasuredPointsPerRevolution) {
  KART_REQUIRE_CAPTURE(path, "einride-recording.bin");
  // Cut rule for this comparison: at the azimuth wrap (cut_azimuth_deg 0), per firing, as the reference counts
  // were made; a full revolution is one between two wraps (the partial first and last are not counted).
  LidarParams p;
  p.cut_azimuth_deg = 0.0;
  p.min_range_m = 0.3;
  RevolutionBuilder builder(p);
  RawPayloadReader reader(path.string());
  PointCloud out;
  std::vector<std::size_t> counts;
  std::uint32_t prev_ts = 0;
  int k = 0;
  PacketInfo info;
  Vlp16Decoder dec(p);
  std::vector<DecodedPoint> scratch;
  while (auto d = reader.next()) {
    scratch.clear();
    ASSERT_TRUE(dec.decode_data(d->payload, info, scratch));
    if (k++ > 0) {
      EXPECT_GE(info.timestamp_us - prev_ts, 1327u);
      EXPECT_LE(info.timestamp_us - prev_ts, 1328u);
    }
    prev_ts = info.timestamp_us;
    if (builder.add_packet(d->payload, k * 1327104LL, out)) {
      counts.push_back(out.points.size());
      EXPECT_TRUE(builder.last_info().complete);
    }
  }
  EXPECT_EQ(reader.payloads(), 1000u);
  EXPECT_EQ(reader.truncated(), 0u);
  EXPECT_EQ(builder.stats().data_packets, 1000u);
  EXPECT_EQ(builder.stats().bad_total(), 0u);
  EXPECT_EQ(builder.stats().no_return, 384000u - 203034u);  // 203,034 non-zero returns
  EXPECT_EQ(builder.stats().points + builder.stats().out_of_range, 203034u);
  ASSERT_EQ(counts.size(), 12u);  // 13 wraps: 12 full revolutions between them
  for (std::size_t n : counts) {
    EXPECT_GE(n, 15245u);
    EXPECT_LE(n, 15365u);
  }
}

TEST(RevolutionBuilderTest, EinrideRecordingKeepsEveryPointAtTheDefaultCut) {
  KART_REQUIRE_CAPTURE(path, "einride-recording.bin");
  LidarParams p;
  p.publish_partial_revolutions = true;
  RevolutionBuilder builder(p);
  RawPayloadReader reader(path.string());
  PointCloud out;
  std::size_t total = 0, complete = 0;
  std::int64_t k = 0;
  while (auto d = reader.next()) {
    if (builder.add_packet(d->payload, ++k, out)) {
      total += out.points.size();
      if (builder.last_info().complete) {
        ++complete;
        EXPECT_GE(out.points.size(), 15000u);  // a full turn of this indoor scene
        EXPECT_LE(out.points.size(), 15600u);
      }
    }
  }
  if (builder.flush(out)) total += out.points.size();
  EXPECT_EQ(total, builder.stats().points);
  EXPECT_EQ(complete, 12u);
}

void check_pcap(const std::filesystem::path& path, std::uint8_t product, std::uint64_t positions) {
  PcapReader reader(path.string());
  LidarParams p;
  Vlp16Decoder dec(p);
  RevolutionBuilder builder(p);
  PointCloud out;
  PacketInfo info;
  std::vector<DecodedPoint> pts;
  std::uint32_t prev_ts = 0;
  std::int64_t prev_capture = 0;
  std::uint64_t data = 0;
  std::vector<std::uint32_t> position_ts;
  double prev_az = -1.0;
  while (auto d = reader.next()) {
    EXPECT_GE(d->host_receive_ns, prev_capture);  // capture times never go back (some are equal)
    prev_capture = d->host_receive_ns;
    builder.add_packet(d->payload, d->host_receive_ns, out);
    if (d->dst_port == PcapReader::kPositionPort) {
      PositionPacket pos;
      ASSERT_TRUE(dec.decode_position(d->payload, pos));
      position_ts.push_back(pos.timestamp_us);
      continue;
    }
    pts.clear();
    ASSERT_TRUE(dec.decode_data(d->payload, info, pts));
    if (data++ > 0) {
      EXPECT_GT(info.timestamp_us, prev_ts);  // strictly increasing
    }
    prev_ts = info.timestamp_us;
    EXPECT_EQ(info.product, product);
    EXPECT_EQ(info.mode, vlp16::ReturnMode::strongest);
    // Decoded as a VLP-16 at 10 Hz: 12 blocks advance about 4.8 deg per packet; 16-laser rings.
    if (prev_az >= 0) {
      EXPECT_NEAR(std::remainder(info.group_azimuth_deg[0] - prev_az, 360.0), 4.78, 0.1);
    }
    prev_az = info.group_azimuth_deg[0];
    EXPECT_GT(pts.size(), 100u);
    for (const auto& q : pts) EXPECT_LT(q.ring, 16);
  }
  EXPECT_EQ(data, 84u);
  EXPECT_EQ(reader.stats().truncated_records, 0u);
  EXPECT_EQ(dec.stats().product_mismatch, product == 0x22 ? 0u : 84u);
  EXPECT_EQ(builder.stats().data_packets, 84u);
  EXPECT_EQ(builder.stats().position_packets, positions);
  ASSERT_EQ(position_ts.size(), positions);
  for (std::size_t i = 1; i < position_ts.size(); ++i) EXPECT_GT(position_ts[i], position_ts[i - 1]);
}

TEST(RevolutionBuilderTest, Pcap2014DecodesAsVlp16DespiteItsProductByte) {
  KART_REQUIRE_CAPTURE(path, "velodyne-vlp16-2014.pcap");
  check_pcap(path, 0x21, 16);
  // Its position packets: timestamps on the data clock, no PPS, no NMEA.
  PcapReader reader(path.string());
  Vlp16Decoder dec(LidarParams{});
  int n = 0;
  while (auto d = reader.next()) {
    if (d->dst_port != PcapReader::kPositionPort) continue;
    PositionPacket pos;
    ASSERT_TRUE(dec.decode_position(d->payload, pos));
    EXPECT_EQ(d->payload.size(), 512u);
    EXPECT_GT(pos.timestamp_us, 332900000u);
    EXPECT_LT(pos.timestamp_us, 333100000u);
    EXPECT_EQ(pos.pps_status, 0);
    EXPECT_FALSE(pos.has_nmea);
    ++n;
  }
  EXPECT_EQ(n, 16);
}

TEST(RevolutionBuilderTest, Pcap2018DecodesWithIncreasingTimestamps) {
  KART_REQUIRE_CAPTURE(path, "velodyne-vlp16-2018.pcap");
  check_pcap(path, 0x22, 0);
}

}  // namespace
}  // namespace kart::lidar
