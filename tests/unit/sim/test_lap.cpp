#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "kart/sim/lap.hpp"
#include "kart/sim/report.hpp"
#include "kart/sim/track_generator.hpp"
#include "kart/sim/track_loaders.hpp"

namespace fs = std::filesystem;
using namespace kart::sim;

namespace {

/// Base pose that puts the footprint centre on the centreline at arc length s.
kart::Pose2 base_on_centreline(const Track& t, const kart::VehicleParams& v, double s_m, double offset_m = 0.0) {
  const kart::Pose2 c = t.pose_at(s_m);
  const double ahead = v.length_m / 2 - v.rear_overhang_m;
  return {c.x_m - ahead * std::cos(c.yaw_rad) - offset_m * std::sin(c.yaw_rad),
          c.y_m - ahead * std::sin(c.yaw_rad) + offset_m * std::cos(c.yaw_rad), c.yaw_rad};
}

}  // namespace

TEST(LapEvaluatorTest, ConstantSpeedAlongTheCentrelineCountsLapsAndTimes) {
  const Track t = builtin_track();
  const kart::VehicleParams v;
  LapEvaluator eval(t, v);
  const double speed = 6.85, dt = 0.01;
  const double total_m = 2 * t.length_m + 10.0;
  double s = 0.0, time = 0.0;
  for (; s <= total_m; s += speed * dt, time += dt) eval.add(time, base_on_centreline(t, v, s), speed, 0.0);
  const LapSummary& r = eval.summary();
  EXPECT_EQ(r.laps_completed, 2);
  ASSERT_EQ(r.lap_times_s.size(), 2u);
  for (double lap : r.lap_times_s) EXPECT_NEAR(lap, t.length_m / speed, 0.05);
  EXPECT_EQ(r.cone_hits, 0);
  EXPECT_FALSE(r.off_track);
  EXPECT_LT(r.cross_track_max_m, 0.05);
  EXPECT_NEAR(r.distance_m, total_m, 0.01 * total_m);
  EXPECT_NEAR(r.avg_speed_mps, speed, 0.1);
  EXPECT_FALSE(r.stopped);
  // Path samples every 0.25 m, rounded up to whole steps of 6.85 cm.
  EXPECT_GE(r.path.size(), static_cast<std::size_t>(total_m / (0.25 + speed * dt)));
  EXPECT_LE(r.path.size(), static_cast<std::size_t>(total_m / 0.25) + 1);
  // Then it stops.
  eval.add(time + 1.0, base_on_centreline(t, v, s), 0.0, 0.0);
  EXPECT_TRUE(eval.summary().stopped);
}

TEST(LapEvaluatorTest, StartingBehindTheLineAndLateralOffsetGiveRightLapAndErrors) {
  const Track t = builtin_track();
  const kart::VehicleParams v;
  LapEvaluator eval(t, v);
  const double speed = 5.0, dt = 0.02;
  double time = 0.0;
  // From 20 m before the start line, 1 m left of the centre: one lap ends 20 m + L later.
  for (double s = -20.0; s <= t.length_m + 5.0; s += speed * dt, time += dt)
    eval.add(time, base_on_centreline(t, v, s, 1.0), speed, 0.0);
  const LapSummary& r = eval.summary();
  EXPECT_EQ(r.laps_completed, 1);
  ASSERT_EQ(r.lap_times_s.size(), 1u);
  EXPECT_NEAR(r.lap_times_s[0], (t.length_m + 20.0) / speed, 0.1);
  EXPECT_NEAR(r.cross_track_rms_m, 1.0, 0.05);
  EXPECT_NEAR(r.cross_track_max_m, 1.0, 0.1);
  EXPECT_FALSE(r.off_track);  // 1 m off centre on a track at least 5 m wide
}

