#pragma once
// Starts participants as child processes, forwards SIGINT/SIGTERM to them, stops them all cleanly, and says
// which one died if one does.
#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "framework/stop.hpp"

namespace kart::up {

struct Child {
  std::string name;               ///< "driver", "perception", ...
  std::vector<std::string> argv;  ///< argv[0] is the program
  pid_t pid = -1;
  std::optional<int> status;      ///< raw waitpid status once it exited
};

/// "exited with code 3", "killed by signal 9 (Killed)".
std::string describe_status(int status);

class Supervisor {
 public:
  ~Supervisor();
  /// Starts a child; it gets SIGTERM if this process dies (PR_SET_PDEATHSIG). Throws on fork/exec failure.
  void start(const std::string& name, std::vector<std::string> argv);
  /// Waits until a child exits or `stop` is requested; returns the index of the child that exited, or nullopt
  /// when the stop was requested.
  std::optional<std::size_t> wait_any(const dds::StopToken& stop);
  /// Sends SIGTERM to every running child, waits up to `grace` for each, then SIGKILLs what is left.
  void stop_all(std::chrono::milliseconds grace);
  const std::vector<Child>& children() const { return children_; }

 private:
  std::vector<Child> children_;
};

}  // namespace kart::up
