#include "kart/can/bus.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <string_view>

#include "kart/common/log.hpp"

namespace kart::can {
namespace {

using Clock = std::chrono::steady_clock;

std::string errno_text(int e) { return std::string(std::strerror(e)); }

/// Waits until fd is readable or the deadline passes; false on timeout or error.
bool wait_readable(int fd, Clock::time_point deadline) {
  while (true) {
    const auto now = Clock::now();
    const auto left = deadline > now ? deadline - now : Clock::duration::zero();
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
    pollfd p{fd, POLLIN, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno != EINTR) return false;
  }
}

/// Counts a SocketCAN error frame and tracks bus-off.
void account_error_frame(BusStats& st, const CanFrame& f, const std::string& uri) {
  ++st.error_frames;
  if ((f.id & CAN_ERR_BUSOFF) && !st.bus_off) {
    st.bus_off = true;
    ++st.bus_off_events;
    KART_LOG_ERROR("can", "%s: controller is BUS-OFF: no frames can be sent until it restarts (%s)", uri.c_str(),
                   describe_error_frame(f).c_str());
  } else if (f.id & CAN_ERR_RESTARTED) {
    if (st.bus_off) KART_LOG_INFO("can", "%s: controller restarted after bus-off", uri.c_str());
    st.bus_off = false;
  } else {
    KART_LOG_RATE_LIMITED(log::Level::warn, "can", "%s: error frame: %s", uri.c_str(), describe_error_frame(f).c_str());
  }
}

std::string can_interfaces() {
  std::string out;
  if (DIR* d = ::opendir("/sys/class/net")) {
    while (dirent* e = ::readdir(d)) {
      if (e->d_name[0] == '.') continue;
      std::ifstream t(std::string("/sys/class/net/") + e->d_name + "/type");
      int type = 0;
      if (t >> type && type == 280) out += (out.empty() ? "" : ", ") + std::string(e->d_name);
    }
    ::closedir(d);
  }
  return out.empty() ? "none" : out;
}

/// "" when the kernel supports PF_CAN sockets, else a sentence saying it does not.
std::string kernel_can_note() {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd >= 0) {
    ::close(fd);
    return "";
  }
  return ". Note: this kernel has no SocketCAN support either (socket(PF_CAN, SOCK_RAW, CAN_RAW): " +
         errno_text(errno) + "): load the can and can_raw modules, or use a udp:// bus with the simulator";
}

// --- SocketCAN -------------------------------------------------------------------------------------
class SocketCanBus final : public Bus {
 public:
  explicit SocketCanBus(const std::string& uri) : uri_(uri) {
    const std::string name = uri.substr(std::string_view("socketcan:").size());
    if (name.empty() || name.size() >= IFNAMSIZ)
      throw BusError(uri + ": expected socketcan:IFNAME with a name of 1.." + std::to_string(IFNAMSIZ - 1) +
                     " characters");
    const unsigned index = ::if_nametoindex(name.c_str());
    if (index == 0) {
      const std::string why = errno_text(errno);
      throw BusError(uri + ": no network interface named '" + name + "' (" + why +
                     "); CAN interfaces on this machine: " + can_interfaces() +
                     ". A virtual one for tests: ip link add dev " + name + " type vcan && ip link set up " + name +
                     kernel_can_note());
    }
    {
      std::ifstream t("/sys/class/net/" + name + "/type");
      int type = 0;
      if (t >> type && type != 280)
        throw BusError(uri + ": interface '" + name + "' is not a CAN interface (link type " + std::to_string(type) +
                       "); CAN interfaces on this machine: " + can_interfaces());
    }
    fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd_ < 0) {
      const int e = errno;
      if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT)
        throw BusError(uri + ": this kernel has no SocketCAN support (socket(PF_CAN, SOCK_RAW, CAN_RAW): " +
                       errno_text(e) + "); load the can and can_raw modules (modprobe can_raw), or use a "
                       "udp://HOST:PORT bus with the simulator");
      throw BusError(uri + ": socket(PF_CAN) failed: " + errno_text(e));
    }
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
      const int e = errno;
      ::close(fd_);
      throw BusError(uri + ": setsockopt(CAN_RAW_ERR_FILTER) failed: " + errno_text(e));
    }
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(index);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      const int e = errno;
      ::close(fd_);
      throw BusError(uri + ": bind to '" + name + "' failed: " + errno_text(e));
    }
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
    if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP))
      KART_LOG_WARN("can", "%s: interface is down; frames cannot be sent until: ip link set up %s", uri.c_str(),
                    name.c_str());
  }
  ~SocketCanBus() override {
    if (fd_ >= 0) ::close(fd_);
  }
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  bool send(const CanFrame& f) override {
    if (!is_valid(f) || f.error) {
      ++st_.send_errors;
      KART_LOG_RATE_LIMITED(log::Level::error, "can", "%s: refusing to send an invalid frame (id 0x%X, dlc %d)",
                            uri_.c_str(), static_cast<unsigned>(f.id), f.dlc);
      return false;
    }
    can_frame cf{};
    cf.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0) | (f.rtr ? CAN_RTR_FLAG : 0);
    cf.len = f.dlc;
    std::memcpy(cf.data, f.data.data(), f.dlc);
    const ssize_t n = ::write(fd_, &cf, sizeof cf);
    if (n != static_cast<ssize_t>(sizeof cf)) {
      const int e = errno;
      ++st_.send_errors;
      KART_LOG_RATE_LIMITED(log::Level::error, "can", "%s: send failed: %s%s", uri_.c_str(),
                            n < 0 ? errno_text(e).c_str() : "short write",
                            e == ENOBUFS ? " (transmit queue full: is the bus connected and acknowledged?)" : "");
      return false;
    }
    ++st_.sent;
    return true;
  }

  std::optional<CanFrame> receive(std::chrono::nanoseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    while (true) {
      can_frame cf{};
      const ssize_t n = ::read(fd_, &cf, sizeof cf);
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
          if (!wait_readable(fd_, deadline)) return std::nullopt;
          continue;
        }
        ++st_.receive_errors;
        KART_LOG_RATE_LIMITED(log::Level::error, "can", "%s: read failed: %s", uri_.c_str(), errno_text(errno).c_str());
        if (!wait_readable(fd_, deadline)) return std::nullopt;
        continue;
      }
      if (n != static_cast<ssize_t>(sizeof cf) || cf.len > 8) {
        ++st_.malformed;
        continue;
      }
      CanFrame f;
      f.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
      f.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
      f.error = (cf.can_id & CAN_ERR_FLAG) != 0;
      f.id = cf.can_id & (f.error ? CAN_ERR_MASK : (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK));
      f.dlc = cf.len;
      std::memcpy(f.data.data(), cf.data, cf.len);
      if (f.error) {
        account_error_frame(st_, f, uri_);
        continue;
      }
      ++st_.received;
      return f;
    }
  }

  int fd() const override { return fd_; }
  const BusStats& stats() const override { return st_; }
  const std::string& uri() const override { return uri_; }

 private:
  std::string uri_;
  int fd_ = -1;
  BusStats st_;
};

