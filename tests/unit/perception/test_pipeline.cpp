// Perception pipeline on VLP-16-like synthetic clouds with known truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "kart/perception/pipeline.hpp"
#include "synthetic_scene.hpp"

namespace kart::perception {
namespace {

using synthetic::Scene;
using synthetic::SceneSpec;
using synthetic::Truth;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

const Eigen::Isometry3d kTBaseLidar = Eigen::Translation3d(0.6, 0.0, 0.75) * Eigen::Isometry3d::Identity();

PerceptionParams defaults_from_profile() {
  return load_perception_file(std::string(KART_SOURCE_DIR) + "/profiles/kart/perception.yaml");
}

PerceptionParams with_mode(Mode mode) {
  PerceptionParams p = defaults_from_profile();
  p.mode = mode;
  return p;
}

struct Metrics {
  double obstacle_precision = 0, obstacle_recall = 0, ground_precision = 0, ground_recall = 0;
  std::size_t obstacles = 0, grounds = 0;
};

// Over the points inside the grid's footprint; cone returns below the don't-care height are left out.
Metrics evaluate(const Scene& scene, const Pipeline& pipe, double half_extent_m) {
  const auto& labels = pipe.labels();
  EXPECT_EQ(labels.size(), scene.cloud_lidar.points.size());
  std::size_t tp_o = 0, fp_o = 0, fn_o = 0, tp_g = 0, fp_g = 0, fn_g = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const auto& q = scene.cloud_lidar.points[i];
    if (std::abs(q.x) > half_extent_m || std::abs(q.y) > half_extent_m) continue;
    const Truth t = scene.truth[i];
    if (t == Truth::cone_base || t == Truth::surround) continue;
    const bool pred_o = labels[i] == PointLabel::obstacle, pred_g = labels[i] == PointLabel::ground;
    const bool true_o = t == Truth::cone;
    if (true_o) {
      tp_o += pred_o;
      fn_o += !pred_o;
      fp_g += pred_g;
    } else {
      tp_g += pred_g;
      fn_g += !pred_g;
      fp_o += pred_o;
    }
  }
  Metrics m;
  m.obstacles = tp_o + fn_o;
  m.grounds = tp_g + fn_g;
  m.obstacle_precision = tp_o + fp_o ? double(tp_o) / double(tp_o + fp_o) : 0.0;
  m.obstacle_recall = tp_o + fn_o ? double(tp_o) / double(tp_o + fn_o) : 0.0;
  m.ground_precision = tp_g + fp_g ? double(tp_g) / double(tp_g + fp_g) : 0.0;
  m.ground_recall = tp_g + fn_g ? double(tp_g) / double(tp_g + fn_g) : 0.0;
  return m;
}

SceneSpec kart_straight(std::uint64_t seed) {
  SceneSpec s;
  s.cones = synthetic::straight_track(6.0, 2.0, -9.0, 11.0, false);
  s.seed = seed;
  return s;
}

// Max cost within +-half_band_m laterally of (x, y).
int max_cost_near(const CostGrid& g, double x, double y, double half_band_m) {
  const int row = g.row_of(x);
  int best = -1;
  for (double dy = -half_band_m; dy <= half_band_m + 1e-9; dy += g.resolution_m) {
    const int col = g.col_of(y + dy);
    if (g.inside(row, col)) best = std::max(best, static_cast<int>(g.at(row, col)));
  }
  return best;
}

// The wall along each edge: every point of the segments joining consecutive cones of a side that the LiDAR saw
// (>= 2 returns; cones under the lowest beam next to the kart are not seen) has cost >= 90 within 0.3 m.
// Returns the number of segments checked.
int expect_continuous_walls(const CostGrid& g, const std::vector<synthetic::Cone>& cones, const std::vector<int>& hits,
                            const std::string& what) {
  int segments = 0;
  for (double side : {1.0, -1.0}) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < cones.size(); ++i)
      if (cones[i].y_m * side > 0 && hits[i] >= 2 && std::abs(cones[i].x_m - 0.6) < 9.5 && std::abs(cones[i].y_m) < 9.5)
        idx.push_back(i);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return cones[a].x_m < cones[b].x_m; });
    for (std::size_t k = 1; k < idx.size(); ++k) {
      const auto& a = cones[idx[k - 1]];
      const auto& b = cones[idx[k]];
      const double len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
      if (len > 8.0) continue;  // a cone missing in between (occluded): not a wall the LiDAR could see
      ++segments;
      int least = 100;
      double at = 0;
      for (double t = 0; t <= 1.0; t += 0.05 / len) {
        const int c = max_cost_near(g, a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m), 0.3);
        if (c < least) {
          least = c;
          at = t;
        }
      }
      EXPECT_GE(least, 90) << what << ": wall gap between cones (" << a.x_m << ", " << a.y_m << ") and (" << b.x_m
                           << ", " << b.y_m << ") at t " << at;
    }
  }
  return segments;
}

// The valley bottom in the row holding x, searched between y_lo and y_hi: the middle of the lowest-cost run.
double valley_y(const CostGrid& g, double x, double y_lo, double y_hi) {
  const int row = g.row_of(x);
  const int c0 = g.col_of(y_hi), c1 = g.col_of(y_lo);  // columns grow to the right (-y)
  int least = std::numeric_limits<int>::max();
  for (int c = c0; c <= c1; ++c) least = std::min(least, static_cast<int>(g.at(row, c)));
  // Middle of the run of least cost closest to the middle of the window.
  double best_y = 0, best_dist = 1e9;
  for (int c = c0; c <= c1; ++c) {
    if (g.at(row, c) != least) continue;
    int e = c;
    while (e + 1 <= c1 && g.at(row, e + 1) == least) ++e;
    const double y = 0.5 * (g.cell_y_m(c) + g.cell_y_m(e));
    const double dist = std::abs(y - 0.5 * (y_lo + y_hi));
    if (dist < best_dist) {
      best_dist = dist;
      best_y = y;
    }
    c = e;
  }
  return best_y;
}

class GroundSegmentation : public ::testing::TestWithParam<std::tuple<Mode, double, double, bool>> {};

