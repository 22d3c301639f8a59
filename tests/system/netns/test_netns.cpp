// Several hosts, played by two network namespaces joined by a veth pair: the simulator and the driver on the
// "kart" host, perception and the planner on the "compute" host, each participant its own process
// (`ip netns exec NS kart PARTICIPANT ...`, with the flags `kart up --sim` uses) and the multi-host UDP profiles
// bound to the veth. The tests show that laps complete as on one host, with multicast discovery and through a
// discovery server, that the clouds really cross the veth (its byte counters: the namespaces still share
// /dev/shm, where data-sharing could carry them unseen), and that a link cut mid-lap stops the kart through the
// driver's watchdog, after which it drives on once the link is back and the operator re-arms it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <net/if.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "process.hpp"
#include "report.hpp"

namespace {
using namespace std::chrono_literals;
using kart::test::Process;

constexpr int kKartHost = 0;     // the simulator (LiDAR and kart) and the driver
constexpr int kComputeHost = 1;  // perception and the planner
// One DDS domain per test (this label owns 50..54), so that runs in parallel cannot hear each other.
constexpr int kDomainMulticast = 50, kDomainServer = 51, kDomainLinkCut = 52, kDomainOneHost = 53;
// PointCloud2 point: x, y, z, intensity (float32), ring (uint16, padded), time (float32): see convert.cpp.
constexpr double kPointStepBytes = 24.0;


double number(const std::string& json, const std::string& key) {
  const auto v = kart::test::json_number(json, key);
  if (!v) {
    ADD_FAILURE() << "no " << key << " in the report:\n" << json;
    return std::nan("");
  }
  return *v;
}
std::string text(const std::string& json, const std::string& key) {
  return kart::test::json_text(json, key).value_or("");
}
// "latency_ms": {"p50": 1.2, "p99": 3.4, ...}
double latency(const std::string& json, const std::string& which) {
  const auto v = kart::test::json_member_number(json, "latency_ms", which);
  if (!v) {
    ADD_FAILURE() << "no latency_ms." << which << " in the report:\n" << json;
    return std::nan("");
  }
  return *v;
}

double wall_now_s() {
  struct timespec ts {};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}
// The participants' log lines carry CLOCK_MONOTONIC seconds (steady_clock), which no namespace changes.
double mono_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
std::optional<double> log_stamp_s(const std::string& line) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex("^\\[ *([0-9.]+)\\]"))) return std::nullopt;
  return std::stod(m[1]);
}

// Waits for a stdout line past the first `skip` lines (each wait examines every line once, in order).
std::optional<std::string> wait_for_line_after(Process& p, std::size_t skip,
                                               const std::function<bool(const std::string&)>& pred,
                                               std::chrono::milliseconds timeout) {
  std::size_t index = 0;
  return p.wait_for_line([&](const std::string& l) { return index++ >= skip && pred(l); }, timeout);
}

// "driving: lap 1/3, 41.2 m, 7.53 m/s, sim 12.3 s, ..." -> distance, speed, sim time.
struct Progress {
  double distance_m = 0, speed_mps = 0, sim_s = 0;
};
std::optional<Progress> driving(const std::string& line) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex("^driving: lap [0-9]+/[0-9]+, ([0-9.]+) m, (-?[0-9.]+) m/s, sim ([0-9.]+) s")))
    return std::nullopt;
  return Progress{std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
}

// --- two hosts -------------------------------------------------------------------------------------------

// Two network namespaces joined by a veth pair, 10.231.SUBNET.1 (kart host) and .2 (compute host). The names
// carry this program's pid and the subnet, so that parallel runs and successive tests cannot collide.
class NetnsPair {
 public:
  explicit NetnsPair(int subnet) {
    const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(subnet);
    for (int h = 0; h < 2; ++h) {
      ns_[h] = "kartns-" + tag + (h == kKartHost ? "-a" : "-b");
      veth_[h] = "kv" + tag + (h == kKartHost ? "a" : "b");  // at most 2 + 7 + 1 + 3 + 1 = 14 characters
      address_[h] = "10.231." + std::to_string(subnet) + (h == kKartHost ? ".1" : ".2");
    }
  }
  ~NetnsPair() { destroy(); }
  NetnsPair(const NetnsPair&) = delete;
  NetnsPair& operator=(const NetnsPair&) = delete;

