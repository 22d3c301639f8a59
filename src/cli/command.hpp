#pragma once
// Subcommands of the `kart` program register themselves here (one static registration per command file),
// so that each module or participant owns its command and the program lists exactly what was built.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace kart::cli {

/// Called after parsing succeeded; returns the process exit code.
using Runner = std::function<int()>;

struct CommandSpec {
  std::string name;
  std::string summary;
  /// Adds the options to `sub` (bound to variables the returned runner captures) and returns the runner.
  std::function<Runner(CLI::App& sub)> define;
};

/// Registers a command; returns true so it can initialise a static.
bool register_command(CommandSpec spec);
const std::vector<CommandSpec>& commands();

/// Thrown by a command for an error the user can fix (bad option, bad file); main prints it on one line.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace kart::cli

#define KART_CLI_CONCAT_(a, b) a##b
#define KART_CLI_CONCAT(a, b) KART_CLI_CONCAT_(a, b)
#define KART_REGISTER_COMMAND(...) \
  [[maybe_unused]] static const bool KART_CLI_CONCAT(kart_registered_command_, __LINE__) = \
      ::kart::cli::register_command(__VA_ARGS__)