bool parse_ipv4(const std::string& host, in_addr& out) {
  if (host == "localhost") return ::inet_pton(AF_INET, "127.0.0.1", &out) == 1;
  return ::inet_pton(AF_INET, host.c_str(), &out) == 1;
}

int parse_port(const std::string& text, const std::string& uri, const char* what) {
  if (text.empty() || text.size() > 5 || text.find_first_not_of("0123456789") != std::string::npos)
    throw BusError(uri + ": bad " + what + " '" + text + "' (expected 0..65535)");
  const int p = std::stoi(text);
  if (p > 65535) throw BusError(uri + ": bad " + what + " '" + text + "' (expected 0..65535)");
  return p;
}

}  // namespace

// --- UDP -------------------------------------------------------------------------------------------
class UdpBus final : public Bus {
 public:
  explicit UdpBus(const std::string& uri) : uri_(uri) {
    std::string rest = uri.substr(std::string_view("udp://").size());
    std::string query;
    if (const auto q = rest.find('?'); q != std::string::npos) {
      query = rest.substr(q + 1);
      rest = rest.substr(0, q);
    }
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos)
      throw BusError(uri + ": expected udp://HOST:PORT[?listen=[ADDR:]PORT]");
    const std::string host = rest.substr(0, colon);
    remote_.sin_family = AF_INET;
    if (!parse_ipv4(host, remote_.sin_addr))
      throw BusError(uri + ": '" + host + "' is not an IPv4 address");
    remote_.sin_port = htons(static_cast<std::uint16_t>(parse_port(rest.substr(colon + 1), uri, "port")));
    fixed_peer_ = remote_.sin_port != 0;