TEST_P(GroundSegmentation, PrecisionAndRecallAtLeast98Percent) {
  const auto [mode, slope_deg, slope_dir_deg, fs] = GetParam();
  Pipeline pipe(with_mode(mode), kTBaseLidar);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SceneSpec s;
    s.cones = fs ? synthetic::straight_track(3.0, 5.0, -9.0, 11.0, true) : synthetic::straight_track(6.0, 2.0, -9.0, 11.0, false);
    s.slope_rad = slope_deg * kDeg;
    s.slope_direction_rad = slope_dir_deg * kDeg;
    s.seed = seed;
    const Scene scene = synthetic::render(s);
    ASSERT_GT(scene.cloud_lidar.points.size(), 25000u);
    CostGrid grid;
    FrameStats stats;
    ASSERT_TRUE(pipe.process(scene.cloud_lidar, grid, stats)) << stats.reason;
    const Metrics m = evaluate(scene, pipe, 10.0);
    SCOPED_TRACE("mode " + std::string(to_string(mode)) + " slope " + std::to_string(slope_deg) + " seed " +
                 std::to_string(seed) + " obstacles " + std::to_string(m.obstacles) + " ground " +
                 std::to_string(m.grounds));
    EXPECT_GT(m.obstacles, fs ? 60u : 300u);
    EXPECT_GE(m.obstacle_precision, 0.98);
    EXPECT_GE(m.obstacle_recall, 0.98);
    EXPECT_GE(m.ground_precision, 0.98);
    EXPECT_GE(m.ground_recall, 0.98);
    // The plane: the LiDAR 0.75 m above it (measured vertically in base, so along the normal on a slope).
    EXPECT_NEAR(stats.lidar_height_m, 0.75 * std::cos(slope_deg * kDeg) - 0.6 * std::sin(slope_deg * kDeg) *
                                                                              std::cos(slope_dir_deg * kDeg),
                0.02);
    EXPECT_NEAR(stats.plane_tilt_rad, slope_deg * kDeg, 0.3 * kDeg);
  }
}

INSTANTIATE_TEST_SUITE_P(
    FlatAndSloped, GroundSegmentation,
    ::testing::Values(std::make_tuple(Mode::fast, 0.0, 0.0, false), std::make_tuple(Mode::paper, 0.0, 0.0, false),
                      std::make_tuple(Mode::fast, 4.0, 0.0, false), std::make_tuple(Mode::paper, 4.0, 0.0, false),
                      std::make_tuple(Mode::fast, 3.0, 120.0, false), std::make_tuple(Mode::paper, 3.0, 120.0, false),
                      std::make_tuple(Mode::fast, 3.0, 45.0, true), std::make_tuple(Mode::paper, 3.0, 45.0, true)));

TEST(PerceptionGrid, LidarSitsAtTheCentreCellAndStampsCarryThrough) {
  Pipeline pipe(PerceptionParams{}, kTBaseLidar);
  const Scene scene = synthetic::render(kart_straight(7));
  CostGrid grid;
  FrameStats stats;
  ASSERT_TRUE(pipe.process(scene.cloud_lidar, grid, stats));
  EXPECT_EQ(grid.rows, 200);
  EXPECT_EQ(grid.cols, 200);
  EXPECT_EQ(grid.row_of(0.6), grid.rows / 2);
  EXPECT_EQ(grid.col_of(0.0), grid.cols / 2);
  EXPECT_NEAR(grid.cell_x_m(grid.rows / 2), 0.6, 1e-9);
  EXPECT_NEAR(grid.cell_y_m(grid.cols / 2), 0.0, 1e-9);
  EXPECT_EQ(grid.stamp_ns, scene.cloud_lidar.stamp_ns);
  EXPECT_EQ(grid.seq, scene.cloud_lidar.seq);
  EXPECT_EQ(grid.quality, GridQuality::ok);
  EXPECT_GT(stats.total_ns, 0);
  EXPECT_EQ(stats.total_ns >= stats.crop_ns + stats.ground_ns + stats.flatten_ns + stats.blur_ns, true);
  for (const auto& q : pipe.non_ground_base().points) EXPECT_GT(q.z, 0.04f);
  EXPECT_EQ(pipe.non_ground_base().points.size(), stats.obstacle_points);
  EXPECT_EQ(pipe.non_ground_base().frame_id, "base");
}

TEST(PerceptionGrid, EveryConeInRangeAppears) {
  for (Mode mode : {Mode::fast, Mode::paper}) {
    Pipeline pipe(with_mode(mode), kTBaseLidar);
    SceneSpec s = kart_straight(11);
    // Add cones off the track at assorted ranges and bearings.
    for (int k = 0; k < 12; ++k) s.cones.push_back({0.6 + 8.5 * std::cos(0.5 * k + 0.3), 8.5 * std::sin(0.5 * k + 0.3)});
    const Scene scene = synthetic::render(s);
    CostGrid grid;
    FrameStats stats;
    ASSERT_TRUE(pipe.process(scene.cloud_lidar, grid, stats));
    int checked = 0;
    for (std::size_t c = 0; c < s.cones.size(); ++c) {
      const auto& cone = s.cones[c];
      if (std::abs(cone.x_m - 0.6) > 9.7 || std::abs(cone.y_m) > 9.7 || scene.hits_per_cone[c] < 2) continue;
      ++checked;
      // An occupied cell within the cone's footprint, and lethal cost at the cone.
      bool occupied = false;
      for (int dr = -3; dr <= 3; ++dr)
        for (int dc = -3; dc <= 3; ++dc) {
          const int r = grid.row_of(cone.x_m) + dr, col = grid.col_of(cone.y_m) + dc;
          if (grid.inside(r, col)) occupied |= pipe.occupancy()[static_cast<std::size_t>(r) * grid.cols + col] != 0;
        }
      EXPECT_TRUE(occupied) << "cone " << c << " at " << cone.x_m << ", " << cone.y_m;
      EXPECT_GE(max_cost_near(grid, cone.x_m, cone.y_m, 0.2), 95) << "cone " << c;
    }
    EXPECT_GT(checked, 25);
  }
}

TEST(PerceptionGrid, DefaultConfigJoinsConesTwoMetresApartIntoAContinuousWall) {
  Pipeline pipe(defaults_from_profile(), kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Scene scene = synthetic::render(kart_straight(seed));
    ASSERT_TRUE(pipe.process(scene.cloud_lidar, grid, stats));
    EXPECT_GE(expect_continuous_walls(grid, kart_straight(seed).cones, scene.hits_per_cone, "kart"), 14);
  }
  // And the middle of the track stays well below the walls.
  for (double x = 0.6 - 8.0; x <= 0.6 + 8.0; x += 0.1) EXPECT_LE(grid.at(grid.row_of(x), grid.col_of(0.0)), 60) << x;
}

