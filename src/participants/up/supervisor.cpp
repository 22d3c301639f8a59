#include "supervisor.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "kart/common/log.hpp"

namespace kart::up {

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "stopped (status " + std::to_string(status) + ")";
}

Supervisor::~Supervisor() { stop_all(std::chrono::seconds(3)); }

void Supervisor::start(const std::string& name, std::vector<std::string> argv) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("cannot start " + name + ": fork failed: " + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(1);  // the supervisor died before prctl took effect
    // Signals come through the supervisor, not from the terminal's process group.
    ::setpgid(0, 0);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    std::fprintf(stderr, "kart up: cannot start %s (%s): %s\n", name.c_str(), args[0], std::strerror(errno));
    ::_exit(127);
  }
  children_.push_back(Child{name, std::move(argv), pid, std::nullopt});
  KART_LOG_INFO("up", "started %s (pid %d)", name.c_str(), static_cast<int>(pid));
}

std::optional<std::size_t> Supervisor::wait_any(const dds::StopToken& stop) {
  for (;;) {
    for (std::size_t i = 0; i < children_.size(); ++i) {
      auto& c = children_[i];
      if (c.status || c.pid <= 0) continue;
      int status = 0;
      if (::waitpid(c.pid, &status, WNOHANG) == c.pid) {
        c.status = status;
        return i;
      }
    }
    if (stop.wait_for(std::chrono::milliseconds(20))) return std::nullopt;
  }
}

void Supervisor::stop_all(std::chrono::milliseconds grace) {
  for (auto& c : children_)
    if (!c.status && c.pid > 0) ::kill(c.pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  for (auto& c : children_) {
    while (!c.status && c.pid > 0) {
      int status = 0;
      if (::waitpid(c.pid, &status, WNOHANG) == c.pid) {
        c.status = status;
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline) {
        KART_LOG_WARN("up", "%s (pid %d) did not stop within %lld ms: killing it", c.name.c_str(),
                      static_cast<int>(c.pid), static_cast<long long>(grace.count()));
        ::kill(c.pid, SIGKILL);
        ::waitpid(c.pid, &status, 0);
        c.status = status;
        break;
      }
      struct timespec ts {0, 10'000'000};
      ::nanosleep(&ts, nullptr);  // polling a child's exit: there is no fd to wait on
    }
  }
}

}  // namespace kart::up
