// Perception per frame, per stage (crop, ground, flatten, blur) and in total, p50 and p99 over the iterations,
// for 30k (VLP-16), 60k (32 beams) and 260k (128 beams) point clouds on 200x200, 400x400 and 800x800 grids
// (0.1 m cells), fast path and paper path in the same run. Eight synthetic frames per cloud size (a kart track,
// 2 cm range noise, 3 % dropouts, surroundings at about 35 m) are cycled so the previous-frame seed is not
// handed the same frame again. OpenCV's own threads are disabled: one core.
// Scaling (fast path, per stage): BM_PerceptionScalePoints grows the cloud from 14k to 256k points (16 to 128
// beams over the same -15..15 deg, so the scene is the same, only denser) on the shipped 401x201 grid;
// BM_PerceptionScaleCells grows the grid from 100^2 to 800^2 cells under the VLP-16 cloud. Expected: crop,
// ground and flatten linear in the points, the blur linear in the cells; scripts/bench fits both.
//
//   taskset -c 1 build-perception/bin/bench_perception --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "kart/perception/pipeline.hpp"
#include "synthetic_scene.hpp"

namespace {

using namespace kart::perception;

constexpr int kFrames = 8;

struct CloudSet {
  std::vector<synthetic::Scene> scenes;
};

const CloudSet& clouds(int size_class) {
  static std::array<CloudSet, 3> sets;
  CloudSet& set = sets[static_cast<std::size_t>(size_class)];
  if (set.scenes.empty()) {
    for (int f = 0; f < kFrames; ++f) {
      synthetic::SceneSpec s;
      if (size_class == 0) {  // VLP-16: 16 x 1800 = 28.8k firings
        s.beams = 16;
      } else if (size_class == 1) {  // 32 beams, -25..15 deg: 57.6k firings
        s.beams = 32;
        s.min_elevation_deg = -25.0;
      } else {  // 128 beams, -25..15 deg, 0.18 deg: 256k firings
        s.beams = 128;
        s.min_elevation_deg = -25.0;
        s.azimuth_step_deg = 0.18;
      }
      s.cones = synthetic::straight_track(6.0, 2.0, -40.0, 40.0, false);
      s.seed = static_cast<std::uint64_t>(f + 1);
      s.slope_rad = 0.01 * f;  // the ground tilts a little from frame to frame
      set.scenes.push_back(synthetic::render(s));
    }
  }
  return set;
}

double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void BM_Perception(benchmark::State& state) {
  cv::setNumThreads(0);
  const int size_class = static_cast<int>(state.range(0));
  const int cells = static_cast<int>(state.range(1));
  const Mode mode = state.range(2) == 0 ? Mode::fast : Mode::paper;
  const CloudSet& set = clouds(size_class);
  PerceptionParams p;
  p.mode = mode;
  p.grid.length_m = p.grid.width_m = cells * p.grid.resolution_m;
  Pipeline pipe(p, Eigen::Translation3d(0.6, 0.0, 0.75) * Eigen::Isometry3d::Identity());
  kart::CostGrid grid;
  FrameStats stats;
  for (int f = 0; f < kFrames; ++f) pipe.process(set.scenes[static_cast<std::size_t>(f)].cloud_lidar, grid, stats);

  std::array<std::vector<double>, 5> t;  // crop, ground, flatten, blur, total (us)
  for (auto& v : t) v.reserve(static_cast<std::size_t>(state.max_iterations));
  std::size_t i = 0, bad = 0;
  for (auto _ : state) {
    const bool ok = pipe.process(set.scenes[i++ % kFrames].cloud_lidar, grid, stats);
    benchmark::DoNotOptimize(grid.cost.data());
    bad += !ok;
    t[0].push_back(stats.crop_ns * 1e-3);
    t[1].push_back(stats.ground_ns * 1e-3);
    t[2].push_back(stats.flatten_ns * 1e-3);
    t[3].push_back(stats.blur_ns * 1e-3);
    t[4].push_back(stats.total_ns * 1e-3);
  }
  const char* names[] = {"crop", "ground", "flatten", "blur", "total"};
  for (int k = 0; k < 5; ++k) {
    state.counters[std::string(names[k]) + "_p50_us"] = percentile(t[static_cast<std::size_t>(k)], 0.50);
    state.counters[std::string(names[k]) + "_p99_us"] = percentile(t[static_cast<std::size_t>(k)], 0.99);
  }
  state.counters["points"] = static_cast<double>(set.scenes[0].cloud_lidar.points.size());
  state.counters["bad_frames"] = static_cast<double>(bad);
  state.SetLabel(std::string(to_string(mode)) + " " + std::to_string(cells) + "x" + std::to_string(cells));
}

// Clouds of the point-scaling series: (beams, azimuth step) over -15..15 deg, four frames each.
struct ScaleCloud {
  int beams;
  double azimuth_step_deg;
};
constexpr std::array<ScaleCloud, 5> kScaleClouds = {{{16, 0.4}, {16, 0.2}, {32, 0.2}, {64, 0.2}, {128, 0.18}}};
constexpr int kScaleFrames = 4;

const std::vector<synthetic::Scene>& scale_clouds(int index) {
  static std::array<std::vector<synthetic::Scene>, kScaleClouds.size()> sets;
  auto& set = sets[static_cast<std::size_t>(index)];
  if (set.empty()) {
    for (int f = 0; f < kScaleFrames; ++f) {
      synthetic::SceneSpec s;
      s.beams = kScaleClouds[static_cast<std::size_t>(index)].beams;
      s.azimuth_step_deg = kScaleClouds[static_cast<std::size_t>(index)].azimuth_step_deg;
      s.cones = synthetic::straight_track(6.0, 2.0, -40.0, 40.0, false);
      s.seed = static_cast<std::uint64_t>(f + 1);
      s.slope_rad = 0.01 * f;
      set.push_back(synthetic::render(s));
    }
  }
  return set;
}

// The fast path on one cloud set and one grid: p50 per stage (us), the points and the cells.
void run_scaling(benchmark::State& state, const std::vector<synthetic::Scene>& scenes, int rows, int cols) {
  cv::setNumThreads(0);
  PerceptionParams p;
  p.mode = Mode::fast;
  p.grid.length_m = rows * p.grid.resolution_m;
  p.grid.width_m = cols * p.grid.resolution_m;
  Pipeline pipe(p, Eigen::Translation3d(0.6, 0.0, 0.75) * Eigen::Isometry3d::Identity());
  kart::CostGrid grid;
  FrameStats stats;
  const std::size_t n = scenes.size();
  for (std::size_t f = 0; f < n; ++f) pipe.process(scenes[f].cloud_lidar, grid, stats);
  std::array<std::vector<double>, 5> t;
  std::size_t i = 0;
  double points = 0.0;
  for (auto _ : state) {
    const auto& cloud = scenes[i++ % n].cloud_lidar;
    pipe.process(cloud, grid, stats);
    benchmark::DoNotOptimize(grid.cost.data());
    points += static_cast<double>(cloud.points.size());
    t[0].push_back(stats.crop_ns * 1e-3);
    t[1].push_back(stats.ground_ns * 1e-3);
    t[2].push_back(stats.flatten_ns * 1e-3);
    t[3].push_back(stats.blur_ns * 1e-3);
    t[4].push_back(stats.total_ns * 1e-3);
  }
  const char* names[] = {"crop", "ground", "flatten", "blur", "total"};
  for (int k = 0; k < 5; ++k)
    state.counters[std::string(names[k]) + "_p50_us"] = percentile(t[static_cast<std::size_t>(k)], 0.50);
  state.counters["points"] = points / double(std::max<std::size_t>(1, i));
  state.counters["cells"] = double(grid.rows) * double(grid.cols);
  state.SetLabel(std::to_string(grid.rows) + "x" + std::to_string(grid.cols));
}

void BM_PerceptionScalePoints(benchmark::State& state) {
  run_scaling(state, scale_clouds(static_cast<int>(state.range(0))), 401, 201);
}
BENCHMARK(BM_PerceptionScalePoints)
    ->ArgName("cloud")
    ->DenseRange(0, static_cast<int>(kScaleClouds.size()) - 1)
    ->Iterations(100)
    ->Unit(benchmark::kMillisecond);

void BM_PerceptionScaleCells(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  run_scaling(state, scale_clouds(1), size, size);
}
BENCHMARK(BM_PerceptionScaleCells)
    ->ArgName("size")
    ->Arg(100)
    ->Arg(200)
    ->Arg(400)
    ->Arg(800)
    ->Iterations(100)
    ->Unit(benchmark::kMillisecond);

void Args(benchmark::internal::Benchmark* b) {
  for (int size_class : {0, 1, 2})
    for (int cells : {200, 400, 800})
      for (int mode : {0, 1}) b->Args({size_class, cells, mode});
  b->ArgNames({"cloud", "cells", "paper"});
  b->Iterations(200);
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_Perception)->Apply(Args);

}  // namespace

BENCHMARK_MAIN();
