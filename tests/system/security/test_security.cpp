// DDS Security end to end, with Fast DDS's built-in plugins (PKI-DH, Access-Permissions, AES-GCM-GMAC) and the
// files scripts/make-security makes: a secure lockstep run of the whole stack, and a secure driver alone whose CAN
// frames this test receives (the UDP CAN backend) while others try to command it:
//   - a participant without security is not even discovered: it neither sees the commands nor reaches the driver;
//   - an authenticated `intruder` cannot create a command writer, and one that forges its own permissions (signed by
//     a CA of its own) is never matched;
//   - the `planner` identity publishing the same commands does move the kart (the control that shows the checks
//     above can fail).
// The attack cases use a real re-arm from the operator's `tools` identity: the driver re-arms only on a fresh,
// valid command stream, so any command of the attacker's that got through would start the kart.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "kart/can/codec.hpp"
#include "kart/can/frame.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/vehicle.hpp"
#include "process.hpp"
#include "report.hpp"

namespace {
using namespace std::chrono_literals;
namespace fs = std::filesystem;


double number(const std::string& json, const std::string& key) {
  const auto v = kart::test::json_number(json, key);
  if (!v) {
    ADD_FAILURE() << "no " << key << " in:\n" << json;
    return -1;
  }
  return *v;
}

bool have_openssl() { return kart::test::run({"sh", "-c", "command -v openssl"}, 10s).exit_code == 0; }

std::string secure_profile() { return kart::test::profiles_dir() + "/dds/secure_single_host.xml"; }

// Options every secure process gets, and the environment every plain one gets (no security from the caller's env).
std::vector<std::string> secure_args(const std::string& dir, int domain) {
  return {"--dds-security", dir, "--dds-profiles", secure_profile(), "--domain", std::to_string(domain)};
}
const std::vector<std::string> kPlainEnv = {"KART_DDS_SECURITY="};

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The kart's controller, played by this test: receives the driver's KART_CMD frames on a UDP port and answers
// each with a KART_FEEDBACK frame at standstill (so the driver may re-arm), recording what it was told.
class FakeKart {
 public:
  struct Frame {
    std::int64_t wall_ns = 0;
    kart::can::DriveCommand command;
  };

  FakeKart() {
    const kart::VehicleParams vehicle = kart::load_vehicle_file(kart::test::profiles_dir() + "/kart/vehicle.yaml");
    codec_ = kart::can::make_codec(vehicle, kart::test::profiles_dir() + "/can/kart.dbc");
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0)
      throw std::runtime_error("cannot bind a UDP socket on 127.0.0.1");
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { loop(); });
  }
  ~FakeKart() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  std::string bus_uri() const { return "udp://127.0.0.1:" + std::to_string(port_); }

  /// Waits until some frame satisfies `pred`; false at the timeout.
  bool wait_for(const std::function<bool(const Frame&)>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return std::any_of(frames_.begin(), frames_.end(), pred); });
  }
  std::vector<Frame> frames() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }
  std::uint64_t malformed() const { return malformed_.load(); }

 private:
  void loop() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      std::uint8_t buf[64];
      sockaddr_in from{};
      socklen_t from_len = sizeof from;
      const ssize_t n = ::recvfrom(fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &from_len);
      if (n <= 0) continue;
      const std::int64_t now = kart::clock::wall_ns();
      const auto f = kart::can::decode_wire(buf, static_cast<std::size_t>(n));
      kart::can::DriveCommand cmd;
      kart::can::CommandCheck check;
      if (!f || !codec_->decode_command(*f, cmd, check)) {
        ++malformed_;
        continue;
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        frames_.push_back(Frame{now, cmd});
      }
      cv_.notify_all();
      kart::can::VehicleFeedback fb;
      fb.state = kart::can::ControllerState::ready;
      fb.source_seq_echo = cmd.source_seq;
      for (const auto& out : codec_->encode_feedback(fb)) {
        std::uint8_t wire[kart::can::kWireFrameSize];
        kart::can::encode_wire(out, wire);
        ::sendto(fd_, wire, sizeof wire, 0, reinterpret_cast<const sockaddr*>(&from), sizeof from);
      }
    }
  }

  std::unique_ptr<kart::can::VehicleCodec> codec_;
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> malformed_{0};
  std::thread thread_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Frame> frames_;
};

bool moves(const FakeKart::Frame& f) { return f.command.speed_mps > 0.5 && f.command.brake_fraction == 0.0; }

