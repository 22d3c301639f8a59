#pragma once
// What the participants' commands share: the process's stop, which SIGINT and SIGTERM request, and the way a
// participant's run function is called from its command.
#include "command.hpp"
#include "framework/participant.hpp"
#include "framework/stop.hpp"

namespace kart::cli {

/// The process's stop token. The first call installs the SIGINT and SIGTERM handlers that request it (once for the
/// process; SIGPIPE is ignored from then on).
dds::StopToken process_stop();

/// Calls `run(stop)` with the process's stop token; an OptionsError of the participant is reported as a UsageError.
template <typename Run>
int run_participant(Run&& run) {
  const dds::StopToken stop = process_stop();
  try {
    return run(stop);
  } catch (const dds::OptionsError& e) {
    throw UsageError(e.what());
  }
}

}  // namespace kart::cli
