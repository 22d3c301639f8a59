// The simulator's lockstep against a stack that answers late: the real `kart sim --lockstep` as a process, and in
// this test a stand-in for the driver, perception and planner that reads the VLP-16 packets over UDP, cuts them
// into revolutions with the driver's own RevolutionBuilder, and answers each with a CAN command frame over the UDP
// CAN backend, tagged like the driver's (one tag per revolution). It answers one revolution at a time, 3 ms after
// the revolution is complete, except two on purpose: the first (after 0.7 s, while the simulator waits at most
// 0.5 s until the stack is up) and a later one (after 1.3 s, longer than the simulator's 1 s wait).
//
// A simulator that takes any new tag for the revolution it awaits takes the late answer for the next revolution
// and from then on stays one revolution behind: each answer is already queued when it starts to wait, so the
// sensor-to-command latency it measures drops from the stack's 3 ms to almost nothing, and the kart drives on
// commands one revolution older than the lockstep promises.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <fstream>
#include <regex>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "kart/can/bus.hpp"
#include "kart/can/codec.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/lidar/params.hpp"
#include "kart/lidar/revolution.hpp"
#include "process.hpp"
#include "report.hpp"

namespace {

using namespace std::chrono_literals;
using kart::test::Process;

constexpr std::int64_t kAnswerNs = 3'000'000;  // the stand-in's time per revolution, like the real stack's p50

/// A UDP socket on 127.0.0.1 with a port the kernel chose.
struct UdpSocket {
  int fd = -1;
  std::uint16_t port = 0;
  UdpSocket() {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
    const int buffer = 4 << 20;  // a held revolution queues about 95 KB
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  }
  ~UdpSocket() {
    if (fd >= 0) ::close(fd);
  }
};


TEST(LockstepWithALateStack, EveryCommandIsTakenForTheRevolutionItAnswers) {
  if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  const std::string cfg = kart::test::profiles_dir() + "/kart";
  const std::string dir = kart::test::temp_dir("lockstep_late");

  UdpSocket lidar;
  ASSERT_GT(lidar.port, 0) << "no UDP socket on 127.0.0.1";
  std::uint16_t sim_can_port = 0;
  {
    UdpSocket probe;  // a free port for the simulator's CAN side, released before it binds it
    sim_can_port = probe.port;
  }
  ASSERT_GT(sim_can_port, 0);
  auto bus = kart::can::open_bus("udp://127.0.0.1:" + std::to_string(sim_can_port) + "?listen=127.0.0.1:0");
  const kart::VehicleParams vehicle = kart::load_vehicle_file(cfg + "/vehicle.yaml");
  auto codec = kart::can::make_codec(vehicle, kart::test::profiles_dir() + "/can/kart.dbc");
  kart::lidar::RevolutionBuilder builder(kart::lidar::load_lidar_file(cfg + "/lidar.yaml"));

  const std::string report = dir + "/report.json";
  Process sim({kart::test::kart_bin(), "sim", "--lockstep", "--vehicle", cfg + "/vehicle.yaml", "--lidar-config",
               cfg + "/lidar.yaml", "--can-config", cfg + "/can.yaml", "--lidar-to",
               "127.0.0.1:" + std::to_string(lidar.port), "--can-bind", "127.0.0.1:" + std::to_string(sim_can_port),
               "--laps", "1", "--max-sim-time-s", "8", "--timeout-s", "120", "--no-auto-arm", "--standstill-end-s", "0",
               "--report", report, "--domain", "65"});

  struct Answer {
    std::int64_t due_ns;
    std::uint32_t revolution;
  };
  std::deque<Answer> pending;
  std::uint32_t revolutions = 0;
  std::int64_t last_answer_ns = 0;
  std::vector<std::uint8_t> buffer(2048);
  kart::PointCloud cloud;
  const auto deadline = std::chrono::steady_clock::now() + 110s;
  while (sim.running() && std::chrono::steady_clock::now() < deadline) {
    // Answers go out in order, one revolution at a time, each when it is due.
    std::int64_t now = kart::clock::mono_ns();
    while (!pending.empty() && pending.front().due_ns <= now) {
      kart::can::DriveCommand cmd;
      cmd.mode = kart::can::DriveMode::autonomous;
      cmd.speed_mps = 2.0;
      cmd.source_seq = static_cast<std::uint8_t>(pending.front().revolution & 0xFF);
      for (const auto& f : codec->encode_command(cmd)) bus->send(f);
      last_answer_ns = now;
      pending.pop_front();
      if (!pending.empty()) pending.front().due_ns = std::max(pending.front().due_ns, now + kAnswerNs);
    }
    while (bus->receive(std::chrono::nanoseconds(0))) {
    }  // the simulated kart's feedback: not needed here
    int timeout_ms = 20;
    if (!pending.empty())
      timeout_ms = static_cast<int>(std::clamp<std::int64_t>((pending.front().due_ns - now) / 1'000'000, 0, 20));
    pollfd pfd{lidar.fd, POLLIN, 0};
    if (::poll(&pfd, 1, timeout_ms) <= 0) continue;
    for (;;) {
      const ssize_t n = ::recv(lidar.fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
      if (n <= 0) break;
      now = kart::clock::mono_ns();
      if (!builder.add_packet(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)), now, cloud))
        continue;
      ++revolutions;
      const std::int64_t delay_ns = revolutions == 1 ? 700'000'000LL : revolutions == 20 ? 1'300'000'000LL : kAnswerNs;
      const std::int64_t after_previous = pending.empty() ? last_answer_ns + kAnswerNs : 0;
      pending.push_back({std::max(now + delay_ns, after_previous), revolutions});
    }
  }
  const auto code = sim.wait(30s);
  ASSERT_TRUE(code.has_value()) << "the simulator did not end";
  // 4: it ended on its simulated-time limit, as asked.
  ASSERT_EQ(*code, 4) << sim.err_text();
  ASSERT_GE(revolutions, 60u) << "the stand-in cut fewer revolutions than 8 s of simulated time hold";

