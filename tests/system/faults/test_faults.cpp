// Fault injection on a simulated lap in real time. The test starts the participants itself, as `kart up --sim`
// does (simulator, driver, perception, planner as separate processes), so that it can kill, freeze and restart one;
// the simulator's LiDAR packets reach the driver through a UDP relay in this process, which can stop forwarding
// (the sensor goes silent while the simulated kart keeps moving). The simulator's trace (every 10 ms of sim time:
// wall clock, pose, speed, the command the kart applies, distance, cone hits) says what the kart did.
//
// Faults: SIGKILL of perception or of the planner, the LiDAR silent, perception or the planner frozen (SIGSTOP).
// Each must end in a controlled stop that starts within the watchdog's time, steers along the last planned path
// and touches no cone; after the participant is back (restarted, SIGCONT, relay on) and the operator re-arms the
// driver, the lap goes on.
// Stale and garbled input: replayed commands, commands naming a wrong cloud counter, clouds from the past, and a
// bounded flood of garbage on the LiDAR port while the real packets flow.
//
// KART_FAULT_REPEATS (default 3) sets how many times each fault is injected.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "process.hpp"

namespace {
using namespace std::chrono_literals;
using kart::test::Process;

// --- limits (profiles/kart/can.yaml and vehicle.yaml) ------------------------------------------------------------
constexpr double kWatchdogTimeoutS = 0.15;  // can.watchdog.timeout_s
constexpr double kCanPeriodS = 0.02;        // can.send_rate_hz 50
// Scheduling on this loaded 2-core machine (several builds and tests share it) plus the trace's 10 ms rows.
constexpr double kMarginS = 0.10;
constexpr double kStopStartBoundS = kWatchdogTimeoutS + kCanPeriodS + kMarginS;
constexpr double kMaxDecelMps2 = 6.0;       // vehicle.max_decel_mps2: the watchdog's stop ramp
constexpr double kStandstillMps = 0.05;     // can.watchdog.standstill_speed_mps
constexpr double kSpeedLagS = 0.5;          // vehicle.speed_lag_s: the margin on the time to a standstill
constexpr double kMaxSteeringRad = 25.0 * M_PI / 180.0;
constexpr double kMaxSpeedMps = 15.0;

double mono_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double wall_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

int repeats() {
  const char* v = std::getenv("KART_FAULT_REPEATS");
  if (!v || !*v) return 3;
  const int n = std::atoi(v);
  return n >= 1 && n <= 100 ? n : 3;
}

// Ports for a domain: inside the domain's own DDS port block (7400 + 250 * domain), above the ports its
// participants use (+0..+31 for a dozen participants), so they are fixed and still cannot meet another domain's.
int port_for(int domain, int k) { return 7400 + 250 * domain + 200 + k; }

bool udp_port_free(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = fd >= 0 && ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  if (fd >= 0) ::close(fd);
  return ok;
}

sockaddr_in loopback(int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  return a;
}

// --- the LiDAR's network path -------------------------------------------------------------------------------------

// Forwards the simulator's packets from one port to the driver's; stop forwarding and the sensor is silent for the
// driver while the simulated kart drives on.
class UdpRelay {
 public:
  UdpRelay(int listen_port, int to_port) : to_(loopback(to_port)) {
    in_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    out_fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    const sockaddr_in a = loopback(listen_port);
    int buf = 4 * 1024 * 1024;
    if (in_fd_ < 0 || out_fd_ < 0 || ::bind(in_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0)
      throw std::runtime_error("relay: cannot bind 127.0.0.1:" + std::to_string(listen_port) + ": " +
                               std::strerror(errno));
    ::setsockopt(in_fd_, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
    thread_ = std::thread([this] { loop(); });
  }
  ~UdpRelay() {
    stop_ = true;
    thread_.join();
    ::close(in_fd_);
    ::close(out_fd_);
  }
  void set_forwarding(bool on) { forward_ = on; }
  std::uint64_t forwarded() const { return forwarded_; }
  std::uint64_t withheld() const { return withheld_; }

 private:
  void loop() {
    std::vector<std::uint8_t> buf(65536);
    while (!stop_) {
      pollfd p{in_fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      const ssize_t n = ::recv(in_fd_, buf.data(), buf.size(), MSG_DONTWAIT);
      if (n < 0) continue;
      if (!forward_) {
        ++withheld_;
        continue;
      }
      // Counted before it leaves: the driver may decode it before sendto() returns here, and a count read then
      // must already hold it.
      ++forwarded_;
      if (::sendto(out_fd_, buf.data(), static_cast<std::size_t>(n), 0, reinterpret_cast<const sockaddr*>(&to_),
                   sizeof to_) < 0)
        --forwarded_;
    }
  }
  int in_fd_ = -1, out_fd_ = -1;
  sockaddr_in to_;
  std::atomic<bool> forward_{true}, stop_{false};
  std::atomic<std::uint64_t> forwarded_{0}, withheld_{0};
  std::thread thread_;
};

struct FloodResult {
  std::uint64_t random_sent = 0;    // random sizes, random bytes
  std::uint64_t bad_flag_sent = 0;  // 1206 bytes laid out as a data packet with one block flag broken
  std::uint64_t send_errors = 0;
  double seconds = 0.0;
  std::uint64_t sent() const { return random_sent + bad_flag_sent; }
};

void random_bytes(std::uint8_t* p, std::size_t n, std::mt19937& rng) {
  for (std::size_t i = 0; i < n; i += 4) {
    const std::uint32_t v = rng();
    std::memcpy(p + i, &v, std::min<std::size_t>(4, n - i));
  }
}

// Garbage to the driver's LiDAR port, as fast as loopback takes it but at most `max_rate_pps`, for `duration_s`:
// it stops by itself. Half the datagrams have random sizes (1..1500 bytes, one in 16 up to 9000) and bytes; half
// are 1206-byte packets that look like VLP-16 data (flags, azimuths and timestamp in range) except for one block
// whose flag is broken.
FloodResult flood(int port, double duration_s, double max_rate_pps, std::uint32_t seed) {
  FloodResult r;
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return r;
  const sockaddr_in to = loopback(port);
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> buf(9000);
  const double t0 = mono_s();
  double now = t0;
  while ((now = mono_s()) - t0 < duration_s) {
    // Rate cap, checked per burst of 64.
    const double due = t0 + static_cast<double>(r.sent()) / max_rate_pps;
    if (due > now) std::this_thread::sleep_for(std::chrono::duration<double>(due - now));
    for (int k = 0; k < 64; ++k) {
      std::size_t size;
      const bool bad_flag = (r.sent() & 1) != 0;
      if (bad_flag) {
        size = 1206;
        random_bytes(buf.data(), size, rng);
        for (int b = 0; b < 12; ++b) {
          std::uint8_t* block = &buf[static_cast<std::size_t>(b) * 100];
          block[0] = 0xFF;
          block[1] = 0xEE;
          const std::uint16_t az = static_cast<std::uint16_t>(rng() % 36000);
          block[2] = static_cast<std::uint8_t>(az & 0xFF);
          block[3] = static_cast<std::uint8_t>(az >> 8);
        }
        const std::uint32_t ts = rng() % 3'600'000'000u;
        std::memcpy(&buf[1200], &ts, 4);
        buf[1204] = 0x37;
        buf[1205] = 0x22;
        std::uint8_t* broken = &buf[(rng() % 12) * 100];
        broken[rng() % 2] ^= static_cast<std::uint8_t>(1 + rng() % 255);
      } else {
        size = (rng() % 16 == 0) ? 1 + rng() % 9000 : 1 + rng() % 1500;
        random_bytes(buf.data(), size, rng);
      }
      if (::sendto(fd, buf.data(), size, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) ++r.send_errors;
      else if (bad_flag) ++r.bad_flag_sent;
      else ++r.random_sent;
    }
  }
  r.seconds = mono_s() - t0;
  ::close(fd);
  return r;
}

// --- the simulator's trace ---------------------------------------------------------------------------------------

struct Row {
  double wall_s = 0, sim_s = 0;
  int armed = 0;
  double x_m = 0, y_m = 0, yaw_rad = 0, speed_mps = 0, steering_rad = 0;
  double cmd_speed_mps = 0, cmd_steering_rad = 0, cmd_brake = 0, distance_m = 0;
  int laps = 0, cone_hits = 0;
};

// Reads the CSV as the simulator appends to it (it flushes about once a second), complete lines only.
class Trace {
 public:
  explicit Trace(std::string path) : path_(std::move(path)) {}
  const std::vector<Row>& rows() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return rows_;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::size_t start = 0, nl;
    while ((nl = chunk.find('\n', start)) != std::string::npos) {
      parse(chunk.substr(start, nl - start));
      start = nl + 1;
    }
    offset_ += start;
    return rows_;
  }
  /// Waits (the file is read every 100 ms) for a row at index >= `from` that satisfies `pred`.
  std::optional<std::size_t> wait_for(const std::function<bool(const Row&)>& pred, std::chrono::milliseconds timeout,
                                      std::size_t from = 0) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto& r = rows();
      for (std::size_t i = from; i < r.size(); ++i)
        if (pred(r[i])) return i;
      from = std::max(from, r.size());
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(100ms);
    }
  }
  /// The first row stamped at or after `wall`.
  std::optional<std::size_t> at_wall(double wall, std::chrono::milliseconds timeout) {
    return wait_for([&](const Row& r) { return r.wall_s >= wall; }, timeout);
  }
  const std::string& path() const { return path_; }

 private:
  void parse(const std::string& line) {
    if (line.empty() || line[0] == 'w') return;  // the header
    Row r;
    const int n = std::sscanf(line.c_str(), "%lf,%lf,%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%d,%d", &r.wall_s,
                              &r.sim_s, &r.armed, &r.x_m, &r.y_m, &r.yaw_rad, &r.speed_mps, &r.steering_rad,
                              &r.cmd_speed_mps, &r.cmd_steering_rad, &r.cmd_brake, &r.distance_m, &r.laps,
                              &r.cone_hits);
    if (n == 14) rows_.push_back(r);
  }
  std::string path_;
  std::size_t offset_ = 0;
  std::vector<Row> rows_;
};

// --- log lines ---------------------------------------------------------------------------------------------------

// "[  1234.567890] WARN  watchdog: TRIPPED: ..." -> 1234.567890 (CLOCK_MONOTONIC, the clock this process reads).
std::optional<double> log_time_s(const std::string& line) {
  double t = 0;
  if (std::sscanf(line.c_str(), " [%lf]", &t) == 1) return t;
  return std::nullopt;
}

// "... too old 12, repeated 0, ..." -> the number after `key`.
std::optional<long long> count_after(const std::string& line, const std::string& key) {
  const auto at = line.find(key + " ");
  if (at == std::string::npos) return std::nullopt;
  return std::atoll(line.c_str() + at + key.size() + 1);
}
// "..., 12 clouds published" -> the number before `key`.
std::optional<long long> count_before(const std::string& line, const std::string& key) {
  const auto at = line.find(" " + key);
  if (at == std::string::npos) return std::nullopt;
  std::size_t b = at;
  while (b > 0 && std::isdigit(static_cast<unsigned char>(line[b - 1]))) --b;
  if (b == at) return std::nullopt;
  return std::atoll(line.c_str() + b);
}

// --- the stack ---------------------------------------------------------------------------------------------------

enum class Role { planner, perception, driver, sim };
const char* name_of(Role r) {
  switch (r) {
    case Role::planner: return "planner";
    case Role::perception: return "perception";
    case Role::driver: return "driver";
    case Role::sim: return "sim";
  }
  return "?";
}

// The four participants with the commands and flags `kart up --sim` uses (src/participants/up/up.cpp), in real
// time: the simulator does not arm the kart (the operator does, `kart request rearm`), does not end the run when the
// kart stands, and traces every 10 ms.
class Stack {
 public:
  Stack(int domain, const std::string& name)
      : domain_(domain),
        dir_(kart::test::temp_dir(name)),
        cfg_(kart::test::profiles_dir() + "/kart"),
        sim_port_(port_for(domain, 0)),
        lidar_port_(port_for(domain, 1)),
        can_port_(port_for(domain, 2)),
        trace_(dir_ + "/trace.csv") {}