    sockaddr_in local{};
    local.sin_family = AF_INET;
    const bool loopback = (ntohl(remote_.sin_addr.s_addr) >> 24) == 127;
    local.sin_addr.s_addr = htonl(loopback ? INADDR_LOOPBACK : INADDR_ANY);
    if (!query.empty()) {
      if (query.rfind("listen=", 0) != 0)
        throw BusError(uri + ": unknown option '" + query + "' (the only option is listen=[ADDR:]PORT)");
      const std::string l = query.substr(7);
      const auto c = l.rfind(':');
      if (c != std::string::npos) {
        if (!parse_ipv4(l.substr(0, c), local.sin_addr))
          throw BusError(uri + ": listen address '" + l.substr(0, c) + "' is not an IPv4 address");
        local.sin_port = htons(static_cast<std::uint16_t>(parse_port(l.substr(c + 1), uri, "listen port")));
      } else {
        local.sin_port = htons(static_cast<std::uint16_t>(parse_port(l, uri, "listen port")));
      }
    }
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw BusError(uri + ": socket(AF_INET, SOCK_DGRAM) failed: " + errno_text(errno));
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) {
      const int e = errno;
      ::close(fd_);
      char a[INET_ADDRSTRLEN] = {};
      ::inet_ntop(AF_INET, &local.sin_addr, a, sizeof a);
      throw BusError(uri + ": cannot listen on " + a + ":" + std::to_string(ntohs(local.sin_port)) + ": " +
                     errno_text(e) + (e == EADDRINUSE ? " (another process uses that port)" : ""));
    }
  }
  ~UdpBus() override {
    if (fd_ >= 0) ::close(fd_);
  }
  UdpBus(const UdpBus&) = delete;
  UdpBus& operator=(const UdpBus&) = delete;

  bool send(const CanFrame& f) override {
    if (!is_valid(f)) {
      ++st_.send_errors;
      KART_LOG_RATE_LIMITED(log::Level::error, "can", "%s: refusing to send an invalid frame (id 0x%X, dlc %d)",
                            uri_.c_str(), static_cast<unsigned>(f.id), f.dlc);
      return false;
    }
    if (!fixed_peer_ && !have_peer_) {
      ++st_.send_errors;
      KART_LOG_RATE_LIMITED(log::Level::warn, "can", "%s: no peer yet (nothing received): frame not sent",
                            uri_.c_str());
      return false;
    }
    std::uint8_t buf[kWireFrameSize];
    encode_wire(f, buf);
    const sockaddr_in& to = fixed_peer_ ? remote_ : peer_;
    const ssize_t n = ::sendto(fd_, buf, sizeof buf, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    if (n != static_cast<ssize_t>(sizeof buf)) {
      ++st_.send_errors;
      KART_LOG_RATE_LIMITED(log::Level::error, "can", "%s: send failed: %s", uri_.c_str(), errno_text(errno).c_str());
      return false;
    }
    ++st_.sent;
    return true;
  }

  std::optional<CanFrame> receive(std::chrono::nanoseconds timeout) override {
    const auto deadline = Clock::now() + timeout;
    while (true) {
      std::uint8_t buf[64];
      sockaddr_in from{};
      socklen_t from_len = sizeof from;
      const ssize_t n =
          ::recvfrom(fd_, buf, sizeof buf, MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &from_len);
      if (n < 0) {
        const int e = errno;
        if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) {
          if (!wait_readable(fd_, deadline)) return std::nullopt;
          continue;
        }
        // ECONNREFUSED reports that an earlier datagram found no listener: not a receive failure as such.
        if (e != ECONNREFUSED) ++st_.receive_errors;
        KART_LOG_RATE_LIMITED(log::Level::warn, "can", "%s: receive: %s", uri_.c_str(), errno_text(e).c_str());
        if (!wait_readable(fd_, deadline)) return std::nullopt;
        continue;
      }
      const auto f = decode_wire(buf, static_cast<std::size_t>(n));
      if (!f) {
        ++st_.malformed;
        KART_LOG_RATE_LIMITED(log::Level::warn, "can", "%s: malformed datagram of %zd bytes dropped", uri_.c_str(), n);
        continue;
      }
      peer_ = from;
      have_peer_ = true;
      if (f->error) {
        account_error_frame(st_, *f, uri_);
        continue;
      }
      ++st_.received;
      return f;
    }
  }

  int fd() const override { return fd_; }
  const BusStats& stats() const override { return st_; }
  const std::string& uri() const override { return uri_; }
  std::uint16_t port() const {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
    return ntohs(a.sin_port);
  }

 private:
  std::string uri_;
  int fd_ = -1;
  sockaddr_in remote_{};
  bool fixed_peer_ = true;
  sockaddr_in peer_{};
  bool have_peer_ = false;
  BusStats st_;
};

