#pragma once
// A DBC database (the Vector CANdb++ text format) and a generic signal codec that encodes and decodes
// exactly what the database says.
//
// Supported: VERSION, NS_, BS_, BU_, BO_ (message), SG_ (signal: start bit, length, @1 Intel / @0 Motorola
// byte order, +/- sign, (factor,offset), [min|max], "unit", receivers), VAL_ (value tables), CM_, BA_*,
// VAL_TABLE_ and other sections are skipped (a multi-line CM_ string is skipped to its closing ";").
// Multiplexed signals (" M" / " m<n>") are rejected with an error: the kart's database has none.
//
// Bit numbering is DBC's: bit b lives in byte b / 8 at position b % 8 (0 = least significant).
// Intel (@1): the start bit is the signal's least significant bit, and the signal grows towards higher bits
// and later bytes. Motorola (@0): the start bit is the signal's MOST significant bit; the signal continues
// towards lower bits of the same byte and then into bit 7 of the next byte.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kart::can {

class DbcError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ByteOrder { intel, motorola };

struct DbcSignal {
  std::string name;
  int start_bit = 0;  ///< as written in the file (LSB for Intel, MSB for Motorola)
  int length = 1;     ///< 1..64 bits
  ByteOrder byte_order = ByteOrder::intel;
  bool is_signed = false;
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0;  ///< physical range from [min|max]; both 0 means "no range given"
  double maximum = 0.0;
  std::string unit;
  std::vector<std::string> receivers;
  std::map<std::int64_t, std::string> values;  ///< from VAL_

  // Derived at parse time: the signal's bits in the frame's 64-bit word (see dbc.cpp).
  int word_shift = 0;
  bool has_range() const { return minimum != 0.0 || maximum != 0.0; }
};

struct DbcMessage {
  std::uint32_t id = 0;  ///< without the DBC's extended flag (bit 31)
  bool extended = false;
  std::string name;
  int dlc = 8;
  std::string transmitter;
  std::vector<DbcSignal> signals;

  /// Throws DbcError naming the message when there is no such signal.
  const DbcSignal& signal(std::string_view name) const;
  const DbcSignal* find_signal(std::string_view name) const;
};

struct DbcDatabase {
  std::string version;
  std::vector<std::string> nodes;
  std::vector<DbcMessage> messages;

  const DbcMessage* find(std::uint32_t id, bool extended) const;
  const DbcMessage* find(std::string_view name) const;
  /// Throws DbcError when there is no such message.
  const DbcMessage& message(std::string_view name) const;
};

/// Parses DBC text. Throws DbcError "<where>:<line>: <reason>" for anything malformed: a signal that does not
/// fit in its message, overlapping signals, a bad number, a duplicate id or name, a VAL_ for an unknown signal.
DbcDatabase parse_dbc(std::string_view text, const std::string& where = "<dbc>");
/// Reads and parses a file; throws DbcError when it cannot be read.
DbcDatabase load_dbc_file(const std::string& path);

// --- generic signal codec (no allocation, no throw) ----------------------------------------------

/// The raw bits of a signal (unsigned, right-aligned). `data` holds at least 8 bytes (a frame's data array).
std::uint64_t extract_raw(const DbcSignal& signal, const std::uint8_t data[8]);
/// The raw value with the sign applied (two's complement when the signal is signed).
std::int64_t extract_signed(const DbcSignal& signal, const std::uint8_t data[8]);
/// Writes the raw bits (the low `length` bits of raw) into data, leaving the other bits alone.
void insert_raw(const DbcSignal& signal, std::uint64_t raw, std::uint8_t data[8]);

/// Physical value: raw * factor + offset.
double decode_signal(const DbcSignal& signal, const std::uint8_t data[8]);

enum class EncodeResult { exact, rounded, saturated, not_finite };
/// Encodes a physical value: raw = round((value - offset) / factor), saturated to what the raw bits can hold
/// (the [min|max] range is not applied here: the typed codecs clamp to vehicle limits and say so).
/// A NaN or infinite value writes raw 0 and returns not_finite.
EncodeResult encode_signal(const DbcSignal& signal, double value, std::uint8_t data[8]);

/// The name VAL_ gives a raw value, or "" when there is none.
std::string_view value_name(const DbcSignal& signal, std::int64_t raw);

}  // namespace kart::can