  ~Stack() { stop(); }

  /// Starts everything and arms the kart; false (with the reason in `why`) when it does not drive.
  bool start(std::string& why) {
    for (int p : {sim_port_, lidar_port_, can_port_})
      if (!udp_port_free(p)) {
        why = "UDP port 127.0.0.1:" + std::to_string(p) + " is in use";
        return false;
      }
    relay_ = std::make_unique<UdpRelay>(sim_port_, lidar_port_);
    // Downstream first, as kart up does, so that nothing the driver publishes at start goes unread.
    for (Role r : {Role::planner, Role::perception, Role::driver, Role::sim}) launch(r);
    if (!proc(Role::sim).wait_for_text("waiting for the kart to be armed", 120s)) {
      why = "the simulator never waited for arming:\n" + proc(Role::sim).err_text();
      return false;
    }
    if (!rearm(60s)) {
      why = "the driver never accepted the operator's re-arm:\n" + tail(proc(Role::driver).err_text());
      return false;
    }
    int rearms = 0;
    if (!drive_on(5.0, 120s, rearms)) {
      why = "the kart did not drive: the driver said:\n" + warnings_since(Role::driver, 0);
      return false;
    }
    return true;
  }

  /// Waits until the kart has driven `metres` more and goes faster than 3 m/s. When it stands latched meanwhile
  /// (a trip that no fault caused: on a loaded machine commands can come too late), the operator re-arms it, as
  /// on the track; `rearms` counts those.
  bool drive_on(double metres, std::chrono::seconds timeout, int& rearms) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    const auto& now_rows = trace_.rows();
    const std::size_t from = now_rows.size();
    const double from_m = now_rows.empty() ? 0.0 : now_rows.back().distance_m;
    while (std::chrono::steady_clock::now() < deadline) {
      if (trace_.wait_for([&](const Row& r) { return r.distance_m >= from_m + metres && r.speed_mps > 3.0; }, 3s,
                          from))
        return true;
      const Row last = trace_.rows().back();
      if (last.cmd_speed_mps == 0 && last.cmd_brake > 0 && last.speed_mps <= kStandstillMps) {
        ++rearms;
        if (!rearm(30s)) return false;
      }
    }
    return false;
  }

