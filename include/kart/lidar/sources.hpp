#pragma once
// Where VLP-16 payloads come from: a UDP socket, a pcap file, or a file of concatenated raw payloads, and a
// pacer that replays recorded packets at their recorded rate. Constructors throw SourceError (setup); the
// per-packet calls never throw and never allocate (each source owns one preallocated buffer; a returned
// payload stays valid until the next call on the same source).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

struct pcap;  // libpcap's handle (pcap_t); its header stays in the .cpp

namespace kart::lidar {

/// A source that cannot be set up: a socket that does not bind, a file that does not open or is not a capture.
class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One UDP payload with when it arrived.
struct Datagram {
  std::span<const std::uint8_t> payload;  ///< at most 65536 bytes; `size_bytes` may be larger (then cut off)
  std::size_t size_bytes = 0;             ///< the datagram's full size as sent
  std::int64_t host_receive_ns = 0;       ///< wall clock (UTC ns) when it was read (UDP) or captured (pcap)
  std::uint16_t dst_port = 0;             ///< destination port (pcap; the bound port for UDP)
};

// --- UDP ------------------------------------------------------------------------------------------------------

struct UdpStats {
  std::uint64_t datagrams = 0;
  std::uint64_t oversize = 0;  ///< datagrams larger than a data packet (1206 bytes), e.g. 64 KB
  std::uint64_t errors = 0;    ///< recv errors other than "no data"
};

/// A non-blocking UDP socket bound to address:port, read through poll() with a timeout into one 65536-byte
/// buffer, so that any datagram up to the UDP maximum is seen whole and one larger than 1206 bytes is detected.
class UdpReceiver {
 public:
  /// Binds (SO_REUSEADDR; port 0 picks a free port, see port()) and requests `rcvbuf_bytes` of receive buffer.
  /// Throws SourceError when the address does not parse or the bind fails.
  UdpReceiver(const std::string& address, int port, int rcvbuf_bytes);
  ~UdpReceiver();
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  /// Waits up to `timeout` for one datagram. nullopt when none arrived in time ("no data" is not an error).
  std::optional<Datagram> receive(std::chrono::milliseconds timeout);

  int port() const { return port_; }
  /// SO_RCVBUF as the kernel reports it after the request (Linux doubles the request and caps it at
  /// net.core.rmem_max, so it may be less than asked).
  int rcvbuf_granted_bytes() const { return rcvbuf_granted_; }
  int rcvbuf_requested_bytes() const { return rcvbuf_requested_; }
  const UdpStats& stats() const { return stats_; }

 private:
  int fd_ = -1;
  int port_ = 0;
  int rcvbuf_requested_ = 0;
  int rcvbuf_granted_ = 0;
  std::vector<std::uint8_t> buffer_;
  UdpStats stats_;
};

// --- pcap -----------------------------------------------------------------------------------------------------

struct PcapStats {
  std::uint64_t records = 0;             ///< records read
  std::uint64_t payloads = 0;            ///< UDP payloads returned (ports 2368 and 8308)
  std::uint64_t other_traffic = 0;       ///< records that are not IPv4/UDP to port 2368 or 8308 (skipped)
  std::uint64_t malformed = 0;           ///< frames too short for their headers (skipped)
  std::uint64_t fragments = 0;           ///< IPv4 fragments (skipped; a VLP-16 datagram is never fragmented)
  std::uint64_t snapped = 0;             ///< records cut short by the capture's snap length (payload cut)
  std::uint64_t truncated_records = 0;   ///< a record cut off by the end of the file (reading stops there)
};

/// Reads a pcap (or pcapng) capture with libpcap: Ethernet (with or without one 802.1Q VLAN tag), Linux cooked
/// (SLL) or raw IPv4 link types; returns the UDP payloads to the VLP-16's data port (2368) and position port
/// (8308) with their capture time. A truncated last record is counted and ends the file; the packets before it
/// come out.
class PcapReader {
 public:
  static constexpr std::uint16_t kDataPort = 2368;
  static constexpr std::uint16_t kPositionPort = 8308;

