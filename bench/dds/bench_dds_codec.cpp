// What one DDS hop spends outside the transport, per payload, one core: serializing and deserializing the
// generated bounded message (Fast CDR) against the raw floor's opaque type of the same bytes (one memcpy), and
// what the participants add around it: to_msg and from_msg (the conversions to and from the core types) and the
// copy of the sample into the mailbox in the reader's listener. bench_dds_hop measures the hop itself; these
// figures say where the difference between its paths goes.
//   taskset -c 1 build/bin/bench_dds_codec --benchmark_min_time=0.2
#include <benchmark/benchmark.h>

#include <string>

#include "framework/convert.hpp"
#include "hop_payloads.hpp"
#include "opaque_type.hpp"

namespace {

using namespace kart::bench_dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;

// The payload's core value, its bounded message and its serialized bytes, made once.
struct Fixture {
  kart::PointCloud cloud;
  kart::CostGrid grid;
  kart_bounded::msg::PointCloud2 cloud_msg;
  kart_bounded::msg::OccupancyGrid grid_msg;
  std::vector<std::uint8_t> bytes;
  bool is_cloud = true;
};

const Fixture& fixture(int index) {
  static std::vector<Fixture> all(payload_specs().size());
  Fixture& f = all[static_cast<std::size_t>(index)];
  if (f.bytes.empty()) {
    const PayloadSpec& spec = payload_specs()[static_cast<std::size_t>(index)];
    f.is_cloud = spec.kind == PayloadKind::cloud;
    if (f.is_cloud) {
      f.cloud = make_cloud();
      kart::dds::to_msg(f.cloud, f.cloud_msg);
      f.bytes = serialize(f.cloud_msg).bytes;
    } else {
      f.grid = make_grid(spec.rows, spec.cols);
      kart::dds::to_msg(f.grid, f.grid_msg);
      f.bytes = serialize(f.grid_msg).bytes;
    }
  }
  return f;
}

void label(benchmark::State& state, const Fixture& f, int index) {
  state.SetLabel(payload_specs()[static_cast<std::size_t>(index)].name + " " + std::to_string(f.bytes.size()) + " B");
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(f.bytes.size()));
  state.counters["bytes"] = static_cast<double>(f.bytes.size());
}

template <typename PubSub, typename Msg>
void serialize_loop(benchmark::State& state, Msg& msg, std::size_t bytes) {
  PubSub type;
  SerializedPayload_t payload(static_cast<std::uint32_t>(bytes + 64));
  for (auto _ : state) {
    payload.length = 0;
    type.serialize(&msg, &payload);
    benchmark::DoNotOptimize(payload.data);
  }
}

template <typename PubSub, typename Msg>
void deserialize_loop(benchmark::State& state, const std::vector<std::uint8_t>& bytes) {
  PubSub type;
  SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(bytes.size());
  Msg msg;  // reused, as the listener's sample is
  for (auto _ : state) {
    payload.pos = 0;
    type.deserialize(&payload, &msg);
    benchmark::DoNotOptimize(msg);
  }
}

// range(0): payload index; range(1): 0 = raw opaque type, 1 = generated bounded type.
void BM_Serialize(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  Fixture f = fixture(index);
  if (state.range(1) == 0) {
    OpaqueSample s;
    s.body.assign(f.bytes.begin() + 4, f.bytes.end());
    OpaquePubSubType type(static_cast<std::uint32_t>(s.body.size()));
    SerializedPayload_t payload(static_cast<std::uint32_t>(f.bytes.size()));
    for (auto _ : state) {
      type.serialize(&s, &payload);
      benchmark::DoNotOptimize(payload.data);
    }
  } else if (f.is_cloud) {
    serialize_loop<kart_bounded::msg::PointCloud2PubSubType>(state, f.cloud_msg, f.bytes.size());
  } else {
    serialize_loop<kart_bounded::msg::OccupancyGridPubSubType>(state, f.grid_msg, f.bytes.size());
  }
  label(state, f, index);
}

void BM_Deserialize(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  const Fixture& f = fixture(index);
  if (state.range(1) == 0) {
    OpaquePubSubType type(static_cast<std::uint32_t>(f.bytes.size() - 4));
    SerializedPayload_t payload(static_cast<std::uint32_t>(f.bytes.size()));
    std::copy(f.bytes.begin(), f.bytes.end(), payload.data);
    payload.length = static_cast<std::uint32_t>(f.bytes.size());
    OpaqueSample s;
    for (auto _ : state) {
      type.deserialize(&payload, &s);
      benchmark::DoNotOptimize(s.body.data());
    }
  } else if (f.is_cloud) {
    deserialize_loop<kart_bounded::msg::PointCloud2PubSubType, kart_bounded::msg::PointCloud2>(state, f.bytes);
  } else {
    deserialize_loop<kart_bounded::msg::OccupancyGridPubSubType, kart_bounded::msg::OccupancyGrid>(state, f.bytes);
  }
  label(state, f, index);
}

// The core value to the message (the sender's conversion).
void BM_ToMsg(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  const Fixture& f = fixture(index);
  kart_bounded::msg::PointCloud2 cloud_msg;
  kart_bounded::msg::OccupancyGrid grid_msg;
  for (auto _ : state) {
    if (f.is_cloud) kart::dds::to_msg(f.cloud, cloud_msg);
    else kart::dds::to_msg(f.grid, grid_msg);
    benchmark::ClobberMemory();
  }
  label(state, f, index);
}

// The message to the core value (the receiver's conversion and checks).
void BM_FromMsg(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  const Fixture& f = fixture(index);
  kart::PointCloud cloud;
  kart::CostGrid grid;
  const char* reason = "";
  for (auto _ : state) {
    if (f.is_cloud) benchmark::DoNotOptimize(kart::dds::from_msg(f.cloud_msg, cloud, &reason));
    else benchmark::DoNotOptimize(kart::dds::from_msg(f.grid_msg, grid, &reason));
    benchmark::ClobberMemory();
  }
  label(state, f, index);
}

// The listener's copy of the sample into the mailbox (`pending = msg`), before the worker swaps it out.
void BM_MailboxCopy(benchmark::State& state) {
  const int index = static_cast<int>(state.range(0));
  const Fixture& f = fixture(index);
  kart_bounded::msg::PointCloud2 cloud_msg;
  kart_bounded::msg::OccupancyGrid grid_msg;
  for (auto _ : state) {
    if (f.is_cloud) cloud_msg = f.cloud_msg;
    else grid_msg = f.grid_msg;
    benchmark::ClobberMemory();
  }
  label(state, f, index);
}

void PayloadsAndTypes(benchmark::internal::Benchmark* b) {
  for (int p = 0; p < static_cast<int>(payload_specs().size()); ++p)
    for (int typed : {0, 1}) b->Args({p, typed});
  b->ArgNames({"payload", "typed"});
  b->Unit(benchmark::kMicrosecond);
}
void Payloads(benchmark::internal::Benchmark* b) {
  for (int p = 0; p < static_cast<int>(payload_specs().size()); ++p) b->Args({p});
  b->ArgNames({"payload"});
  b->Unit(benchmark::kMicrosecond);
}

BENCHMARK(BM_Serialize)->Apply(PayloadsAndTypes);
BENCHMARK(BM_Deserialize)->Apply(PayloadsAndTypes);
BENCHMARK(BM_ToMsg)->Apply(Payloads);
BENCHMARK(BM_FromMsg)->Apply(Payloads);
BENCHMARK(BM_MailboxCopy)->Apply(Payloads);

}  // namespace

BENCHMARK_MAIN();
