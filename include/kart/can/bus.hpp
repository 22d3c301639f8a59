#pragma once
// CAN backends chosen by a URI:
//   socketcan:IFNAME            a raw SocketCAN socket bound to IFNAME (e.g. socketcan:can0, socketcan:vcan0);
//                               non-blocking, with all error classes enabled (CAN_RAW_ERR_FILTER): error frames are
//                               counted and decoded, bus-off is reported in stats() and logged, never returned as data.
//   udp://HOST:PORT[?listen=[ADDR:]LPORT]
//                               the same frames in 16-byte datagrams (frame.hpp) to HOST:PORT, received on LPORT
//                               (default: an ephemeral port; ADDR defaults to 127.0.0.1 when HOST is a loopback
//                               address, else 0.0.0.0). PORT 0 means "reply to whoever sent last" (a simulator that
//                               does not know the driver's port in advance). The usual pair on one machine:
//                               driver udp://127.0.0.1:47001?listen=47002, simulator udp://127.0.0.1:47002?listen=47001.
// open_bus throws BusError with a message that says what to do (no such interface, no CAN in this kernel, ...).
// send() and receive() never throw.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "kart/can/frame.hpp"

namespace kart::can {

class BusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BusStats {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;       ///< data frames returned by receive()
  std::uint64_t send_errors = 0;    ///< send() returned false (queue full, interface down, no peer yet)
  std::uint64_t receive_errors = 0; ///< failed reads
  std::uint64_t malformed = 0;      ///< datagrams of the wrong size or with an impossible id/dlc (dropped)
  std::uint64_t error_frames = 0;   ///< SocketCAN error frames seen
  std::uint64_t bus_off_events = 0;
  bool bus_off = false;             ///< the controller reported bus-off and has not reported a restart since
};

class Bus {
 public:
  virtual ~Bus() = default;
  /// Queues one frame; false when it could not be written (counted, rate-limited log).
  virtual bool send(const CanFrame& frame) = 0;
  /// The next data frame, waiting at most `timeout` (zero: poll). nullopt on timeout.
  virtual std::optional<CanFrame> receive(std::chrono::nanoseconds timeout) = 0;
  /// The file descriptor to wait on (readable when frames are pending).
  virtual int fd() const = 0;
  virtual const BusStats& stats() const = 0;
  /// The URI it was opened with.
  virtual const std::string& uri() const = 0;
};

/// Opens the backend a URI names. Throws BusError.
std::unique_ptr<Bus> open_bus(const std::string& uri);

/// The local port a udp:// bus listens on (useful with listen=0); 0 for other backends.
std::uint16_t udp_local_port(const Bus& bus);

/// Describes a SocketCAN error frame (class bits and controller status) in one line, for logs and tools.
std::string describe_error_frame(const CanFrame& frame);

}  // namespace kart::can
