// The main job end to end: `kart up --sim --lockstep` starts the simulator, driver, perception and planner as
// separate processes talking DDS, VLP-16 packets over UDP and CAN frames over the UDP backend; the tests read the
// lap report it writes. Lockstep makes the results independent of the machine's load.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>

#include "process.hpp"
#include "report.hpp"

namespace {
using namespace std::chrono_literals;


double number(const std::string& json, const std::string& key) {
  const auto v = kart::test::json_number(json, key);
  if (!v) {
    ADD_FAILURE() << "no " << key << " in the report:\n" << json;
    return -1;
  }
  return *v;
}
bool boolean(const std::string& json, const std::string& key) {
  const auto v = kart::test::json_bool(json, key);
  if (!v) {
    ADD_FAILURE() << "no " << key << " in the report";
    return false;
  }
  return *v;
}
std::string text(const std::string& json, const std::string& key) {
  return kart::test::json_text(json, key).value_or("");
}
std::vector<double> list(const std::string& json, const std::string& key) {
  return kart::test::json_numbers(json, key);
}

struct RunResult {
  int exit_code = -1;
  std::string report;
  std::string err;
};

// Each run gets a DDS domain of its own so that runs in parallel cannot hear each other.
RunResult drive(const std::string& name, std::vector<std::string> extra, int domain) {
  const std::string dir = kart::test::temp_dir(name);
  std::vector<std::string> argv = {kart::test::kart_bin(), "up", "--sim", "--lockstep", "--report", dir + "/report.json",
                                   "--plot", dir + "/lap.png", "--domain", std::to_string(domain), "--timeout-s", "900"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const auto r = kart::test::run(argv, 1000s);
  return RunResult{r.exit_code, kart::test::read_file(dir + "/report.json"), r.err};
}

class Laps : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  }
};

// An open corridor of blue/yellow cones `length_m` long and `width_m` wide, closed at `wall_at_m` by orange cones:
// a straight line across (a wall perpendicular to the kart) or a half circle (an upside-down U).
std::string dead_end_track(const std::string& name, double wall_at_m, bool u_shape) {
  const std::string path = kart::test::temp_dir(name) + "/track.csv";
  std::ofstream out(path);
  // The corridor runs on past the wall, so that reaching its end (2 m short) means going through the wall.
  const double width = 5.0, length = wall_at_m + 4.0;
  out << "tag,x,y,direction,x_variance,y_variance,xy_covariance\n";
  out << "car_start,0,0,0,0,0,0\n";
  for (double x = -4.0; x <= length + 1e-9; x += 2.0) {
    out << "blue," << x << "," << width / 2 << ",0,0,0,0\n";
    out << "yellow," << x << "," << -width / 2 << ",0,0,0,0\n";
  }
  if (u_shape) {
    // The closed end of the U faces the kart: a half circle from the left boundary round to the right one.
    const double r = width / 2 - 0.3;
    for (int i = 0; i <= 8; ++i) {
      const double a = 3.14159265358979323846 / 2 - 3.14159265358979323846 * i / 8.0;
      out << "orange," << (wall_at_m - r) + r * std::cos(a) << "," << r * std::sin(a) << ",0,0,0,0\n";
    }
  } else {
    for (double y = -width / 2 + 0.5; y <= width / 2 - 0.5 + 1e-9; y += 0.8)
      out << "orange," << wall_at_m << "," << y << ",0,0,0,0\n";
  }
  return path;
}

// The constant-speed baseline: the paper's row-by-row expansion at its constant 6.85 m/s, with every other
// addition (the fast perception, the speed-scheduled lookahead, the safety rules). The pure paper pipeline
// (`--mode paper`) leaves this track at its first corner (README, "Results"), so the speed policy is measured
// against this.
const char* kConstantSpeedAdditions =
    "fast-ground,tuned-blur,cone-normalise,cone-links,valley,blind-zone-memory,speed-lookahead,dead-end-stop,"
    "grid-checks";