  void launch(Role r) {
    const std::string kart = kart::test::kart_bin();
    const std::string vehicle = cfg_ + "/vehicle.yaml";
    std::vector<std::string> a;
    switch (r) {
      case Role::planner:
        a = {kart, "planner", "--vehicle", vehicle, "--config", cfg_ + "/planner.yaml", "--mode", "fast"};
        break;
      case Role::perception:
        a = {kart, "perception", "--vehicle", vehicle, "--config", cfg_ + "/perception.yaml"};
        break;
      case Role::driver:
        a = {kart, "driver", "--vehicle", vehicle, "--lidar-config", cfg_ + "/lidar.yaml", "--can-config",
             cfg_ + "/can.yaml", "--lidar-bind", "127.0.0.1:" + std::to_string(lidar_port_), "--can",
             "udp://127.0.0.1:" + std::to_string(can_port_)};
        break;
      case Role::sim:
        a = {kart, "sim", "--vehicle", vehicle, "--lidar-to", "127.0.0.1:" + std::to_string(sim_port_),
             "--can-bind", "127.0.0.1:" + std::to_string(can_port_), "--laps", "1000", "--mode", "fast",
             "--no-auto-arm", "--standstill-end-s", "0", "--max-sim-time-s", "3000", "--timeout-s", "1500",
             "--trace", trace_.path(), "--report", dir_ + "/report.json"};
        break;
    }
    a.insert(a.end(), {"--domain", std::to_string(domain_)});
    auto& slot = procs_[static_cast<int>(r)];
    if (slot) retired_.push_back(std::move(slot));  // keeps what the dead one wrote
    slot = std::make_unique<Process>(a);
  }

  Process& proc(Role r) { return *procs_[static_cast<int>(r)]; }
  Trace& trace() { return trace_; }
  UdpRelay& relay() { return *relay_; }
  int domain() const { return domain_; }
  int lidar_port() const { return lidar_port_; }
  const std::string& dir() const { return dir_; }

  /// The operator's re-arm, repeated (as a person presses the button again) until the driver accepts it: it
  /// refuses while the kart still brakes or before three fresh commands came.
  bool rearm(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      Process& driver = proc(Role::driver);
      const std::size_t from = driver.err_count();
      const auto r = kart::test::run({kart::test::kart_bin(), "request", "rearm", "--domain", std::to_string(domain_),
                                      "--timeout-s", "10"},
                                     20s);
      if (r.exit_code != 0) {
        // Said, so that a re-arm that never gets through shows why (no driver matched, no state, no ack).
        std::fprintf(stderr, "kart request rearm exited %d: %s\n", r.exit_code, r.err.c_str());
        continue;
      }
      const auto line = driver.wait_for_stderr_from(
          from,
          [](const std::string& l) {
            return l.find("re-arm from kart request") != std::string::npos ||
                   l.find("re-armed") != std::string::npos;
          },
          3s);
      if (line && (line->find("accepted") != std::string::npos || line->find("re-armed") != std::string::npos))
        return true;
      if (line && line->find("already_armed") != std::string::npos) return true;
    }
    return false;
  }

  /// Whether the driver's watchdog is armed now, from its log (its state changes are logged as they happen).
  bool driver_armed() {
    const auto lines = proc(Role::driver).err_lines();
    for (auto it = lines.rbegin(); it != lines.rend(); ++it)
      if (it->find("driver: watchdog ") != std::string::npos) return it->find("watchdog armed") != std::string::npos;
    return false;
  }