  /// Creates both namespaces and the link; returns what failed, or an empty string.
  std::string create() {
    remove_stale();
    created_ = true;  // from here on, whatever part exists is removed again
    for (int h = 0; h < 2; ++h)
      if (auto e = ip({"netns", "add", ns_[h]}); !e.empty()) return e;
    if (auto e = ip({"link", "add", veth_[0], "netns", ns_[0], "type", "veth", "peer", "name", veth_[1], "netns", ns_[1]});
        !e.empty())
      return e;
    for (int h = 0; h < 2; ++h) {
      for (const auto& cmd : std::vector<std::vector<std::string>>{
               {"-n", ns_[h], "link", "set", "lo", "up"},
               {"-n", ns_[h], "addr", "add", address_[h] + "/24", "dev", veth_[h]},
               {"-n", ns_[h], "link", "set", veth_[h], "multicast", "on", "up"}})
        if (auto e = ip(cmd); !e.empty()) return e;
    }
    return multicast_routes();
  }

  /// Fast DDS's discovery multicast (239.255.0.1) leaves only with a route for it; an interface that goes down
  /// loses its routes, so this is done again after the link comes back.
  std::string multicast_routes() {
    for (int h = 0; h < 2; ++h)
      if (auto e = ip({"-n", ns_[h], "route", "replace", "224.0.0.0/4", "dev", veth_[h]}); !e.empty()) return e;
    return "";
  }

  /// Sets the veth down or up from a thread that enters the namespace, and says when: with no process to start,
  /// the moment is known to a few microseconds even on a loaded machine.
  struct LinkChange {
    double wall_s = 0, mono_s = 0;  // just before the change (CLOCK_REALTIME, CLOCK_MONOTONIC)
    double took_s = 0;
    std::string error;
  };
  LinkChange change_link(int host, bool up) const {
    LinkChange c;
    std::thread t([&] {
      const int ns_fd = ::open(("/run/netns/" + ns_[host]).c_str(), O_RDONLY | O_CLOEXEC);
      if (ns_fd < 0 || ::setns(ns_fd, CLONE_NEWNET) != 0) {
        c.error = "cannot enter " + ns_[host] + ": " + std::strerror(errno);
        if (ns_fd >= 0) ::close(ns_fd);
        return;
      }
      ::close(ns_fd);
      const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
      struct ifreq ifr {};
      std::snprintf(ifr.ifr_name, IFNAMSIZ, "%s", veth_[host].c_str());
      if (fd < 0 || ::ioctl(fd, SIOCGIFFLAGS, &ifr) != 0) {
        c.error = "cannot read the flags of " + veth_[host] + ": " + std::strerror(errno);
      } else {
        ifr.ifr_flags = static_cast<short>(up ? (ifr.ifr_flags | IFF_UP) : (ifr.ifr_flags & ~IFF_UP));
        c.wall_s = wall_now_s();
        c.mono_s = mono_now_s();
        if (::ioctl(fd, SIOCSIFFLAGS, &ifr) != 0) c.error = "cannot set " + veth_[host] + ": " + std::strerror(errno);
        c.took_s = mono_now_s() - c.mono_s;
      }
      if (fd >= 0) ::close(fd);
    });
    t.join();
    return c;
  }

  /// The veth's byte counter (tx_bytes or rx_bytes) as that namespace sees it.
  std::uint64_t bytes(int host, const std::string& counter) const {
    const auto r = kart::test::run(
        {"ip", "netns", "exec", ns_[host], "cat", "/sys/class/net/" + veth_[host] + "/statistics/" + counter}, 30s);
    if (r.exit_code != 0) {
      ADD_FAILURE() << "cannot read " << counter << " of " << veth_[host] << ": " << r.err;
      return 0;
    }
    return std::stoull(r.out);
  }

  std::vector<std::string> exec(int host, std::vector<std::string> argv) const {
    std::vector<std::string> a = {"ip", "netns", "exec", ns_[host]};
    a.insert(a.end(), argv.begin(), argv.end());
    return a;
  }
  const std::string& veth(int host) const { return veth_[host]; }
  const std::string& address(int host) const { return address_[host]; }

 private:
  static std::string ip(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {"ip"};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto r = kart::test::run(argv, 30s);
    if (r.exit_code == 0) return "";
    std::string cmd;
    for (const auto& a : argv) cmd += a + " ";
    return cmd + "failed (exit " + std::to_string(r.exit_code) + "): " + r.err;
  }

  // Ends what is still running in a namespace of ours (the test started it) and deletes the namespace; the veth
  // goes with it.
  static void remove_namespace(const std::string& ns) {
    const auto pids = kart::test::run({"ip", "netns", "pids", ns}, 30s);
    std::stringstream in(pids.out);
    for (long pid = 0; in >> pid;)
      if (pid > 1) ::kill(static_cast<pid_t>(pid), SIGKILL);
    kart::test::run({"ip", "netns", "del", ns}, 30s);
  }

