#include "shutdown.hpp"

#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cerrno>
#include <fcntl.h>

namespace kart::dds {
namespace {
std::atomic<bool> g_requested{false};
std::atomic<int> g_signal{0};
int g_pipe[2] = {-1, -1};

void on_signal(int sig) {
  g_signal.store(sig);
  g_requested.store(true);
  if (g_pipe[1] >= 0) {
    const char c = 1;
    [[maybe_unused]] ssize_t n = ::write(g_pipe[1], &c, 1);
  }
}
}  // namespace

void Shutdown::install() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  if (::pipe2(g_pipe, O_CLOEXEC | O_NONBLOCK) != 0) g_pipe[0] = g_pipe[1] = -1;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

bool Shutdown::requested() { return g_requested.load(); }

void Shutdown::request() { on_signal(0); }

int Shutdown::signal_number() { return g_signal.load(); }

bool Shutdown::wait_for(std::chrono::nanoseconds timeout) {
  if (g_requested.load()) return true;
  if (g_pipe[0] < 0) {
    // No pipe: fall back to a bounded poll on nothing (still returns at the timeout).
    ::poll(nullptr, 0, static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()));
    return g_requested.load();
  }
  struct pollfd p {g_pipe[0], POLLIN, 0};
  const auto ms = std::chrono::duration_cast<std::chrono::microseconds>(timeout).count();
  struct timespec ts {static_cast<time_t>(ms / 1000000), static_cast<long>((ms % 1000000) * 1000)};
  ::ppoll(&p, 1, &ts, nullptr);
  // Leave the byte in the pipe so every waiter wakes.
  return g_requested.load();
}

}  // namespace kart::dds