  /// The driver's watchdog trips logged between two CLOCK_MONOTONIC times.
  std::vector<std::string> trips_between(double from_mono_s, double to_mono_s) {
    std::vector<std::string> out;
    for (const auto& l : proc(Role::driver).err_lines()) {
      const auto t = log_time_s(l);
      if (t && *t >= from_mono_s && *t <= to_mono_s && l.find("TRIPPED") != std::string::npos) out.push_back(l);
    }
    return out;
  }

  /// For a failure's message: the perception's and planner's last lines, whether each still runs, and (with gdb
  /// on the machine) where each of their threads is now, so that a participant that hangs shows where.
  std::string diagnose() {
    std::string out;
    for (Role r : {Role::perception, Role::planner}) {
      Process& p = proc(r);
      const bool alive = p.running();
      out += std::string("\n--- ") + name_of(r) + (alive ? " (running)" : " (exited)") + " said:\n" +
             tail(p.err_text());
      if (!alive || std::system("command -v gdb >/dev/null 2>&1") != 0) continue;
      const auto bt = kart::test::run({"gdb", "-batch", "-nx", "-p", std::to_string(p.pid()), "-ex",
                                       "thread apply all bt 12"},
                                      60s);
      out += std::string("--- ") + name_of(r) + "'s threads (gdb):\n" + tail(bt.out, 16000);
    }
    return out;
  }

  /// What `who` warned about from its stderr line `from` on (for a failure's message).
  std::string warnings_since(Role who, std::size_t from) {
    const auto lines = proc(who).err_lines();
    std::string out;
    for (std::size_t i = from; i < lines.size(); ++i)
      if (lines[i].find("WARN") != std::string::npos || lines[i].find("re-arm") != std::string::npos ||
          lines[i].find("stopping:") != std::string::npos)
        out += lines[i] + "\n";
    return tail(out);
  }

  /// The newest line of `who` containing `text` (periodic counters).
  std::optional<std::string> last_line(Role who, const std::string& text) {
    const auto lines = proc(who).err_lines();
    for (auto it = lines.rbegin(); it != lines.rend(); ++it)
      if (it->find(text) != std::string::npos) return *it;
    return std::nullopt;
  }

  /// SIGINT to all (the simulator first, so that its trace and report are complete), then the final counters.
  void stop() {
    if (stopped_) return;
    stopped_ = true;
    for (Role r : {Role::sim, Role::planner, Role::perception, Role::driver}) {
      auto& p = procs_[static_cast<int>(r)];
      if (!p) continue;
      p->signal(SIGCONT);
      p->signal(SIGINT);
      if (!p->wait(15s)) p->signal(SIGKILL);
    }
    for (Role r : {Role::driver, Role::perception, Role::planner}) {
      auto& p = procs_[static_cast<int>(r)];
      if (!p) continue;
      for (const char* key : {"LiDAR stopping", "CAN stopping", "stopping after", "counters:"})
        for (const auto& l : p->err_lines())
          if (l.find(key) != std::string::npos) std::printf("%s final: %s\n", name_of(r), l.c_str());
    }
  }

  static std::string tail(const std::string& text, std::size_t n = 4000) {
    return text.size() <= n ? text : text.substr(text.size() - n);
  }

 private:
  int domain_;
  std::string dir_, cfg_;
  int sim_port_, lidar_port_, can_port_;
  Trace trace_;
  std::unique_ptr<UdpRelay> relay_;
  std::array<std::unique_ptr<Process>, 4> procs_;
  std::vector<std::unique_ptr<Process>> retired_;
  bool stopped_ = false;
};

// --- faults ------------------------------------------------------------------------------------------------------

enum class Fault { kill_perception, kill_planner, lidar_silent, freeze_perception, freeze_planner };
const char* name_of(Fault f) {
  switch (f) {
    case Fault::kill_perception: return "SIGKILL perception";
    case Fault::kill_planner: return "SIGKILL planner";
    case Fault::lidar_silent: return "LiDAR silent (relay off)";
    case Fault::freeze_perception: return "SIGSTOP perception";
    case Fault::freeze_planner: return "SIGSTOP planner";
  }
  return "?";
}

// A frozen participant is released once the kart stands (about 2 s), or on every second run only after this long:
// longer than the DDS participant lease (profiles/dds/single_host.xml: 2 s), so the others drop it and it has to be
// found again when it resumes, while it finds on waking that it has heard nobody for longer than the lease.
constexpr double kLongFreezeS = 5.0;

// Holds a SIGSTOP fault until a CLOCK_MONOTONIC time (the fault's duration, not a wait for an event).
void hold_freeze_until(double mono) {
  const double left = mono - mono_s();
  if (left > 0) std::this_thread::sleep_for(std::chrono::duration<double>(left));
}

// All five, or those KART_FAULTS names (comma-separated, e.g. "freeze_perception,kill_planner"), to repeat one.
std::vector<Fault> faults_to_run() {
  const std::vector<std::pair<const char*, Fault>> known = {{"kill_perception", Fault::kill_perception},
                                                            {"kill_planner", Fault::kill_planner},
                                                            {"lidar_silent", Fault::lidar_silent},
                                                            {"freeze_perception", Fault::freeze_perception},
                                                            {"freeze_planner", Fault::freeze_planner}};
  const char* v = std::getenv("KART_FAULTS");
  std::vector<Fault> out;
  if (!v || !*v) {
    for (const auto& k : known) out.push_back(k.second);
    return out;
  }
  std::string list = std::string(v) + ",";
  for (std::size_t b = 0, e; (e = list.find(',', b)) != std::string::npos; b = e + 1) {
    const std::string name = list.substr(b, e - b);
    bool found = false;
    for (const auto& k : known)
      if (name == k.first) {
        out.push_back(k.second);
        found = true;
      }
    if (!found) return {};
  }
  return out;
}

