#include "kart/common/check.hpp"

namespace kart::detail {
void check_failed(const char* file, int line, const char* condition, const std::string& message) {
  std::ostringstream os;
  os << file << ":" << line << ": check failed: " << condition;
  if (!message.empty()) os << ": " << message;
  throw std::logic_error(os.str());
}
}  // namespace kart::detail
