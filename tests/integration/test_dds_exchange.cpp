// Two `kart` processes exchange every message type over DDS on one host; what arrives must be exactly what was
// sent (content digests), including a 660 KB and a 2.6 MB point cloud, with no sample missing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <csignal>

#include <nlohmann/json.hpp>

#include "process.hpp"

namespace {
using namespace std::chrono_literals;
using kart::test::Process;

struct Sample {
  int index;
  std::string digest;
  long long size;
};

std::map<int, Sample> parse(const std::vector<std::string>& lines, const std::string& event) {
  std::map<int, Sample> out;
  for (const auto& l : lines) {
    // `kart topic` prints one JSON object a line: {"event", "topic", "index", "stamp_ns", "size", "digest"}.
    const auto j = nlohmann::json::parse(l, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object()) {
      ADD_FAILURE() << "not a JSON object: " << l;
      continue;
    }
    if (j.value("event", "") != event) continue;
    // Receivers number samples in arrival order; the stamp names the sample sent (index = stamp step).
    const auto stamp = j.at("stamp_ns").get<long long>();
    const int sent_index = static_cast<int>((stamp - 1700000000000000000LL) / 100000000LL);
    out[sent_index] = Sample{sent_index, j.at("digest").get<std::string>(), j.at("size").get<long long>()};
  }
  return out;
}

std::string profile(const std::string& name) { return kart::test::profiles_dir() + "/dds/" + name; }

struct Exchange {
  std::map<int, Sample> sent, received;
  std::string pub_err, echo_err;
};

// Starts an echo, waits until it has matched the publisher, then lets the publisher go: no sample is sent
// before both sides know each other.
Exchange exchange(const std::string& topic, int count, std::size_t size, const std::string& profile_file,
                  bool ros_types = false, const std::vector<std::string>& extra = {}) {
  const std::string kart = kart::test::kart_bin();
  std::vector<std::string> echo_args = {kart, "topic", "echo", topic, "--count", std::to_string(count),
                                        "--timeout-s", "60", "--dds-profiles", profile_file};
  if (ros_types) echo_args.push_back("--ros-types");
  echo_args.insert(echo_args.end(), extra.begin(), extra.end());
  std::vector<std::string> pub_args = {kart, "topic", "pub", topic, "--count", std::to_string(count), "--size",
                                       std::to_string(size), "--rate-hz", "10", "--go-on-stdin", "--timeout-s", "60",
                                       "--dds-profiles", profile_file};
  pub_args.insert(pub_args.end(), extra.begin(), extra.end());
  Process echo(echo_args);
  Process pub(pub_args);
  Exchange ex;
  const bool echo_matched = echo.wait_for_text("\"event\":\"matched\"", 30s).has_value();
  const bool pub_matched = pub.wait_for_text("\"event\":\"matched\"", 30s).has_value();
  if (echo_matched && pub_matched) {
    pub.write_stdin("go\n");
    pub.close_stdin();
    pub.wait(60s);
    echo.wait(60s);
  }
  EXPECT_TRUE(echo_matched) << echo.err_text();
  EXPECT_TRUE(pub_matched) << pub.err_text();
  ex.sent = parse(pub.out_lines(), "sent");
  ex.received = parse(echo.out_lines(), "received");
  ex.pub_err = pub.err_text();
  ex.echo_err = echo.err_text();
  return ex;
}

void expect_identical(const Exchange& ex, int count) {
  ASSERT_EQ(static_cast<int>(ex.sent.size()), count) << ex.pub_err;
  EXPECT_EQ(ex.received.size(), ex.sent.size()) << "samples were lost\n" << ex.echo_err;
  for (const auto& [i, s] : ex.sent) {
    auto it = ex.received.find(i);
    if (it == ex.received.end()) {
      ADD_FAILURE() << "sample " << i << " never arrived";
      continue;
    }
    EXPECT_EQ(it->second.digest, s.digest) << "sample " << i << " arrived changed";
    EXPECT_EQ(it->second.size, s.size);
  }
}

class DdsExchange : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  }
};

struct Case {
  const char* topic;
  std::size_t size;
  long long expect_bytes;  // size reported for a sample (data bytes for clouds and grids), 0 to skip the check
};

TEST_F(DdsExchange, EveryMessageTypeArrivesIntactOnTheSingleHostProfile) {
  const Case cases[] = {
      {"rt/kart/lidar/points", 27500, 27500LL * 24},    // 660 KB: a VLP-16 revolution
      {"rt/kart/lidar/points", 110000, 110000LL * 24},  // 2.6 MB: a 64-beam revolution
      {"rt/kart/perception/costmap", 200 * 200, 200 * 200},
      {"rt/kart/perception/costmap", 400 * 400, 400 * 400},
      {"rt/kart/planning/path", 120, 120},
      {"rt/kart/planning/goal", 1, 1},
      {"rt/kart/cmd", 1, 1},
      {"rt/kart/vehicle/state", 1, 1},
      {"rt/kart/driver/request", 1, 1},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(c.topic) + " size " + std::to_string(c.size));
    const Exchange ex = exchange(c.topic, 6, c.size, profile("single_host.xml"));
    expect_identical(ex, 6);
    if (!ex.sent.empty() && c.expect_bytes) {
      EXPECT_EQ(ex.sent.begin()->second.size, c.expect_bytes);
    }
  }
}