TEST(LapEvaluatorTest, DrivingThroughAConeCountsItOnce) {
  const Track t = builtin_track();
  const kart::VehicleParams v;
  LapEvaluator eval(t, v);
  // Pick the left cone nearest to 30 m along the track and drive across the boundary over it, then sit on it.
  const kart::Pose2 p30 = t.pose_at(30.0);
  const std::size_t k = *t.nearest_cone(p30.x_m - 3 * std::sin(p30.yaw_rad), p30.y_m + 3 * std::cos(p30.yaw_rad));
  const Cone cone = t.cones[k];
  ASSERT_EQ(cone.kind, ConeKind::left);
  const double yaw = p30.yaw_rad + M_PI / 2;  // towards the left boundary
  const double ahead = v.length_m / 2 - v.rear_overhang_m;
  double time = 0.0;
  for (double d = -3.0; d <= 0.0; d += 0.05, time += 0.01)  // the footprint centre ends on the cone
    eval.add(time, {cone.x_m + (d - ahead) * std::cos(yaw), cone.y_m + (d - ahead) * std::sin(yaw), yaw}, 2.0, 0.0);
  for (int i = 0; i < 50; ++i, time += 0.01)
    eval.add(time, {cone.x_m - ahead * std::cos(yaw), cone.y_m - ahead * std::sin(yaw), yaw}, 0.0, 0.0);
  const LapSummary& r = eval.summary();
  EXPECT_EQ(r.cone_hits, 1);  // the neighbours 2 m away along the boundary stay clear of the 1.2 m wide body
  ASSERT_EQ(r.hit_cones.size(), 1u);
  EXPECT_EQ(r.hit_cones[0], k);
  EXPECT_TRUE(r.stopped);
}

TEST(LapEvaluatorTest, PassingBesideAConeIsNotAHit) {
  const Track t = builtin_track();
  kart::VehicleParams v;
  LapEvalParams params;
  LapEvaluator eval(t, v, params);
  const Cone cone = t.cones[10];
  const double clear = v.width_m / 2 + params.cone_radius_m + 0.05;  // 5 cm of air
  // Drive along x past the cone with the body 5 cm from its base.
  double time = 0.0;
  for (double d = -5.0; d <= 5.0; d += 0.05, time += 0.01) eval.add(time, {cone.x_m + d, cone.y_m - clear, 0.0}, 5.0, 0.0);
  EXPECT_EQ(std::count(eval.summary().hit_cones.begin(), eval.summary().hit_cones.end(), std::size_t{10}), 0);
}

// A kart cone stands on a 0.38 m square plate: the kart's side 0.17 m from the cone's centre clears the body
// (0.15 m) but runs over the plate, and that is a touch. Without the plate (a cone without one) it is not.
TEST(LapEvaluatorTest, RunningOverAConesBasePlateIsAHit) {
  const Track t = builtin_track();
  kart::VehicleParams v;
  const Cone cone = t.cones[10];
  for (const double plate_m : {0.19, 0.0}) {
    LapEvalParams params;
    params.cone_radius_m = 0.15;
    params.cone_plate_half_width_m = plate_m;
    LapEvaluator eval(t, v, params);
    const double side_m = v.width_m / 2 + 0.17;
    double time = 0.0;
    for (double d = -5.0; d <= 5.0; d += 0.05, time += 0.01)
      eval.add(time, {cone.x_m + d, cone.y_m - side_m, 0.0}, 5.0, 0.0);
    EXPECT_EQ(std::count(eval.summary().hit_cones.begin(), eval.summary().hit_cones.end(), std::size_t{10}),
              plate_m > 0.0 ? 1 : 0)
        << "plate half width " << plate_m;
  }
}

