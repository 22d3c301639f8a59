#pragma once
// CRC-8 SAE J1850 (polynomial 0x1D, initial value 0xFF, final XOR 0xFF, not reflected; check value of
// "123456789" is 0x4B), as used by AUTOSAR E2E profile 1. The kart's command and feedback frames carry it:
// see profiles/can/kart.dbc and kart_crc() below for what it covers.
#include <cstddef>
#include <cstdint>

namespace kart::can {

/// Continues a CRC-8 SAE J1850 computation; start with crc = 0xFF and XOR the result with 0xFF at the end.
std::uint8_t crc8_j1850_update(std::uint8_t crc, const std::uint8_t* data, std::size_t size);
/// The complete CRC-8 SAE J1850 of a buffer.
std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t size);

/// The CRC of a kart frame: CRC-8 SAE J1850 over the 11-bit id as two bytes, high byte first
/// (0x100 -> 01 00), followed by data bytes 0..6 (byte 7 holds the CRC itself).
std::uint8_t kart_crc(std::uint32_t id, const std::uint8_t data[8]);

}  // namespace kart::can
