#pragma once
// The hand-off from a reader's callback (on Fast DDS's thread) to the participant's worker: one sample waits, and
// a newer one replaces it, so the worker always takes the newest and the callback never waits on the work. Of two
// samples the one stamped earlier is dropped and counted. The worker takes the waiting sample by swapping buffers:
// a message grown once (a cloud, a grid) is not reallocated from frame to frame.
#include <fastdds/rtps/common/SampleIdentity.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <utility>

namespace kart::dds {

template <typename Msg>
class Mailbox {
 public:
  using Identity = eprosima::fastrtps::rtps::SampleIdentity;

  /// Gives the waiting buffer to `f` (e.g. to reserve it for the largest sample) before any sample arrives.
  template <typename F>
  void prepare(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    f(pending_);
  }

  /// From the callback: offers a copy of `msg`, stamped `stamp_ns`, with the identity the worker will answer.
  /// False when a sample stamped later was already waiting (this one is the older: dropped).
  bool put(const Msg& msg, const Identity& id, std::int64_t stamp_ns) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (full_) {
        ++dropped_;  // one of the two goes: the older
        if (stamp_ns < pending_stamp_ns_) return false;
      }
      pending_ = msg;  // copies into the same buffers each time: no allocation once grown
      pending_id_ = id;
      pending_stamp_ns_ = stamp_ns;
      full_ = true;
    }
    cv_.notify_one();
    return true;
  }

  /// From the worker: waits up to `timeout` for a sample and swaps it into `msg`; false when none came.
  bool take(std::chrono::milliseconds timeout, Msg& msg, Identity& id) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return full_; })) return false;
    std::swap(msg, pending_);
    id = pending_id_;
    full_ = false;
    return true;
  }

  /// Samples dropped so far: replaced while waiting, or older than the one waiting.
  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  Msg pending_;
  Identity pending_id_;
  std::int64_t pending_stamp_ns_ = 0;
  bool full_ = false;
  std::uint64_t dropped_ = 0;
};

}  // namespace kart::dds