  // Namespaces of this label left by a run that was killed (its pid no longer exists).
  static void remove_stale() {
    const auto list = kart::test::run({"ip", "netns", "list"}, 30s);
    std::stringstream in(list.out);
    for (std::string line; std::getline(in, line);) {
      std::smatch m;
      if (!std::regex_search(line, m, std::regex("^(kartns-([0-9]+)-[0-9]+-[ab])"))) continue;
      const pid_t owner = static_cast<pid_t>(std::stol(m[2]));
      if (::kill(owner, 0) != 0 && errno == ESRCH) remove_namespace(m[1]);
    }
  }

  void destroy() {
    if (!created_) return;
    for (int h = 0; h < 2; ++h) remove_namespace(ns_[h]);
    created_ = false;
  }

  std::array<std::string, 2> ns_, veth_, address_;
  bool created_ = false;
};

// How the participants find each other: the DDS profile file, the domain and, for a server, its address.
struct Deployment {
  const NetnsPair& net;
  int domain;
  std::string profiles_file;
  std::string discovery_server;  // HOST:PORT, or empty for multicast discovery

  /// `kart ARGS...` on one host, with the DDS flags every participant takes there.
  std::vector<std::string> kart(int host, std::vector<std::string> args) const {
    std::vector<std::string> a = {kart::test::kart_bin()};
    a.insert(a.end(), args.begin(), args.end());
    a.insert(a.end(), {"--dds-profiles", profiles_file, "--dds-interface", net.veth(host), "--domain",
                       std::to_string(domain)});
    if (!discovery_server.empty()) a.insert(a.end(), {"--discovery-server", discovery_server});
    return net.exec(host, a);
  }
};

// The four participants, started as `kart up --sim` starts them (src/participants/up/up.cpp), each in the
// namespace of its host. The LiDAR packets and the CAN-over-UDP frames stay on the kart host's own loopback.
struct Stack {
  std::unique_ptr<Process> planner, perception, driver, sim;

  Stack(const Deployment& d, bool lockstep, const std::vector<std::string>& sim_args) {
    const std::string cfg = kart::test::profiles_dir() + "/kart";
    const std::string vehicle = cfg + "/vehicle.yaml";
    std::vector<std::string> pl = {"planner", "--vehicle", vehicle, "--config", cfg + "/planner.yaml", "--mode", "fast"};
    std::vector<std::string> pe = {"perception", "--vehicle", vehicle, "--config", cfg + "/perception.yaml"};
    std::vector<std::string> dr = {"driver", "--vehicle", vehicle, "--lidar-config", cfg + "/lidar.yaml",
                                   "--can-config", cfg + "/can.yaml", "--lidar-bind", "127.0.0.1:2368",
                                   "--can", "udp://127.0.0.1:47001"};
    std::vector<std::string> si = {"sim", "--vehicle", vehicle, "--lidar-to", "127.0.0.1:2368", "--can-bind",
                                   "127.0.0.1:47001", "--mode", "fast"};
    if (lockstep) {
      // As in `kart up --lockstep`: the simulated kart does not move while the stack computes, so the age limits
      // are relaxed and a loaded machine cannot change the lap.
      pl.insert(pl.end(), {"--max-grid-age-s", "2.0"});
      pe.insert(pe.end(), {"--max-cloud-age-s", "2.0"});
      dr.insert(dr.end(), {"--watchdog-timeout-s", "2.0", "--max-command-age-s", "2.0"});
      si.push_back("--lockstep");
    }
    si.insert(si.end(), sim_args.begin(), sim_args.end());
    // Downstream first, so that nothing the driver publishes at start goes unread.
    planner = std::make_unique<Process>(d.kart(kComputeHost, pl));
    perception = std::make_unique<Process>(d.kart(kComputeHost, pe));
    driver = std::make_unique<Process>(d.kart(kKartHost, dr));
    sim = std::make_unique<Process>(d.kart(kKartHost, si));
  }

  /// Stops the participants (the simulator has ended or is ended first) and says which did not exit cleanly.
  std::string stop() {
    std::string problems;
    if (sim->running()) sim->signal(SIGINT);
    if (!sim->wait(60s)) problems += "the simulator did not stop; ";
    for (auto* p : {planner.get(), perception.get(), driver.get()}) p->signal(SIGTERM);
    for (auto [name, p] : {std::pair{"planner", planner.get()}, {"perception", perception.get()},
                           {"driver", driver.get()}}) {
      const auto code = p->wait(30s);
      if (!code) problems += std::string(name) + " did not stop; ";
      else if (*code != 0 && *code != 128 + SIGTERM)
        problems += std::string(name) + " exited with " + std::to_string(*code) + "; ";
    }
    return problems;
  }

  /// The first participant that is no longer running, or an empty string.
  std::string dead() {
    for (auto [name, p] : {std::pair{"sim", sim.get()}, {"driver", driver.get()}, {"perception", perception.get()},
                           {"planner", planner.get()}})
      if (!p->running()) return name;
    return "";
  }

