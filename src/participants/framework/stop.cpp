#include "stop.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <ctime>

namespace kart::dds::detail {

StopState::StopState() {
  if (::pipe2(pipe, O_CLOEXEC | O_NONBLOCK) != 0) pipe[0] = pipe[1] = -1;
}

StopState::~StopState() {
  for (const int fd : pipe)
    if (fd >= 0) ::close(fd);
}

void StopState::request(int signal_number) noexcept {
  signal.store(signal_number);
  requested.store(true);
  if (pipe[1] >= 0) {
    const char c = 1;
    [[maybe_unused]] ssize_t n = ::write(pipe[1], &c, 1);
  }
}

bool StopState::wait_for(std::chrono::nanoseconds timeout) const {
  if (requested.load()) return true;
  if (pipe[0] < 0) {
    // No pipe: fall back to a bounded poll on nothing (still returns at the timeout).
    ::poll(nullptr, 0, static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()));
    return requested.load();
  }
  struct pollfd p {pipe[0], POLLIN, 0};
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(timeout).count();
  struct timespec ts {static_cast<time_t>(us / 1000000), static_cast<long>((us % 1000000) * 1000)};
  ::ppoll(&p, 1, &ts, nullptr);
  // Leave the byte in the pipe so every waiter wakes.
  return requested.load();
}

}  // namespace kart::dds::detail