TEST_F(DdsExchange, RosShapedUnboundedReadersReceiveWhatTheKartWriters) {
  // A reader generated from the unbounded ROS definitions (sequence<uint8>, string), in another process, reads
  // the bounded twins the kart writes: the two are the same on the wire.
  for (const std::string& file : {profile("single_host.xml"), profile("udp_loopback.xml")}) {
    SCOPED_TRACE(file);
    expect_identical(exchange("rt/kart/lidar/points", 5, 27500, file, /*ros_types=*/true), 5);
    expect_identical(exchange("rt/kart/perception/costmap", 5, 400 * 400, file, /*ros_types=*/true), 5);
  }
}

TEST_F(DdsExchange, TopicAndTypeNamesOnTheWireAreTheRos2Ones) {
  if (std::system("command -v tshark >/dev/null 2>&1") != 0) GTEST_SKIP() << "tshark is not installed";
  const std::string dir = kart::test::temp_dir("tshark");
  const std::string capture = dir + "/discovery.pcapng";
  // Capture UDP on loopback while the exchange runs with the UDP-loopback profile (every RTPS message on UDP).
  Process tshark({"tshark", "-i", "lo", "-f", "udp", "-w", capture});
  ASSERT_TRUE(tshark.wait_for_stderr("Capturing on", 30s)) << tshark.err_text();
  const std::map<std::string, std::string> expected = {
      {"rt/kart/lidar/points", "sensor_msgs::msg::dds_::PointCloud2_"},
      {"rt/kart/perception/costmap", "nav_msgs::msg::dds_::OccupancyGrid_"},
      {"rt/kart/planning/path", "nav_msgs::msg::dds_::Path_"},
      {"rt/kart/planning/goal", "geometry_msgs::msg::dds_::PointStamped_"},
      {"rt/kart/cmd", "ackermann_msgs::msg::dds_::AckermannDriveStamped_"},
      {"rt/kart/vehicle/state", "kart_msgs::msg::dds_::VehicleState_"},
  };
  for (const auto& [topic, type] : expected) expect_identical(exchange(topic, 2, 100, profile("udp_loopback.xml")), 2);
  tshark.signal(SIGINT);
  ASSERT_TRUE(tshark.wait(30s).has_value());
  const auto r = kart::test::run({"tshark", "-r", capture, "-Y", "rtps.param.topicName", "-T", "fields", "-E",
                                  "occurrence=f", "-e", "rtps.param.topicName", "-e", "rtps.param.typeName"},
                                 120s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::map<std::string, std::set<std::string>> seen;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);) {
    const auto tab = line.find('\t');
    if (tab != std::string::npos) seen[line.substr(0, tab)].insert(line.substr(tab + 1));
  }
  for (const auto& [topic, type] : expected) {
    ASSERT_TRUE(seen.count(topic)) << topic << " was not announced on the wire";
    EXPECT_EQ(seen[topic], std::set<std::string>{type}) << topic;
  }
  for (const auto& [topic, types] : seen) EXPECT_EQ(topic.rfind("rt/kart/", 0), 0u) << "unexpected topic " << topic;
}

}  // namespace

namespace {

std::uint64_t loopback_bytes() {
  std::ifstream in("/sys/class/net/lo/statistics/tx_bytes");
  std::uint64_t v = 0;
  in >> v;
  return v;
}

// Bytes that crossed loopback (UDP) while 6 clouds of 2.6 MB were exchanged with `profile_file`.
std::uint64_t loopback_bytes_for_clouds(const std::string& profile_file, std::uint64_t* payload) {
  const std::uint64_t before = loopback_bytes();
  const Exchange ex = exchange("rt/kart/lidar/points", 6, 110000, profile_file);
  const std::uint64_t after = loopback_bytes();
  expect_identical(ex, 6);
  *payload = 6ull * 110000ull * 24ull;
  return after - before;
}

TEST_F(DdsExchange, PointCloudsTravelByDataSharingNotOverUdp) {
  std::uint64_t payload = 0;
  // Control: with the UDP-loopback profile the clouds must show up on loopback, so the measurement can see them.
  const std::uint64_t udp = loopback_bytes_for_clouds(profile("udp_loopback.xml"), &payload);
  EXPECT_GT(udp, payload) << "the control run did not move the clouds over loopback";

  // Single-host profile: no shared-memory transport, UDP on loopback, and data-sharing ON for the large topics
  // (the writer cannot even be created without it). The clouds do not cross loopback: only data-sharing can have
  // carried them; discovery and the other topics are small.
  const std::uint64_t single = loopback_bytes_for_clouds(profile("single_host.xml"), &payload);
  EXPECT_LT(single, payload / 20) << "clouds crossed loopback: a silent fallback from data-sharing";
}

}  // namespace

namespace {
TEST_F(DdsExchange, DiscoveryServerClientsFindEachOtherWithoutMulticast) {
  if (std::system("command -v fastdds >/dev/null 2>&1") != 0) GTEST_SKIP() << "fastdds (fastdds-tools) is not installed";
  // A discovery server on loopback, and two clients of it with the discovery-server profile bound to `lo`.
  Process server({"fastdds", "discovery", "-i", "0", "-l", "127.0.0.1", "-p", "11811"});
  ASSERT_TRUE(server.wait_for_text("Server is running", 30s)) << server.err_text();
  const std::vector<std::string> extra = {"--dds-interface", "lo", "--discovery-server", "127.0.0.1:11811"};
  expect_identical(exchange("rt/kart/cmd", 4, 1, profile("discovery_client.xml"), false, extra), 4);
  expect_identical(exchange("rt/kart/lidar/points", 3, 27500, profile("discovery_client.xml"), false, extra), 3);
  server.signal(SIGINT);
  server.wait(10s);
}
}  // namespace
