#include "kart/sim/pcap_writer.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include "kart/common/log.hpp"

namespace kart::sim {
namespace {

constexpr std::size_t kEthernetBytes = 14;
constexpr std::size_t kIpv4Bytes = 20;
constexpr std::size_t kUdpBytes = 8;
constexpr std::size_t kMaxUdpPayload = 65535 - kIpv4Bytes - kUdpBytes;  // 65507

void put_le32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
  p[2] = static_cast<std::uint8_t>(v >> 16);
  p[3] = static_cast<std::uint8_t>(v >> 24);
}
void put_le16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_be16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}

}  // namespace

PcapWriter::PcapWriter(const std::string& path) : path_(path), out_(path, std::ios::binary | std::ios::trunc) {
  if (!out_) throw std::runtime_error("cannot create pcap file '" + path + "'");
  std::array<std::uint8_t, 24> header{};
  put_le32(&header[0], 0xa1b2c3d4u);  // magic: microsecond stamps
  put_le16(&header[4], 2);            // version 2.4
  put_le16(&header[6], 4);
  put_le32(&header[8], 0);            // thiszone
  put_le32(&header[12], 0);           // sigfigs
  put_le32(&header[16], 65535);       // snaplen
  put_le32(&header[20], 1);           // LINKTYPE_ETHERNET
  out_.write(reinterpret_cast<const char*>(header.data()), header.size());
  if (!out_) throw std::runtime_error("cannot write pcap file '" + path + "'");
}

PcapWriter::~PcapWriter() {
  if (out_.is_open()) out_.flush();
}

void PcapWriter::flush() {
  out_.flush();
  if (!out_) throw std::runtime_error("cannot write pcap file '" + path_ + "'");
}

bool PcapWriter::write_udp(std::span<const std::uint8_t> payload, double stamp_s, std::uint16_t dst_port,
                           std::uint16_t src_port) {
  if (payload.size() > kMaxUdpPayload || !std::isfinite(stamp_s) || stamp_s < 0.0 || stamp_s >= 4294967296.0) {
    ++packets_rejected_;
    KART_LOG_RATE_LIMITED(log::Level::warn, "sim", "pcap: rejected a datagram of %zu bytes stamped %.6f s",
                          payload.size(), stamp_s);
    return false;
  }
  const auto frame_bytes = static_cast<std::uint32_t>(kEthernetBytes + kIpv4Bytes + kUdpBytes + payload.size());
  std::array<std::uint8_t, 16 + kEthernetBytes + kIpv4Bytes + kUdpBytes> head{};
  auto sec = static_cast<std::uint32_t>(std::floor(stamp_s));
  auto usec = static_cast<std::uint32_t>(std::llround((stamp_s - std::floor(stamp_s)) * 1e6));
  if (usec >= 1000000u) {
    ++sec;
    usec -= 1000000u;
  }
  put_le32(&head[0], sec);
  put_le32(&head[4], usec);
  put_le32(&head[8], frame_bytes);   // captured
  put_le32(&head[12], frame_bytes);  // on the wire

  std::uint8_t* eth = &head[16];
  for (int i = 0; i < 6; ++i) eth[i] = 0xff;  // broadcast, as the sensor sends by default
  const std::uint8_t src_mac[6] = {0x60, 0x76, 0x88, 0x00, 0x00, 0x01};  // Velodyne's OUI
  for (int i = 0; i < 6; ++i) eth[6 + i] = src_mac[i];
  put_be16(&eth[12], 0x0800);  // IPv4

  std::uint8_t* ip = eth + kEthernetBytes;
  ip[0] = 0x45;  // version 4, 5 words
  ip[1] = 0;
  put_be16(&ip[2], static_cast<std::uint16_t>(kIpv4Bytes + kUdpBytes + payload.size()));
  put_be16(&ip[4], ip_id_++);
  put_be16(&ip[6], 0x4000);  // don't fragment
  ip[8] = 64;                // TTL
  ip[9] = 17;                // UDP
  const std::uint8_t src_ip[4] = {192, 168, 1, 201};
  const std::uint8_t dst_ip[4] = {255, 255, 255, 255};
  for (int i = 0; i < 4; ++i) {
    ip[12 + i] = src_ip[i];
    ip[16 + i] = dst_ip[i];
  }
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < kIpv4Bytes; i += 2) sum += (static_cast<std::uint32_t>(ip[i]) << 8) | ip[i + 1];
  while (sum >> 16) sum = (sum & 0xffffu) + (sum >> 16);
  put_be16(&ip[10], static_cast<std::uint16_t>(~sum));

  std::uint8_t* udp = ip + kIpv4Bytes;
  put_be16(&udp[0], src_port);
  put_be16(&udp[2], dst_port);
  put_be16(&udp[4], static_cast<std::uint16_t>(kUdpBytes + payload.size()));
  put_be16(&udp[6], 0);  // no checksum

  out_.write(reinterpret_cast<const char*>(head.data()), head.size());
  out_.write(reinterpret_cast<const char*>(payload.data()), static_cast<std::streamsize>(payload.size()));
  if (!out_) throw std::runtime_error("cannot write pcap file '" + path_ + "'");
  ++packets_written_;
  return true;
}

}  // namespace kart::sim