struct StopFigures {
  double speed_at_fault_mps = 0;
  double trip_s = 0;        // fault -> the driver's watchdog trips (its log, CLOCK_MONOTONIC)
  double stop_start_s = 0;  // fault -> the command the kart applies turns into the stop ramp (trace)
  double standstill_s = 0;  // fault -> speed <= 0.05 m/s (trace)
  double distance_m = 0;    // driven from the fault to the standstill
};

// Where the stop starts in the trace: the command the kart applies becomes the watchdog's ramp (speed falling to 0,
// then 0 with the holding brake) and stays so. `f` is the first row after the fault, `latch` the first with the
// holding brake.
std::size_t stop_start_row(const std::vector<Row>& rows, std::size_t f, std::size_t latch) {
  std::size_t j = latch;
  while (j > f && rows[j - 1].cmd_speed_mps >= rows[j].cmd_speed_mps) --j;
  if (j > f) return j;  // the ramp starts with a step up to the measured speed, or after a last command in flight
  for (std::size_t k = f + 1; k <= latch; ++k)
    if (rows[k].cmd_speed_mps != rows[k - 1].cmd_speed_mps || rows[k].cmd_brake != rows[k - 1].cmd_brake) return k;
  return latch;
}

class FaultsOnARealTimeLap : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  }
};

TEST_F(FaultsOnARealTimeLap, EachFaultEndsInAControlledStopWithoutAConeAndTheLapGoesOnAfterRecovery) {
  const int n = repeats();
  Stack stack(60, "faults");
  std::string why;
  ASSERT_TRUE(stack.start(why)) << why;
  Trace& trace = stack.trace();
  std::mt19937 rng(20261212);
  const std::vector<Fault> faults = faults_to_run();
  ASSERT_FALSE(faults.empty()) << "KART_FAULTS names no fault (known: kill_perception, kill_planner, lidar_silent, "
                                  "freeze_perception, freeze_planner)";
  std::map<Fault, std::vector<StopFigures>> figures;
  int unprovoked_rearms = 0;  // re-arms after trips no fault caused (late commands on a loaded machine)

  for (int run = 0; run < n; ++run) {
    for (Fault fault : faults) {
      SCOPED_TRACE(std::string(name_of(fault)) + ", run " + std::to_string(run + 1));
      // Drive on a random stretch first, so that faults land on straights and in corners alike.
      const double drive_m = 5.0 + static_cast<double>(rng() % 30);
      ASSERT_TRUE(stack.drive_on(drive_m, 90s, unprovoked_rearms)) << "the kart does not drive before the fault";
      // The trace is up to a second behind: the driver's log says whether the kart is still armed right now
      // (on this loaded machine it may just have tripped by itself on a late command).
      for (int tries = 0; !stack.driver_armed() && tries < 5; ++tries)
        ASSERT_TRUE(stack.drive_on(5.0, 90s, unprovoked_rearms));
      ASSERT_TRUE(stack.driver_armed()) << "the kart keeps tripping by itself:\n"
                                        << Stack::tail(stack.proc(Role::driver).err_text());

      const std::size_t driver_from = stack.proc(Role::driver).err_count();
      const double fault_mono = mono_s(), fault_wall = wall_s();
      const double freeze_s = run % 2 == 1 ? kLongFreezeS : 0.0;
      switch (fault) {
        case Fault::kill_perception: stack.proc(Role::perception).signal(SIGKILL); break;
        case Fault::kill_planner: stack.proc(Role::planner).signal(SIGKILL); break;
        case Fault::lidar_silent: stack.relay().set_forwarding(false); break;
        case Fault::freeze_perception: stack.proc(Role::perception).signal(SIGSTOP); break;
        case Fault::freeze_planner: stack.proc(Role::planner).signal(SIGSTOP); break;
      }

      // The stop: standstill in the trace, the trip in the driver's log.
      const auto f = trace.at_wall(fault_wall, 10s);
      ASSERT_TRUE(f) << "no trace after the fault";
      const auto still = trace.wait_for([](const Row& r) { return r.speed_mps <= kStandstillMps; }, 20s, *f);
      ASSERT_TRUE(still) << "the kart did not stop";
      const auto latch = trace.wait_for([](const Row& r) { return r.cmd_speed_mps == 0 && r.cmd_brake > 0; }, 5s, *f);
      ASSERT_TRUE(latch) << "the kart never got the holding brake";
      const auto trip = stack.proc(Role::driver).wait_for_stderr_from(
          driver_from, [](const std::string& l) { return l.find("TRIPPED") != std::string::npos; }, 5s);
      ASSERT_TRUE(trip) << "the driver's watchdog did not trip";
      // The stop steers along the newest planned path (from a cloud a few tenths of a second old), not a held angle.
      const auto steering = stack.proc(Role::driver).wait_for_stderr_from(
          driver_from, [](const std::string& l) { return l.find("driver: stopping: ") != std::string::npos; }, 5s);
      ASSERT_TRUE(steering) << "the driver did not say how it steers the stop";
      EXPECT_NE(steering->find("along the last planned path"), std::string::npos) << *steering;
      const std::vector<Row> rows = trace.rows();
      const Row& at_fault = rows[*f];
      StopFigures s;
      s.speed_at_fault_mps = at_fault.speed_mps;
      s.trip_s = log_time_s(*trip).value_or(1e9) - fault_mono;
      s.stop_start_s = rows[stop_start_row(rows, *f, *latch)].wall_s - fault_wall;
      s.standstill_s = rows[*still].wall_s - fault_wall;
      s.distance_m = rows[*still].distance_m - at_fault.distance_m;
      figures[fault].push_back(s);
      EXPECT_LE(s.trip_s, kStopStartBoundS) << *trip;
      EXPECT_LE(s.stop_start_s, kStopStartBoundS);
      // The stop's start, the ramp at the vehicle's deceleration, and the kart's speed lag as the stated margin.
      // The README's documented run: at most 2.09 s from 11.54 m/s, where this bound is 2.69 s.
      EXPECT_LE(s.standstill_s, kStopStartBoundS + at_fault.speed_mps / kMaxDecelMps2 + kSpeedLagS)
          << "from " << at_fault.speed_mps << " m/s";
      // Controlled: the kart only slows from the stop's start to the standstill (the command may step up to the
      // measured speed when the trip ramp takes over from a planner's own stop, but the kart never speeds up).
      // (From 0.1 s on: the kart's actuators apply a command after a dead time.)
      const std::size_t start = stop_start_row(rows, *f, *latch);
      for (std::size_t i = start + 1; i <= *still; ++i)
        if (rows[i].wall_s > rows[start].wall_s + 0.1) {
          ASSERT_LE(rows[i].speed_mps, rows[i - 1].speed_mps + 0.01) << "the kart sped up during the stop";
        }
      EXPECT_EQ(rows[*still].cone_hits, at_fault.cone_hits) << "a cone was hit while stopping";

      // Recovery: the participant back, the operator re-arms, the lap goes on. (The restarted participant must find
      // the others by itself: the single-host profile has no shared-memory transport, whose ports a killed
      // participant leaves broken in Fast DDS 2.9; see profiles/dds/single_host.xml.)
      switch (fault) {
        case Fault::kill_perception:
          ASSERT_TRUE(stack.proc(Role::perception).wait(5s));
          stack.launch(Role::perception);
          break;
        case Fault::kill_planner:
          ASSERT_TRUE(stack.proc(Role::planner).wait(5s));
          stack.launch(Role::planner);
          break;
        case Fault::lidar_silent: stack.relay().set_forwarding(true); break;
        case Fault::freeze_perception:
        case Fault::freeze_planner:
          hold_freeze_until(fault_mono + freeze_s);
          stack.proc(fault == Fault::freeze_perception ? Role::perception : Role::planner).signal(SIGCONT);
          break;
      }
      ASSERT_TRUE(stack.rearm(60s)) << "the driver said:\n"
                                    << Stack::tail(stack.proc(Role::driver).err_text()) << stack.diagnose();
      const double stood_m = rows[*still].distance_m;
      const int hits = rows[*still].cone_hits;
      int extra = 0;
      ASSERT_TRUE(stack.drive_on(20.0, 90s, extra))
          << "the lap did not go on after the re-arm: " << trace.rows().back().distance_m - stood_m
          << " m; the driver said:\n" << stack.warnings_since(Role::driver, driver_from) << "the planner said:\n"
          << stack.warnings_since(Role::planner, 0) << stack.diagnose();
      unprovoked_rearms += extra;
      EXPECT_EQ(trace.rows().back().cone_hits, hits) << "a cone was hit after the re-arm";
      std::printf("%-26s run %2d: %.2f m/s at the fault; trip %.3f s, stop starts %.3f s, standstill %.2f s after "
                  "%.2f m%s%s\n",
                  name_of(fault), run + 1, s.speed_at_fault_mps, s.trip_s, s.stop_start_s, s.standstill_s,
                  s.distance_m, freeze_s > 0 && (fault == Fault::freeze_perception || fault == Fault::freeze_planner)
                                    ? " (frozen 5 s, past the DDS lease)" : "",
                  extra ? " (re-armed again after a trip of its own on the way on)" : "");
      std::fflush(stdout);
    }
  }

  std::printf("\n| case | runs | worst trip (s) | worst stop start in trace (s) | worst stop time (s) | worst stop "
              "distance (m) | fastest at fault (m/s) |\n|---|---|---|---|---|---|---|\n");
  for (Fault fault : faults) {
    const auto& v = figures[fault];
    if (v.empty()) continue;
    StopFigures w;
    for (const auto& s : v) {
      w.trip_s = std::max(w.trip_s, s.trip_s);
      w.stop_start_s = std::max(w.stop_start_s, s.stop_start_s);
      w.standstill_s = std::max(w.standstill_s, s.standstill_s);
      w.distance_m = std::max(w.distance_m, s.distance_m);
      w.speed_at_fault_mps = std::max(w.speed_at_fault_mps, s.speed_at_fault_mps);
    }
    std::printf("| %s | %zu | %.3f | %.3f | %.2f | %.2f | %.2f |\n", name_of(fault), v.size(), w.trip_s,
                w.stop_start_s, w.standstill_s, w.distance_m, w.speed_at_fault_mps);
  }
  std::printf("(bound on the trip and the stop start: watchdog %.2f s + CAN period %.2f s + margin %.2f s = %.2f s)\n",
              kWatchdogTimeoutS, kCanPeriodS, kMarginS, kStopStartBoundS);
  const Row& last = trace.rows().back();
  std::printf("lap state at the end: %.1f m driven, %d laps, %d cone hits; %d re-arms after trips no fault caused\n",
              last.distance_m, last.laps, last.cone_hits, unprovoked_rearms);
  EXPECT_EQ(last.cone_hits, 0);
  stack.stop();
}

