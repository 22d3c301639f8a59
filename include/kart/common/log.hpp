#pragma once
// Logging for the whole project: one line per event on stderr, with level, component and a monotonic
// timestamp. Per-frame paths use RateLimiter so a flood of bad input cannot flood the log.
#include <atomic>
#include <chrono>
#include <cstdarg>
#include <cstdint>

namespace kart::log {

enum class Level : int { debug = 0, info = 1, warn = 2, error = 3 };

/// Sets the lowest level printed (default info). Thread-safe.
void set_level(Level level);
Level level();
/// Parses "debug", "info", "warn" or "error"; throws std::invalid_argument otherwise.
Level parse_level(const char* name);

/// printf-style logging. `component` names the module or participant ("lidar", "driver").
void write(Level level, const char* component, const char* fmt, ...) __attribute__((format(printf, 3, 4)));
void vwrite(Level level, const char* component, const char* fmt, std::va_list args);

/// Lets at most one message through per period; counts what it suppressed so the next message can say so.
class RateLimiter {
 public:
  explicit RateLimiter(std::chrono::nanoseconds period = std::chrono::seconds(1)) : period_ns_(period.count()) {}
  /// True when a message may be written now; `suppressed` receives how many were held back since the last one.
  bool allow(std::uint64_t* suppressed = nullptr);

 private:
  std::int64_t period_ns_;
  std::atomic<std::int64_t> next_ns_{0};
  std::atomic<std::uint64_t> suppressed_{0};
};

}  // namespace kart::log

#define KART_LOG_DEBUG(component, ...) ::kart::log::write(::kart::log::Level::debug, component, __VA_ARGS__)
#define KART_LOG_INFO(component, ...) ::kart::log::write(::kart::log::Level::info, component, __VA_ARGS__)
#define KART_LOG_WARN(component, ...) ::kart::log::write(::kart::log::Level::warn, component, __VA_ARGS__)
#define KART_LOG_ERROR(component, ...) ::kart::log::write(::kart::log::Level::error, component, __VA_ARGS__)

/// Logs through a RateLimiter (a static one per call site), appending how many messages were suppressed.
#define KART_LOG_RATE_LIMITED(level, component, ...)                                         \
  do {                                                                                       \
    static ::kart::log::RateLimiter kart_rl_;                                                \
    std::uint64_t kart_rl_suppressed_ = 0;                                                   \
    if (kart_rl_.allow(&kart_rl_suppressed_)) {                                              \
      ::kart::log::write(level, component, __VA_ARGS__);                                     \
      if (kart_rl_suppressed_ > 0)                                                           \
        ::kart::log::write(level, component, "(%llu similar messages suppressed)",           \
                           static_cast<unsigned long long>(kart_rl_suppressed_));            \
    }                                                                                        \
  } while (0)