  /// Writes each participant's stderr to DIR/NAME.log (read them when a test fails).
  void save_logs(const std::string& dir) const {
    for (auto [name, p] : {std::pair{"sim", sim.get()}, {"driver", driver.get()}, {"perception", perception.get()},
                           {"planner", planner.get()}}) {
      std::ofstream out(dir + "/" + name + ".log");
      for (const auto& l : p->err_lines()) out << l << "\n";
      if (std::string(name) == "sim")
        for (const auto& l : p->out_lines()) out << l << "\n";
    }
  }

  std::string logs() const {
    std::string s;
    for (auto [name, p] : {std::pair{"sim", sim.get()}, {"driver", driver.get()}, {"perception", perception.get()},
                           {"planner", planner.get()}}) {
      s += "--- " + std::string(name) + " stderr (last lines):\n";
      const auto lines = p->err_lines();
      for (std::size_t i = lines.size() > 25 ? lines.size() - 25 : 0; i < lines.size(); ++i) s += lines[i] + "\n";
    }
    return s;
  }
};

// "LiDAR stopping: 530 clouds published (last 15234 points, ...)" from the driver's log at shutdown (or the
// periodic "LiDAR running: ..." line before it).
std::pair<double, double> clouds_published(const Process& driver) {
  std::smatch m;
  std::pair<double, double> found{0, 0};
  for (const auto& l : driver.err_lines())
    if (std::regex_search(l, m, std::regex("LiDAR [a-z]+: ([0-9]+) clouds published \\(last ([0-9]+) points")))
      found = {std::stod(m[1]), std::stod(m[2])};
  if (found.first == 0) ADD_FAILURE() << "the driver did not report the clouds it published";
  return found;
}

class TwoHosts : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty() || kart::test::profiles_dir().empty())
      GTEST_SKIP() << "KART_BIN and KART_PROFILES are not set";
    if (::geteuid() != 0) GTEST_SKIP() << "network namespaces need root (ip netns add)";
    if (kart::test::run({"ip", "-V"}, 10s).exit_code != 0) GTEST_SKIP() << "iproute2 (ip) is not installed";
  }

  // Creates the pair or skips: a machine (or container) may forbid namespaces even to root.
  bool make_net(NetnsPair& net) {
    const std::string e = net.create();
    if (e.empty()) return true;
    skip_reason_ = "cannot create network namespaces here: " + e;
    return false;
  }
  std::string skip_reason_;
};

struct LapOverTheVeth {
  std::string report;
  std::uint64_t tx_bytes = 0, rx_bytes = 0;  // on the kart host's veth during the run
  double clouds = 0, cloud_points = 0;
  std::string driver_dds;  // the driver's account of its DDS profile (transports, discovery)
};

// One lockstep lap of the built-in track with the participants split over the two hosts.
LapOverTheVeth lockstep_lap(const NetnsPair& net, const Deployment& d, const std::string& name) {
  const std::string dir = kart::test::temp_dir(name);
  LapOverTheVeth r;
  const std::uint64_t tx0 = net.bytes(kKartHost, "tx_bytes"), rx0 = net.bytes(kKartHost, "rx_bytes");
  Stack stack(d, /*lockstep=*/true, {"--laps", "1", "--report", dir + "/report.json", "--timeout-s", "600"});
  const auto code = stack.sim->wait(660s);
  EXPECT_TRUE(code.has_value()) << "the simulator did not finish\n" << stack.logs();
  EXPECT_EQ(code.value_or(-1), 0) << stack.logs();
  const std::string problems = stack.stop();
  stack.save_logs(dir);
  EXPECT_TRUE(problems.empty()) << problems << "\n" << stack.logs();
  r.tx_bytes = net.bytes(kKartHost, "tx_bytes") - tx0;
  r.rx_bytes = net.bytes(kKartHost, "rx_bytes") - rx0;
  std::tie(r.clouds, r.cloud_points) = clouds_published(*stack.driver);
  for (const auto& l : stack.driver->err_lines())
    if (l.find("kart_driver: profile") != std::string::npos) r.driver_dds = l;
  r.report = kart::test::read_file(dir + "/report.json");
  return r;
}