// --- stale and garbled input -------------------------------------------------------------------------------------

// One stack for the cases below (they run in order and each leaves the kart driving).
class StaleAndGarbledInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (kart::test::kart_bin().empty()) return;
    stack_ = new Stack(61, "stale");
    if (!stack_->start(start_error_)) start_error_ = "the stack did not start: " + start_error_;
  }
  static void TearDownTestSuite() {
    delete stack_;
    stack_ = nullptr;
  }
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
    ASSERT_TRUE(start_error_.empty()) << start_error_;
    // Each case starts with the kart driving, whatever the one before left.
    Trace& t = stack_->trace();
    int rearms = 0;
    ASSERT_TRUE(stack_->drive_on(2.0, 90s, rearms));
    if (rearms) std::printf("the kart stood latched: re-armed it %d time(s) first\n", rearms);
    hits_before_ = t.rows().back().cone_hits;
    rows_before_ = t.rows().size();
    driver_from_ = stack_->proc(Role::driver).err_count();
  }
  // The kart drove on while the bad input came (CLOCK_MONOTONIC window; a little after, for what was in flight):
  // no trip in the driver's log, and no cone over the whole case. Outside the window, a trip of its own on this
  // loaded machine (a late command) is not the input's doing. (A stop the planner commands is no trip: it is
  // the planner's answer to the track, e.g. braking for the hairpin.)
  void expect_driving_on(double from_mono_s, double to_mono_s) {
    to_mono_s += 0.5;
    const double wall_minus_mono = wall_s() - mono_s();
    Trace& t = stack_->trace();
    ASSERT_TRUE(t.at_wall(to_mono_s + wall_minus_mono + 0.1, 15s));
    const auto trips = stack_->trips_between(from_mono_s, to_mono_s);
    EXPECT_TRUE(trips.empty()) << "the kart tripped while the bad input came: " << trips.front()
                               << "\nthe driver said:\n" << stack_->warnings_since(Role::driver, driver_from_);
    EXPECT_EQ(t.rows().back().cone_hits, hits_before_);
  }
  // Runs `kart topic ...` to its end; returns the CLOCK_MONOTONIC window in which it published (from the readers
  // matching to its exit).
  static std::pair<double, double> publish(const std::vector<std::string>& args, int& exit_code, std::string& err) {
    Process p(topic(args));
    p.close_stdin();
    p.wait_for_text("\"matched\"", 60s);
    const double from = mono_s();
    const auto code = p.wait(60s);
    const double to = mono_s();
    exit_code = code.value_or(-1);
    err = p.err_text();
    return {from, to};
  }
  // A counter from the newest periodic line of `who` (waits for a line printed after now when `fresh`).
  static long long counter(Role who, const std::string& line_key, const std::string& key, bool before_key = false,
                           bool fresh = false) {
    Process& p = stack_->proc(who);
    std::optional<std::string> line;
    if (fresh) {
      line = p.wait_for_stderr_from(p.err_count(),
                                    [&](const std::string& l) { return l.find(line_key) != std::string::npos; }, 12s);
    } else {
      line = stack_->last_line(who, line_key);
      if (!line)
        line = p.wait_for_stderr_from(0, [&](const std::string& l) { return l.find(line_key) != std::string::npos; },
                                      12s);
    }
    if (!line) {
      ADD_FAILURE() << "no '" << line_key << "' line from the " << name_of(who);
      return -1;
    }
    const auto v = before_key ? count_before(*line, key) : count_after(*line, key);
    if (!v) ADD_FAILURE() << "no '" << key << "' in: " << *line;
    return v.value_or(-1);
  }
  // Waits until the counter reaches `at_least` (the lines come every 5 s).
  static long long wait_counter(Role who, const std::string& line_key, const std::string& key, long long at_least,
                                bool before_key = false) {
    long long v = -1;
    for (int i = 0; i < 4 && v < at_least; ++i) v = counter(who, line_key, key, before_key, true);
    return v;
  }
  static std::vector<std::string> topic(std::vector<std::string> args) {
    std::vector<std::string> a = {kart::test::kart_bin(), "topic"};
    a.insert(a.end(), args.begin(), args.end());
    a.insert(a.end(), {"--domain", std::to_string(stack_->domain())});
    return a;
  }
  static std::string recording_;
  static Stack* stack_;
  static std::string start_error_;
  int hits_before_ = 0;
  std::size_t rows_before_ = 0;
  std::size_t driver_from_ = 0;
};
Stack* StaleAndGarbledInput::stack_ = nullptr;
std::string StaleAndGarbledInput::start_error_;
std::string StaleAndGarbledInput::recording_;

