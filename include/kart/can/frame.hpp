#pragma once
// A classic CAN frame (up to 8 data bytes), independent of the backend that carries it, and its fixed
// 16-byte wire encoding for the UDP backend (the layout of Linux's struct can_frame, little-endian).
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace kart::can {

inline constexpr std::uint32_t kMaxStandardId = 0x7FF;
inline constexpr std::uint32_t kMaxExtendedId = 0x1FFFFFFF;

struct CanFrame {
  std::uint32_t id = 0;     ///< 11-bit (standard) or 29-bit (extended) identifier, without flag bits
  bool extended = false;    ///< 29-bit identifier (EFF)
  bool rtr = false;         ///< remote transmission request
  bool error = false;       ///< an error frame reported by the controller (SocketCAN CAN_ERR_FLAG); id holds the error class
  std::uint8_t dlc = 0;     ///< data length 0..8
  std::array<std::uint8_t, 8> data{};

  bool operator==(const CanFrame& o) const = default;
};

/// True when the id fits its format and dlc <= 8.
bool is_valid(const CanFrame& frame);

/// Up to four frames produced by one encode call (a VESC command is two frames); never allocates.
struct FrameBatch {
  std::array<CanFrame, 4> frames{};
  std::size_t count = 0;
  void push(const CanFrame& f) {
    if (count < frames.size()) frames[count++] = f;
  }
  const CanFrame* begin() const { return frames.data(); }
  const CanFrame* end() const { return frames.data() + count; }
};

// --- 16-byte wire encoding (UDP backend) ---------------------------------------------------------
// bytes 0..3: can_id, little-endian, with flags EFF 0x80000000, RTR 0x40000000, ERR 0x20000000
// byte 4: dlc (0..8); bytes 5..7: zero; bytes 8..15: data (unused bytes zero).
inline constexpr std::size_t kWireFrameSize = 16;
inline constexpr std::uint32_t kWireEffFlag = 0x80000000u;
inline constexpr std::uint32_t kWireRtrFlag = 0x40000000u;
inline constexpr std::uint32_t kWireErrFlag = 0x20000000u;

void encode_wire(const CanFrame& frame, std::uint8_t out[kWireFrameSize]);
/// Rejects a wrong size, dlc > 8 or an id that does not fit its format.
std::optional<CanFrame> decode_wire(const std::uint8_t* bytes, std::size_t size);

// --- candump -L / cansend text ("123#DEADBEEF", "12345678#00", "123#R") ------------------------
std::string to_cansend_string(const CanFrame& frame);
/// Parses the cansend format (3 hex digits: standard id, 8: extended id). Classic frames only.
std::optional<CanFrame> parse_cansend_string(std::string_view text);

}  // namespace kart::can