// The plate is square in the map while the kart is turned: its corner reaches further than its side. A kart
// heading 45 degrees whose outline's corner stops 0.22 m from the cone's centre, on the diagonal, touches the plate's
// corner (0.27 m out) but not its side (0.19 m), nor the body.
TEST(LapEvaluatorTest, APlatesCornerCountsWhenTheKartIsTurned) {
  const Track t = builtin_track();
  kart::VehicleParams v;
  const Cone cone = t.cones[10];
  auto touched = [&](double corner_gap_m) {
    LapEvalParams params;
    params.cone_radius_m = 0.15;
    params.cone_plate_half_width_m = 0.19;
    LapEvaluator eval(t, v, params);
    // Kart heading +45 deg, its front-left corner towards the cone along the map's (-1, -1) diagonal from it.
    const double yaw = M_PI / 4, cy = std::cos(yaw), sy = std::sin(yaw);
    const double fx = v.length_m - v.rear_overhang_m, fy = v.width_m / 2;  // the front-left corner in base
    const double corner_x = cone.x_m - corner_gap_m / std::sqrt(2.0), corner_y = cone.y_m - corner_gap_m / std::sqrt(2.0);
    // The corner sits on the diagonal only if the kart is turned so; with yaw 45 the front-left corner in the
    // map is base + R (fx, fy): put the base so that the corner is where asked.
    const double bx = corner_x - (cy * fx - sy * fy), by = corner_y - (sy * fx + cy * fy);
    eval.add(0.0, {bx, by, yaw}, 0.0, 0.0);
    return eval.summary().cone_hits > 0;
  };
  EXPECT_TRUE(touched(0.20));   // inside the plate's corner (0.269 m)
  EXPECT_FALSE(touched(0.30));  // clear of it
}

TEST(LapEvaluatorTest, BadSamplesAreDroppedAndCounted) {
  const Track t = builtin_track();
  LapEvaluator eval(t, kart::VehicleParams{});
  eval.add(0.0, t.start, 1.0, 0.0);
  eval.add(0.0, t.start, 1.0, 0.0);  // time does not advance
  eval.add(0.1, {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}, 1.0, 0.0);
  eval.add(0.2, t.start, std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_EQ(eval.dropped_samples(), 3u);
  EXPECT_EQ(eval.summary().path.size(), 1u);
}

TEST(LapEvaluatorTest, OpenTrackHasNoLapAndRunningPastTheEndIsOffTrack) {
  std::string csv = "# x_m,y_m,w_tr_right_m,w_tr_left_m\n";
  for (int i = 0; i <= 30; ++i) csv += std::to_string(2.0 * i) + ",0,2.5,2.5\n";
  const Track t = load_track_text(csv, TrackFormat::centreline_csv, {}, "straight");
  ASSERT_FALSE(t.has_lap);
  kart::VehicleParams v;
  LapEvaluator eval(t, v);
  double time = 0.0;
  for (double x = 0.0; x <= 50.0; x += 0.1, time += 0.02) eval.add(time, {x, 0.0, 0.0}, 5.0, 0.0);
  EXPECT_FALSE(eval.summary().off_track);
  EXPECT_EQ(eval.summary().off_track_at_m, -1.0);
  for (double x = 50.0; x <= 62.0; x += 0.1, time += 0.02) eval.add(time, {x, 0.0, 0.0}, 5.0, 0.0);
  EXPECT_EQ(eval.summary().laps_completed, 0);
  EXPECT_TRUE(eval.summary().off_track);
  // It left when its footprint's centre (0.6 m ahead of the rear axle) was 0.5 m (the tolerance) past the
  // corridor's end at x = 60 m: the axle at 59.9 m, 59.9 m driven.
  EXPECT_NEAR(eval.summary().off_track_at_m, 59.9, 0.15);
  EXPECT_NEAR(eval.summary().progress_m, 60.0, 0.5);
}

TEST(ReportTest, LatencyPercentilesAreNearestRank) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  const LatencyStats s = latency_stats(v);
  EXPECT_EQ(s.p50_ms, 50.0);
  EXPECT_EQ(s.p99_ms, 99.0);
  EXPECT_EQ(s.samples, 100u);
  EXPECT_EQ(latency_stats({}).p99_ms, 0.0);
}