TEST(ObstacleMarks, OnlyTheConesAndTheLineJoiningThemAre100AndTheWallAroundStays) {
  // Cones 2 m apart on both sides of a 6 m track: their blur saturates over a band about 1.3 m wide along each
  // boundary. With the footprint guard's marks only a cone's own cells and the line joining two cones of one
  // boundary are 100 (what the body must not touch or cross); the rest of the wall stays, at 99 at most.
  const auto grid_with = [](bool marks, CostGrid& grid) {
    PerceptionParams params = defaults_from_profile();
    if (!marks)
      params.apply(method::parse("paper", "fast-ground,tuned-blur,cone-normalise,cone-links,valley,blind-zone-memory"));
    Pipeline pipe(params, kTBaseLidar);
    FrameStats stats;
    for (std::uint64_t seed = 1; seed <= 3; ++seed)
      ASSERT_TRUE(pipe.process(synthetic::render(kart_straight(seed)).cloud_lidar, grid, stats)) << stats.reason;
  };
  CostGrid marked, unmarked;
  grid_with(true, marked);
  grid_with(false, unmarked);
  const std::vector<synthetic::Cone> cones = kart_straight(1).cones;
  int gaps = 0;
  for (const synthetic::Cone& a : cones)
    for (const synthetic::Cone& b : cones) {
    // Neighbours on one side, well in view.
    if (a.y_m != b.y_m || std::abs(b.x_m - a.x_m - 2.0) > 1e-6 || a.x_m < 2.0 || b.x_m > 10.0) continue;
    const double x = 0.5 * (a.x_m + b.x_m), side = a.y_m > 0.0 ? 1.0 : -1.0;
    SCOPED_TRACE("gap at x " + std::to_string(x) + ", y " + std::to_string(a.y_m));
    ++gaps;
    EXPECT_EQ(max_cost_near(marked, x, a.y_m, 0.2), 100) << "no boundary line between the two cones";
    EXPECT_GE(marked.at(marked.row_of(x), marked.col_of(a.y_m - side * 0.4)), 80) << "the wall went with the cap";
    int marked_inside = 0, unmarked_inside = 0;
    for (double y = -2.6; y <= 2.6 + 1e-9; y += 0.1) {
      marked_inside += marked.at(marked.row_of(x), marked.col_of(y)) == 100;
      unmarked_inside += unmarked.at(unmarked.row_of(x), unmarked.col_of(y)) == 100;
    }
    EXPECT_EQ(marked_inside, 0) << "cells at 100 more than 0.4 m inside the boundary";
    EXPECT_GT(unmarked_inside, 0) << "without the marks the blur saturates inside the boundary (their reason)";
    }
  EXPECT_GE(gaps, 6);
}

struct ValleyCase {
  const char* name;
  double radius_m;  // 0: straight
  Mode mode;
};

class CostValley : public ::testing::TestWithParam<ValleyCase> {};

TEST_P(CostValley, MinimumWithinThirtyCentimetresOfTheCentreline) {
  const ValleyCase vc = GetParam();
  Pipeline pipe(with_mode(vc.mode), kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  const double w = 6.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SceneSpec s;
    s.cones = vc.radius_m == 0.0 ? synthetic::straight_track(w, 2.0, -9.0, 11.0, false)
                                 : synthetic::arc_track(vc.radius_m, w, 2.0, -8.0, 16.0, false);
    s.seed = seed;
    ASSERT_TRUE(pipe.process(synthetic::render(s).cloud_lidar, grid, stats)) << stats.reason;
  }
  for (double x = 0.6 + 1.0; x <= 0.6 + 6.0; x += 0.5) {
    const double yc = vc.radius_m == 0.0 ? 0.0 : synthetic::arc_centre_y(vc.radius_m, x);
    const double y = valley_y(grid, x, yc - w / 2 + 0.6, yc + w / 2 - 0.6);
    EXPECT_NEAR(y, yc, 0.3) << vc.name << " x " << x;
  }
}

INSTANTIATE_TEST_SUITE_P(StraightAndCurved, CostValley,
                         ::testing::Values(ValleyCase{"straight", 0.0, Mode::fast},
                                           ValleyCase{"straight_paper", 0.0, Mode::paper},
                                           ValleyCase{"left_r15", 15.0, Mode::fast},
                                           ValleyCase{"right_r12", -12.0, Mode::fast},
                                           ValleyCase{"left_r15_paper", 15.0, Mode::paper}),
                         [](const auto& test_info) { return std::string(test_info.param.name); });

struct TrackCase {
  const char* name;
  double width_m, spacing_m;
  bool fs;
};

class AutoTunedBlur : public ::testing::TestWithParam<TrackCase> {};

TEST_P(AutoTunedBlur, EstimatesTheTrackAndGivesWallsAndACentredValley) {
  const TrackCase tc = GetParam();
  Pipeline pipe(defaults_from_profile(), kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  SceneSpec s;
  // Cones at -7.5, -2.5, 2.5, 7.5 m for FS: four per side in view (one next to the kart would be under the beams).
  s.cones = synthetic::straight_track(tc.width_m, tc.spacing_m, tc.fs ? -7.5 : -9.0, 11.0, tc.fs);
  Scene scene;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    s.seed = seed;
    scene = synthetic::render(s);
    ASSERT_TRUE(pipe.process(scene.cloud_lidar, grid, stats)) << stats.reason;
  }
  EXPECT_NEAR(stats.track_width_m, tc.width_m, 0.15 * tc.width_m);
  EXPECT_NEAR(stats.cone_spacing_m, tc.spacing_m, 0.15 * tc.spacing_m);
  EXPECT_GE(stats.sigma_along_m, tc.spacing_m / 2.5 - 0.05);
  EXPECT_LE(stats.sigma_across_m, tc.width_m / 4.0);
  EXPECT_GE(expect_continuous_walls(grid, s.cones, scene.hits_per_cone, tc.name), tc.fs ? 6 : 16);
  for (double x = 0.6 + 1.0; x <= 0.6 + 6.0; x += 0.5) {
    const double y = valley_y(grid, x, -tc.width_m / 2 + 0.4, tc.width_m / 2 - 0.4);
    EXPECT_NEAR(y, 0.0, 0.3) << tc.name << " x " << x;
    EXPECT_LT(grid.at(grid.row_of(x), grid.col_of(y)), 80) << tc.name << " x " << x;
  }
}

INSTANTIATE_TEST_SUITE_P(FormulaStudentAndKart, AutoTunedBlur,
                         ::testing::Values(TrackCase{"fs_3m_5m", 3.0, 5.0, true},
                                           TrackCase{"kart_6m_2m", 6.0, 2.0, false}),
                         [](const auto& test_info) { return std::string(test_info.param.name); });