void expect_clean_lap_over_the_veth(const LapOverTheVeth& r) {
  ASSERT_FALSE(r.report.empty()) << "no report";
  EXPECT_EQ(text(r.report, "result"), "completed") << r.report;
  EXPECT_EQ(number(r.report, "laps_completed"), 1) << r.report;
  EXPECT_EQ(number(r.report, "cone_hits"), 0) << r.report;
  EXPECT_LE(number(r.report, "frames_dropped"), 2) << r.report;
  // Every cloud the driver published went from the kart host to perception on the compute host. Data-sharing
  // through the /dev/shm both namespaces see would carry them without a byte on the veth; over UDP each cloud
  // adds its serialized size (points x 24 bytes; the last cloud's count stands for all: ground returns dominate).
  const double frames = number(r.report, "frames");
  const double cloud_bytes = r.cloud_points * kPointStepBytes;
  const double expected = std::min(frames, r.clouds) * cloud_bytes;
  std::printf("veth (kart host): %.1f MB out, %.2f MB in; %0.f frames, %.0f clouds of about %.0f KB -> %.1f MB expected "
              "out at least\n",
              r.tx_bytes * 1e-6, r.rx_bytes * 1e-6, frames, r.clouds, cloud_bytes * 1e-3, 0.8 * expected * 1e-6);
  EXPECT_GT(frames, 100) << r.report;
  EXPECT_GT(r.cloud_points, 1000);
  EXPECT_GE(static_cast<double>(r.tx_bytes), 0.8 * expected)
      << "the clouds did not cross the veth: data-sharing or shared memory carried them";
  // The commands and the vehicle state come back; the cost grid stays on the compute host (perception and the
  // planner are both there), so far less comes in than goes out.
  EXPECT_LT(static_cast<double>(r.rx_bytes), 0.1 * static_cast<double>(r.tx_bytes));
}

TEST_F(TwoHosts, LockstepLapWithMulticastDiscoveryCarriesTheCloudsOverTheVeth) {
  NetnsPair net(1);
  if (!make_net(net)) GTEST_SKIP() << skip_reason_;
  const Deployment d{net, kDomainMulticast, kart::test::profiles_dir() + "/dds/multi_host.xml", ""};
  const LapOverTheVeth r = lockstep_lap(net, d, "netns-multicast");
  expect_clean_lap_over_the_veth(r);
  EXPECT_NE(r.driver_dds.find("UDPv4(" + net.address(kKartHost)), std::string::npos) << r.driver_dds;
  std::printf("two hosts (multicast discovery) report:\n%s\n", r.report.c_str());

  // The same lap on one host with the default profile (data-sharing, loopback), for the latency figure.
  const std::string dir = kart::test::temp_dir("netns-one-host");
  const auto one = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "1", "--report",
                                    dir + "/report.json", "--domain", std::to_string(kDomainOneHost), "--timeout-s",
                                    "600"},
                                   660s);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const std::string single = kart::test::read_file(dir + "/report.json");
  EXPECT_EQ(text(single, "result"), "completed") << single;
  std::printf("sensor-to-command latency (lockstep lap): one host p50 %.2f ms, p99 %.2f ms; two hosts over the veth "
              "(multi_host.xml) p50 %.2f ms, p99 %.2f ms\n",
              latency(single, "p50"), latency(single, "p99"), latency(r.report, "p50"), latency(r.report, "p99"));
}

TEST_F(TwoHosts, LockstepLapThroughADiscoveryServer) {
  if (kart::test::run({"sh", "-c", "command -v fast-discovery-server"}, 10s).exit_code != 0)
    GTEST_SKIP() << "fast-discovery-server (Debian fastdds-tools) is not installed";
  NetnsPair net(2);
  if (!make_net(net)) GTEST_SKIP() << skip_reason_;
  // The server on the kart host, restricted to its veth like the clients (profiles/dds/discovery_server.xml says
  // why a server on all interfaces cannot answer the clients on its own host). `fastdds discovery -x FILE` runs
  // this same program through a Python wrapper, which would outlive a signal sent to it.
  const std::string port = "11811";
  std::string xml = kart::test::read_file(kart::test::profiles_dir() + "/dds/discovery_server.xml");
  ASSERT_FALSE(xml.empty());
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"@KART_INTERFACE_ADDRESS@", net.address(kKartHost)},
                                 {"@KART_DISCOVERY_SERVER_PORT@", port}})
    for (auto at = xml.find(from); at != std::string::npos; at = xml.find(from, at + to.size())) xml.replace(at, from.size(), to);
  const std::string server_xml = kart::test::temp_dir("netns-server-profile") + "/discovery_server.xml";
  std::ofstream(server_xml) << xml;
  Process server(net.exec(kKartHost, {"fast-discovery-server", "-x", server_xml}));
  ASSERT_TRUE(server.wait_for_text("Server is running", 30s)) << server.err_text();
  ASSERT_TRUE(server.wait_for_line(
      [&](const std::string& l) { return l.find("UDPv4:[" + net.address(kKartHost) + "]:" + port) != std::string::npos; },
      10s))
      << "the server does not listen on the veth";
  const Deployment d{net, kDomainServer, kart::test::profiles_dir() + "/dds/discovery_client.xml",
                     net.address(kKartHost) + ":" + port};
  const LapOverTheVeth r = lockstep_lap(net, d, "netns-server");
  expect_clean_lap_over_the_veth(r);
  EXPECT_NE(r.driver_dds.find("discovery client of a discovery server"), std::string::npos) << r.driver_dds;
  EXPECT_TRUE(server.running()) << "the discovery server died:\n" << server.err_text();
  server.signal(SIGINT);
  server.wait(10s);
  std::printf("two hosts (discovery server) report:\n%s\n", r.report.c_str());
}

