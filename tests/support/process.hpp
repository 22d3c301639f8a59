#pragma once
// Test support: run a program as a child process, read its stdout and stderr line by line, wait for a line that
// matches (with a timeout, never a sleep), write to its stdin, signal it, and reap it. Used by the integration and
// system tests, which start the real `kart` participants as processes.
#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace kart::test {

class Process {
 public:
  /// Starts `argv[0]` with the arguments and extra environment entries ("NAME=VALUE").
  explicit Process(std::vector<std::string> argv, std::vector<std::string> env = {});
  ~Process();  // SIGKILLs and reaps a child still running
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  /// Waits until a stdout line satisfies `pred`; returns it, or nullopt at the timeout or when the child exits.
  std::optional<std::string> wait_for_line(const std::function<bool(const std::string&)>& pred,
                                           std::chrono::milliseconds timeout);
  /// Same, for a line containing `text`.
  std::optional<std::string> wait_for_text(const std::string& text, std::chrono::milliseconds timeout);
  /// Waits until stderr has a line containing `text`.
  std::optional<std::string> wait_for_stderr(const std::string& text, std::chrono::milliseconds timeout);
  /// Waits until a stderr line at index `first` or later satisfies `pred` (for what happens after an event:
  /// take err_count() before it); returns the line, or nullopt at the timeout or when the child exits.
  std::optional<std::string> wait_for_stderr_from(std::size_t first, const std::function<bool(const std::string&)>& pred,
                                                  std::chrono::milliseconds timeout);
  std::size_t err_count() const;
  /// All stdout/stderr lines so far.
  std::vector<std::string> out_lines() const;
  std::vector<std::string> err_lines() const;
  std::string err_text() const;
  void write_stdin(const std::string& text);
  void close_stdin();
  void signal(int sig);
  /// Waits for the child to exit; returns its exit code (128+signal if killed), or nullopt at the timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  bool running();

 private:
  void reader_loop(int fd, std::vector<std::string>* lines);
  pid_t pid_ = -1;
  int stdin_fd_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  std::optional<int> exit_code_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::string> out_;
  std::vector<std::string> err_;
  int open_streams_ = 2;
  std::thread out_thread_;
  std::thread err_thread_;
};

/// Runs a program to completion (bounded by `timeout`) and returns its exit code and output.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
RunResult run(std::vector<std::string> argv, std::chrono::milliseconds timeout, std::vector<std::string> env = {});

/// A participant log cut down for a failure message: every warning, error and `kart up:` line, then the last
/// `tail` lines. A failure message keeps what says where a run broke even when the whole log would be cut.
std::string log_digest(const std::string& log, std::size_t tail = 20);

/// The kart program under test (env KART_BIN) and the profiles folder (env KART_PROFILES).
std::string kart_bin();
std::string profiles_dir();
/// The shared reference data folder (env KART_DATA_DIR, else the build's default); empty if absent.
std::string data_dir();
/// A fresh temporary folder for one test.
std::string temp_dir(const std::string& name);

}  // namespace kart::test
