#include "kart/sim/pcap_writer.hpp"

#include <pcap/pcap.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "kart/common/log.hpp"

namespace kart::sim {
namespace {

constexpr std::size_t kEthernetBytes = 14;
constexpr std::size_t kIpv4Bytes = 20;
constexpr std::size_t kUdpBytes = 8;
constexpr std::size_t kMaxUdpPayload = 65535 - kIpv4Bytes - kUdpBytes;  // 65507
constexpr std::size_t kSnapshotBytes = 65535;

void put_be16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}

}  // namespace

PcapWriter::PcapWriter(const std::string& path) : path_(path) {
  pcap_ = pcap_open_dead(DLT_EN10MB, static_cast<int>(kSnapshotBytes));
  if (!pcap_) throw std::runtime_error("cannot create pcap file '" + path + "': libpcap has no Ethernet handle");
  // libpcap takes "-" for standard output; the writer always writes the file named.
  const std::string file = path == "-" ? "./-" : path;
  dumper_ = pcap_dump_open(pcap_, file.c_str());
  if (!dumper_) {
    const std::string reason = pcap_geterr(pcap_);
    pcap_close(pcap_);
    throw std::runtime_error("cannot create pcap file '" + path + "': " + reason);
  }
  frame_.reserve(kEthernetBytes + kIpv4Bytes + kUdpBytes + lidar::vlp16::kDataPacketBytes);
}

PcapWriter::~PcapWriter() {
  pcap_dump_close(dumper_);  // flushes and closes the file
  pcap_close(pcap_);
}

void PcapWriter::check_written() const {
  if (std::ferror(pcap_dump_file(dumper_)))
    throw std::runtime_error("cannot write pcap file '" + path_ + "': " + std::strerror(errno));
}

void PcapWriter::flush() {
  if (pcap_dump_flush(dumper_) != 0)
    throw std::runtime_error("cannot write pcap file '" + path_ + "': " + std::strerror(errno));
  check_written();
}

bool PcapWriter::write_udp(std::span<const std::uint8_t> payload, double stamp_s, std::uint16_t dst_port,
                           std::uint16_t src_port) {
  if (payload.size() > kMaxUdpPayload || !std::isfinite(stamp_s) || stamp_s < 0.0 || stamp_s >= 4294967296.0) {
    ++packets_rejected_;
    KART_LOG_RATE_LIMITED(log::Level::warn, "sim", "pcap: rejected a datagram of %zu bytes stamped %.6f s",
                          payload.size(), stamp_s);
    return false;
  }
  const std::size_t frame_bytes = kEthernetBytes + kIpv4Bytes + kUdpBytes + payload.size();
  auto sec = static_cast<std::uint32_t>(std::floor(stamp_s));
  auto usec = static_cast<std::uint32_t>(std::llround((stamp_s - std::floor(stamp_s)) * 1e6));
  if (usec >= 1000000u) {
    ++sec;
    usec -= 1000000u;
  }
  frame_.assign(kEthernetBytes + kIpv4Bytes + kUdpBytes, 0);
  frame_.insert(frame_.end(), payload.begin(), payload.end());

  std::uint8_t* eth = frame_.data();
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

  pcap_pkthdr record{};
  record.ts.tv_sec = static_cast<time_t>(sec);
  record.ts.tv_usec = static_cast<suseconds_t>(usec);
  record.caplen = static_cast<bpf_u_int32>(frame_bytes);  // the whole frame is kept
  record.len = static_cast<bpf_u_int32>(frame_bytes);
  pcap_dump(reinterpret_cast<u_char*>(dumper_), &record, frame_.data());
  check_written();
  ++packets_written_;
  return true;
}

}  // namespace kart::sim
