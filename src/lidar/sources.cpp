#include "kart/lidar/sources.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <pcap/pcap.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>

#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "kart/lidar/vlp16_packet.hpp"

namespace kart::lidar {
namespace {
constexpr std::size_t kUdpBufferBytes = 65536;

std::string errno_text() { return std::strerror(errno); }

inline std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }
}  // namespace

// --- UdpReceiver ----------------------------------------------------------------------------------------------

UdpReceiver::UdpReceiver(const std::string& address, int port, int rcvbuf_bytes)
    : rcvbuf_requested_(rcvbuf_bytes), buffer_(kUdpBufferBytes) {
  const std::string where = "UDP " + address + ":" + std::to_string(port);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (port < 0 || port > 65535 || inet_pton(AF_INET, address.c_str(), &addr.sin_addr) != 1)
    throw SourceError(where + ": not an IPv4 address and port");
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw SourceError(where + ": socket: " + errno_text());
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (rcvbuf_bytes > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_bytes, sizeof rcvbuf_bytes);
  socklen_t len = sizeof rcvbuf_granted_;
  ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_granted_, &len);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string e = errno_text();
    ::close(fd_);
    fd_ = -1;
    throw SourceError(where + ": bind: " + e);
  }
  sockaddr_in bound{};
  socklen_t blen = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &blen);
  port_ = ntohs(bound.sin_port);
  if (rcvbuf_granted_ < rcvbuf_bytes)
    KART_LOG_WARN("lidar", "%s: receive buffer %d bytes requested, kernel granted %d (raise net.core.rmem_max)",
                  where.c_str(), rcvbuf_bytes, rcvbuf_granted_);
}

UdpReceiver::~UdpReceiver() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<Datagram> UdpReceiver::receive(std::chrono::milliseconds timeout) {
  const std::int64_t deadline_ns = clock::mono_ns() + std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  for (;;) {
    // MSG_TRUNC: the return value is the datagram's real size even if it did not fit.
    const ssize_t n = ::recv(fd_, buffer_.data(), buffer_.size(), MSG_TRUNC | MSG_DONTWAIT);
    if (n >= 0) {
      Datagram d;
      d.size_bytes = static_cast<std::size_t>(n);
      d.payload = std::span<const std::uint8_t>(buffer_.data(), std::min(d.size_bytes, buffer_.size()));
      d.host_receive_ns = clock::wall_ns();
      d.dst_port = static_cast<std::uint16_t>(port_);
      ++stats_.datagrams;
      if (d.size_bytes > vlp16::kDataPacketBytes) ++stats_.oversize;
      return d;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      ++stats_.errors;
      KART_LOG_RATE_LIMITED(log::Level::warn, "lidar", "UDP recv on port %d: %s", port_, std::strerror(errno));
    }
    const std::int64_t left_ns = deadline_ns - clock::mono_ns();
    if (left_ns <= 0) return std::nullopt;
    pollfd pfd{fd_, POLLIN, 0};
    const int ms = static_cast<int>((left_ns + 999999) / 1000000);
    const int r = ::poll(&pfd, 1, ms);
    if (r == 0) return std::nullopt;
    if (r < 0 && errno != EINTR) {
      ++stats_.errors;
      return std::nullopt;
    }
  }
}

// --- PcapReader -----------------------------------------------------------------------------------------------

PcapReader::PcapReader(const std::string& path, std::uint16_t data_port, std::uint16_t position_port)
    : data_port_(data_port), position_port_(position_port) {
  char err[PCAP_ERRBUF_SIZE] = {0};
  handle_ = pcap_open_offline_with_tstamp_precision(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, err);
  if (!handle_) throw SourceError(path + ": not a readable pcap capture: " + err);
  link_type_ = pcap_datalink(handle_);
  if (link_type_ != DLT_EN10MB && link_type_ != DLT_LINUX_SLL && link_type_ != DLT_RAW &&
      link_type_ != DLT_IPV4) {
    const char* name = pcap_datalink_val_to_name(link_type_);
    pcap_close(handle_);
    handle_ = nullptr;
    throw SourceError(path + ": link type " + (name ? name : std::to_string(link_type_)) +
                      " is not supported (Ethernet, Linux cooked or raw IPv4)");
  }
}

PcapReader::~PcapReader() {
  if (handle_) pcap_close(handle_);
}