std::uint16_t udp_local_port(const Bus& bus) {
  const auto* u = dynamic_cast<const UdpBus*>(&bus);
  return u == nullptr ? 0 : u->port();
}

std::unique_ptr<Bus> open_bus(const std::string& uri) {
  if (uri.rfind("socketcan:", 0) == 0) return std::make_unique<SocketCanBus>(uri);
  if (uri.rfind("udp://", 0) == 0) return std::make_unique<UdpBus>(uri);
  throw BusError("'" + uri + "': unknown CAN bus (expected socketcan:IFNAME or udp://HOST:PORT[?listen=PORT])");
}

std::string describe_error_frame(const CanFrame& f) {
  std::string s;
  auto add = [&](const char* t) { s += (s.empty() ? "" : ", ") + std::string(t); };
  if (f.id & CAN_ERR_TX_TIMEOUT) add("tx timeout");
  if (f.id & CAN_ERR_LOSTARB) add("lost arbitration");
  if (f.id & CAN_ERR_CRTL) {
    const std::uint8_t c = f.dlc > 1 ? f.data[1] : 0;
    std::string t = "controller";
    if (c & CAN_ERR_CRTL_RX_OVERFLOW) t += " rx-overflow";
    if (c & CAN_ERR_CRTL_TX_OVERFLOW) t += " tx-overflow";
    if (c & CAN_ERR_CRTL_RX_WARNING) t += " rx-warning";
    if (c & CAN_ERR_CRTL_TX_WARNING) t += " tx-warning";
    if (c & CAN_ERR_CRTL_RX_PASSIVE) t += " rx-passive";
    if (c & CAN_ERR_CRTL_TX_PASSIVE) t += " tx-passive";
    if (c & CAN_ERR_CRTL_ACTIVE) t += " back-to-active";
    add(t.c_str());
  }
  if (f.id & CAN_ERR_PROT) add("protocol violation");
  if (f.id & CAN_ERR_TRX) add("transceiver");
  if (f.id & CAN_ERR_ACK) add("no ack");
  if (f.id & CAN_ERR_BUSOFF) add("bus-off");
  if (f.id & CAN_ERR_BUSERROR) add("bus error");
  if (f.id & CAN_ERR_RESTARTED) add("restarted");
  if (f.id & CAN_ERR_CNT) {
    char b[48];
    std::snprintf(b, sizeof b, "error counters tx %u rx %u", f.dlc > 6 ? f.data[6] : 0u, f.dlc > 7 ? f.data[7] : 0u);
    add(b);
  }
  return s.empty() ? "unspecified" : s;
}

}  // namespace kart::can