  const std::string json = kart::test::read_file(report);
  const auto latency_p50 = kart::test::json_member_number(json, "latency_ms", "p50");
  const auto frames_dropped = kart::test::json_number(json, "frames_dropped");
  ASSERT_TRUE(latency_p50 && frames_dropped) << json;
  const double p50 = *latency_p50, dropped = *frames_dropped;
  std::printf("stand-in answered %u revolutions; simulator: latency p50 %.3f ms, %.0f frames dropped\n", revolutions,
              p50, dropped);
  // Each revolution's own answer comes kAnswerNs after its last packet; an answer already queued (one revolution
  // behind) would measure close to 0.
  EXPECT_GE(p50, 0.7 * static_cast<double>(kAnswerNs) * 1e-6) << json;
  // The answer that came after 1.3 s is the one revolution the simulator gave up waiting for.
  EXPECT_LE(dropped, 2) << json;
  const auto in_step = sim.wait_for_stderr("in step from here", 1s);
  EXPECT_TRUE(in_step) << sim.err_text();
  const auto summary = sim.wait_for_stderr("late answers applied but not waited for", 1s);
  ASSERT_TRUE(summary) << sim.err_text();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(*summary, m, std::regex("; ([0-9]+) late answers")));
  EXPECT_GE(std::stoi(m[1]), 1) << "the answer after 1.3 s was not recognised as late: " << *summary;
}


// --- exit codes: the simulator's verdict on a run the stand-in drives blind --------------------------------------

/// A straight corridor 6 m wide and 60 m long, cones every 3 m on both sides, the kart starting at (0, start_y).
std::string corridor(const std::string& dir, double start_y_m) {
  const std::string path = dir + "/corridor.csv";
  std::ofstream out(path);
  out << "tag,x,y,direction,x_variance,y_variance,xy_covariance\n";
  out << "car_start,0," << start_y_m << ",0,0,0,0\n";
  for (int x = -6; x <= 60; x += 3) out << "blue," << x << ",3,0,0,0,0\nyellow," << x << ",-3,0,0,0,0\n";
  return path;
}

