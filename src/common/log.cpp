#include "kart/common/log.hpp"

#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "kart/common/clock.hpp"

namespace kart::log {
namespace {
std::atomic<int> g_level{static_cast<int>(Level::info)};
std::mutex g_mutex;
const char* name(Level l) {
  switch (l) {
    case Level::debug: return "DEBUG";
    case Level::info: return "INFO";
    case Level::warn: return "WARN";
    case Level::error: return "ERROR";
  }
  return "?";
}
}  // namespace

void set_level(Level level) { g_level.store(static_cast<int>(level)); }
Level level() { return static_cast<Level>(g_level.load()); }

Level parse_level(const char* text) {
  if (std::strcmp(text, "debug") == 0) return Level::debug;
  if (std::strcmp(text, "info") == 0) return Level::info;
  if (std::strcmp(text, "warn") == 0) return Level::warn;
  if (std::strcmp(text, "error") == 0) return Level::error;
  throw std::invalid_argument(std::string("unknown log level '") + text + "' (debug, info, warn, error)");
}

void vwrite(Level lvl, const char* component, const char* fmt, std::va_list args) {
  if (static_cast<int>(lvl) < g_level.load()) return;
  char body[2048];
  std::vsnprintf(body, sizeof body, fmt, args);
  const double t_s = static_cast<double>(clock::mono_ns()) * 1e-9;
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "[%12.6f] %-5s %s: %s\n", t_s, name(lvl), component, body);
  std::fflush(stderr);
}

void write(Level lvl, const char* component, const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  vwrite(lvl, component, fmt, args);
  va_end(args);
}

bool RateLimiter::allow(std::uint64_t* suppressed) {
  const std::int64_t now = clock::mono_ns();
  std::int64_t next = next_ns_.load(std::memory_order_relaxed);
  if (now >= next && next_ns_.compare_exchange_strong(next, now + period_ns_)) {
    const std::uint64_t s = suppressed_.exchange(0);
    if (suppressed) *suppressed = s;
    return true;
  }
  suppressed_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

}  // namespace kart::log
