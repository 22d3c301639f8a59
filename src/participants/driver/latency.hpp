#pragma once
// End-to-end latency inside the driver: from the packet that completed a revolution (its host receive time) to the
// first CAN frame written for the command derived from that revolution. Keyed by the cloud's DDS sequence number.
#include <algorithm>
#include <array>
#include <cstdint>
#include <mutex>
#include <vector>

#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"

namespace kart::driver_participant {

/// Samples of one latency, kept (up to a bound) for percentiles at the end.
class LatencySamples {
 public:
  // All of the bounded buffer is written once here (resize, then clear keeps the capacity), so that its pages are
  // resident from the start: otherwise the resident memory creeps up by 8 bytes a frame until the bound, which a
  // long run cannot tell from a leak, and the first pass takes page faults on the per-frame path.
  explicit LatencySamples(const char* what) : what_(what) {
    samples_us_.resize(kMax);
    samples_us_.clear();
  }
  void add(double us) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (samples_us_.size() < kMax) samples_us_.push_back(us);
    else samples_us_[count_ % kMax] = us;
    ++count_;
  }
  void log_summary() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (samples_us_.empty()) return;
    std::vector<double> s = samples_us_;
    std::sort(s.begin(), s.end());
    auto q = [&](double p) { return s[std::min(s.size() - 1, static_cast<std::size_t>(p * (s.size() - 1) + 0.5))]; };
    KART_LOG_INFO("driver", "latency %s over %zu samples: p50 %.0f us, p99 %.0f us, max %.0f us", what_, s.size(),
                  q(0.5), q(0.99), s.back());
  }

 private:
  static constexpr std::size_t kMax = 100000;
  const char* what_;
  std::mutex mutex_;
  std::vector<double> samples_us_;
  std::uint64_t count_ = 0;
};

class LatencyTracker {
 public:
  void on_cloud(std::uint32_t seq, std::int64_t last_packet_wall_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    ring_[seq % ring_.size()] = Entry{seq, last_packet_wall_ns};
  }
  void on_frame(std::uint32_t seq) {
    std::int64_t stamp_ns = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const Entry& e = ring_[seq % ring_.size()];
      if (e.seq != seq || e.stamp_ns == 0) return;  // not one of our clouds, or too old to be in the ring
      stamp_ns = e.stamp_ns;
    }
    samples_.add(static_cast<double>(clock::wall_ns() - stamp_ns) * 1e-3);
  }
  void log_summary() { samples_.log_summary(); }

 private:
  struct Entry {
    std::uint32_t seq = 0;
    std::int64_t stamp_ns = 0;
  };
  std::mutex mutex_;
  std::array<Entry, 256> ring_{};
  LatencySamples samples_{"last packet of a revolution -> CAN frame"};
};

}  // namespace kart::driver_participant
