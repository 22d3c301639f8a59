#include "participant_command.hpp"

#include <csignal>

namespace kart::cli {
namespace {
// Set once, before the handlers are installed, and never freed: a signal may arrive at any time until the process
// ends, static destructors included.
dds::StopSource* g_stop = nullptr;

void on_signal(int sig) { g_stop->request(sig); }
}  // namespace

dds::StopToken process_stop() {
  static const dds::StopSource* const source = [] {
    g_stop = new dds::StopSource();
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    return g_stop;
  }();
  return source->token();
}

}  // namespace kart::cli
