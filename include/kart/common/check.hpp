#pragma once
// Invariant checks, always on: a failed check throws std::logic_error naming the file, line and condition.
#include <sstream>
#include <stdexcept>
#include <string>

namespace kart::detail {
[[noreturn]] void check_failed(const char* file, int line, const char* condition, const std::string& message);
}

#define KART_CHECK(condition, message)                                                   \
  do {                                                                                   \
    if (!(condition)) {                                                                  \
      std::ostringstream kart_check_os_;                                                 \
      kart_check_os_ << message;                                                         \
      ::kart::detail::check_failed(__FILE__, __LINE__, #condition, kart_check_os_.str()); \
    }                                                                                    \
  } while (0)
