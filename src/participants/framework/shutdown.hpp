#pragma once
// Clean shutdown on SIGINT/SIGTERM: main installs the handlers once; loops wait on the flag with a timeout
// instead of sleeping, so a signal ends every wait at once.
#include <chrono>

namespace kart::dds {

class Shutdown {
 public:
  /// Installs SIGINT and SIGTERM handlers (idempotent). SIGPIPE is ignored.
  static void install();
  /// True once a signal arrived or request() was called.
  static bool requested();
  /// Requests shutdown from inside the program (e.g. a fatal error in a worker).
  static void request();
  /// Waits up to `timeout` for a shutdown request; returns requested().
  static bool wait_for(std::chrono::nanoseconds timeout);
  /// The signal that requested shutdown, 0 if none.
  static int signal_number();
};

}  // namespace kart::dds