TEST(AutoTunedBlur, MeasuresTheConeSpacingAtAHairpinAhead) {
  // The kart on the right leg of the built-in track's hairpin (5.8 m wide, centre radius 6 m), cones 2 m apart:
  // the far wall runs across the grid, so a spacing taken between the cones "left" and "right" of a running
  // centre in forward order mixed its cones with the inner edge's and came out 3-5 m, and the blur along the rows
  // grew with it until it closed the way round the hairpin.
  const double w = 5.8, spacing = 2.0, cx = 4.0, cy = 6.0;
  SceneSpec s;
  for (double x = -9.0; x < cx; x += spacing) {
    s.cones.push_back(synthetic::Cone{x, -w / 2});           // outer edge of the kart's leg
    s.cones.push_back(synthetic::Cone{x, w / 2});            // inner edge (the island between the legs)
    s.cones.push_back(synthetic::Cone{x, 2.0 * cy - w / 2});  // the island's other side, along the return leg
  }
  for (double r : {cy - w / 2, cy + w / 2}) {  // round the hairpin: inner and outer edge
    const int n = static_cast<int>(std::round(3.14159265358979 * r / spacing));
    for (int k = 0; k <= n; ++k) {
      const double a = -1.5707963267949 + 3.14159265358979 * k / n;
      s.cones.push_back(synthetic::Cone{cx + r * std::cos(a), cy + r * std::sin(a)});
    }
  }
  Pipeline pipe(defaults_from_profile(), kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    s.seed = seed;
    ASSERT_TRUE(pipe.process(synthetic::render(s).cloud_lidar, grid, stats)) << stats.reason;
  }
  EXPECT_NEAR(stats.cone_spacing_m, spacing, 0.15 * spacing);
  EXPECT_LT(stats.sigma_along_m, 1.2);
}

TEST(AutoTunedBlur, FixedPaperBlurLeavesGapsOnAFormulaStudentTrack) {
  // The reason for tuning: the paper's fixed blur, fine for cones 2 m apart, leaves the 5 m gaps of an FS track open.
  Pipeline pipe(with_mode(Mode::paper), kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  SceneSpec s;
  s.cones = synthetic::straight_track(3.0, 5.0, -9.0, 11.0, true);
  ASSERT_TRUE(pipe.process(synthetic::render(s).cloud_lidar, grid, stats));
  int least = 100;
  for (double x = 0.6 + 1.0; x <= 0.6 + 7.0; x += 0.1) least = std::min(least, max_cost_near(grid, x, 1.5, 0.3));
  EXPECT_LT(least, 90);
}

TEST(ConeLinks, AWallAcrossTheRowsIsClosedAndTheTrackStaysOpen) {
  // The outer wall of a corner ahead runs across the grid's rows, where the blur is narrowest: cones 3 m apart in a
  // line 8 m ahead, from 4.5 m left to 4.5 m right, beyond the end of the two side walls of a 6 m track. Linking
  // closes the line's gaps; it never joins the two side walls (6 m apart, more than the width limit), so the track
  // between them stays open.
  for (bool link : {false, true}) {
    PerceptionParams params = defaults_from_profile();
    params.blur.link_cones = link;
    Pipeline pipe(params, kTBaseLidar);
    CostGrid grid;
    FrameStats stats;
    SceneSpec s;
    s.cones = synthetic::straight_track(6.0, 3.0, -6.0, 4.0, false);
    for (double y = -4.5; y <= 4.6; y += 3.0) s.cones.push_back(synthetic::Cone{8.6, y});
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      s.seed = seed;
      ASSERT_TRUE(pipe.process(synthetic::render(s).cloud_lidar, grid, stats)) << stats.reason;
    }
    int least_on_line = 100;
    double least_y = 0.0;
    for (double y = -4.0; y <= 4.0; y += 0.1) {
      const int c = max_cost_near(grid, 8.6, y, 0.2);
      if (c < least_on_line) least_on_line = c, least_y = y;
    }
    int most_on_centreline = 0;
    for (double x = 0.6 + 1.0; x <= 6.0; x += 0.1)
      most_on_centreline = std::max(most_on_centreline, static_cast<int>(grid.at(grid.row_of(x), grid.col_of(0.0))));
    if (link) {
      EXPECT_GE(stats.cone_links, 3);
      EXPECT_GE(least_on_line, 80) << "a gap in the wall across the rows stays open at y " << least_y << " ("
                                   << stats.cone_links << " links, width " << stats.track_width_m << " m)";
      EXPECT_LE(most_on_centreline, 40) << "a link joined the two side walls across the track";
    } else {
      EXPECT_EQ(stats.cone_links, 0);
      EXPECT_LT(least_on_line, 60) << "without links the gaps should be open (the reason for linking)";
    }
  }
}

// The grid of a still scene of cones after three frames (noise seeds 1-3), with the boundary-pair links or without
// them (link_pair_max_m 0); false, with a failure recorded, when a frame is refused.
bool grid_of_cones(const std::vector<synthetic::Cone>& cones, bool pair_links, CostGrid& grid, FrameStats& stats) {
  PerceptionParams params = defaults_from_profile();
  if (!pair_links) params.blur.link_pair_max_m = 0.0;
  Pipeline pipe(params, kTBaseLidar);
  SceneSpec s;
  s.cones = cones;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    s.seed = seed;
    if (!pipe.process(synthetic::render(s).cloud_lidar, grid, stats)) {
      ADD_FAILURE() << "frame " << seed << " refused: " << stats.reason;
      return false;
    }
  }
  return true;
}

TEST(ConeLinks, BoundariesFiveMetresApartAreClosedAndNeverJoinedAcross) {
  // A 5 m wide track with cones 5 m apart along each boundary (the largest Formula Student spacing), in step or
  // staggered by half the spacing, running across the grid's rows (the track after a corner ahead), where the
  // blur is narrowest across a boundary. The mutual-nearest rule cannot link them (its links are shorter than
  // 4 m); the boundary-pair rule does, and adds nothing between the two sides.
  // (At this spacing the blur along the rows is over 2 m wide, so the two boundaries' own blobs fill the middle of
  // a corridor that runs across the rows next to each cone: that is the blur's doing, the same with or without the
  // links, and the reason for comparing the corridor with the links against the corridor without them.)
  for (double stagger : {0.0, 2.5}) {
    SCOPED_TRACE("stagger " + std::to_string(stagger));
    std::vector<int> corridor[2];
    int least_on_near[2] = {100, 100};
    std::vector<synthetic::Cone> cones;
    for (double y = -10.0; y <= 10.01; y += 5.0) {
      cones.push_back(synthetic::fs_cone(6.5, y));
      cones.push_back(synthetic::fs_cone(11.5, y + stagger));
    }
    for (bool pairs : {false, true}) {
      CostGrid grid;
      FrameStats stats;
      ASSERT_TRUE(grid_of_cones(cones, pairs, grid, stats));
      for (double y = -5.0; y <= 5.0; y += 0.1) {
        least_on_near[pairs] = std::min(least_on_near[pairs], max_cost_near(grid, 6.5, y, 0.2));
        corridor[pairs].push_back(grid.at(grid.row_of(9.0), grid.col_of(y)));
      }
      if (pairs) {
        EXPECT_GE(stats.cone_links, 4);
      }
    }
    EXPECT_LT(least_on_near[0], 60) << "without the pair rule the 5 m gaps stay open (the reason for it)";
    EXPECT_GE(least_on_near[1], 80) << "the pair rule leaves a gap in the near boundary";
    for (std::size_t k = 0; k < corridor[0].size(); ++k)
      EXPECT_LE(corridor[1][k], corridor[0][k] + 1) << "a link across the track at y " << -5.0 + 0.1 * k;
  }
}

