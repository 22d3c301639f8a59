#include "process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace kart::test {

Process::Process(std::vector<std::string> argv, std::vector<std::string> env) {
  int in[2], out[2], err[2];
  if (::pipe2(in, O_CLOEXEC) || ::pipe2(out, O_CLOEXEC) || ::pipe2(err, O_CLOEXEC))
    throw std::runtime_error("pipe failed");
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    ::dup2(in[0], 0);
    ::dup2(out[1], 1);
    ::dup2(err[1], 2);
    ::setpgid(0, 0);
    for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::fprintf(stderr, "exec %s failed: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  ::close(err[1]);
  stdin_fd_ = in[1];
  out_fd_ = out[0];
  err_fd_ = err[0];
  out_thread_ = std::thread([this] { reader_loop(out_fd_, &out_); });
  err_thread_ = std::thread([this] { reader_loop(err_fd_, &err_); });
}

Process::~Process() {
  if (running()) {
    ::kill(pid_, SIGKILL);
    wait(std::chrono::seconds(10));
  }
  close_stdin();
  if (out_thread_.joinable()) out_thread_.join();
  if (err_thread_.joinable()) err_thread_.join();
  ::close(out_fd_);
  ::close(err_fd_);
}

void Process::reader_loop(int fd, std::vector<std::string>* lines) {
  std::string partial;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    partial.append(buf, static_cast<std::size_t>(n));
    std::size_t pos;
    while ((pos = partial.find('\n')) != std::string::npos) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        lines->push_back(partial.substr(0, pos));
      }
      cv_.notify_all();
      partial.erase(0, pos + 1);
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (!partial.empty()) lines->push_back(partial);
  --open_streams_;
  cv_.notify_all();
}

namespace {
std::optional<std::string> find_in(const std::vector<std::string>& lines, std::size_t& from,
                                   const std::function<bool(const std::string&)>& pred) {
  for (; from < lines.size(); ++from)
    if (pred(lines[from])) return lines[from++];
  return std::nullopt;
}
}  // namespace

std::optional<std::string> Process::wait_for_line(const std::function<bool(const std::string&)>& pred,
                                                  std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  std::size_t from = 0;
  std::optional<std::string> found;
  cv_.wait_for(lock, timeout, [&] {
    found = find_in(out_, from, pred);
    return found.has_value() || open_streams_ == 0;
  });
  if (!found) found = find_in(out_, from, pred);
  return found;
}

std::optional<std::string> Process::wait_for_text(const std::string& text, std::chrono::milliseconds timeout) {
  return wait_for_line([&](const std::string& l) { return l.find(text) != std::string::npos; }, timeout);
}

std::optional<std::string> Process::wait_for_stderr(const std::string& text, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  std::size_t from = 0;
  std::optional<std::string> found;
  auto pred = [&](const std::string& l) { return l.find(text) != std::string::npos; };
  cv_.wait_for(lock, timeout, [&] {
    found = find_in(err_, from, pred);
    return found.has_value() || open_streams_ == 0;
  });
  if (!found) found = find_in(err_, from, pred);
  return found;
}

std::optional<std::string> Process::wait_for_stderr_from(std::size_t first,
                                                         const std::function<bool(const std::string&)>& pred,
                                                         std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  std::size_t from = first;
  std::optional<std::string> found;
  cv_.wait_for(lock, timeout, [&] {
    found = find_in(err_, from, pred);
    return found.has_value() || open_streams_ == 0;
  });
  if (!found) found = find_in(err_, from, pred);
  return found;
}

std::size_t Process::err_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return err_.size();
}

std::vector<std::string> Process::out_lines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return out_;
}
std::vector<std::string> Process::err_lines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return err_;
}
std::string Process::err_text() const {
  std::string s;
  for (const auto& l : err_lines()) s += l + "\n";
  return s;
}

void Process::write_stdin(const std::string& text) {
  if (stdin_fd_ >= 0) {
    [[maybe_unused]] ssize_t n = ::write(stdin_fd_, text.data(), text.size());
  }
}
void Process::close_stdin() {
  if (stdin_fd_ >= 0) ::close(stdin_fd_);
  stdin_fd_ = -1;
}
void Process::signal(int sig) {
  if (pid_ > 0 && !exit_code_) ::kill(pid_, sig);
}

std::optional<int> Process::wait(std::chrono::milliseconds timeout) {
  if (exit_code_) return exit_code_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return exit_code_;
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    // Wait for output or 10 ms, whichever comes first; waitpid has no timeout of its own.
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::milliseconds(10));
  }
}

bool Process::running() { return pid_ > 0 && !wait(std::chrono::milliseconds(0)).has_value(); }

RunResult run(std::vector<std::string> argv, std::chrono::milliseconds timeout, std::vector<std::string> env) {
  Process p(std::move(argv), std::move(env));
  p.close_stdin();
  RunResult r;
  const auto code = p.wait(timeout);
  if (!code) {
    p.signal(SIGKILL);
    p.wait(std::chrono::seconds(5));
    r.exit_code = -1;
  } else {
    r.exit_code = *code;
  }
  // Let the reader threads drain what the child wrote before it exited.
  p.wait_for_line([](const std::string&) { return false; }, std::chrono::milliseconds(2000));
  for (const auto& l : p.out_lines()) r.out += l + "\n";
  r.err = p.err_text();
  return r;
}

std::string kart_bin() {
  const char* v = std::getenv("KART_BIN");
  return v ? v : "";
}
std::string profiles_dir() {
  const char* v = std::getenv("KART_PROFILES");
  return v ? v : "";
}
std::string data_dir() {
  namespace fs = std::filesystem;
  const char* v = std::getenv("KART_DATA_DIR");
#ifdef KART_DATA_DIR_DEFAULT
  const std::string d = v ? v : KART_DATA_DIR_DEFAULT;
#else
  const std::string d = v ? v : "";
#endif
  return (!d.empty() && fs::is_directory(d)) ? d : "";
}
std::string log_digest(const std::string& log, std::size_t tail) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::string out = "warnings and errors:\n";
  const std::size_t tail_from = lines.size() > tail ? lines.size() - tail : 0;
  for (std::size_t i = 0; i < tail_from; ++i) {
    const auto& l = lines[i];
    if (l.find(" WARN ") != std::string::npos || l.find(" ERROR ") != std::string::npos ||
        l.find("kart up:") != std::string::npos || l.find("Error]") != std::string::npos)
      out += l + "\n";
  }
  out += "last " + std::to_string(lines.size() - tail_from) + " lines:\n";
  for (std::size_t i = tail_from; i < lines.size(); ++i) out += lines[i] + "\n";
  return out;
}

std::string temp_dir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path p = fs::temp_directory_path() / ("kart-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

}  // namespace kart::test
