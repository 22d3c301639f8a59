#pragma once
#include <chrono>
#include <cstdint>

namespace kart::clock {
/// Monotonic time in nanoseconds (steady_clock): for intervals, timeouts and latency.
inline std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
/// Wall-clock (UTC, system_clock) time in nanoseconds since the Unix epoch: for message stamps.
inline std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace kart::clock