// The driver's own count, from the line it logs when it stops: "... N commands received, M rejected ...".
int commands_received(const std::string& driver_err) {
  std::smatch m;
  if (!std::regex_search(driver_err, m, std::regex("CAN stopping: [0-9]+ frames sent, ([0-9]+) commands received")))
    return -1;
  return std::stoi(m[1]);
}

class Security : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (kart::test::kart_bin().empty() || !have_openssl()) return;
    dir_ = new std::string(kart::test::temp_dir("security") + "/files");
    const auto r =
        kart::test::run({std::string(KART_SOURCE_DIR) + "/scripts/make-security", *dir_, "--domain", "70-74"}, 120s);
    made_ = r.exit_code == 0;
    if (!made_) std::fprintf(stderr, "scripts/make-security failed:\n%s%s\n", r.out.c_str(), r.err.c_str());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
    if (!have_openssl()) GTEST_SKIP() << "openssl is not installed (Debian package openssl): cannot make certificates";
    ASSERT_TRUE(made_) << "scripts/make-security failed (see above)";
  }
  const std::string& dir() const { return *dir_; }

  // A secure driver, kart side only, on `kart`'s bus; started latched.
  std::unique_ptr<kart::test::Process> start_driver(FakeKart& kart, int domain) {
    auto p = std::make_unique<kart::test::Process>(
        concat({kart::test::kart_bin(), "driver", "--no-lidar", "--can", kart.bus_uri()}, secure_args(dir(), domain)));
    EXPECT_TRUE(kart.wait_for([](const FakeKart::Frame&) { return true; }, 30s)) << p->err_text();
    return p;
  }
  // The operator's re-arm (identity tools); returns what `kart request` printed.
  kart::test::RunResult rearm(int domain) {
    return kart::test::run(concat({kart::test::kart_bin(), "request", "rearm"}, secure_args(dir(), domain)), 60s);
  }
  // Stops the driver and returns its stderr.
  static std::string stop(kart::test::Process& p) {
    p.signal(SIGINT);
    EXPECT_EQ(p.wait(20s), 0) << p.err_text();
    return p.err_text();
  }

  static std::string* dir_;
  static bool made_;
};
std::string* Security::dir_ = nullptr;
bool Security::made_ = false;

// Command publisher: `kart topic pub rt/kart/cmd --live`, 20 Hz, with the given extra options.
std::vector<std::string> command_pub(int count, const std::vector<std::string>& extra) {
  return concat({kart::test::kart_bin(), "topic", "pub", "rt/kart/cmd", "--live", "--count", std::to_string(count),
                 "--rate-hz", "20"},
                extra);
}

// Every frame the driver sent commands a standstill with the brake applied (it stayed latched).
void expect_all_braking(const std::vector<FakeKart::Frame>& frames) {
  ASSERT_FALSE(frames.empty());
  int moving = 0;
  for (const auto& f : frames)
    if (f.command.speed_mps != 0.0 || f.command.brake_fraction <= 0.0) ++moving;
  EXPECT_EQ(moving, 0) << moving << " of " << frames.size() << " frames did not command a braked standstill";
}

// One secure lockstep run of the whole stack on domain 70, watched by a plain participant and by the operator's
// secure tools identity; what each printed and the run's report.
struct SecureLap {
  std::optional<int> code;
  std::string up_log, tools_log;
  std::vector<std::string> tools_out, plain_out;
  std::string report;
  bool plain_stopped = false, tools_stopped = false;
  // Fast DDS 2.9 left a security handshake between two participants unfinished (each secure participant says so
  // after 5 s, see participant.cpp); the pair then never matches.
  bool handshake_stuck() const {
    const char* what = "security handshake with participant";
    return up_log.find(what) != std::string::npos || tools_log.find(what) != std::string::npos;
  }
};

