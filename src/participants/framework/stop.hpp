#pragma once
// How a participant is told to stop: its run function gets a StopToken and its loops wait on it with a timeout
// instead of sleeping, so that a request ends every wait at once. The StopSource behind the token belongs to whoever
// runs the participant (the command line triggers it on SIGINT/SIGTERM); a participant may also request the stop
// itself (a fatal error in a worker, the last sample awaited).
#include <atomic>
#include <chrono>
#include <memory>

namespace kart::dds {

namespace detail {
/// The shared state of one stop: the flag, the signal that set it, and a self-pipe that wakes every waiter.
struct StopState {
  StopState();
  ~StopState();
  StopState(const StopState&) = delete;
  StopState& operator=(const StopState&) = delete;
  /// Async-signal-safe: lock-free atomic stores and one write(2).
  void request(int signal_number) noexcept;
  bool wait_for(std::chrono::nanoseconds timeout) const;

  std::atomic<bool> requested{false};
  std::atomic<int> signal{0};
  int pipe[2] = {-1, -1};
};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "a signal handler may set the stop");
}  // namespace detail

/// What a participant holds to see (and request) its stop. Copies share the same stop.
class StopToken {
 public:
  /// True once the stop was requested.
  bool requested() const { return state_->requested.load(); }
  /// Requests the stop from inside the participant; every waiter wakes.
  void request() const { state_->request(0); }
  /// Waits up to `timeout` for the stop; returns requested().
  bool wait_for(std::chrono::nanoseconds timeout) const { return state_->wait_for(timeout); }
  /// The signal that requested the stop, 0 if none did.
  int signal_number() const { return state_->signal.load(); }

 private:
  friend class StopSource;
  explicit StopToken(std::shared_ptr<detail::StopState> state) : state_(std::move(state)) {}
  std::shared_ptr<detail::StopState> state_;
};

/// Owns a stop and hands out its tokens.
class StopSource {
 public:
  StopSource() : state_(std::make_shared<detail::StopState>()) {}
  StopToken token() const { return StopToken(state_); }
  /// Requests the stop and wakes every waiter; async-signal-safe, so a signal handler may call it (with the signal's
  /// number).
  void request(int signal_number = 0) const noexcept { state_->request(signal_number); }
  bool requested() const { return state_->requested.load(); }

 private:
  std::shared_ptr<detail::StopState> state_;
};

}  // namespace kart::dds
