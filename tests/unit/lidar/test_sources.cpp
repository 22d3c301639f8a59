// Packet sources: pcap files (good, VLAN-tagged, broken header, truncated last record), raw payload files,
// real loopback UDP, replay pacing, and the lidar parameters.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstring>

#include "kart/lidar/params.hpp"
#include "kart/lidar/revolution.hpp"
#include "kart/lidar/sources.hpp"
#include "lidar_test_util.hpp"

namespace kart::lidar {
namespace {

using test::read_file;
using test::TempDir;
using test::write_file;

std::uint32_t le32(const std::uint8_t* p) {
  return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
void put_le32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Rewrites a classic little-endian pcap, inserting an 802.1Q tag (VLAN 5) into every Ethernet frame.
std::vector<std::uint8_t> add_vlan_tags(const std::vector<std::uint8_t>& in) {
  std::vector<std::uint8_t> out(in.begin(), in.begin() + 24);
  std::size_t off = 24;
  while (off + 16 <= in.size()) {
    const std::uint32_t incl = le32(&in[off + 8]);
    const std::uint32_t orig = le32(&in[off + 12]);
    std::uint8_t hdr[16];
    std::memcpy(hdr, &in[off], 16);
    put_le32(hdr + 8, incl + 4);
    put_le32(hdr + 12, orig + 4);
    out.insert(out.end(), hdr, hdr + 16);
    const auto* frame = &in[off + 16];
    out.insert(out.end(), frame, frame + 12);
    const std::uint8_t tag[4] = {0x81, 0x00, 0x00, 0x05};
    out.insert(out.end(), tag, tag + 4);
    out.insert(out.end(), frame + 12, frame + incl);
    off += 16 + incl;
  }
  return out;
}

std::vector<std::vector<std::uint8_t>> all_payloads(PcapReader& reader) {
  std::vector<std::vector<std::uint8_t>> v;
  while (auto d = reader.next()) v.emplace_back(d->payload.begin(), d->payload.end());
  return v;
}

TEST(PcapReaderTest, ReadsEthernetFramesWithAndWithoutAVlanTag) {
  KART_REQUIRE_CAPTURE(path, "velodyne-vlp16-2014.pcap");
  TempDir tmp;
  const auto tagged = tmp.path() / "vlan.pcap";
  write_file(tagged, add_vlan_tags(read_file(path)));
  PcapReader plain(path.string());
  PcapReader vlan(tagged.string());
  const auto a = all_payloads(plain);
  const auto b = all_payloads(vlan);
  ASSERT_EQ(a.size(), 100u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(plain.stats().payloads, 100u);
  EXPECT_EQ(vlan.stats().other_traffic, 0u);
  EXPECT_TRUE(is_pcap_file(tagged.string()));
}

TEST(PcapReaderTest, BrokenHeaderGivesAClearError) {
  KART_REQUIRE_CAPTURE(path, "velodyne-vlp16-2018.pcap");
  TempDir tmp;
  auto bytes = read_file(path);
  bytes[0] = 0x12;
  bytes[1] = 0x34;  // not a pcap magic
  write_file(tmp.path() / "magic.pcap", bytes);
  bytes = read_file(path);
  bytes.resize(10);  // not even a whole file header
  write_file(tmp.path() / "short.pcap", bytes);
  for (const char* name : {"magic.pcap", "short.pcap"}) {
    try {
      PcapReader r((tmp.path() / name).string());
      ADD_FAILURE() << name << " opened";
    } catch (const SourceError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("not a readable pcap"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(PcapReader((tmp.path() / "absent.pcap").string()), SourceError);
}

TEST(PcapReaderTest, TruncatedLastRecordIsCountedAndEarlierPacketsDecode) {
  KART_REQUIRE_CAPTURE(path, "velodyne-vlp16-2014.pcap");
  TempDir tmp;
  auto bytes = read_file(path);
  bytes.resize(bytes.size() - 700);  // the last record (a data packet) loses its tail
  const auto cut = tmp.path() / "cut.pcap";
  write_file(cut, bytes);
  PcapReader reader(cut.string());
  RevolutionBuilder builder(LidarParams{});
  PointCloud out;
  std::uint64_t n = 0;
  while (auto d = reader.next()) {
    builder.add_packet(d->payload, d->host_receive_ns, out);
    ++n;
  }
  EXPECT_EQ(n, 99u);
  EXPECT_EQ(reader.stats().truncated_records, 1u);
  EXPECT_FALSE(reader.end_error().empty());
  EXPECT_EQ(builder.stats().data_packets, 83u);
  EXPECT_EQ(builder.stats().position_packets, 16u);
  EXPECT_EQ(builder.stats().bad_total(), 0u);
}

TEST(RawPayloadReaderTest, TrailingPartialPayloadIsCountedNotReturned) {
  TempDir tmp;
  std::vector<std::uint8_t> bytes;
  for (int k = 0; k < 3; ++k) {
    const auto p = vlp16::encode(test::sweep_content(10.0 * k, 10.0, 1000u + 1327u * k));
    bytes.insert(bytes.end(), p.begin(), p.end());
  }
  bytes.resize(bytes.size() + 600, 0xFF);
  write_file(tmp.path() / "raw.bin", bytes);
  RawPayloadReader reader((tmp.path() / "raw.bin").string());
  RevolutionBuilder builder(LidarParams{});
  PointCloud out;
  int n = 0;
  while (auto d = reader.next()) {
    EXPECT_EQ(d->payload.size(), 1206u);
    builder.add_packet(d->payload, n++, out);
  }
  EXPECT_EQ(n, 3);
  EXPECT_EQ(reader.truncated(), 1u);
  EXPECT_EQ(reader.truncated_bytes(), 600u);
  EXPECT_EQ(builder.stats().data_packets, 3u);
  EXPECT_FALSE(is_pcap_file((tmp.path() / "raw.bin").string()));
  EXPECT_THROW(RawPayloadReader((tmp.path() / "absent.bin").string()), SourceError);
}

TEST(ReplayTest, AsFastAsPossibleDeliversEveryPayloadInOrder) {
  KART_REQUIRE_CAPTURE(path, "velodyne-vlp16-2018.pcap");
  PcapReader reader(path.string());
  ReplayPacer pacer(ReplayPacer::Speed::as_fast_as_possible);
  std::int64_t prev = 0;
  const auto n = replay(reader, pacer, [&](const Datagram& d) {
    EXPECT_GE(d.host_receive_ns, prev);
    prev = d.host_receive_ns;
  });
  EXPECT_EQ(n, 84u);
}

TEST(ReplayTest, RecordedSpeedDeadlinesFollowCaptureTimes) {
  // Deadlines only (no timing assertion): each is start + capture offset / rate, independent of lateness.
  ReplayPacer pacer(ReplayPacer::Speed::recorded, 1000.0);
  const std::int64_t d0 = pacer.wait(5'000'000'000LL);
  const std::int64_t d1 = pacer.wait(5'001'000'000LL);  // 1 ms later at 1000x: 1 us
  const std::int64_t d2 = pacer.wait(5'003'000'000LL);
  EXPECT_EQ(d1 - d0, 1000);
  EXPECT_EQ(d2 - d0, 3000);
}

class UdpSender {
 public:
  explicit UdpSender(int port) : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {
    addr_.sin_family = AF_INET;
    addr_.sin_port = htons(static_cast<std::uint16_t>(port));
    addr_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~UdpSender() { ::close(fd_); }
  bool send(const std::vector<std::uint8_t>& bytes) {
    return ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&addr_), sizeof addr_) ==
           static_cast<ssize_t>(bytes.size());
  }

 private:
  int fd_;
  sockaddr_in addr_{};
};

TEST(UdpReceiverTest, ReceivesOverLoopbackAndDetectsOversizeDatagrams) {
  UdpReceiver rx("127.0.0.1", 0, 4 * 1024 * 1024);
  ASSERT_GT(rx.port(), 0);
  EXPECT_GT(rx.rcvbuf_granted_bytes(), 0);
  EXPECT_EQ(rx.rcvbuf_requested_bytes(), 4 * 1024 * 1024);
  EXPECT_FALSE(rx.receive(std::chrono::milliseconds(10)).has_value());  // nothing sent yet: a clean timeout

  UdpSender tx(rx.port());
  constexpr int kPackets = 40;
  std::vector<std::vector<std::uint8_t>> sent;
  for (int k = 0; k < kPackets; ++k) {
    sent.push_back(test::to_vector(vlp16::encode(test::sweep_content(0.4 * 12 * k, 10.0, 1000u + 1327u * k))));
    if (k == 10) sent.push_back(std::vector<std::uint8_t>(65000, 0x5A));  // a 64 KB datagram
    if (k == 20) sent.push_back(std::vector<std::uint8_t>(sent.back().begin(), sent.back().begin() + 700));
  }
  for (const auto& s : sent) ASSERT_TRUE(tx.send(s));

  RevolutionBuilder builder(LidarParams{});
  PointCloud out;
  std::size_t got = 0;
  while (got < sent.size()) {
    auto d = rx.receive(std::chrono::milliseconds(2000));
    ASSERT_TRUE(d.has_value()) << "timed out after " << got << " of " << sent.size() << " datagrams";
    EXPECT_EQ(d->size_bytes, sent[got].size());
    EXPECT_EQ(std::vector<std::uint8_t>(d->payload.begin(), d->payload.end()), sent[got]);
    EXPECT_GT(d->host_receive_ns, 0);
    builder.add_packet(d->payload, d->host_receive_ns, out);
    ++got;
  }
  EXPECT_EQ(rx.stats().datagrams, sent.size());
  EXPECT_EQ(rx.stats().oversize, 1u);
  EXPECT_EQ(builder.stats().data_packets, static_cast<std::uint64_t>(kPackets));
  EXPECT_EQ(builder.stats().bad_count(BadPacket::oversize), 1u);
  EXPECT_EQ(builder.stats().bad_count(BadPacket::truncated), 1u);
}

TEST(UdpReceiverTest, BadAddressIsASetupError) {
  EXPECT_THROW(UdpReceiver("not-an-address", 2368, 1 << 20), SourceError);
  EXPECT_THROW(UdpReceiver("127.0.0.1", 70000, 1 << 20), SourceError);
}

TEST(LidarParamsTest, ShippedProfileLoadsWithTheDocumentedDefaults) {
  const LidarParams p = load_lidar_file(std::string(KART_SOURCE_DIR) + "/profiles/kart/lidar.yaml");
  const LidarParams d;
  EXPECT_EQ(p.model, "VLP-16");
  EXPECT_DOUBLE_EQ(p.min_range_m, 0.3);
  EXPECT_DOUBLE_EQ(p.max_range_m, d.max_range_m);
  EXPECT_DOUBLE_EQ(p.cut_azimuth_deg, d.cut_azimuth_deg);
  EXPECT_EQ(p.publish_partial_revolutions, d.publish_partial_revolutions);
  EXPECT_EQ(p.udp_address, "0.0.0.0");
  EXPECT_EQ(p.udp_port, 2368);
  EXPECT_EQ(p.position_port, 8308);
  EXPECT_EQ(p.rcvbuf_bytes, 4 * 1024 * 1024);
}

TEST(LidarParamsTest, UnknownKeysAndBadValuesAreRejected) {
  auto load = [](const std::string& text) {
    config::Reader r = config::Reader::from_string(text);
    return load_lidar(r);
  };
  EXPECT_DOUBLE_EQ(load("cut_azimuth_deg: 45.5\nudp: {port: 2370}").cut_azimuth_deg, 45.5);
  EXPECT_EQ(load("udp: {port: 2370}").udp_port, 2370);
  EXPECT_THROW(load("min_range: 0.3"), config::ConfigError);         // unit missing from the name
  EXPECT_THROW(load("udp: {prot: 2368}"), config::ConfigError);      // typo in a nested key
  EXPECT_THROW(load("model: HDL-32E"), config::ConfigError);
  EXPECT_THROW(load("cut_azimuth_deg: 360"), config::ConfigError);
  EXPECT_THROW(load("min_range_m: -1"), config::ConfigError);
  EXPECT_THROW(load("max_range_m: 0.2"), config::ConfigError);
  EXPECT_THROW(load("udp: {rcvbuf_bytes: 10}"), config::ConfigError);
  EXPECT_THROW(load("udp: {port: 0}"), config::ConfigError);
}

}  // namespace
}  // namespace kart::lidar