SecureLap secure_lap(const std::string& dir, const std::string& out) {
  SecureLap lap;
  // Watching the commands for the whole run: a participant without security on the same domain, and the
  // operator's secure tools identity. Both run until stopped (--count 0).
  kart::test::Process plain(
      {kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--count", "0", "--timeout-s", "300", "--domain", "70"},
      kPlainEnv);
  kart::test::Process tools(
      concat({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--count", "0", "--timeout-s", "300"},
             secure_args(dir, 70)));
  EXPECT_TRUE(plain.wait_for_stderr("kart_topic_echo: profile", 30s)) << plain.err_text();
  EXPECT_TRUE(tools.wait_for_stderr("security: identity 'tools'", 30s)) << tools.err_text();
  std::filesystem::remove(out + "/report.json");
  kart::test::Process up(concat({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--report", out + "/report.json",
                                 "--sim-arg=--max-sim-time-s=15", "--timeout-s", "300"},
                                secure_args(dir, 70)));
  lap.code = up.wait(300s);
  lap.up_log = up.err_text();
  plain.signal(SIGINT);
  tools.signal(SIGINT);
  lap.plain_stopped = plain.wait(20s).has_value();
  lap.tools_stopped = tools.wait(20s).has_value();
  lap.tools_log = tools.err_text();
  lap.tools_out = tools.out_lines();
  lap.plain_out = plain.out_lines();
  lap.report = kart::test::read_file(out + "/report.json");
  return lap;
}

TEST_F(Security, SecureLockstepRunDrivesAndPlainParticipantsSeeNothing) {
  const std::string out = kart::test::temp_dir("secure-lap");
  const auto count = [](const std::vector<std::string>& lines, const std::string& what) {
    return std::count_if(lines.begin(), lines.end(),
                         [&](const std::string& l) { return l.find(what) != std::string::npos; });
  };
  SecureLap lap = secure_lap(dir(), out);
  if (lap.handshake_stuck() && (kart::test::json_number(lap.report, "distance_m").value_or(0.0) <= 30.0 ||
                                count(lap.tools_out, "\"event\":\"received\"") < 100)) {
    // The one retry, only for the middleware's stuck handshake, and said: any other failure fails at once.
    std::printf("a security handshake stayed unfinished (Fast DDS 2.9; see docs/known-limits.md), so the run did not "
                "drive or was not seen; running it once more:\n%s\n",
                kart::test::log_digest(lap.up_log, 0).c_str());
    lap = secure_lap(dir(), out);
  }
  ASSERT_TRUE(lap.code.has_value()) << lap.up_log;
  EXPECT_EQ(*lap.code, 4) << "the run should end at its simulated-time limit\n" << kart::test::log_digest(lap.up_log);
  // Every participant came up secure, each with its own identity.
  for (const char* id : {"driver", "perception", "planner", "sim"})
    EXPECT_NE(lap.up_log.find(std::string("security: identity '") + id + "' (builtin.PKI-DH"), std::string::npos)
        << id << "\n"
        << lap.up_log;
  EXPECT_TRUE(lap.plain_stopped);
  EXPECT_TRUE(lap.tools_stopped);
  // The secure tools identity matched the planner's writer and saw the commands of the run...
  EXPECT_EQ(count(lap.tools_out, "\"event\":\"matched\""), 1) << lap.tools_log;
  EXPECT_GE(count(lap.tools_out, "\"event\":\"received\""), 100) << lap.tools_log;
  // ...the plain participant did not even discover it.
  EXPECT_EQ(count(lap.plain_out, "\"event\""), 0) << "a participant without security saw the commands";
  const std::string& report = lap.report;
  EXPECT_GE(number(report, "frames"), 140) << "15 s at 10 Hz, every revolution answered by a command frame";
  EXPECT_LE(number(report, "frames_dropped"), 2);
  EXPECT_EQ(number(report, "cone_hits"), 0) << report;
  // When the kart did not move, what every participant said (the driver's counters of commands received and
  // rejected, the watchdog's state, the matches each one saw) is what tells where the chain broke.
  EXPECT_GT(number(report, "distance_m"), 30.0) << kart::test::log_digest(lap.up_log, 60) << "\nthe report:\n"
                                                << report;
  std::printf("secure lockstep report:\n%s\n", report.c_str());
}

TEST_F(Security, UnauthenticatedCommandsDoNotMoveTheKart) {
  FakeKart kart;
  auto driver = start_driver(kart, 71);
  // No security: it cannot discover the secure driver, so it writes into the void (no reader to wait for).
  kart::test::Process attacker(command_pub(100, {"--wait-readers", "0", "--domain", "71"}), kPlainEnv);
  ASSERT_TRUE(attacker.wait_for_text("\"index\":5,", 30s)) << attacker.err_text();
  const auto r = rearm(71);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(driver->wait_for_stderr("re-arm from kart request: no_fresh_commands", 10s)) << driver->err_text();
  EXPECT_EQ(attacker.wait(30s), 0) << attacker.err_text();
  const std::string err = stop(*driver);
  EXPECT_EQ(commands_received(err), 0) << err;
  expect_all_braking(kart.frames());
  EXPECT_EQ(kart.malformed(), 0u);
}

TEST_F(Security, AuthenticatedIntruderCannotWriteCommandsAndDoesNotMoveTheKart) {
  FakeKart kart;
  auto driver = start_driver(kart, 72);
  // The intruder is a member of the domain: it may read the vehicle state, as its permissions allow...
  const auto watch = kart::test::run(concat({kart::test::kart_bin(), "topic", "echo", "rt/kart/vehicle/state",
                                             "--count", "3", "--timeout-s", "30", "--dds-identity", "intruder"},
                                            secure_args(dir(), 72)),
                                     60s);
  EXPECT_EQ(watch.exit_code, 0) << watch.err;
  // ...but it cannot create a writer of the commands.
  const auto attack = kart::test::run(
      command_pub(100, concat({"--wait-readers", "0", "--dds-identity", "intruder"}, secure_args(dir(), 72))), 60s);
  EXPECT_EQ(attack.exit_code, 1) << attack.out << attack.err;
  EXPECT_NE(attack.err.find("could not create the writer of rt/kart/cmd: the permissions of identity 'intruder'"),
            std::string::npos)
      << attack.err;
  EXPECT_EQ(attack.out.find("\"event\":\"sent\""), std::string::npos) << attack.out;

  // An intruder that signs permissions to command with a CA of its own: its writer exists, but the driver checks
  // permissions against the kart's permissions CA and never matches it.
  const std::string forged = kart::test::temp_dir("forged") + "/files";
  const auto made =
      kart::test::run({std::string(KART_SOURCE_DIR) + "/scripts/make-security", forged, "--domain", "70-74"}, 120s);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  for (const char* f : {"identity_ca.pem", "intruder/cert.pem", "intruder/key.pem"})
    fs::copy_file(dir() + "/" + f, forged + "/" + f, fs::copy_options::overwrite_existing);
  // The forged set's planner permissions, re-granted to the intruder's subject and signed by the forged CA.
  std::string perms = kart::test::read_file(forged + "/planner/permissions.xml");
  perms = std::regex_replace(perms, std::regex("CN=planner"), "CN=intruder");
  std::ofstream(forged + "/intruder/permissions.xml") << perms;
  const auto signed_ =
      kart::test::run({"openssl", "smime", "-sign", "-text", "-in", forged + "/intruder/permissions.xml", "-out",
                       forged + "/intruder/permissions.p7s", "-signer", forged + "/permissions_ca.pem", "-inkey",
                       forged + "/permissions_ca.key"},
                      30s);
  ASSERT_EQ(signed_.exit_code, 0) << signed_.err;
  kart::test::Process forger(
      command_pub(200, {"--wait-readers", "1", "--timeout-s", "15", "--dds-identity", "intruder", "--dds-security",
                        forged, "--dds-profiles", secure_profile(), "--domain", "72"}));

  const auto r = rearm(72);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(driver->wait_for_stderr("re-arm from kart request: no_fresh_commands", 10s)) << driver->err_text();
  EXPECT_EQ(forger.wait(60s), 3) << "the forged writer must never match the driver\n" << forger.err_text();
  EXPECT_NE(forger.err_text().find("no reader matched rt/kart/cmd"), std::string::npos) << forger.err_text();
  const std::string err = stop(*driver);
  EXPECT_EQ(commands_received(err), 0) << err;
  expect_all_braking(kart.frames());
}

// Sample `i` of `kart topic pub --live` names related sequence i+1: the driver puts its low byte in the frame.
std::map<int, std::int64_t> sent_stamps(const std::vector<std::string>& lines) {
  std::map<int, std::int64_t> out;
  for (const auto& l : lines) {
    const auto j = nlohmann::json::parse(l, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object()) {
      ADD_FAILURE() << "kart topic pub printed a line that is not a JSON object: " << l;
      continue;
    }
    if (j.value("event", "") == "sent") out[j.at("index").get<int>()] = j.at("stamp_ns").get<std::int64_t>();
  }
  return out;
}

// Command sample written -> the driver's CAN frame received, per command, in microseconds.
std::vector<double> command_latencies_us(const std::map<int, std::int64_t>& sent,
                                         const std::vector<FakeKart::Frame>& frames) {
  std::vector<double> out;
  std::size_t from = 0;
  for (const auto& [i, stamp] : sent) {
    const std::uint8_t seq = static_cast<std::uint8_t>((i + 1) & 0xFF);
    for (std::size_t k = from; k < frames.size(); ++k) {
      if (frames[k].wall_ns < stamp) continue;
      if (frames[k].command.source_seq == seq) {
        out.push_back(static_cast<double>(frames[k].wall_ns - stamp) * 1e-3);
        from = k;
        break;
      }
    }
  }
  return out;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// The positive control: the same commands from the planner identity are accepted and move the kart. Run secure
// and, for comparison, with no security at all; both print the command latency (written -> CAN frame).
void drive_with_planner_commands(bool secure, int domain, const std::string& dir) {
  FakeKart kart;
  std::vector<std::string> dds =
      secure ? secure_args(dir, domain) : std::vector<std::string>{"--domain", std::to_string(domain)};
  const std::vector<std::string> env = secure ? std::vector<std::string>{} : kPlainEnv;
  kart::test::Process driver(concat({kart::test::kart_bin(), "driver", "--no-lidar", "--can", kart.bus_uri()}, dds),
                             env);
  ASSERT_TRUE(kart.wait_for([](const FakeKart::Frame&) { return true; }, 30s)) << driver.err_text();
  kart::test::Process planner(
      command_pub(200, concat({"--wait-readers", "1", "--timeout-s", "30", "--dds-identity", "planner"}, dds)), env);
  ASSERT_TRUE(planner.wait_for_text("\"index\":5,", 40s)) << planner.err_text();
  const auto r = kart::test::run(concat({kart::test::kart_bin(), "request", "rearm"}, dds), 60s, env);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(kart.wait_for(moves, 15s)) << "the planner's commands did not move the kart\n" << driver.err_text();
  EXPECT_EQ(planner.wait(30s), 0) << planner.err_text();
  driver.signal(SIGINT);
  EXPECT_EQ(driver.wait(20s), 0);
  EXPECT_GE(commands_received(driver.err_text()), 150) << driver.err_text();
  const auto lat = command_latencies_us(sent_stamps(planner.out_lines()), kart.frames());
  EXPECT_GE(lat.size(), 150u);
  std::printf("%s: command written -> CAN frame received: %zu commands, p50 %.0f us, p99 %.0f us\n",
              secure ? "secure" : "plain", lat.size(), percentile(lat, 0.5), percentile(lat, 0.99));
}

TEST_F(Security, AuthorisedPlannerCommandsMoveTheKart) { drive_with_planner_commands(true, 73, dir()); }

TEST_F(Security, PlainCommandsMoveTheKartWithoutSecurityForComparison) {
  drive_with_planner_commands(false, 74, dir());
}

TEST_F(Security, MissingOrUnreadableSecurityFilesAreOneClearLine) {
  // A missing key.
  const std::string broken = kart::test::temp_dir("broken") + "/files";
  fs::copy(dir(), broken, fs::copy_options::recursive);
  fs::remove(broken + "/planner/key.pem");
  auto r = kart::test::run(concat({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--count", "1",
                                   "--timeout-s", "1", "--dds-identity", "planner"},
                                  secure_args(broken, 72)),
                           30s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("kart: error: DDS security: cannot read the private key of identity 'planner': " + broken +
                       "/planner/key.pem (No such file or directory)"),
            std::string::npos)
      << r.err;
  // A certificate that is not one: Fast DDS refuses it, and the program says so instead of crashing.
  std::ofstream(broken + "/planner/key.pem") << "not a key\n";
  std::ofstream(broken + "/planner/cert.pem") << "-----BEGIN CERTIFICATE-----\ngarbage\n-----END CERTIFICATE-----\n";
  r = kart::test::run(concat({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--count", "1", "--timeout-s",
                              "1", "--dds-identity", "planner"},
                             secure_args(broken, 72)),
                      30s);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("kart: error: could not create the secure DDS participant (identity 'planner'"),
            std::string::npos)
      << r.err;
  // An identity the folder does not have.
  r = kart::test::run(concat({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--dds-identity", "nobody"},
                             secure_args(dir(), 72)),
                      30s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot read the certificate of identity 'nobody'"), std::string::npos) << r.err;
  // A secure profile without a security folder.
  r = kart::test::run(
      {kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--dds-profiles", secure_profile(), "--domain", "72"},
      30s, kPlainEnv);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("is a secure profile: pass --dds-security DIR"), std::string::npos) << r.err;
  // A security folder with a profile that has no security.
  r = kart::test::run({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--dds-security", dir(),
                       "--dds-profiles", kart::test::profiles_dir() + "/dds/single_host.xml", "--domain", "72"},
                      30s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("has no security properties"), std::string::npos) << r.err;
}

}  // namespace