std::optional<Datagram> PcapReader::next() {
  while (!done_) {
    pcap_pkthdr* hdr = nullptr;
    const u_char* data = nullptr;
    const int r = pcap_next_ex(handle_, &hdr, &data);
    if (r == PCAP_ERROR_BREAK) {  // clean end of file
      done_ = true;
      break;
    }
    if (r != 1) {
      // libpcap reports a record cut off by the end of the file as an error ("truncated dump file").
      done_ = true;
      end_error_ = pcap_geterr(handle_);
      ++stats_.truncated_records;
      KART_LOG_WARN("lidar", "pcap: reading stopped at record %llu: %s",
                    static_cast<unsigned long long>(stats_.records + 1), end_error_.c_str());
      break;
    }
    ++stats_.records;
    const std::uint8_t* p = data;
    std::size_t len = hdr->caplen;
    // Link layer down to the IPv4 header.
    std::uint16_t ethertype = 0x0800;
    if (link_type_ == DLT_EN10MB) {
      if (len < 14) {
        ++stats_.malformed;
        continue;
      }
      ethertype = be16(p + 12);
      std::size_t off = 14;
      if (ethertype == 0x8100 || ethertype == 0x88A8) {  // one VLAN tag
        if (len < 18) {
          ++stats_.malformed;
          continue;
        }
        ethertype = be16(p + 16);
        off = 18;
      }
      p += off;
      len -= off;
    } else if (link_type_ == DLT_LINUX_SLL) {
      if (len < 16) {
        ++stats_.malformed;
        continue;
      }
      ethertype = be16(p + 14);
      p += 16;
      len -= 16;
    }
    if (ethertype != 0x0800) {
      ++stats_.other_traffic;
      continue;
    }
    if (len < 20 || (p[0] >> 4) != 4) {
      if (len < 20) ++stats_.malformed;
      else ++stats_.other_traffic;
      continue;
    }
    const std::size_t ihl = static_cast<std::size_t>(p[0] & 0x0F) * 4;
    if (ihl < 20 || len < ihl + 8) {
      ++stats_.malformed;
      continue;
    }
    if (p[9] != 17) {  // not UDP
      ++stats_.other_traffic;
      continue;
    }
    const std::uint16_t frag = be16(p + 6);
    if ((frag & 0x3FFF) != 0) {  // more-fragments flag or a fragment offset
      ++stats_.fragments;
      continue;
    }
    const std::uint8_t* udp = p + ihl;
    const std::uint16_t dst = be16(udp + 2);
    const std::uint16_t udp_len = be16(udp + 4);
    if (dst != data_port_ && dst != position_port_) {
      ++stats_.other_traffic;
      continue;
    }
    if (udp_len < 8) {
      ++stats_.malformed;
      continue;
    }
    const std::size_t want = udp_len - 8u;
    const std::size_t have = len - ihl - 8;
    Datagram d;
    d.size_bytes = want;
    d.payload = std::span<const std::uint8_t>(udp + 8, std::min(want, have));
    if (have < want) ++stats_.snapped;
    d.host_receive_ns = static_cast<std::int64_t>(hdr->ts.tv_sec) * 1000000000LL +
                        static_cast<std::int64_t>(hdr->ts.tv_usec);  // tv_usec holds ns at nano precision
    d.dst_port = dst;
    ++stats_.payloads;
    return d;
  }
  return std::nullopt;
}

// --- RawPayloadReader -----------------------------------------------------------------------------------------

RawPayloadReader::RawPayloadReader(const std::string& path) : buffer_(vlp16::kDataPacketBytes) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw SourceError(path + ": cannot open: " + errno_text());
}

RawPayloadReader::~RawPayloadReader() {
  if (file_) std::fclose(file_);
}

std::optional<Datagram> RawPayloadReader::next() {
  if (!file_) return std::nullopt;
  const std::size_t n = std::fread(buffer_.data(), 1, buffer_.size(), file_);
  if (n < buffer_.size()) {
    if (n > 0) {
      ++truncated_;
      truncated_bytes_ = n;
      KART_LOG_WARN("lidar", "raw payload file ends with a partial payload of %zu bytes: ignored", n);
    }
    std::fclose(file_);
    file_ = nullptr;
    return std::nullopt;
  }
  ++payloads_;
  Datagram d;
  d.payload = std::span<const std::uint8_t>(buffer_.data(), buffer_.size());
  d.size_bytes = buffer_.size();
  d.dst_port = 2368;
  return d;
}

bool is_pcap_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  std::uint8_t m[4] = {0, 0, 0, 0};
  const std::size_t n = std::fread(m, 1, 4, f);
  std::fclose(f);
  if (n != 4) return false;
  const std::uint32_t le = m[0] | (m[1] << 8) | (m[2] << 16) | (static_cast<std::uint32_t>(m[3]) << 24);
  return le == 0xA1B2C3D4u || le == 0xD4C3B2A1u || le == 0xA1B23C4Du || le == 0x4D3CB2A1u ||
         le == 0x0A0D0D0Au;  // classic (us, ns; both byte orders) and pcapng
}

// --- ReplayPacer ----------------------------------------------------------------------------------------------

ReplayPacer::ReplayPacer(Speed speed, double rate) : speed_(speed), rate_(rate > 0.0 ? rate : 1.0) {}

std::int64_t ReplayPacer::wait(std::int64_t capture_ns) {
  const std::int64_t now = clock::mono_ns();
  if (speed_ == Speed::as_fast_as_possible) return now;
  if (!started_) {
    started_ = true;
    first_capture_ns_ = capture_ns;
    start_mono_ns_ = now;
    return now;
  }
  const auto offset_ns = static_cast<std::int64_t>(static_cast<double>(capture_ns - first_capture_ns_) / rate_);
  const std::int64_t deadline = start_mono_ns_ + offset_ns;
  if (deadline > now) {
    std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(deadline)));
  }
  return deadline;
}

}  // namespace kart::lidar