// --- a link cut mid-lap -----------------------------------------------------------------------------------

struct TraceRow {
  double wall_s, sim_s, speed_mps, cmd_speed_mps, cmd_steering_rad, cmd_brake, distance_m;
  int armed, cone_hits;
};
std::vector<TraceRow> read_trace(const std::string& path) {
  std::vector<TraceRow> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream s(line);
    for (std::string item; std::getline(s, item, ',');) v.push_back(std::stod(item));
    if (v.size() != 14) continue;  // a last line cut short
    // wall_s,sim_s,armed,x_m,y_m,yaw_rad,speed_mps,steering_rad,cmd_speed_mps,cmd_steering_rad,cmd_brake,
    // distance_m,laps,cone_hits
    rows.push_back({v[0], v[1], v[6], v[8], v[9], v[10], v[11], static_cast<int>(v[2]), static_cast<int>(v[13])});
  }
  return rows;
}

// The operator arms the kart from the kart host (`kart request rearm`, which reads the trip count from the vehicle
// state). The driver accepts only at a standstill after fresh commands, so a refusal is answered by asking again
// (a request takes about a second to join the domain), until `deadline`.
bool rearm(const Deployment& d, Stack& stack, std::chrono::steady_clock::time_point deadline, std::string& log) {
  Process& driver = *stack.driver;
  while (std::chrono::steady_clock::now() < deadline) {
    if (const std::string dead = stack.dead(); !dead.empty()) {
      log += "the " + dead + " is no longer running\n";
      return false;
    }
    const std::size_t first = driver.err_count();
    const auto r = kart::test::run(d.kart(kKartHost, {"request", "rearm", "--timeout-s", "10"}), 30s);
    log += r.out + r.err;
    if (r.exit_code != 0) continue;  // no driver or no vehicle state in reach yet
    const auto answer = driver.wait_for_stderr_from(
        first, [](const std::string& l) { return l.find("re-arm from kart request") != std::string::npos; }, 5s);
    if (answer) log += *answer + "\n";
    if (answer && answer->find(": accepted") != std::string::npos) return true;
  }
  return false;
}

