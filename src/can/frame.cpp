#include "kart/can/frame.hpp"

#include <cstdio>

namespace kart::can {

bool is_valid(const CanFrame& f) {
  if (f.dlc > 8) return false;
  if (f.error) return f.id <= kMaxExtendedId;
  return f.id <= (f.extended ? kMaxExtendedId : kMaxStandardId);
}

void encode_wire(const CanFrame& f, std::uint8_t out[kWireFrameSize]) {
  std::uint32_t word = f.id & kMaxExtendedId;
  if (f.extended) word |= kWireEffFlag;
  if (f.rtr) word |= kWireRtrFlag;
  if (f.error) word |= kWireErrFlag;
  out[0] = static_cast<std::uint8_t>(word);
  out[1] = static_cast<std::uint8_t>(word >> 8);
  out[2] = static_cast<std::uint8_t>(word >> 16);
  out[3] = static_cast<std::uint8_t>(word >> 24);
  const std::uint8_t dlc = f.dlc > 8 ? 8 : f.dlc;
  out[4] = dlc;
  out[5] = out[6] = out[7] = 0;
  for (int i = 0; i < 8; ++i) out[8 + i] = i < dlc ? f.data[i] : 0;
}

std::optional<CanFrame> decode_wire(const std::uint8_t* b, std::size_t size) {
  if (b == nullptr || size != kWireFrameSize) return std::nullopt;
  const std::uint32_t word = static_cast<std::uint32_t>(b[0]) | (static_cast<std::uint32_t>(b[1]) << 8) |
                             (static_cast<std::uint32_t>(b[2]) << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  CanFrame f;
  f.extended = (word & kWireEffFlag) != 0;
  f.rtr = (word & kWireRtrFlag) != 0;
  f.error = (word & kWireErrFlag) != 0;
  f.id = word & kMaxExtendedId;
  f.dlc = b[4];
  if (f.dlc > 8) return std::nullopt;
  for (int i = 0; i < f.dlc; ++i) f.data[i] = b[8 + i];
  if (!is_valid(f)) return std::nullopt;
  return f;
}

std::string to_cansend_string(const CanFrame& f) {
  char buf[40];
  int n = f.extended ? std::snprintf(buf, sizeof buf, "%08X#", static_cast<unsigned>(f.id))
                     : std::snprintf(buf, sizeof buf, "%03X#", static_cast<unsigned>(f.id));
  std::string s(buf, static_cast<std::size_t>(n));
  if (f.rtr) {
    s += 'R';
    return s;
  }
  for (int i = 0; i < f.dlc && i < 8; ++i) {
    std::snprintf(buf, sizeof buf, "%02X", f.data[i]);
    s += buf;
  }
  return s;
}

namespace {
int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

std::optional<CanFrame> parse_cansend_string(std::string_view t) {
  const auto hash = t.find('#');
  if (hash == std::string_view::npos) return std::nullopt;
  const std::string_view id_text = t.substr(0, hash);
  std::string_view data_text = t.substr(hash + 1);
  if (id_text.size() != 3 && id_text.size() != 8) return std::nullopt;
  CanFrame f;
  f.extended = id_text.size() == 8;
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) return std::nullopt;
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  f.id = id;
  if (!data_text.empty() && (data_text[0] == 'R' || data_text[0] == 'r')) {
    if (data_text.size() != 1) return std::nullopt;
    f.rtr = true;
    return is_valid(f) ? std::optional<CanFrame>(f) : std::nullopt;
  }
  std::size_t i = 0;
  while (i < data_text.size()) {
    if (data_text[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= data_text.size() || f.dlc >= 8) return std::nullopt;
    const int hi = hex_value(data_text[i]);
    const int lo = hex_value(data_text[i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    f.data[f.dlc++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  if (!is_valid(f)) return std::nullopt;
  return f;
}

}  // namespace kart::can
