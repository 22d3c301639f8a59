// Planning plus control per frame (Planner::step: input checks, forward-region scan, expansion, dead-end check,
// pure pursuit, speed profile) on realistic grids: cones every 2 m along both borders of a curving track,
// rasterised as occupied cells and inflated with a separable Gaussian blur like the perception's, at 0.1 m.
// Each run cycles through 4 different grids (left and right turns of several radii) so the grid is not hot in
// the cache from the previous iteration. Reports p50/p99 per frame as counters.
// Scaling: BM_PlanScaleGrid runs the same work (45 expansions, which fit the smallest grid) on 100^2..800^2 grids;
// the expected cost is independent of the grid size (the expansion and the forward-region scan visit
// expansions x window cells, the boundary check stops at the first wall). BM_PlanScaleExpansions grows
// max_expansions on the 800^2 grid: expected linear in the expansions. scripts/bench fits both.
//   build-planning/bin/bench_planning --benchmark_repetitions=1
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#include "kart/planning/planner.hpp"

namespace {

using kart::CostGrid;

/// With `marks` the grid is what perception makes with the footprint-guard switch: the blur capped at 99 and
/// 100 only on the cones' own cells, which the guard checks the body against; without, the blur saturates at 100.
CostGrid blurred_track(int size, double radius_m, bool left, bool marks = false) {
  CostGrid g;
  g.rows = g.cols = size;
  g.resolution_m = 0.1;
  g.origin_x_m = 0.6 - (size / 2 + 0.5) * 0.1;
  g.origin_y_m = (size / 2 + 0.5) * 0.1;
  g.quality = kart::GridQuality::ok;
  std::vector<float> occ(static_cast<std::size_t>(size) * size, 0.f);
  const double half_width_m = 2.3, sign = left ? 1.0 : -1.0;
  const double reach_m = size * 0.1 * 0.7;
  for (double s = -reach_m; s <= reach_m * 2.0; s += 2.0) {
    double x, y, h;
    if (s <= 0.0) {
      x = s, y = 0.0, h = 0.0;
    } else {
      const double a = s / radius_m;
      x = radius_m * std::sin(a), y = sign * radius_m * (1.0 - std::cos(a)), h = sign * a;
    }
    for (double side : {1.0, -1.0}) {
      const double cx = x - side * half_width_m * std::sin(h), cy = y + side * half_width_m * std::cos(h);
      const int r = g.row_of(cx), c = g.col_of(cy);
      if (g.inside(r, c)) occ[static_cast<std::size_t>(r) * size + c] = 1.f;
    }
  }
  // Separable Gaussian, sigma 0.6 m (6 cells), kernel +-3 sigma; scaled so a lone cone peaks at 100.
  const int k = 18;
  std::vector<float> kernel(2 * k + 1);
  for (int i = -k; i <= k; ++i) kernel[i + k] = std::exp(-0.5f * float(i * i) / 36.f);
  std::vector<float> tmp(occ.size(), 0.f), out(occ.size(), 0.f);
  for (int r = 0; r < size; ++r)
    for (int c = 0; c < size; ++c) {
      float acc = 0.f;
      for (int i = -k; i <= k; ++i)
        if (c + i >= 0 && c + i < size) acc += kernel[i + k] * occ[static_cast<std::size_t>(r) * size + c + i];
      tmp[static_cast<std::size_t>(r) * size + c] = acc;
    }
  for (int r = 0; r < size; ++r)
    for (int c = 0; c < size; ++c) {
      float acc = 0.f;
      for (int i = -k; i <= k; ++i)
        if (r + i >= 0 && r + i < size) acc += kernel[i + k] * tmp[static_cast<std::size_t>(r + i) * size + c];
      out[static_cast<std::size_t>(r) * size + c] = acc;
    }
  g.cost.resize(occ.size());
  // Blurred cones 2 m apart leave a ridge of ~0.2 of the peak between them: gain 3.5 makes it a wall.
  for (std::size_t i = 0; i < out.size(); ++i) {
    const long c = std::lround(std::min(1.f, out[i] * 3.5f) * 100.f);
    g.cost[i] = static_cast<std::int8_t>(!marks ? c : occ[i] > 0.f ? 100 : std::min(99L, c));
  }
  return g;
}

// The four grids of a size, made once: Google Benchmark calls a benchmark several times while it sizes the run,
// and blurring 800^2 grids each time would cost more than the benchmark.
const std::vector<CostGrid>& track_grids(int size, bool marks) {
  static std::map<std::pair<int, bool>, std::vector<CostGrid>> cache;
  auto it = cache.find({size, marks});
  if (it == cache.end())
    it = cache
             .emplace(std::make_pair(size, marks),
                      std::vector<CostGrid>{blurred_track(size, 25.0, true, marks), blurred_track(size, 12.0, false, marks),
                                            blurred_track(size, 40.0, false, marks), blurred_track(size, 15.0, true, marks)})
             .first;
  return it->second;
}

/// The footprint guard: off (the planner's step without it, comparable with the step before the guard existed),
/// on over the saturated blur (every arc near a boundary touches), or on over perception's obstacle marks (what the
/// kart runs).
enum class Guard { off, blur, marks };

void run(benchmark::State& state, int size, int max_expansions, Guard guard = Guard::blur) {
  std::vector<CostGrid> grids = track_grids(size, guard == Guard::marks);
  kart::VehicleParams vehicle;
  kart::planning::PlannerParams params;
  params.expansion.max_expansions = std::min(max_expansions, size / 2 - 1);
  params.guard.enabled = guard != Guard::off;
  kart::planning::Planner planner(params, vehicle);
  std::int64_t stamp = 1'700'000'000'000'000'000LL;
  std::vector<double> us;
  us.reserve(1 << 20);
  std::size_t i = 0, driving = 0, guard_hits = 0;
  double steps = 0.0;
  for (auto _ : state) {
    CostGrid& g = grids[i++ % grids.size()];
    stamp += 100'000'000;
    g.stamp_ns = stamp;
    const kart::planning::VehicleStateInput vs{7.0, 0.0, stamp};
    const auto t0 = std::chrono::steady_clock::now();
    const auto& out = planner.step(g, vs, stamp + 20'000'000);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out.steering_rad);
    driving += out.stop ? 0 : 1;
    guard_hits += out.diag.guard_hit ? 1 : 0;
    steps += out.diag.expansions;
    if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  std::sort(us.begin(), us.end());
  if (!us.empty()) {
    state.counters["p50_us"] = us[us.size() / 2];
    state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
    state.counters["max_us"] = us.back();
  }
  state.counters["driving_frac"] = double(driving) / double(std::max<std::size_t>(1, i));
  state.counters["expansions"] = params.expansion.max_expansions;
  state.counters["steps"] = steps / double(std::max<std::size_t>(1, i));  // expansions actually done, mean
  state.counters["cells"] = double(size) * double(size);
  state.counters["guard_hits"] = double(guard_hits) / double(std::max<std::size_t>(1, i));
}

void BM_PlanGridSize(benchmark::State& state) { run(state, static_cast<int>(state.range(0)), 120); }
BENCHMARK(BM_PlanGridSize)->Arg(200)->Arg(400)->Arg(800)->Unit(benchmark::kMicrosecond);

void BM_PlanGridSizeNoGuard(benchmark::State& state) { run(state, static_cast<int>(state.range(0)), 120, Guard::off); }
BENCHMARK(BM_PlanGridSizeNoGuard)->Arg(200)->Arg(400)->Arg(800)->Unit(benchmark::kMicrosecond);

void BM_PlanGridSizeMarks(benchmark::State& state) { run(state, static_cast<int>(state.range(0)), 120, Guard::marks); }
BENCHMARK(BM_PlanGridSizeMarks)->Arg(200)->Arg(400)->Arg(800)->Unit(benchmark::kMicrosecond);

void BM_PlanMaxExpansions400(benchmark::State& state) { run(state, 400, static_cast<int>(state.range(0))); }
BENCHMARK(BM_PlanMaxExpansions400)->Arg(30)->Arg(60)->Arg(120)->Arg(199)->Unit(benchmark::kMicrosecond);

void BM_PlanMaxExpansions800(benchmark::State& state) { run(state, 800, static_cast<int>(state.range(0))); }
BENCHMARK(BM_PlanMaxExpansions800)->Arg(120)->Arg(240)->Arg(399)->Unit(benchmark::kMicrosecond);

void BM_PlanScaleGrid(benchmark::State& state) { run(state, static_cast<int>(state.range(0)), 45); }
BENCHMARK(BM_PlanScaleGrid)->ArgName("size")->Arg(100)->Arg(200)->Arg(400)->Arg(800)->Unit(benchmark::kMicrosecond);

void BM_PlanScaleExpansions(benchmark::State& state) { run(state, 800, static_cast<int>(state.range(0))); }
BENCHMARK(BM_PlanScaleExpansions)
    ->ArgName("max_expansions")
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(399)
    ->Unit(benchmark::kMicrosecond);

void BM_PlanScaleExpansionsNoGuard(benchmark::State& state) {
  run(state, 800, static_cast<int>(state.range(0)), Guard::off);
}
BENCHMARK(BM_PlanScaleExpansionsNoGuard)
    ->ArgName("max_expansions")
    ->Arg(25)
    ->Arg(100)
    ->Arg(399)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