TEST(ConeLinks, TheLastConesOfTheTwoBoundariesInViewAreNotJoinedAcross) {
  // The far end of a 3.5 m Formula Student corridor: cones 4.5 m apart, the right boundary one stagger (3 m)
  // further than the left. The left boundary's last cone sees its predecessor behind it and the right boundary's
  // last cone ahead across the track, 130 deg apart: a boundary pair by angle. The right boundary's last cone has
  // no pair of its own, so before it kept a single picker the link across closed the corridor's end (a dead end
  // the planner stopped for on every other corner of such a track). Each boundary's own gaps stay closed.
  const double half = 1.75;
  std::vector<int> across[2];
  int least_left = 100, least_right = 100;
  std::vector<synthetic::Cone> cones;
  for (double x : {1.0, 5.5, 10.0}) cones.push_back(synthetic::fs_cone(x, half));
  for (double x : {4.0, 8.5, 13.0}) cones.push_back(synthetic::fs_cone(x, -half));
  for (bool pairs : {false, true}) {
    CostGrid grid;
    FrameStats stats;
    ASSERT_TRUE(grid_of_cones(cones, pairs, grid, stats));
    // The middle third of the segment from the left's last cone (10, 1.75) to the right's (13, -1.75).
    for (double t = 1.0 / 3.0; t <= 2.0 / 3.0 + 1e-9; t += 1.0 / 30.0)
      across[pairs].push_back(grid.at(grid.row_of(10.0 + 3.0 * t), grid.col_of(half - 2.0 * half * t)));
    if (pairs) {
      for (double x = 5.5; x <= 10.0; x += 0.1) least_left = std::min(least_left, max_cost_near(grid, x, half, 0.2));
      for (double x = 8.5; x <= 13.0; x += 0.1)
        least_right = std::min(least_right, max_cost_near(grid, x, -half, 0.2));
    }
  }
  for (std::size_t k = 0; k < across[0].size(); ++k)
    EXPECT_LE(across[1][k], across[0][k] + 1) << "a link joins the two boundaries' last cones, point " << k;
  EXPECT_GE(least_left, 80) << "the left boundary's last gap is open";
  EXPECT_GE(least_right, 80) << "the right boundary's last gap is open";
}

TEST(ConeLinks, AtABendABoundaryConeIsNotTakenFromItsNeighbourByAStraighterLineAcrossTheTrack) {
  // The bend of the shared layout `thin` where the kart left the track, as the kart saw it 20 m after its start:
  // the left boundary A (5.3, 1.0), B (8.7, -1.2), C (12.6, 0.2) turns by 53 degrees at B, so B's own neighbours
  // lie 128 degrees apart as seen from it, while the right cone R (4.8, -3.4) lies 169 degrees from C: the
  // straightest line through B runs across the track. B picked C and R, A picked B, R picked its own neighbours,
  // and the left boundary had a 4.05 m gap between A and B that the planned path went through.
  const std::vector<synthetic::Cone> cones = {
      synthetic::fs_cone(1.3, 2.4),  synthetic::fs_cone(5.3, 1.0),  synthetic::fs_cone(8.7, -1.2),
      synthetic::fs_cone(12.6, 0.2), synthetic::fs_cone(0.8, -1.9), synthetic::fs_cone(4.8, -3.4),
      synthetic::fs_cone(7.9, -6.2), synthetic::fs_cone(11.1, -6.8)};
  int least_ab = 100;
  std::vector<int> across[2];
  for (bool pairs : {false, true}) {
    CostGrid grid;
    FrameStats stats;
    ASSERT_TRUE(grid_of_cones(cones, pairs, grid, stats));
    // The middle third of A-B, and of B-R (across the track).
    for (double t = 1.0 / 3.0; t <= 2.0 / 3.0 + 1e-9; t += 1.0 / 30.0) {
      if (pairs) least_ab = std::min(least_ab, max_cost_near(grid, 5.3 + 3.4 * t, 1.0 - 2.2 * t, 0.2));
      across[pairs].push_back(grid.at(grid.row_of(8.7 - 3.9 * t), grid.col_of(-1.2 - 2.2 * t)));
    }
  }
  EXPECT_GE(least_ab, 80) << "the left boundary's gap between A and B is open";
  for (std::size_t k = 0; k < across[0].size(); ++k)
    EXPECT_LE(across[1][k], across[0][k] + 1) << "a link joins B to the right boundary, point " << k;
}

// --- blind-zone memory ---