TEST_F(Laps, FastModeDrivesFiveCleanLapsAQuarterFasterThanConstantSpeedWithSteadyLaps) {
  // Constant speed (the dead-end safety may still slow it): five laps, no cone.
  const RunResult paper = drive("paper5", {"--laps", "5", "--mode", "paper", "--with", kConstantSpeedAdditions}, 42);
  ASSERT_EQ(paper.exit_code, 0) << paper.err;
  EXPECT_EQ(text(paper.report, "result"), "completed");
  EXPECT_EQ(number(paper.report, "laps_completed"), 5);
  EXPECT_EQ(number(paper.report, "cone_hits"), 0);
  EXPECT_FALSE(boolean(paper.report, "off_track"));
  ASSERT_EQ(list(paper.report, "lap_times_s").size(), 5u);
  std::printf("constant-speed baseline report:\n%s\n", paper.report.c_str());

  // The fast speed policy: five laps, no cone, and an average speed at least 1.25 times the baseline's.
  const RunResult fast = drive("fast5", {"--laps", "5", "--mode", "fast"}, 41);
  ASSERT_EQ(fast.exit_code, 0) << fast.err;
  EXPECT_EQ(text(fast.report, "result"), "completed");
  EXPECT_EQ(number(fast.report, "laps_completed"), 5);
  EXPECT_EQ(number(fast.report, "cone_hits"), 0);
  EXPECT_FALSE(boolean(fast.report, "off_track"));
  EXPECT_GE(number(fast.report, "avg_speed_mps"), 1.25 * number(paper.report, "avg_speed_mps"));
  // 10.30 m/s with 0.8 of the configured grip in turns, 10.20-10.22 with 0.75 (planner.yaml: a kart with 0.7 g where
  // 0.9 g is configured ran wide into the hairpin with 0.8); 10.1 leaves room for the run-to-run spread.
  EXPECT_GE(number(fast.report, "avg_speed_mps"), 10.1);
  EXPECT_LE(number(fast.report, "frames_dropped"), 2);
  const auto fast_laps = list(fast.report, "lap_times_s");
  ASSERT_EQ(fast_laps.size(), 5u);
  // The flying laps (2-5; lap 1 starts from a standstill) within a quarter of a second of each other.
  const auto [flo, fhi] = std::minmax_element(fast_laps.begin() + 1, fast_laps.end());
  std::printf("fast mode: flying-lap spread %.2f s\nfast mode report:\n%s\n", *fhi - *flo, fast.report.c_str());
  EXPECT_LE(*fhi - *flo, 0.25) << fast.report;
}

// `--mode paper` runs the paper's method in every participant that has a part in it, and each says so at start:
// PCL's RANSAC, one isotropic Gaussian, no memory (perception); the row-by-row expansion, pursuit of its goal
// point, constant speed, no dead-end stop or grid checks (planner). Two seconds of driving are enough to see it.
TEST_F(Laps, PaperModeRunsThePapersPipelineInEveryParticipant) {
  const std::string dir = kart::test::temp_dir("paper-pure");
  const auto r = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--mode", "paper", "--report",
                                  dir + "/report.json", "--domain", "40", "--timeout-s", "120",
                                  "--sim-arg=--max-sim-time-s=4"},
                                 180s);
  EXPECT_EQ(r.exit_code, 4) << "it ends on the simulated-time limit\n" << r.err;
  for (const char* line : {"planner: method: paper (no addition)", "perception: method: paper (no addition)",
                           "additions in use: none (the paper's pipeline)",
                           "additions in use: turning expansion off, lookahead goal, speed paper, dead-end stop off, "
                           "grid checks off"})
    EXPECT_NE(r.err.find(line), std::string::npos) << "no '" << line << "' in:\n" << r.err;
  EXPECT_EQ(text(kart::test::read_file(dir + "/report.json"), "mode"), "paper");
  // And the additions named with --with, in both.
  const auto w = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--mode", "paper", "--with",
                                  "safety", "--domain", "40", "--timeout-s", "120", "--sim-arg=--max-sim-time-s=2"},
                                 180s);
  EXPECT_NE(w.err.find("planner: method: paper + blind-zone-memory, dead-end-stop, grid-checks"), std::string::npos)
      << w.err;
  EXPECT_NE(w.err.find("perception: method: paper + blind-zone-memory, dead-end-stop, grid-checks"),
            std::string::npos)
      << w.err;
  EXPECT_NE(w.err.find("additions in use: blind-zone-memory"), std::string::npos) << w.err;
}

// Where a dead-end run ended: stopped (exit 3), no cone touched, never off the track, the kart's outline at least
// 0.3 m from every cone's footprint (the wall's included) and inside the 5 m corridor (its centre within
// 2.5 - 0.6 m of the middle, 0.6 m being half the kart's width), after driving up to the wall (40 m ahead; a stop
// from 10 m/s needs about 12 m, so it must have covered more than 25 m).
void expect_stopped_short_of_the_wall(const RunResult& r) {
  EXPECT_EQ(r.exit_code, 3) << "exit 3: the kart stopped before finishing\n" << r.err;
  EXPECT_EQ(text(r.report, "result"), "stopped") << r.report;
  EXPECT_TRUE(boolean(r.report, "stopped"));
  EXPECT_EQ(number(r.report, "cone_hits"), 0) << r.report;
  EXPECT_FALSE(boolean(r.report, "off_track")) << r.report;
  EXPECT_FALSE(boolean(r.report, "has_lap"));
  EXPECT_GE(number(r.report, "final_cone_clearance_m"), 0.3) << r.report;
  EXPECT_LE(std::abs(number(r.report, "final_cross_track_m")), 2.5 - 0.6) << r.report;
  EXPECT_GT(number(r.report, "distance_m"), 25.0) << "it should drive up to the wall first\n" << r.report;
  std::printf("stopped after %.2f m, %.2f m from the nearest cone, %.2f m off the middle\n",
              number(r.report, "distance_m"), number(r.report, "final_cone_clearance_m"),
              number(r.report, "final_cross_track_m"));
}

