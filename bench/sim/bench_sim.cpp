// Simulator core speed: LiDAR packets generated per second on a track of about 500 cones, and kart-model steps
// per second. Real time is 754 packets/s (10 Hz, single return) and 1000 model substeps/s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "kart/common/vehicle.hpp"
#include "kart/sim/kart_model.hpp"
#include "kart/sim/lidar_sim.hpp"

namespace {

using kart::sim::ConeShape;

constexpr double kPi = 3.14159265358979323846;

// An oval of about 434 m centreline (two 100 m straights, two half circles of 18.6 m radius), 5 m wide,
// cones every ~1.75 m on each side: 500 cones.
struct Oval {
  double straight_m = 100.0;
  double radius_m = 18.6;
  double length_m() const { return 2.0 * straight_m + 2.0 * kPi * radius_m; }
  // Point at arc length s along the centreline, offset `lateral_m` to the left, and the heading.
  void at(double s, double lateral_m, double& x, double& y, double& yaw) const {
    s = std::fmod(s, length_m());
    if (s < 0) s += length_m();
    const double arc = kPi * radius_m;
    if (s < straight_m) {
      x = s;
      y = lateral_m;
      yaw = 0.0;
    } else if (s < straight_m + arc) {
      const double a = (s - straight_m) / radius_m - kPi / 2.0;
      x = straight_m + (radius_m - lateral_m) * std::cos(a);
      y = radius_m + (radius_m - lateral_m) * std::sin(a);
      yaw = a + kPi / 2.0;
    } else if (s < 2.0 * straight_m + arc) {
      x = straight_m - (s - straight_m - arc);
      y = 2.0 * radius_m - lateral_m;
      yaw = kPi;
    } else {
      const double a = (s - 2.0 * straight_m - arc) / radius_m + kPi / 2.0;
      x = (radius_m - lateral_m) * std::cos(a);
      y = radius_m + (radius_m - lateral_m) * std::sin(a);
      yaw = a + kPi / 2.0;
    }
  }
};

std::vector<ConeShape> oval_cones(const Oval& oval, int per_side) {
  std::vector<ConeShape> cones;
  for (int i = 0; i < per_side; ++i) {
    const double s = oval.length_m() * i / per_side;
    double x, y, yaw;
    oval.at(s, 2.5, x, y, yaw);
    cones.push_back(ConeShape::fs_small(x, y));
    oval.at(s, -2.5, x, y, yaw);
    cones.push_back(ConeShape::fs_small(x, y));
  }
  return cones;
}

void run_lidar(benchmark::State& state, kart::lidar::vlp16::ReturnMode mode) {
  const Oval oval;
  const std::vector<ConeShape> cones = oval_cones(oval, 250);
  kart::sim::LidarSimParams params;  // defaults: 2 cm noise, intensity noise
  params.return_mode = mode;
  params.dropout_probability = 0.01;
  kart::sim::LidarSim sim(params, kart::VehicleParams{}.T_base_lidar);
  sim.set_cones(cones);
  const double speed_mps = 10.0;
  const kart::sim::BasePoseFn T_map_base = [&](double t) {
    double x, y, yaw;
    oval.at(speed_mps * t, 0.0, x, y, yaw);
    return Eigen::Isometry3d(Eigen::Translation3d(x, y, 0.0) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  };
  std::size_t packets = 0;
  std::uint64_t checksum = 0;
  const kart::sim::PacketSink sink = [&](const kart::lidar::vlp16::DataPacket& p, double) {
    checksum += p[100];
  };
  double t = 0.0;
  const double rev_s = sim.revolution_period_s();
  for (auto _ : state) {
    packets += sim.generate(t, t + rev_s, T_map_base, sink);
    t += rev_s;
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(packets));
  state.counters["cones"] = static_cast<double>(cones.size());
  // Packets per second over the sensor's own rate: how many times faster than real time.
  const double realtime_pps = 1.0 / sim.packet_period_s();
  state.counters["x_realtime"] =
      benchmark::Counter(static_cast<double>(packets) / realtime_pps, benchmark::Counter::kIsRate);
}

void BM_LidarRevolution500ConesStrongest(benchmark::State& state) {
  run_lidar(state, kart::lidar::vlp16::ReturnMode::strongest);
}
BENCHMARK(BM_LidarRevolution500ConesStrongest)->Unit(benchmark::kMillisecond);

void BM_LidarRevolution500ConesDual(benchmark::State& state) {
  run_lidar(state, kart::lidar::vlp16::ReturnMode::dual);
}
BENCHMARK(BM_LidarRevolution500ConesDual)->Unit(benchmark::kMillisecond);

void BM_KartModelSubsteps(benchmark::State& state) {
  kart::sim::KartModel model(kart::VehicleParams{});
  std::int64_t substeps = 0;
  int i = 0;
  for (auto _ : state) {
    // A command every 10 ms (the driver's rate), then 10 substeps of 1 ms.
    const double t = model.time_s();
    model.command(kart::sim::ActuatorCommand{0.3 * std::sin(0.9 * t), 8.0 + 2.0 * std::sin(0.3 * t), 0.0});
    model.step(0.01);
    substeps += 10;
    if (++i % 100000 == 0) model.reset(kart::Pose2{}, 0.0);
    benchmark::DoNotOptimize(model.state());
  }
  state.SetItemsProcessed(substeps);
}
BENCHMARK(BM_KartModelSubsteps);

}  // namespace

BENCHMARK_MAIN();