/// Runs `kart sim --lockstep` on `track` with a stand-in stack that answers every revolution at once with the same
/// command; returns the simulator's exit code (-1 when it did not end) and its report.
std::pair<int, std::string> drive_blind(const std::string& dir, const std::string& track, double speed_mps,
                                        double steering_rad, int domain) {
  const std::string cfg = kart::test::profiles_dir() + "/kart";
  UdpSocket lidar;
  std::uint16_t sim_can_port = 0;
  {
    UdpSocket probe;
    sim_can_port = probe.port;
  }
  auto bus = kart::can::open_bus("udp://127.0.0.1:" + std::to_string(sim_can_port) + "?listen=127.0.0.1:0");
  const kart::VehicleParams vehicle = kart::load_vehicle_file(cfg + "/vehicle.yaml");
  auto codec = kart::can::make_codec(vehicle, kart::test::profiles_dir() + "/can/kart.dbc");
  kart::lidar::RevolutionBuilder builder(kart::lidar::load_lidar_file(cfg + "/lidar.yaml"));
  const std::string report = dir + "/report.json";
  Process sim({kart::test::kart_bin(), "sim", "--lockstep", "--track", track, "--vehicle", cfg + "/vehicle.yaml",
               "--lidar-config", cfg + "/lidar.yaml", "--can-config", cfg + "/can.yaml", "--lidar-to",
               "127.0.0.1:" + std::to_string(lidar.port), "--can-bind", "127.0.0.1:" + std::to_string(sim_can_port),
               "--laps", "1", "--max-sim-time-s", "30", "--timeout-s", "120", "--no-auto-arm", "--report", report,
               "--domain", std::to_string(domain)});
  std::vector<std::uint8_t> buffer(2048);
  kart::PointCloud cloud;
  std::uint32_t revolutions = 0;
  const auto deadline = std::chrono::steady_clock::now() + 110s;
  while (sim.running() && std::chrono::steady_clock::now() < deadline) {
    while (bus->receive(std::chrono::nanoseconds(0))) {
    }
    pollfd pfd{lidar.fd, POLLIN, 0};
    if (::poll(&pfd, 1, 20) <= 0) continue;
    for (;;) {
      const ssize_t n = ::recv(lidar.fd, buffer.data(), buffer.size(), MSG_DONTWAIT);
      if (n <= 0) break;
      if (!builder.add_packet(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                              kart::clock::mono_ns(), cloud))
        continue;
      ++revolutions;
      kart::can::DriveCommand cmd;
      cmd.mode = kart::can::DriveMode::autonomous;
      cmd.speed_mps = speed_mps;
      cmd.steering_rad = steering_rad;
      cmd.source_seq = static_cast<std::uint8_t>(revolutions & 0xFF);
      for (const auto& f : codec->encode_command(cmd)) bus->send(f);
    }
  }
  const auto code = sim.wait(30s);
  return {code.value_or(-1), kart::test::read_file(report)};
}

// A kart that runs along the left boundary close enough to touch its cones, but never leaves the corridor,
// reaches the end of the open track: exit 6, cone hits.
TEST(SimExitCodes, ConesTouchedOnTheWayToTheEndGiveSix) {
  if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  const std::string dir = kart::test::temp_dir("exit_cones");
  // Its centre 0.7 m from the cones' line: its side (0.6 m) runs over the 0.19 m plates, its centre stays inside.
  const auto [code, report] = drive_blind(dir, corridor(dir, 2.3), 4.0, 0.0, 66);
  EXPECT_EQ(code, 6) << report;
  EXPECT_GT(kart::test::json_number(report, "cone_hits").value_or(0), 0) << report;
  EXPECT_FALSE(kart::test::json_bool(report, "off_track").value_or(true)) << report;
  EXPECT_EQ(kart::test::json_text(report, "result").value_or(""), "reached the end of the open track") << report;
}

// A kart that turns out of the corridor: exit 5, off track (whatever it touched on the way).
TEST(SimExitCodes, LeavingTheTrackGivesFive) {
  if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  const std::string dir = kart::test::temp_dir("exit_off");
  const auto [code, report] = drive_blind(dir, corridor(dir, 0.0), 3.0, 0.3, 67);
  EXPECT_EQ(code, 5) << report;
  EXPECT_TRUE(kart::test::json_bool(report, "off_track").value_or(false)) << report;
}

}  // namespace