TEST_F(Laps, StopsBeforeAWallPerpendicularToTheKart) {
  const RunResult r = drive("wall", {"--track", dead_end_track("wall-track", 40.0, false), "--mode", "fast"}, 43);
  expect_stopped_short_of_the_wall(r);
}

TEST_F(Laps, StopsBeforeAnUpsideDownU) {
  const RunResult r = drive("u", {"--track", dead_end_track("u-track", 40.0, true), "--mode", "fast"}, 44);
  expect_stopped_short_of_the_wall(r);
}

TEST_F(Laps, MalformedTrackFileNamesTheFileTheLineAndTheReason) {
  const std::string path = kart::test::temp_dir("malformed") + "/bad.csv";
  std::ofstream(path) << "tag,x,y,direction,x_variance,y_variance,xy_covariance\nblue,1.0,2.0,0,0,0,0\nblue,abc,2.0,0,0,0,0\n";
  const auto r = kart::test::run({kart::test::kart_bin(), "sim", "--track", path, "--domain", "45"}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(path + ":3"), std::string::npos) << r.err;
}

TEST_F(Laps, ATrackTheKartCannotFitInIsRefused) {
  const std::string path = kart::test::temp_dir("narrow") + "/narrow.csv";
  std::ofstream out(path);
  out << "x_m,y_m,w_tr_right_m,w_tr_left_m\n";
  for (int i = 0; i <= 60; ++i) out << i * 1.0 << ",0,0.4,0.4\n";
  out.close();
  const auto r = kart::test::run({kart::test::kart_bin(), "sim", "--track", path, "--domain", "46"}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("does not fit"), std::string::npos) << r.err;
}

TEST_F(Laps, UpSaysWhichParticipantDied) {
  kart::test::Process up({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "50", "--domain", "47"});
  const auto started = up.wait_for_stderr("started perception (pid ", 60s);
  ASSERT_TRUE(started) << up.err_text();
  const auto at = started->find("(pid ") + 5;
  const pid_t perception = static_cast<pid_t>(std::stol(started->substr(at)));
  // Once the kart drives, kill perception the hard way.
  ASSERT_TRUE(up.wait_for_text("driving:", 120s)) << up.err_text();
  ASSERT_EQ(::kill(perception, SIGKILL), 0);
  const auto code = up.wait(60s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  EXPECT_TRUE(up.wait_for_stderr("kart up: perception (pid " + std::to_string(perception) +
                                     ") died: killed by signal 9",
                                 5s))
      << up.err_text();
}

}  // namespace

namespace {
TEST_F(Laps, RealTimeLapAfterTheOperatorArmsTheKart) {
  // Real time (packets at the sensor's rate, the 0.15 s watchdog in force), and no automatic arming: the kart stays
  // latched until `kart request rearm`, as on the real kart.
  const std::string dir = kart::test::temp_dir("realtime");
  kart::test::Process up({kart::test::kart_bin(), "up", "--sim", "--laps", "1", "--sim-arg=--no-auto-arm", "--domain",
                          "48", "--timeout-s", "300", "--report", dir + "/report.json"});
  ASSERT_TRUE(up.wait_for_text("waiting for the kart to be armed", 120s)) << up.err_text();
  EXPECT_FALSE(up.wait_for_text("driving:", 2s)) << "the kart drove before anyone armed it";
  const auto arm = kart::test::run({kart::test::kart_bin(), "request", "rearm", "--domain", "48"}, 60s);
  ASSERT_EQ(arm.exit_code, 0) << arm.err;
  const auto code = up.wait(300s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << up.err_text();
  const std::string report = kart::test::read_file(dir + "/report.json");
  EXPECT_EQ(text(report, "result"), "completed") << report;
  EXPECT_EQ(number(report, "cone_hits"), 0) << report;
  EXPECT_FALSE(boolean(report, "off_track")) << report;
  EXPECT_FALSE(boolean(report, "lockstep"));
  EXPECT_LE(number(report, "frames_dropped"), 0.05 * number(report, "frames")) << report;
}
}  // namespace