TEST_F(StaleAndGarbledInput, ReplayedOldCommandsAreRejectedAsTooOld) {
  recording_ = stack_->dir() + "/commands.jsonl";
  const auto rec = kart::test::run(topic({"echo", "rt/kart/cmd", "--count", "30", "--record", recording_,
                                          "--timeout-s", "30"}),
                                   60s);
  ASSERT_EQ(rec.exit_code, 0) << rec.err;
  const long long old_before = counter(Role::driver, "CAN running", "too old");
  // Sent again with their old stamps (seconds old by now), naming the clouds they were derived from.
  int code = -1;
  std::string err;
  const auto window = publish({"pub", "rt/kart/cmd", "--replay", recording_, "--count", "0", "--rate-hz", "50"},
                              code, err);
  ASSERT_EQ(code, 0) << err;
  const long long old_after = wait_counter(Role::driver, "CAN running", "too old", old_before + 30);
  // The tool's writer keeps one sample (the command profile), so at 50 Hz one may be replaced before it leaves:
  // most, not all, arrive; every one that arrives is counted (and none drives the kart: expect_driving_on).
  EXPECT_GE(old_after - old_before, 25) << "the driver did not count the 30 replayed commands as too old";
  std::printf("replayed 30 recorded commands: the driver counted %lld more too old\n", old_after - old_before);
  expect_driving_on(window.first, window.second);
}

TEST_F(StaleAndGarbledInput, CommandsWithAWrongFrameCounterAreRejected) {
  ASSERT_FALSE(recording_.empty()) << "needs the recording of the test before";
  // Fresh stamps, but the cloud counters the commands name are long past: out of sequence.
  const long long old_seq = counter(Role::driver, "CAN running", "old sequence");
  int code = -1;
  std::string err;
  const auto w1 = publish({"pub", "rt/kart/cmd", "--replay", recording_, "--count", "0", "--rate-hz", "50",
                           "--stamp-offset-s", "0"},
                          code, err);
  ASSERT_EQ(code, 0) << err;
  // The tool's writer keeps one sample, so at 50 Hz one may be replaced before it leaves: most, not all, arrive.
  const long long old_seq_after = wait_counter(Role::driver, "CAN running", "old sequence", old_seq + 30);
  EXPECT_GE(old_seq_after - old_seq, 25);
  expect_driving_on(w1.first, w1.second);
  int rearms = 0;
  ASSERT_TRUE(stack_->drive_on(2.0, 90s, rearms));
  // Fresh stamps and counters far ahead of any cloud sent: taken as new, each would drive the kart and make the
  // real commands after it look old.
  const long long ahead = counter(Role::driver, "CAN running", "ahead of the newest cloud");
  const auto w2 = publish({"pub", "rt/kart/cmd", "--replay", recording_, "--count", "0", "--rate-hz", "50",
                           "--stamp-offset-s", "0", "--source-seq-offset", "100000"},
                          code, err);
  ASSERT_EQ(code, 0) << err;
  const long long ahead_after = wait_counter(Role::driver, "CAN running", "ahead of the newest cloud", ahead + 30);
  EXPECT_GE(ahead_after - ahead, 25);
  // None was taken: one that had been would have made the planner's next commands old sequences.
  EXPECT_EQ(counter(Role::driver, "CAN running", "old sequence"), old_seq_after);
  std::printf("30 commands with past counters: %lld more old sequence; 30 with counters ahead: %lld more ahead\n",
              old_seq_after - old_seq, ahead_after - ahead);
  expect_driving_on(w2.first, w2.second);
}