TEST(ReportTest, JsonEscapesStringsAndParsesBack) {
  RunReport r;
  r.track = "tracks/\"odd\" name\\with\ttab\nnewline \x01 \xc3\xa9";
  r.mode = "fast";
  r.has_lap = true;
  r.laps_requested = 2;
  r.laps_completed = 2;
  r.lap_times_s = {63.4, 63.25};
  r.limit_fractions = {0.8123456789, std::numeric_limits<double>::infinity()};
  r.avg_speed_mps = 6.85;
  r.cross_track_rms_m = std::numeric_limits<double>::quiet_NaN();  // becomes null
  r.off_track_at_m = 12.0;  // not off track: null whatever it holds
  r.latency = latency_stats({1.5, 2.5, 3.5});
  r.frames = 1268;
  r.frames_dropped = 3;
  r.stopped = true;
  r.result = "stopped: \"dead end\"";

  const fs::path dir = fs::temp_directory_path() / ("kart_report_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "r.json";
  write_report_json(r, file.string());
  EXPECT_THROW(write_report_json(r, (dir / "no" / "such" / "r.json").string()), std::runtime_error);
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, to_json(r));
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');

  const auto d = nlohmann::ordered_json::parse(text);
  ASSERT_TRUE(d.is_object()) << text;
  std::vector<std::string> keys;
  for (const auto& [key, value] : d.items()) keys.push_back(key);
  const std::vector<std::string> expected_keys = {
      "track", "mode", "lockstep", "has_lap", "track_length_m", "track_width_m", "cone_spacing_m",
      "centreline_limit_lap_s", "centreline_limit_flying_lap_s", "laps_requested", "laps_completed", "lap_times_s",
      "limit_fractions", "avg_speed_mps", "cone_hits", "obstacle_hits", "off_track", "off_track_at_m", "stopped",
      "cross_track_rms_m", "cross_track_max_m", "distance_m", "final_pose", "final_cross_track_m",
      "min_cone_clearance_m", "final_cone_clearance_m", "sim_time_s", "wall_time_s", "latency_ms", "frames", "frames_dropped", "result"};
  EXPECT_EQ(keys, expected_keys) << text;

  EXPECT_EQ(d.at("track"), r.track);
  EXPECT_EQ(d.at("mode"), "fast");
  EXPECT_EQ(d.at("result"), r.result);
  EXPECT_EQ(d.at("lockstep"), false);
  EXPECT_EQ(d.at("has_lap"), true);
  EXPECT_EQ(d.at("stopped"), true);
  EXPECT_EQ(d.at("off_track"), false);
  EXPECT_TRUE(d.at("off_track_at_m").is_null()) << text;
  EXPECT_TRUE(d.at("cross_track_rms_m").is_null()) << text;
  EXPECT_TRUE(d.at("laps_completed").is_number_integer());
  EXPECT_EQ(d.at("laps_completed"), 2);
  EXPECT_EQ(d.at("laps_requested"), 2);
  EXPECT_EQ(d.at("lap_times_s").get<std::vector<double>>(), (std::vector<double>{63.4, 63.25}));
  // Six significant digits, and null for what is not finite.
  ASSERT_EQ(d.at("limit_fractions").size(), 2u) << text;
  EXPECT_EQ(d.at("limit_fractions").at(0), 0.812346);
  EXPECT_TRUE(d.at("limit_fractions").at(1).is_null()) << text;
  EXPECT_EQ(d.at("avg_speed_mps"), 6.85);
  EXPECT_EQ(d.at("track_width_m").at("min"), 0.0);
  EXPECT_EQ(d.at("final_pose").size(), 3u);
  EXPECT_EQ(d.at("latency_ms").at("p50"), 2.5);
  EXPECT_EQ(d.at("latency_ms").at("p99"), 3.5);
  EXPECT_EQ(d.at("latency_ms").at("samples"), 3);
  EXPECT_EQ(d.at("frames"), 1268);
  EXPECT_EQ(d.at("frames_dropped"), 3);

  // Off the track: where it left it.
  r.off_track = true;
  r.off_track_at_m = 41.25;
  EXPECT_EQ(nlohmann::json::parse(to_json(r)).at("off_track_at_m"), 41.25);
  // Bytes that are not UTF-8 still give valid JSON.
  r.track = "bad \xff\xfe name";
  const auto bad = nlohmann::json::parse(to_json(r));
  EXPECT_EQ(bad.at("track"), "bad \xef\xbf\xbd\xef\xbf\xbd name");

  if (std::system("command -v python3 >/dev/null 2>&1") != 0) {
    fs::remove_all(dir);
    GTEST_SKIP() << "python3 not found: JSON not parsed by an independent reader";
  }
  const std::string check =
      "python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); "
      "assert d[\"laps_completed\"]==2 and d[\"lap_times_s\"]==[63.4,63.25] and d[\"has_lap\"] is True "
      "and d[\"stopped\"] is True and d[\"off_track\"] is False and d[\"cross_track_rms_m\"] is None "
      "and d[\"latency_ms\"][\"p50\"]==2.5 and d[\"latency_ms\"][\"p99\"]==3.5 and d[\"frames\"]==1268 "
      "and d[\"frames_dropped\"]==3 and d[\"track\"].endswith(\"\\u00e9\") and \"\\n\" in d[\"track\"] "
      "and d[\"track\"].startswith(\"tracks/\\\"odd\\\" name\\\\with\"), d' " +
      file.string();
  EXPECT_EQ(std::system(check.c_str()), 0) << text;
  fs::remove_all(dir);
}

