// libFuzzer target: the DBC parser, the generic signal codec on what it parsed, and the frame decoders
// (wire datagrams, cansend text, the kart DBC profile both sides, VESC). The first input byte picks the target.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "kart/can/codec.hpp"
#include "kart/can/vesc.hpp"
#include "kart/common/log.hpp"

namespace {
using namespace kart::can;

constexpr const char* kKartDbc = KART_FUZZ_DBC;

KartDbcCodec& kart_codec() {
  static KartDbcCodec codec(load_dbc_file(kKartDbc));
  return codec;
}

CanFrame frame_from(const std::uint8_t* d, std::size_t n) {
  CanFrame f;
  if (n >= 4) f.id = (d[0] | (d[1] << 8) | (d[2] << 16) | (static_cast<std::uint32_t>(d[3]) << 24)) & kMaxExtendedId;
  f.extended = n >= 5 && (d[4] & 1);
  if (!f.extended) f.id &= kMaxStandardId;
  f.rtr = n >= 5 && (d[4] & 2);
  f.dlc = n >= 6 ? d[5] % 9 : 0;
  for (std::size_t i = 0; i < 8 && 6 + i < n; ++i) f.data[i] = d[6 + i];
  return f;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  kart::log::set_level(kart::log::Level::error);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t which = data[0] % 4;
  const std::uint8_t* d = data + 1;
  const std::size_t n = size - 1;
  switch (which) {
    case 0: {  // DBC text, then exercise every parsed signal
      try {
        const DbcDatabase db = parse_dbc(std::string_view(reinterpret_cast<const char*>(d), n), "fuzz");
        std::uint8_t buf[8] = {0x5A, 0xA5, 0xFF, 0x00, 0x12, 0x34, 0x56, 0x78};
        for (const auto& m : db.messages)
          for (const auto& s : m.signals) {
            const double v = decode_signal(s, buf);
            encode_signal(s, v, buf);
            encode_signal(s, 1e300, buf);
            (void)extract_signed(s, buf);
          }
      } catch (const DbcError&) {
      }
      break;
    }
    case 1: {  // wire datagram and cansend text
      (void)decode_wire(d, n);
      if (n == kWireFrameSize) {
        if (auto f = decode_wire(d, n)) {
          std::uint8_t out[kWireFrameSize];
          encode_wire(*f, out);
          if (std::memcmp(out, d, 4) != 0 && !(f->error)) __builtin_trap();  // id word must round-trip
        }
      }
      if (auto f = parse_cansend_string(std::string_view(reinterpret_cast<const char*>(d), n)))
        (void)to_cansend_string(*f);
      break;
    }
    case 2: {  // kart DBC profile, both sides
      const CanFrame f = frame_from(d, n);
      DriveCommand c;
      CommandCheck check;
      VehicleFeedback fb;
      kart_codec().decode_command(f, c, check);
      kart_codec().decode_feedback(f, fb);
      break;
    }
    default: {  // VESC
      static VescCodec vesc{kart::VescParams{}};
      const CanFrame f = frame_from(d, n);
      DriveCommand c;
      CommandCheck check;
      VehicleFeedback fb;
      vesc.decode_command(f, c, check);
      vesc.decode_feedback(f, fb);
      (void)decode_vesc_status(f);
      break;
    }
  }
  return 0;
}
