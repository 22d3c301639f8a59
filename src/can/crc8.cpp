#include "kart/can/crc8.hpp"

#include <array>

namespace kart::can {
namespace {
constexpr std::uint8_t kPoly = 0x1D;

constexpr std::array<std::uint8_t, 256> make_table() {
  std::array<std::uint8_t, 256> t{};
  for (int i = 0; i < 256; ++i) {
    std::uint8_t c = static_cast<std::uint8_t>(i);
    for (int b = 0; b < 8; ++b) c = static_cast<std::uint8_t>((c & 0x80) ? ((c << 1) ^ kPoly) : (c << 1));
    t[static_cast<std::size_t>(i)] = c;
  }
  return t;
}
constexpr auto kTable = make_table();
}  // namespace

std::uint8_t crc8_j1850_update(std::uint8_t crc, const std::uint8_t* data, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) crc = kTable[crc ^ data[i]];
  return crc;
}

std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t size) {
  return static_cast<std::uint8_t>(crc8_j1850_update(0xFF, data, size) ^ 0xFF);
}

std::uint8_t kart_crc(std::uint32_t id, const std::uint8_t data[8]) {
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>((id >> 8) & 0x07), static_cast<std::uint8_t>(id)};
  std::uint8_t crc = crc8_j1850_update(0xFF, id_bytes, 2);
  crc = crc8_j1850_update(crc, data, 7);
  return static_cast<std::uint8_t>(crc ^ 0xFF);
}

}  // namespace kart::can
