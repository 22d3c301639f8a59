#pragma once
// Writes UDP datagrams into a classic pcap file through libpcap (the machine's byte order, microsecond stamps,
// Ethernet link type), framed the way a VLP-16 sends them: Ethernet II, IPv4 (header checksum filled in) and UDP
// (checksum 0 = not computed, allowed over IPv4). Wireshark, tcpdump and the project's own pcap reader open the
// result.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "kart/lidar/vlp16_packet.hpp"

// libpcap's handles (pcap_t, pcap_dumper_t), declared here so that users of the writer need not see <pcap/pcap.h>.
struct pcap;
struct pcap_dumper;

namespace kart::sim {

inline constexpr std::uint16_t kVlp16DataPort = 2368;
inline constexpr std::uint16_t kVlp16PositionPort = 8308;

class PcapWriter {
 public:
  /// Creates (truncates) `path` and writes the global header. Throws std::runtime_error naming the path and
  /// libpcap's reason.
  explicit PcapWriter(const std::string& path);
  ~PcapWriter();
  PcapWriter(const PcapWriter&) = delete;
  PcapWriter& operator=(const PcapWriter&) = delete;

  /// One datagram from 192.168.1.201:src_port to 255.255.255.255:dst_port, stamped `stamp_s` (seconds since
  /// the Unix epoch, or any origin the reader agrees on; must be >= 0). Payloads over 65507 bytes or negative
  /// stamps are rejected (returns false, counted). Throws std::runtime_error when the file cannot be written.
  bool write_udp(std::span<const std::uint8_t> payload, double stamp_s, std::uint16_t dst_port = kVlp16DataPort,
                 std::uint16_t src_port = kVlp16DataPort);
  /// A VLP-16 data packet to port 2368.
  bool write(const lidar::vlp16::DataPacket& packet, double stamp_s) { return write_udp(packet, stamp_s); }

  void flush();
  std::uint64_t packets_written() const { return packets_written_; }
  std::uint64_t packets_rejected() const { return packets_rejected_; }
  const std::string& path() const { return path_; }

 private:
  /// Throws std::runtime_error when the file is in error (a write or a flush failed).
  void check_written() const;

  std::string path_;
  pcap* pcap_ = nullptr;  ///< a handle with no capture behind it: the link type and snapshot length of the file
  pcap_dumper* dumper_ = nullptr;
  std::vector<std::uint8_t> frame_;  ///< the frame being written, kept to reuse its memory
  std::uint16_t ip_id_ = 0;
  std::uint64_t packets_written_ = 0;
  std::uint64_t packets_rejected_ = 0;
};

}  // namespace kart::sim