  /// Throws SourceError with libpcap's reason when the file does not open or its header is broken.
  explicit PcapReader(const std::string& path, std::uint16_t data_port = kDataPort,
                      std::uint16_t position_port = kPositionPort);
  ~PcapReader();
  PcapReader(const PcapReader&) = delete;
  PcapReader& operator=(const PcapReader&) = delete;

  /// The next payload, or nullopt at the end of the file (or at a truncated record).
  std::optional<Datagram> next();
  const PcapStats& stats() const { return stats_; }
  /// The error that ended reading early (empty when the file ended cleanly).
  const std::string& end_error() const { return end_error_; }

 private:
  pcap* handle_ = nullptr;
  int link_type_ = 0;
  std::uint16_t data_port_;
  std::uint16_t position_port_;
  bool done_ = false;
  std::string end_error_;
  PcapStats stats_;
};

// --- raw payload files ----------------------------------------------------------------------------------------

/// Reads a file of concatenated 1206-byte data payloads (no pcap or UDP headers), like einride-recording.bin.
class RawPayloadReader {
 public:
  /// Throws SourceError when the file does not open.
  explicit RawPayloadReader(const std::string& path);
  ~RawPayloadReader();
  RawPayloadReader(const RawPayloadReader&) = delete;
  RawPayloadReader& operator=(const RawPayloadReader&) = delete;

  /// The next payload, or nullopt at the end. A trailing partial payload is counted (truncated()) and not
  /// returned. host_receive_ns is 0 (the file has no capture times).
  std::optional<Datagram> next();
  std::uint64_t payloads() const { return payloads_; }
  /// Trailing bytes that did not make a whole payload (0 or 1 partial payload).
  std::uint64_t truncated() const { return truncated_; }
  std::size_t truncated_bytes() const { return truncated_bytes_; }

 private:
  std::FILE* file_ = nullptr;
  std::vector<std::uint8_t> buffer_;
  std::uint64_t payloads_ = 0;
  std::uint64_t truncated_ = 0;
  std::size_t truncated_bytes_ = 0;
};

/// True when the file starts with a pcap or pcapng magic number (false also when it cannot be read).
bool is_pcap_file(const std::string& path);

// --- replay pacing --------------------------------------------------------------------------------------------

/// Paces recorded packets: at the recorded rate (scaled by `rate`) against absolute deadlines on the steady
/// clock, deadline = start + (capture - first capture) / rate, so that sleeping late never accumulates drift;
/// or as fast as possible (tests, offline decoding), where wait() returns at once.
class ReplayPacer {
 public:
  enum class Speed { recorded, as_fast_as_possible };
  explicit ReplayPacer(Speed speed, double rate = 1.0);
  /// Blocks until the packet captured at `capture_ns` is due (the first call is due at once). Returns the
  /// steady-clock deadline it waited for, ns.
  std::int64_t wait(std::int64_t capture_ns);
  /// Forgets the timeline (e.g. when a replay loops back to the start).
  void reset() { started_ = false; }

 private:
  Speed speed_;
  double rate_;
  bool started_ = false;
  std::int64_t first_capture_ns_ = 0;
  std::int64_t start_mono_ns_ = 0;
};

/// Replays a source (PcapReader or RawPayloadReader): for each payload, waits on the pacer, then calls
/// `sink(const Datagram&)`. Returns the number of payloads delivered. Raw payloads have no capture times: they
/// are spaced by the VLP-16's packet period.
template <typename Source, typename Sink>
std::uint64_t replay(Source& source, ReplayPacer& pacer, Sink&& sink) {
  std::uint64_t n = 0;
  while (auto d = source.next()) {
    const std::int64_t t_ns = d->host_receive_ns != 0 ? d->host_receive_ns
                                                       : static_cast<std::int64_t>(n) * 1327104;  // 1327.104 us
    pacer.wait(t_ns);
    sink(*d);
    ++n;
  }
  return n;
}

}  // namespace kart::lidar