TEST(ReportTest, FillFromSummaryCopiesTheLapResults) {
  const Track t = builtin_track();
  LapSummary s;
  s.laps_completed = 3;
  s.lap_times_s = {1, 2, 3};
  s.cone_hits = 2;
  s.off_track = true;
  s.distance_m = 12.5;
  RunReport r;
  fill_from_summary(r, t, s);
  EXPECT_EQ(r.track, "builtin");
  EXPECT_TRUE(r.has_lap);
  EXPECT_EQ(r.laps_completed, 3);
  EXPECT_EQ(r.cone_hits, 2);
  EXPECT_TRUE(r.off_track);
  EXPECT_EQ(r.distance_m, 12.5);
  EXPECT_EQ(r.lap_times_s.size(), 3u);
}

TEST(ReportTest, ExitCodeIsZeroOnlyForACleanFinish) {
  RunReport r;
  r.result = "completed";
  EXPECT_EQ(run_exit(r), RunExit::ok);
  r.result = "reached the end of the open track";
  EXPECT_EQ(run_exit(r), RunExit::ok);
  r.result = "stopped after the finish line";
  EXPECT_EQ(run_exit(r), RunExit::ok);
  r.result = "stopped";
  EXPECT_EQ(run_exit(r), RunExit::stopped);
  r.result = "sim time limit";
  EXPECT_EQ(run_exit(r), RunExit::limit);
  r.result = "wall-clock limit";
  EXPECT_EQ(run_exit(r), RunExit::limit);
  r.result = "the stack never armed the kart";
  EXPECT_EQ(run_exit(r), RunExit::error);
  r.result = "interrupted";
  EXPECT_EQ(run_exit(r), RunExit::error);
  // A completed lap that touched a cone is no clean run; leaving the track outranks everything.
  r.result = "completed";
  r.cone_hits = 2;
  EXPECT_EQ(run_exit(r), RunExit::cone_hits);
  r.off_track = true;
  EXPECT_EQ(run_exit(r), RunExit::off_track);
  r.result = "stopped";
  EXPECT_EQ(run_exit(r), RunExit::off_track);
  // The codes are distinct, and --help names each.
  const std::string help = run_exit_help();
  for (int code : {0, 1, 2, 3, 4, 5, 6}) EXPECT_NE(help.find(std::to_string(code) + " "), std::string::npos) << code;
}