// A kart braking to a stop before a wall of Formula Student cones (0.325 m) 0.8 m apart across a 5 m corridor: the
// wall's cells at the last frame, with and without the memory. `v0` m/s down to 0 at 5 m/s2, one cloud per 0.1 s,
// then `standing` more frames at rest. Returns the cells of the wall's middle occupied at the end, and the least
// cost along it.
struct WallRun {
  int wall_cells = 0;
  int least_cost_on_wall = 100;
  FrameStats last;
  std::size_t remembered = 0;
};
WallRun approach_wall(bool memory, bool odometry_known, int standing) {
  PerceptionParams params = defaults_from_profile();
  params.memory.enabled = memory;
  // The memory alone: the boundary-pair links would also close the wall's middle between its outer cones, which
  // stay in view (their own test is in ConeLinks).
  params.blur.link_pair_max_m = 0.0;
  Pipeline pipe(params, kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  const double stop_at_m = 2.0;  // the wall's distance from the base at rest: 1.4 m from the LiDAR
  double v = 3.0, ahead = stop_at_m + v * v / (2 * 5.0);
  std::uint32_t seq = 0;
  for (int frame = 0; v > 0.0 || frame < standing + 100; ++frame) {
    const double v_next = std::max(0.0, v - 0.5);
    const double ds = v > 0.0 ? 0.5 * (v + v_next) * 0.1 : 0.0;
    ahead -= ds;
    v = v_next;
    SceneSpec s;
    s.seed = 100 + seq;
    for (double x = -6.0; x <= ahead + 1e-9; x += 2.0) {
      s.cones.push_back(synthetic::fs_cone(x, 2.5));
      s.cones.push_back(synthetic::fs_cone(x, -2.5));
    }
    for (double y = -2.0; y <= 2.01; y += 0.8) s.cones.push_back(synthetic::fs_cone(ahead, y));
    PointCloud cloud = synthetic::render(s).cloud_lidar;
    cloud.seq = ++seq;
    Odometry odo;
    odo.known = odometry_known;
    odo.speed_mps = v;
    pipe.process(cloud, odo, grid, stats);
    if (v <= 0.0 && --standing < 0) break;
  }
  WallRun r;
  r.last = stats;
  r.remembered = pipe.remembered().size();
  const auto& occ = pipe.occupancy();
  // The middle of the wall: its cones there are 1.5 m from the LiDAR, under every beam (those at +-1.2 m are seen).
  for (double y = -0.8; y <= 0.8001; y += 0.1) {
    for (double x = stop_at_m - 0.2; x <= stop_at_m + 0.2; x += 0.1)
      r.wall_cells += occ[static_cast<std::size_t>(grid.row_of(x)) * grid.cols + grid.col_of(y)] != 0;
    r.least_cost_on_wall = std::min(r.least_cost_on_wall, max_cost_near(grid, stop_at_m, y, 0.3));
  }
  return r;
}

TEST(BlindZoneMemory, AWallUnderTheBeamsStaysInTheGrid) {
  // Without the memory the wall 1.4 m from the LiDAR is under every beam: gone from the grid (why the memory exists).
  const WallRun off = approach_wall(false, true, 0);
  EXPECT_EQ(off.wall_cells, 0);
  EXPECT_LT(off.least_cost_on_wall, 80);
  // With it, carried by the odometry, the wall is still closed, and stays so while the kart stands before it.
  const WallRun on = approach_wall(true, true, 0);
  EXPECT_GE(on.wall_cells, 4);
  EXPECT_GE(on.least_cost_on_wall, 80);
  EXPECT_GT(on.last.remembered_cells, 0u);
  EXPECT_NEAR(on.last.memory_radius_m, (0.75 - 0.3) / std::tan(15.0 * kDeg) + 0.3, 0.05);
  const WallRun stood = approach_wall(true, true, 30);
  EXPECT_GE(stood.wall_cells, on.wall_cells);
  EXPECT_GE(stood.least_cost_on_wall, 80);
  // Without odometry nothing can be carried: the memory starts afresh every frame.
  const WallRun blind = approach_wall(true, false, 0);
  EXPECT_EQ(blind.wall_cells, 0);
  EXPECT_EQ(blind.last.remembered_cells, 0u);
}

TEST(BlindZoneMemory, KeepsNothingOutsideTheZoneAndForgetsAfterAGap) {
  PerceptionParams params = defaults_from_profile();
  params.memory.keep_revolutions = 0;  // the blind zone alone (LocalMap tests the rest of the grid)
  Pipeline pipe(params, kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  Odometry creep;  // 5 m/s: 0.5 m per 0.1 s revolution
  creep.known = true;
  creep.speed_mps = 5.0;
  // Two cones: one that will be under the beams (1.3 m from the LiDAR), one well in view (3.5 m).
  SceneSpec with;
  with.cones = {synthetic::fs_cone(0.6 + 1.8, 0.0), synthetic::fs_cone(0.6 + 3.5, 1.0)};
  PointCloud cloud = synthetic::render(with).cloud_lidar;
  cloud.seq = 1;
  ASSERT_TRUE(pipe.process(cloud, creep, grid, stats)) << stats.reason;
  const auto occupied_near = [&](double x, double y) {
    int n = 0;
    for (double dx = -0.2; dx <= 0.2001; dx += 0.1)
      for (double dy = -0.2; dy <= 0.2001; dy += 0.1)
        n += pipe.occupancy()[static_cast<std::size_t>(grid.row_of(x + dx)) * grid.cols + grid.col_of(y + dy)];
    return n;
  };
  ASSERT_GT(occupied_near(0.6 + 1.8, 0.0), 0) << "the near cone is seen at 1.8 m";
  ASSERT_GT(occupied_near(0.6 + 3.5, 1.0), 0);
  // The kart creeps 0.5 m closer and both cones are taken away: the near one, now 1.3 m off and under the beams,
  // is kept where the odometry puts it; the far one, in view, is gone as the scan says.
  SceneSpec without;
  cloud = synthetic::render(without).cloud_lidar;
  cloud.seq = 2;
  pipe.process(cloud, creep, grid, stats);
  EXPECT_GT(occupied_near(0.6 + 1.3, 0.0), 0);
  EXPECT_EQ(occupied_near(0.6 + 1.8, 0.0), 0) << "kept where it was, not where the kart's motion put it";
  EXPECT_EQ(occupied_near(0.6 + 3.0, 1.0), 0) << "the memory kept a cone the scan sees gone";
  EXPECT_GT(stats.remembered_cells, 0u);
  // A gap of more than max_gap_revolutions clouds: nothing is carried across it.
  cloud.seq = 2 + static_cast<std::uint32_t>(params.memory.max_gap_revolutions) + 1;
  creep.speed_mps = 0.0;
  pipe.process(cloud, creep, grid, stats);
  EXPECT_TRUE(stats.memory_reset);
  EXPECT_EQ(stats.remembered_cells, 0u);
  EXPECT_EQ(occupied_near(0.6 + 1.3, 0.0), 0);
}

// --- local map ---

// A cone in view for the first `sightings` revolutions, then out of view (never in the blind zone), while the kart
// turns left at 4 m/s, 0.16 rad/s (a 25 m radius: 0.4 m and 0.016 rad per revolution). Checks that the local map
// holds it where it is for `kept` revolutions after it was last seen, and not after.
void expect_cone_kept(int sightings, int kept, const PerceptionParams& params) {
  Pipeline pipe(params, kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  Odometry odo;
  odo.known = true;
  odo.speed_mps = 4.0;
  odo.yaw_rate_radps = 0.16;
  const Eigen::Vector2d cone(0.6 + 10.0, 1.0);
  // Where the cone is in the base frame after t seconds on the arc (the exact motion, not the pipeline's steps).
  const auto cone_after = [&](double t) {
    const double R = odo.speed_mps / odo.yaw_rate_radps, th = odo.yaw_rate_radps * t;
    const Eigen::Vector2d base(R * std::sin(th), R * (1.0 - std::cos(th)));
    const Eigen::Vector2d d = cone - base;
    return Eigen::Vector2d(std::cos(th) * d.x() + std::sin(th) * d.y(), -std::sin(th) * d.x() + std::cos(th) * d.y());
  };
  const auto occupied_near = [&](Eigen::Vector2d p) {
    int n = 0;
    for (double dx = -0.2; dx <= 0.2001; dx += 0.1)
      for (double dy = -0.2; dy <= 0.2001; dy += 0.1) {
        const int r = grid.row_of(p.x() + dx), c = grid.col_of(p.y() + dy);
        if (grid.inside(r, c)) n += pipe.occupancy()[static_cast<std::size_t>(r) * grid.cols + c];
      }
    return n;
  };
  for (std::uint32_t seq = 1; seq <= static_cast<std::uint32_t>(sightings + kept + 3); ++seq) {
    const Eigen::Vector2d at = cone_after(0.1 * (seq - 1));
    // Near the blind zone the memory keeps what it confirmed for as long as it is there: out of this test.
    ASSERT_GT((at - Eigen::Vector2d(0.6, 0.0)).norm(), 3.0) << "revolution " << seq << ": the cone comes too near";
    SceneSpec scene;
    if (seq <= static_cast<std::uint32_t>(sightings)) scene.cones = {synthetic::fs_cone(at.x(), at.y())};
    PointCloud cloud = synthetic::render(scene).cloud_lidar;
    cloud.seq = seq;
    pipe.process(cloud, odo, grid, stats);
    const int age = static_cast<int>(seq) - sightings;  // revolutions since it was last seen
    if (age <= 0) {
      ASSERT_GT(occupied_near(at), 0) << "revolution " << seq << ": the cone in view is not in the grid";
    } else if (age <= kept) {
      EXPECT_GT(occupied_near(at), 0) << "revolution " << seq << ": not within 0.2 m of (" << at.x() << ", " << at.y()
                                      << ")";
      EXPECT_GT(stats.remembered_cells, 0u);
    } else {
      EXPECT_EQ(occupied_near(at), 0) << "revolution " << seq << ": kept " << age << " revolutions, " << kept
                                      << " expected";
    }
  }
}

TEST(LocalMap, AConeSeenTwiceStaysWhereItIsForKeepRevolutionsThenGoes) {
  PerceptionParams params = defaults_from_profile();
  params.memory.keep_revolutions = 10;
  params.memory.confirm_revolutions = 3;
  expect_cone_kept(2, params.memory.keep_revolutions, params);
  expect_cone_kept(3, params.memory.keep_revolutions, params);
}

TEST(LocalMap, AConeSeenOnceStaysForConfirmRevolutionsOnly) {
  // A return seen in one revolution (a splash, a ring's arc of ground on a slope) does not stay for the local map's
  // 3 s; without confirmation (0) it does.
  PerceptionParams params = defaults_from_profile();
  params.memory.keep_revolutions = 10;
  params.memory.confirm_revolutions = 3;
  expect_cone_kept(1, 3, params);
  params.memory.confirm_revolutions = 0;
  expect_cone_kept(1, params.memory.keep_revolutions, params);
}

// The kart drives straight at 10 m/s between two rows of cones 5 m apart along x, while its odometry says 5 %
// too fast and turning 0.166 rad/s to the left (a 1 deg steering offset at 10 m/s), with noise on both; a cone
// outside the corridor is seen for three revolutions and then hidden. Returns how far from its true place
// (in the base frame) the local map holds that cone after `revolutions`, or a negative number when it holds
// nothing within 2 m of it (the nearest boundary cone is 3.5 m from it).
double remembered_cone_error_m(bool register_scan, int revolutions) {
  PerceptionParams params = defaults_from_profile();
  params.memory.register_scan = register_scan;
  Pipeline pipe(params, kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Vector2d hidden(15.0, 6.0);  // world = base at revolution 0
  double x_kart = 0.0;
  for (int k = 0; k <= revolutions; ++k) {
    SceneSpec scene;
    scene.seed = 100 + static_cast<std::uint64_t>(k);
    for (double x = -20.0; x <= 80.0; x += 5.0)
      for (double y : {-2.5, 2.5}) scene.cones.push_back(synthetic::Cone{x - x_kart, y, 0.7, 0.15, 0.025});
    if (k < 3) scene.cones.push_back(synthetic::Cone{hidden.x() - x_kart, hidden.y(), 0.7, 0.15, 0.025});
    PointCloud cloud = synthetic::render(scene).cloud_lidar;
    cloud.seq = static_cast<std::uint32_t>(k + 1);
    Odometry odo;
    odo.known = true;
    odo.speed_mps = 10.0 * 1.05 + 0.1 * noise(rng);
    odo.yaw_rate_radps = 10.0 * std::tan(1.0 * kDeg) / 1.05 + 0.08 * noise(rng);
    pipe.process(cloud, odo, grid, stats);
    x_kart += 1.0;  // 10 m/s for one 0.1 s revolution
  }
  x_kart -= 1.0;
  const Eigen::Vector2d truth(hidden.x() - x_kart, hidden.y());
  double best = -1.0;
  for (const auto& q : pipe.remembered()) {
    const double d = (q.cast<double>() - truth).norm();
    if (d < 2.0 && (best < 0 || d < best)) best = d;
  }
  return best;
}

TEST(LocalMap, RemembersAConeWithin20CentimetresOver30MetresOfOdometryThatIsOff) {
  // 30 m of driving after the cone was last seen (30 revolutions: the most keep_revolutions = 30 keeps).
  const double with = remembered_cone_error_m(true, 32);
  EXPECT_GE(with, 0.0) << "the cone is gone from the local map";
  EXPECT_LE(with, 0.2) << "registered against the scans, the map must not drift";
  // The same odometry without the registration: the carried map turns with the odometry's error (0.5 rad over
  // the 3 s), the cone is not within the bound (or not within 2 m at all): what the registration is for.
  const double without = remembered_cone_error_m(false, 32);
  EXPECT_TRUE(without < 0.0 || without > 0.2) << without;
  std::printf("hidden cone after 30 m: %.3f m off with the registration, %s without\n", with,
              without < 0 ? "nothing within 2 m" : (std::to_string(without) + " m off").c_str());
}

// --- bad input ---

TEST(PerceptionBadInput, EmptyCloudGivesAnEmptyGrid) {
  Pipeline pipe(PerceptionParams{}, kTBaseLidar);
  PointCloud cloud;
  cloud.seq = 42;
  CostGrid grid;
  FrameStats stats;
  EXPECT_FALSE(pipe.process(cloud, grid, stats));
  EXPECT_EQ(grid.quality, GridQuality::empty);
  EXPECT_EQ(grid.seq, 42u);
  ASSERT_EQ(grid.cost.size(), 200u * 200u);
  EXPECT_TRUE(std::all_of(grid.cost.begin(), grid.cost.end(), [](std::int8_t v) { return v == -1; }));
  EXPECT_STRNE(stats.reason, "");
  EXPECT_EQ(pipe.bad_frames(), 1u);
}

TEST(PerceptionBadInput, AllNanAndAllZeroPointsGiveAnEmptyGrid) {
  for (float v : {std::numeric_limits<float>::quiet_NaN(), 0.f, std::numeric_limits<float>::infinity()}) {
    Pipeline pipe(PerceptionParams{}, kTBaseLidar);
    PointCloud cloud;
    cloud.points.assign(30000, PointXYZIRT{v, v, v, 0.f, 0, 0.f});
    CostGrid grid;
    FrameStats stats;
    EXPECT_FALSE(pipe.process(cloud, grid, stats));
    EXPECT_EQ(grid.quality, GridQuality::empty);
    EXPECT_EQ(stats.valid_points, 0u);
    EXPECT_NE(std::string(stats.reason).find("no valid points"), std::string::npos);
  }
}

TEST(PerceptionBadInput, PartlyNanCloudStillWorks) {
  Pipeline pipe(PerceptionParams{}, kTBaseLidar);
  Scene scene = synthetic::render(kart_straight(3));
  for (std::size_t i = 0; i < scene.cloud_lidar.points.size(); i += 10) scene.cloud_lidar.points[i].x = std::nanf("");
  CostGrid grid;
  FrameStats stats;
  EXPECT_TRUE(pipe.process(scene.cloud_lidar, grid, stats));
  EXPECT_EQ(pipe.labels()[0], PointLabel::invalid);
}

TEST(PerceptionBadInput, NoGroundGivesADegradedGrid) {
  for (Mode mode : {Mode::fast, Mode::paper}) {
    Pipeline pipe(with_mode(mode), kTBaseLidar);
    // Only two vertical walls, 3 m to each side, 0.3..2 m high in base.
    PointCloud cloud;
    for (int i = 0; i < 20000; ++i) {
      const float x = -8.f + 16.f * static_cast<float>(i % 200) / 200.f;
      const float z = 0.3f + 1.7f * static_cast<float>(i / 200) / 100.f - 0.75f;  // lidar frame
      cloud.points.push_back(PointXYZIRT{x - 0.6f, (i % 2) ? 3.f : -3.f, z, 10.f, 0, 0.f});
    }
    CostGrid grid;
    FrameStats stats;
    EXPECT_FALSE(pipe.process(cloud, grid, stats));
    EXPECT_EQ(grid.quality, GridQuality::degraded) << to_string(mode);
    EXPECT_FALSE(stats.plane_found);
    EXPECT_NE(std::string(stats.reason).find("no ground plane"), std::string::npos);
    // The walls are still in the grid (heights above the assumed plane z_base = 0).
    EXPECT_GE(grid.at(grid.row_of(3.0), grid.col_of(3.0)), 95);
  }
}

TEST(PerceptionBadInput, TenMillionPointsAreDecimatedNotFatal) {
  Pipeline pipe(PerceptionParams{}, kTBaseLidar);
  const Scene scene = synthetic::render(kart_straight(5));
  PointCloud big;
  big.points.reserve(10'000'000);
  while (big.points.size() < 10'000'000) {
    const std::size_t take = std::min(scene.cloud_lidar.points.size(), 10'000'000 - big.points.size());
    big.points.insert(big.points.end(), scene.cloud_lidar.points.begin(), scene.cloud_lidar.points.begin() + take);
  }
  CostGrid grid;
  FrameStats stats;
  EXPECT_FALSE(pipe.process(big, grid, stats));
  EXPECT_TRUE(stats.decimated);
  EXPECT_EQ(grid.quality, GridQuality::degraded);
  EXPECT_LE(stats.valid_points, pipe.params().max_input_points);
  EXPECT_TRUE(pipe.labels().empty());
  EXPECT_TRUE(stats.plane_found);
  // The track is still seen.
  EXPECT_GE(max_cost_near(grid, 4.6, 3.0, 0.3), 90);
}

TEST(PerceptionBadInput, RecoversAfterBadFrames) {
  Pipeline pipe(PerceptionParams{}, kTBaseLidar);
  CostGrid grid;
  FrameStats stats;
  PointCloud empty;
  EXPECT_FALSE(pipe.process(empty, grid, stats));
  EXPECT_TRUE(pipe.process(synthetic::render(kart_straight(2)).cloud_lidar, grid, stats));
  EXPECT_EQ(grid.quality, GridQuality::ok);
  EXPECT_STREQ(stats.reason, "");
}

// --- rain and dust ---

// Replaces a share of the returns with a particle at a random range of 0.3-4 m along the same beam (as rain or dust
// does) and counts the occupied cells within 4.5 m of the LiDAR that the clean scene does not have.
TEST(Isolation, ParticlesNearTheLidarStayOutOfTheGridAndTheConesStay) {
  const Scene clean = synthetic::render(kart_straight(21));
  PointCloud dusty = clean.cloud_lidar;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::size_t particles = 0;
  for (auto& q : dusty.points) {
    if (uni(rng) >= 0.01) continue;  // 1 %: twice the matrix's rain
    const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    const double r = 0.3 + 3.7 * uni(rng);
    q.x = static_cast<float>(q.x / norm * r);
    q.y = static_cast<float>(q.y / norm * r);
    q.z = static_cast<float>(q.z / norm * r);
    q.intensity = 3.f;
    ++particles;
  }
  ASSERT_GT(particles, 200u);
  auto occupied_cells_near = [](const PerceptionParams& params, const PointCloud& cloud, std::size_t& isolated) {
    Pipeline pipe(params, kTBaseLidar);
    CostGrid grid;
    FrameStats stats;
    EXPECT_TRUE(pipe.process(cloud, grid, stats)) << stats.reason;
    isolated = stats.isolated_points;
    std::vector<std::size_t> cells;
    for (int r = 0; r < grid.rows; ++r)
      for (int c = 0; c < grid.cols; ++c)
        if (pipe.occupancy()[static_cast<std::size_t>(r) * grid.cols + c] &&
            std::hypot(grid.cell_x_m(r) - 0.6, grid.cell_y_m(c)) < 4.5)
          cells.push_back(static_cast<std::size_t>(r) * grid.cols + c);
    return cells;
  };
  PerceptionParams on = defaults_from_profile();
  PerceptionParams off = on;
  off.isolation.enabled = false;
  std::size_t iso_clean = 0, iso_dusty = 0, iso_off = 0;
  const auto base = occupied_cells_near(on, clean.cloud_lidar, iso_clean);
  const auto with = occupied_cells_near(on, dusty, iso_dusty);
  const auto without = occupied_cells_near(off, dusty, iso_off);
  auto extra = [&](const std::vector<std::size_t>& v) {
    std::size_t n = 0;
    for (std::size_t c : v) n += std::find(base.begin(), base.end(), c) == base.end();
    return n;
  };
  std::printf("particles %zu; cells within 4.5 m not in the clean scene: %zu with the filter, %zu without; isolated "
              "returns dropped %zu (clean scene %zu)\n",
              particles, extra(with), extra(without), iso_dusty, iso_clean);
  EXPECT_GT(extra(without), 20u);  // the test can fail: without the filter the particles are obstacles
  EXPECT_LE(extra(with), 1u);
  // The cones near the LiDAR keep their cells: at most a tenth of the clean scene's are lost.
  std::size_t kept = 0;
  for (std::size_t c : base) kept += std::find(with.begin(), with.end(), c) != with.end();
  EXPECT_GE(kept * 10, base.size() * 9);
  EXPECT_GT(base.size(), 20u);
}

}  // namespace

}  // namespace kart::perception
