// Decode throughput of the VLP-16 decoder and of revolution assembly, one core: packets/s (items) and ns per
// point (counter). Runs on einride-recording.bin (real indoor returns, 53% non-zero) when the shared data is
// there, else on encoder-made packets (every channel a return), and says which in the label.
//   build-lidar/bin/bench_lidar --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "kart/common/log.hpp"
#include "kart/lidar/revolution.hpp"
#include "kart/lidar/vlp16_decoder.hpp"

namespace {

struct Payloads {
  std::vector<std::vector<std::uint8_t>> packets;
  std::string label;
};

const Payloads& payloads() {
  static const Payloads p = [] {
    Payloads out;
    const char* env = std::getenv("KART_DATA_DIR");
    const std::filesystem::path path =
        std::filesystem::path((env && *env) ? env : KART_DATA_DIR_DEFAULT) / "vlp16" / "einride-recording.bin";
    std::ifstream in(path, std::ios::binary);
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t off = 0; off + 1206 <= bytes.size(); off += 1206)
      out.packets.emplace_back(bytes.begin() + static_cast<std::ptrdiff_t>(off),
                               bytes.begin() + static_cast<std::ptrdiff_t>(off + 1206));
    if (!out.packets.empty()) {
      out.label = "einride-recording.bin";
      return out;
    }
    // No shared data: 1000 packets of a head at 10 Hz, every channel returning 2-80 m.
    for (int k = 0; k < 1000; ++k) {
      kart::lidar::vlp16::PacketContent c;
      for (int b = 0; b < 12; ++b) {
        c.azimuth_deg[static_cast<std::size_t>(b)] = std::fmod((k * 12 + b) * 0.39813, 360.0);
        for (int ch = 0; ch < 32; ++ch)
          c.returns[static_cast<std::size_t>(b)][static_cast<std::size_t>(ch)] = {
              2.0f + static_cast<float>((k * 7 + b * 32 + ch) % 780) * 0.1f, static_cast<std::uint8_t>(ch * 7)};
      }
      c.timestamp_us = static_cast<std::uint32_t>(1000 + std::llround(k * 1327.104));
      const auto packet = kart::lidar::vlp16::encode(c);
      out.packets.emplace_back(packet.begin(), packet.end());
    }
    out.label = "encoder-made (data absent)";
    return out;
  }();
  return p;
}

void BM_DecodePacket(benchmark::State& state) {
  const Payloads& data = payloads();
  kart::lidar::Vlp16Decoder decoder(kart::lidar::LidarParams{});
  kart::lidar::PacketInfo info;
  std::vector<kart::lidar::DecodedPoint> points;
  points.reserve(kart::lidar::kMaxPointsPerPacket);
  std::size_t i = 0;
  std::uint64_t n_points = 0;
  for (auto _ : state) {
    points.clear();
    decoder.decode_data(data.packets[i], info, points);
    benchmark::DoNotOptimize(points.data());
    n_points += points.size();
    if (++i == data.packets.size()) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["ns_per_point"] = benchmark::Counter(static_cast<double>(n_points),
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["points_per_packet"] = static_cast<double>(n_points) / static_cast<double>(state.iterations());
  state.SetLabel(data.label);
}
BENCHMARK(BM_DecodePacket);

void BM_RevolutionBuilder(benchmark::State& state) {
  const Payloads& data = payloads();
  kart::lidar::RevolutionBuilder builder(kart::lidar::LidarParams{});
  kart::PointCloud cloud;
  std::size_t i = 0;
  std::int64_t host_ns = 0;
  std::uint64_t revolutions = 0;
  // The recording loops: its timestamps jump back at the wrap, which the builder treats as a restart.
  for (auto _ : state) {
    revolutions += builder.add_packet(data.packets[i], host_ns += 1327104, cloud);
    benchmark::DoNotOptimize(cloud.points.data());
    if (++i == data.packets.size()) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["ns_per_point"] =
      benchmark::Counter(static_cast<double>(builder.stats().points),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["revolutions"] = static_cast<double>(revolutions);
  state.SetLabel(data.label);
}
BENCHMARK(BM_RevolutionBuilder);

}  // namespace

int main(int argc, char** argv) {
  kart::log::set_level(kart::log::Level::error);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