TEST_F(StaleAndGarbledInput, CloudsFromThePastAreDroppedByPerceptionAndNoCommandComesFromThem) {
  const long long old_before = counter(Role::perception, "frames, last", "old", true);
  const long long foreign_before = counter(Role::driver, "CAN running", "not from this driver's clouds");
  int code = -1;
  std::string err;
  const auto window = publish({"pub", "rt/kart/lidar/points", "--count", "10", "--rate-hz", "5", "--size", "20000",
                               "--stamp-offset-s", "-3"},
                              code, err);
  ASSERT_EQ(code, 0) << err;
  const long long old_after = wait_counter(Role::perception, "frames, last", "old", old_before + 10, true);
  // Clouds are best effort (keep last 1): one may be lost on the way; every one that arrives is counted.
  EXPECT_GE(old_after - old_before, 8) << "perception did not count the 10 clouds stamped 3 s ago as old";
  // A command derived from a cloud not the driver's would be counted as such: none is.
  const long long foreign_after = counter(Role::driver, "CAN running", "not from this driver's clouds", false, true);
  EXPECT_EQ(foreign_after, foreign_before);
  std::printf("10 clouds stamped 3 s ago: perception counted %lld more old; commands not from the driver's clouds: "
              "%lld more\n",
              old_after - old_before, foreign_after - foreign_before);
  expect_driving_on(window.first, window.second);
}

TEST_F(StaleAndGarbledInput, AGarbageFloodOnTheLidarPortIsCountedAndTheGoodStreamGoesOn) {
  const long long bad_before = counter(Role::driver, "LiDAR running", "bad", true);
  const long long flag_before = counter(Role::driver, "LiDAR running", "bad flag");
  const auto clouds_line_before = stack_->last_line(Role::driver, "LiDAR running");
  ASSERT_TRUE(clouds_line_before);
  const double flood_s = 5.0, cap_pps = 100000.0;  // a gigabit link full of 1206-byte datagrams: about 98k/s
  const double flood_from = mono_s();
  const FloodResult f = flood(stack_->lidar_port(), flood_s, cap_pps, 7);
  const double flood_to = mono_s();
  std::printf("flood: %llu datagrams in %.2f s (%.0f/s; %llu random, %llu data-sized with a broken flag), %llu send "
              "errors\n",
              static_cast<unsigned long long>(f.sent()), f.seconds, static_cast<double>(f.sent()) / f.seconds,
              static_cast<unsigned long long>(f.random_sent), static_cast<unsigned long long>(f.bad_flag_sent),
              static_cast<unsigned long long>(f.send_errors));
  ASSERT_GT(f.sent(), 10000u) << "the flood did not get going";
  // The first counters printed wholly after the flood.
  Process& driver = stack_->proc(Role::driver);
  const auto line = driver.wait_for_stderr_from(
      driver.err_count(), [](const std::string& l) { return l.find("LiDAR running") != std::string::npos; }, 12s);
  ASSERT_TRUE(line);
  const std::uint64_t forwarded = stack_->relay().forwarded();
  const long long bad = count_before(*line, "bad").value_or(-1) - bad_before;
  const long long flag = count_after(*line, "bad flag").value_or(-1) - flag_before;
  const long long ok = count_before(*line, "ok").value_or(-1);
  std::printf("driver after the flood: %s\n", line->c_str());
  // The kernel drops what the socket cannot hold, so not all of it is seen; what is seen is counted as bad.
  EXPECT_GT(bad, 0);
  EXPECT_GT(flag, 0) << "no data-sized packet with a broken flag was counted";
  EXPECT_LE(bad, static_cast<long long>(f.sent()));
  // No garbage was taken for data: every packet decoded is one the relay forwarded from the simulator.
  EXPECT_LE(ok, static_cast<long long>(forwarded));
  // Revolutions kept coming at the sensor's 10 Hz over the lines' interval, which holds the flood.
  const double t0 = log_time_s(*clouds_line_before).value_or(0), t1 = log_time_s(*line).value_or(0);
  const long long c0 = count_before(*clouds_line_before, "clouds published").value_or(0);
  const long long c1 = count_before(*line, "clouds published").value_or(0);
  const double rate_hz = static_cast<double>(c1 - c0) / (t1 - t0);
  std::printf("clouds published over %.1f s holding the flood: %lld (%.2f Hz)\n", t1 - t0, c1 - c0, rate_hz);
  EXPECT_GE(rate_hz, 9.0);
  // No command out of the vehicle's range reached the kart.
  const auto& rows = stack_->trace().rows();
  double max_step = 0;
  for (std::size_t i = rows_before_; i < rows.size(); ++i) {
    EXPECT_LE(std::fabs(rows[i].cmd_steering_rad), kMaxSteeringRad + 1e-6);
    EXPECT_LE(rows[i].cmd_speed_mps, kMaxSpeedMps + 1e-6);
    if (i > rows_before_)
      max_step = std::max(max_step, std::fabs(rows[i].cmd_steering_rad - rows[i - 1].cmd_steering_rad));
  }
  std::printf("largest steering step the kart got during the flood: %.4f rad\n", max_step);
  expect_driving_on(flood_from, flood_to);
}

}  // namespace
