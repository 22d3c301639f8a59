// The system tests' report readers (tests/support/report.hpp) on reports the simulator's own writer makes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "kart/sim/report.hpp"
#include "report.hpp"

namespace {
using namespace kart::sim;
using namespace kart::test;

RunReport sample() {
  RunReport r;
  r.track = "tracks/\"quoted\" \\ back\nslash";
  r.mode = "paper";
  r.lockstep = true;
  r.laps_completed = 3;
  r.lap_times_s = {61.5, std::numeric_limits<double>::quiet_NaN(), 60.25};
  r.cone_hits = 2;
  r.off_track = false;
  r.latency = latency_stats({4.0, 6.0});
  r.final_pose = {1.5, -2.25, 0.5};
  r.frames_dropped = 7;
  r.result = "stopped: dead end";
  return r;
}

TEST(ReportReader, ReadsEachKindOfFieldOfARealReport) {
  const std::string json = to_json(sample());
  EXPECT_EQ(json_text(json, "track"), "tracks/\"quoted\" \\ back\nslash");
  EXPECT_EQ(json_text(json, "result"), "stopped: dead end");
  EXPECT_EQ(json_number(json, "laps_completed"), 3.0);
  EXPECT_EQ(json_number(json, "cone_hits"), 2.0);
  EXPECT_EQ(json_number(json, "frames_dropped"), 7.0);
  EXPECT_EQ(json_bool(json, "lockstep"), true);
  EXPECT_EQ(json_bool(json, "off_track"), false);
  const auto laps = json_numbers(json, "lap_times_s");
  ASSERT_EQ(laps.size(), 3u);
  EXPECT_EQ(laps[0], 61.5);
  EXPECT_TRUE(std::isnan(laps[1]));  // written as null
  EXPECT_EQ(laps[2], 60.25);
  EXPECT_EQ(json_member_number(json, "latency_ms", "p50"), 4.0);
  EXPECT_EQ(json_member_number(json, "latency_ms", "p99"), 6.0);
  EXPECT_EQ(json_member_number(json, "final_pose", "y_m"), -2.25);
}

TEST(ReportReader, MissingNullOrOtherKindsOfValueGiveNothing) {
  const std::string json = to_json(sample());
  EXPECT_EQ(json_number(json, "no_such_key"), std::nullopt);
  EXPECT_EQ(json_number(json, "off_track_at_m"), std::nullopt);  // null: never off the track
  EXPECT_EQ(json_number(json, "track"), std::nullopt);
  EXPECT_EQ(json_text(json, "cone_hits"), std::nullopt);
  EXPECT_EQ(json_bool(json, "mode"), std::nullopt);
  EXPECT_TRUE(json_numbers(json, "no_such_key").empty());
  EXPECT_TRUE(json_numbers(json, "cone_hits").empty());
  EXPECT_EQ(json_member_number(json, "latency_ms", "p75"), std::nullopt);
  EXPECT_EQ(json_member_number(json, "cone_hits", "p50"), std::nullopt);
  // Only top-level keys: a member of a nested object is not a field of the report.
  EXPECT_EQ(json_number(json, "p50"), std::nullopt);
  // No report written at all.
  EXPECT_EQ(json_text("", "result"), std::nullopt);
  EXPECT_EQ(json_number(" \n", "cone_hits"), std::nullopt);
}

TEST(ReportReader, TextThatIsNotAJsonObjectFailsWithTheParsersMessage) {
  const std::string json = to_json(sample());
  const std::string truncated = json.substr(0, json.size() / 2);
  try {
    (void)json_number(truncated, "cone_hits");
    ADD_FAILURE() << "a truncated report was read";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("not JSON"), std::string::npos) << what;
    EXPECT_NE(what.find("parse error"), std::string::npos) << what;
  }
  EXPECT_THROW((void)json_text("{\"result\": \"completed\",}", "result"), std::runtime_error);
  EXPECT_THROW((void)json_bool("[true]", "off_track"), std::runtime_error);
  EXPECT_THROW((void)json_numbers("{\"lap_times_s\": [1, \"two\"]}", "lap_times_s"), std::runtime_error);
}

}  // namespace
