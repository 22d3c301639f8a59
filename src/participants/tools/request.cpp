// `kart request rearm|stop`: what an operator sends to the driver. A re-arm names the trip count the driver
// reports in rt/kart/vehicle/state, so it is read from there first; the driver still applies its own rule
// (standstill, fresh commands). A stop brakes the kart to a standstill and latches it.
#include "request.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>

#include "framework/convert.hpp"
#include "framework/topics.hpp"
#include "kart/common/clock.hpp"

namespace kart::dds {

int run_request(const RequestOptions& o, const StopToken& stop) {
  Participant p(o.dds, "kart_request");
  auto writer = p.make_writer(kDriverRequestTopic);
  std::atomic<std::int64_t> trips{-1};
  std::atomic<int> stop_state{-1};
  auto reader = p.make_reader(kVehicleStateTopic,
                              [&](const kart_msgs::msg::VehicleState& m, const eprosima::fastdds::dds::SampleInfo&) {
                                trips.store(m.trip_count());
                                stop_state.store(m.stop_state());
                              });
  const auto timeout = std::chrono::milliseconds(static_cast<int>(o.timeout_s * 1000));
  if (!writer.wait_for_matched(1, timeout)) {
    std::fprintf(stderr, "kart request: no driver is listening on %s\n", topic::kDriverRequest);
    return 3;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  if (o.kind == "rearm") {
    while (trips.load() < 0 && std::chrono::steady_clock::now() < deadline) stop.wait_for(std::chrono::milliseconds(20));
    if (trips.load() < 0) {
      std::fprintf(stderr, "kart request: no vehicle state from the driver: cannot name its trip count\n");
      return 3;
    }
  }
  drive::Request request;
  request.kind = o.kind == "stop" ? drive::RequestKind::stop : drive::RequestKind::rearm;
  request.trip_count = static_cast<std::uint32_t>(std::max<std::int64_t>(0, trips.load()));
  request.requested_by = "kart request";
  request.reason = o.reason;
  kart_msgs::msg::DriverRequest req;
  to_msg(request, clock::wall_ns(), req);
  if (!writer.write(req)) {
    std::fprintf(stderr, "kart request: the write failed\n");
    return 1;
  }
  // Reliable delivery needs the writer alive until the driver has the request: exit only once it acknowledged.
  if (!writer.wait_for_acknowledgments(std::max(timeout, std::chrono::milliseconds(1000)))) {
    std::fprintf(stderr, "kart request: the driver did not acknowledge the %s request within %.1f s\n",
                 o.kind.c_str(), std::max(o.timeout_s, 1.0));
    return 1;
  }
  namespace C = kart_msgs::msg::VehicleState_Constants;
  const int s = stop_state.load();
  std::printf("sent %s (trip count %u); the driver's state: %s\n", o.kind.c_str(), request.trip_count,
              s == C::STOP_NONE      ? "armed"
              : s == C::STOP_BRAKING ? "braking"
              : s == C::STOP_LATCHED ? "latched"
                                     : "unknown");
  (void)reader;
  return 0;
}

}  // namespace kart::dds