TEST_F(TwoHosts, LinkCutMidLapStopsTheKartAndItDrivesOnAfterTheLinkReturnsAndTheOperatorRearms) {
  NetnsPair net(3);
  if (!make_net(net)) GTEST_SKIP() << skip_reason_;
  const Deployment d{net, kDomainLinkCut, kart::test::profiles_dir() + "/dds/multi_host.xml", ""};
  const std::string dir = kart::test::temp_dir("netns-linkcut");
  const std::string trace_path = dir + "/trace.csv", report_path = dir + "/report.json";
  // Real time, the driver's 0.15 s watchdog in force; the kart waits for the operator, and a standstill does not
  // end the run.
  Stack stack(d, /*lockstep=*/false,
              {"--laps", "3", "--no-auto-arm", "--standstill-end-s", "0", "--trace", trace_path, "--report",
               report_path, "--timeout-s", "500"});
  ASSERT_TRUE(stack.sim->wait_for_text("waiting for the kart to be armed", 120s)) << stack.logs();
  std::size_t driver_lines_at_arm = stack.driver->err_count();
  std::string rearm_log;
  ASSERT_TRUE(rearm(d, stack, std::chrono::steady_clock::now() + 90s, rearm_log))
      << rearm_log << stack.logs();

  auto trip_since = [&](std::size_t first) -> std::optional<std::string> {
    const auto lines = stack.driver->err_lines();
    for (std::size_t i = first; i < lines.size(); ++i)
      if (lines[i].find("TRIPPED") != std::string::npos) return lines[i];
    return std::nullopt;
  };
  auto wait_standstill = [&](double min_sim_s) {
    return wait_for_line_after(*stack.sim, 0, [&](const std::string& l) {
      const auto p = driving(l);
      return p && p->speed_mps < 0.05 && p->sim_s >= min_sim_s;
    }, 60s);
  };

  // Drives until a progress line satisfies `reached`. A watchdog trip on the way (a command gap over 0.15 s: a
  // machine too loaded for real time; on one host too) is reported, and the operator re-arms once the kart stands
  // (four times at most).
  std::vector<std::string> early_trips;
  std::string phase = "before the cut";
  auto drive_until = [&](const std::function<bool(const Progress&)>& reached) -> std::optional<Progress> {
    for (int rearms = 0; rearms <= 4; ++rearms) {
      const auto line = wait_for_line_after(*stack.sim, stack.sim->out_lines().size(), [&](const std::string& l) {
        const auto p = driving(l);
        return p && (reached(*p) || (p->speed_mps < 0.05 && trip_since(driver_lines_at_arm)));
      }, 180s);
      if (!line) return std::nullopt;
      if (const auto trip = trip_since(driver_lines_at_arm)) {
        early_trips.push_back(phase + ": " + *trip);
        if (!wait_standstill(driving(*line)->sim_s)) return std::nullopt;
        driver_lines_at_arm = stack.driver->err_count();
        if (!rearm(d, stack, std::chrono::steady_clock::now() + 90s, rearm_log)) return std::nullopt;
        continue;
      }
      return driving(*line);
    }
    return std::nullopt;
  };

  // Cut the link on a straight: the watchdog's stop holds the last steering angle for the whole stopping distance
  // (up to about 10 m from 10 m/s), which a corner may not leave room for. The built-in track runs straight from
  // the start to about 30 m, from 100 to 160 m, 220 to 285 m and 311 to 375 m; the first one comes soonest, so the
  // cut is least exposed to a trip of the loaded machine before it.
  auto on_a_straight = [](const Progress& p) {
    const double s_m = p.distance_m;
    return p.speed_mps >= 4.0 && ((s_m >= 6 && s_m <= 17) || (s_m >= 105 && s_m <= 130) ||
                                  (s_m >= 225 && s_m <= 250) || (s_m >= 315 && s_m <= 340));
  };
  const std::optional<Progress> at_cut = drive_until(on_a_straight);
  ASSERT_TRUE(at_cut) << "the kart never drove on a straight with the watchdog armed (" << early_trips.size()
                      << " trips of its own: this machine cannot run the stack in real time now)\n"
                      << rearm_log << stack.logs();
  const std::size_t driver_lines_at_cut = stack.driver->err_count();
  const NetnsPair::LinkChange cut = net.change_link(kComputeHost, false);
  ASSERT_EQ(cut.error, "");

  // The driver's watchdog trips for want of commands and brakes the kart to a standstill, where it latches.
  const auto tripped = stack.driver->wait_for_stderr_from(
      driver_lines_at_cut, [](const std::string& l) { return l.find("TRIPPED: no_command") != std::string::npos; }, 10s);
  ASSERT_TRUE(tripped) << stack.logs();
  ASSERT_EQ(trip_since(driver_lines_at_arm).value_or(""), *tripped) << "the watchdog had tripped before the cut";
  ASSERT_TRUE(stack.driver->wait_for_stderr_from(
      driver_lines_at_cut, [](const std::string& l) { return l.find("LATCHED (no_command)") != std::string::npos; }, 20s))
      << stack.logs();
  // The link stays down until the kart has stood 3 s: longer than the 2 s participant lease, so that the
  // participants forget each other and must discover each other again.
  const auto stood = wait_standstill(at_cut->sim_s + 3.0);
  ASSERT_TRUE(stood) << stack.logs();
  const double stopped_distance_m = driving(*stood)->distance_m;

  const NetnsPair::LinkChange up = net.change_link(kComputeHost, true);
  ASSERT_EQ(up.error, "");
  ASSERT_EQ(net.multicast_routes(), "");
  // Once discovery has matched again, the planner's commands reach the driver and the operator's re-arm is
  // accepted (refused before: no fresh commands).
  rearm_log.clear();
  driver_lines_at_arm = stack.driver->err_count();
  ASSERT_TRUE(rearm(d, stack, std::chrono::steady_clock::now() + 90s, rearm_log))
      << rearm_log << stack.logs();
  const double rearmed_after_s = mono_now_s() - up.mono_s;
  phase = "after the re-arm that followed the cut";
  ASSERT_TRUE(drive_until([&](const Progress& p) { return p.distance_m >= stopped_distance_m + 20.0; }))
      << rearm_log << stack.logs();
  stack.sim->signal(SIGINT);
  ASSERT_TRUE(stack.sim->wait(60s)) << stack.logs();
  const std::string problems = stack.stop();
  stack.save_logs(dir);
  EXPECT_TRUE(problems.empty()) << problems << "\n" << stack.logs();

  // Bound: the 0.15 s timeout runs from the last command, which arrived before the cut, so the trip comes at most
  // 0.15 s after it; the driver wakes at the trip deadline itself and sends the braking frame at once (one 20 ms
  // CAN period is the most a frame could wait); the trace has a row every 10 ms; 0.12 s more for the wake-ups of
  // the driver and the simulator on a loaded 2-core machine.
  const double bound_s = 0.15 + 0.02 + 0.01 + 0.12;
  // The driver's own account: it tripped within the watchdog timeout of the cut.
  const auto trip_s = log_stamp_s(*tripped);
  ASSERT_TRUE(trip_s) << *tripped;
  EXPECT_LE(*trip_s - cut.mono_s, bound_s) << *tripped;
  EXPECT_GE(*trip_s - cut.mono_s, 0.0) << *tripped;

  // The simulated kart's account (the trace): the command it applies changes from the last one in force at the
  // cut (no planner command can arrive while the link is down; one already past the veth lands within a few ms)
  // to the watchdog's stop ramp, which falls to zero and then holds the brake.
  const std::vector<TraceRow> rows = read_trace(trace_path);
  ASSERT_GT(rows.size(), 100u);
  std::size_t i_cut = 0;
  while (i_cut + 1 < rows.size() && rows[i_cut + 1].wall_s <= cut.wall_s + 0.01) ++i_cut;
  const TraceRow& frozen = rows[i_cut];
  ASSERT_TRUE(frozen.armed && frozen.speed_mps > 3.0) << "the kart was not driving at the cut";
  auto differs = [&](const TraceRow& r) {
    return std::abs(r.cmd_speed_mps - frozen.cmd_speed_mps) > 0.002 ||
           std::abs(r.cmd_steering_rad - frozen.cmd_steering_rad) > 0.0002 || std::abs(r.cmd_brake - frozen.cmd_brake) > 0.002;
  };
  std::size_t i_brake = i_cut + 1;
  while (i_brake < rows.size() && !differs(rows[i_brake])) ++i_brake;
  ASSERT_LT(i_brake, rows.size()) << "the command never changed after the cut";
  const double brake_after_s = rows[i_brake].wall_s - cut.wall_s;
  EXPECT_LE(brake_after_s, bound_s) << "the kart got the stop command " << brake_after_s << " s after the cut";
  // From there the commanded speed only falls (the watchdog's ramp at the kart's deceleration, braking), to zero
  // with the brake held (latched).
  std::size_t i_latched = i_brake;
  for (; i_latched < rows.size() && !(rows[i_latched].cmd_speed_mps == 0.0 && rows[i_latched].cmd_brake > 0.0);
       ++i_latched) {
    if (i_latched > i_brake) {
      EXPECT_LE(rows[i_latched].cmd_speed_mps, rows[i_latched - 1].cmd_speed_mps + 1e-3)
          << "the commanded speed rose at sim time " << rows[i_latched].sim_s << " s while stopping";
    }
  }
  ASSERT_LT(i_latched, rows.size()) << "the command never came to zero speed with the brake held";
  std::size_t i_still = i_brake;
  while (i_still < rows.size() && rows[i_still].speed_mps >= 0.05) ++i_still;
  ASSERT_LT(i_still, rows.size()) << "the kart never stood still after the cut";
  const double stop_time_s = rows[i_still].wall_s - cut.wall_s;
  const double stop_distance_m = rows[i_still].distance_m - frozen.distance_m;
  // It drove on: 20 m more after the re-arm, and no cone was hit at any time.
  EXPECT_GE(rows.back().distance_m, rows[i_still].distance_m + 20.0);
  EXPECT_EQ(rows.back().cone_hits, 0);
  const std::string report = kart::test::read_file(report_path);
  EXPECT_EQ(number(report, "cone_hits"), 0) << report;
  for (const auto& t : early_trips) std::printf("the watchdog tripped while driving, not for the cut (then re-armed), %s\n", t.c_str());
  std::printf("link cut at %.1f m, %.2f m/s: watchdog tripped %.3f s after the cut (driver's log), the kart got the "
              "stop command after %.3f s (bound %.2f s), standstill after %.2f s and %.2f m; the link was down %.1f s; "
              "re-armed %.1f s after the link came back; then %.1f m more; %d cone hits\n",
              frozen.distance_m, frozen.speed_mps, *trip_s - cut.mono_s, brake_after_s, bound_s, stop_time_s,
              stop_distance_m, up.mono_s - cut.mono_s, rearmed_after_s, rows.back().distance_m - rows[i_still].distance_m,
              rows.back().cone_hits);
  std::printf("real-time run over the veth: sensor-to-command latency p50 %.2f ms, p99 %.2f ms (the cut included)\n",
              latency(report, "p50"), latency(report, "p99"));
}

}  // namespace
