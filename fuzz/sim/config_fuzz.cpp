// Feeds arbitrary bytes to the strict YAML reader and the vehicle loader. ConfigError is a correct rejection.
#include <cstddef>
#include <cstdint>
#include <string>

#include "kart/common/config.hpp"
#include "kart/common/vehicle.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    kart::config::Reader root = kart::config::Reader::from_string(text, "fuzz");
    kart::config::Reader v = root.child("vehicle");
    (void)kart::load_vehicle(v);
    root.finish();
  } catch (const kart::config::ConfigError&) {
  }
  return 0;
}