TEST(LapEvaluatorTest, FinalClearanceIsTheGapToTheNearestConesFootprint) {
  const Track t = builtin_track();
  kart::VehicleParams v;
  LapEvalParams params;
  params.cone_radius_m = 0.15;
  params.cone_plate_half_width_m = 0.19;
  LapEvaluator eval(t, v, params);
  EXPECT_TRUE(std::isinf(eval.final_cone_clearance_m()));
  const Cone cone = t.cones[10];
  // Heading +x, the front edge 0.5 m short of the plate's near side (0.19 m before the cone's centre).
  const double front = v.length_m - v.rear_overhang_m;
  const kart::Pose2 pose{cone.x_m - 0.19 - 0.5 - front, cone.y_m, 0.0};
  eval.add(0.0, pose, 0.0, 0.0);
  EXPECT_NEAR(eval.clearance_m(pose, cone.x_m, cone.y_m), 0.5, 1e-9);
  EXPECT_LE(eval.final_cone_clearance_m(), 0.5 + 1e-9);
  EXPECT_EQ(eval.clearance_m({cone.x_m - front, cone.y_m, 0.0}, cone.x_m, cone.y_m), 0.0);
}

TEST(LapEvaluatorTest, TheSmallestClearanceOverTheRunIsKeptAndATouchMakesItZero) {
  Track t = builtin_track();
  t.cones = {t.cones[10]};  // the one cone, none of its neighbours along the boundary
  kart::VehicleParams v;
  LapEvalParams params;
  params.cone_radius_m = 0.15;
  params.cone_plate_half_width_m = 0.0;
  LapEvaluator eval(t, v, params);
  EXPECT_TRUE(std::isinf(eval.summary().min_cone_clearance_m));
  const Cone cone = t.cones[0];
  const double front = v.length_m - v.rear_overhang_m;
  // Approaching head on: 0.9 m, then 0.4 m from the cone's edge, then back to 0.7 m: the smallest stays.
  double time = 0.0;
  for (double gap : {0.9, 0.4, 0.7}) {
    eval.add(time, {cone.x_m - 0.15 - gap - front, cone.y_m, 0.0}, 1.0, 0.0);
    time += 0.1;
  }
  EXPECT_NEAR(eval.summary().min_cone_clearance_m, 0.4, 1e-9);
  EXPECT_EQ(eval.summary().cone_hits, 0);
  eval.add(time, {cone.x_m - 0.1 - front, cone.y_m, 0.0}, 1.0, 0.0);
  EXPECT_EQ(eval.summary().cone_hits, 1);
  EXPECT_EQ(eval.summary().min_cone_clearance_m, 0.0);
}

TEST(LapEvaluatorTest, AnObstacleOnTheTrackCountsWhenTheOutlineTouchesItAndOnlyThen) {
  const Track t = builtin_track();
  const kart::VehicleParams v;
  const kart::Pose2 at = t.pose_at(60.0);
  // A 0.5 m box 1.2 m left of the centreline: the kart's outline (1.2 m wide) passes 0.35 m from it on the
  // centreline, and overlaps it by 0.15 m 0.5 m further left.
  const double off = 1.2;
  const LapEvaluator::Obstacle box{at.x_m - std::sin(at.yaw_rad) * off, at.y_m + std::cos(at.yaw_rad) * off, 0.25};
  for (double lateral : {0.0, 0.5}) {
    LapEvaluator eval(t, v);
    eval.set_obstacles({box});
    double time = 0.0;
    for (double s = 40.0; s <= 80.0; s += 0.05, time += 0.01) eval.add(time, base_on_centreline(t, v, s, lateral), 5.0, 0.0);
    EXPECT_EQ(eval.summary().obstacle_hits, lateral > 0.0 ? 1 : 0) << "lateral " << lateral;
    EXPECT_EQ(eval.summary().cone_hits, 0);
    RunReport r;
    fill_from_summary(r, t, eval.summary());
    EXPECT_EQ(r.obstacle_hits, eval.summary().obstacle_hits);
    if (lateral > 0.0) {
      EXPECT_EQ(run_exit(r), RunExit::cone_hits);
    }
  }
}
