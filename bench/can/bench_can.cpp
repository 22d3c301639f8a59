// Per-frame cost of the driver's CAN path: a command arrives, the watchdog ticks, the setpoint is encoded.
#include <benchmark/benchmark.h>

#include <string>

#include "kart/can/codec.hpp"
#include "kart/can/vesc.hpp"
#include "kart/drive/watchdog.hpp"

namespace {
using namespace kart::can;
using namespace kart::drive;

KartDbcCodec make_codec() { return KartDbcCodec(load_dbc_file(std::string(KART_SOURCE_DIR) + "/profiles/can/kart.dbc")); }

/// One 50 Hz cycle of the driver: on_command + tick + encode_command (DBC profile).
void BM_CommandWatchdogEncode(benchmark::State& state) {
  KartDbcCodec codec = make_codec();
  WatchdogParams p;
  p.start_armed = true;
  Watchdog wd(p, kart::VehicleParams{});
  CommandArrival a;
  a.command.speed_mps = 6.85;
  a.command.steering_rad = 0.12;
  a.source_age_s = 0.01;
  std::int64_t t = 0;
  std::uint32_t seq = 0;
  for (auto _ : state) {
    t += 20000000;
    a.arrival_ns = t;
    a.sequence = ++seq;
    a.command.source_seq = static_cast<std::uint8_t>(seq);
    wd.on_command(a);
    const WatchdogOutput o = wd.tick(t + 1000);
    const FrameBatch b = codec.encode_command(o.setpoint);
    benchmark::DoNotOptimize(b);
  }
}
BENCHMARK(BM_CommandWatchdogEncode);

void BM_EncodeCommandDbc(benchmark::State& state) {
  KartDbcCodec codec = make_codec();
  DriveCommand c;
  c.speed_mps = 6.85;
  c.steering_rad = 0.12;
  unsigned i = 0;
  for (auto _ : state) {
    c.steering_rad = static_cast<double>(i++ & 1023) * 1e-4;  // stays inside the database range
    benchmark::DoNotOptimize(codec.encode_command(c));
  }
}
BENCHMARK(BM_EncodeCommandDbc);

void BM_DecodeCommandDbc(benchmark::State& state) {
  KartDbcCodec tx = make_codec();
  KartDbcCodec rx(tx.database());
  DriveCommand c;
  c.speed_mps = 6.85;
  CanFrame frames[16];
  for (auto& f : frames) f = tx.encode_command(c).frames[0];
  DriveCommand out;
  CommandCheck check;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(rx.decode_command(frames[i++ & 15], out, check));
  }
}
BENCHMARK(BM_DecodeCommandDbc);

void BM_EncodeCommandVesc(benchmark::State& state) {
  VescCodec codec{kart::VescParams{}};
  DriveCommand c;
  c.speed_mps = 6.85;
  c.steering_rad = 0.12;
  unsigned i = 0;
  for (auto _ : state) {
    c.steering_rad = static_cast<double>(i++ & 1023) * 1e-4;
    benchmark::DoNotOptimize(codec.encode_command(c));
  }
}
BENCHMARK(BM_EncodeCommandVesc);
}  // namespace

BENCHMARK_MAIN();
