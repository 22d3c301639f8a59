// Generalisation: one lockstep lap in fast mode on each of 20 generated tracks of each family (profiles/kart/sim.yaml):
//   kart (generated:SEED): 4-7 m wide, centreline radii of at least 5 m, cones 2-5 m apart, tall kart cones;
//   Formula Student (generated-fs:SEED): 3-5 m wide, hairpins down to 9 m outer diameter, cones 3-5 m apart,
//     0.325 m cones.
//
// Seeds: the TEST set is 7100-7119 of each family. No parameter was tuned on them: tuning is judged on the TUNING
// set, 1000-1019 (`scripts/survey`'s default), or any seed below 7000; never on these.
//
// A run is clean when the lap completed, no cone was touched, the kart never left the track, and `kart up` said so
// by exiting 0. A table per track is printed (length, width, cone spacing, result, speed, fraction of the
// centreline limit). What is asserted:
//   kart family: at least 18 of 20 clean. The target is 20 of 20; two are tolerated because lockstep is not
//     bit-identical from run to run and a few of these tracks (cones 4-5 m apart) are marginal: six runs on the
//     code of 2026-12-20 gave 20, 19, 20, 20, 19 and 18 of 20, the failures a stop inside or one cone touched,
//     never off the track (before the boundary-pair links, the local map and the confirmed corridor: 10 of 20);
//     on the code of 2026-12-21 (the local ground, the rain filter): 20 of 20;
//   Formula Student family: the exit code agrees with the report on every track, no run ends off the track, at
//     most one touches a cone, and at least 16 are clean (before the footprint guard: 11-15 clean and 1-2 off in
//     five runs of 2026-12-21; with the guard against the blur 17 and 16 clean, against perception's marks 19, at
//     least 16 and 19, none off the track; the last of those runs touched one cone, on 7103, the others none). The target
//     (no cone hit, 19 of 20 clean: 95 % of both families together) is not asserted: the table says how far from
//     it a run is.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "process.hpp"
#include "report.hpp"

namespace {
using namespace std::chrono_literals;

constexpr int kFirstTestSeed = 7100;
constexpr int kTestSeeds = 20;

struct Tally {
  int clean = 0;
  int off_track = 0;
  int with_hits = 0;
  int stopped_inside = 0;
  double limit_fraction_sum = 0.0;
  int completed = 0;
  std::string failures;
};

Tally drive_family(const std::string& prefix) {
  Tally t;
  std::printf("%-20s %7s %9s %6s %-16s %6s %5s %5s %6s %4s\n", "track", "length", "width", "cones", "result", "m/s",
              "hits", "off", "limit", "exit");
  for (int seed = kFirstTestSeed; seed < kFirstTestSeed + kTestSeeds; ++seed) {
    const std::string track = prefix + ":" + std::to_string(seed);
    const std::string dir = kart::test::temp_dir("gen-" + prefix + std::to_string(seed));
    const auto r = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "1", "--mode", "fast",
                                    "--track", track, "--report", dir + "/report.json", "--domain", std::to_string(49),
                                    "--timeout-s", "400", "--sim-arg=--max-sim-time-s", "--sim-arg=240"},
                                   450s);
    const std::string report = kart::test::read_file(dir + "/report.json");
    const std::string result = kart::test::json_text(report, "result").value_or("no report");
    const int hits = static_cast<int>(kart::test::json_number(report, "cone_hits").value_or(-1));
    const bool off = kart::test::json_bool(report, "off_track").value_or(true);
    const bool completed = result == "completed";
    const bool good = completed && hits == 0 && !off;
    // The exit code says the same as the report: 0 for a clean lap only.
    EXPECT_EQ(r.exit_code == 0, good) << track << ": exit " << r.exit_code << " for " << result << ", " << hits
                                      << " cone hits, off track " << off << "\n"
                                      << kart::test::log_digest(r.err);
    const auto fractions = kart::test::json_numbers(report, "limit_fractions");
    const double fraction = fractions.empty() ? 0.0 : fractions.front();
    t.clean += good ? 1 : 0;
    t.off_track += off ? 1 : 0;
    t.with_hits += hits > 0 ? 1 : 0;
    t.stopped_inside += (!completed && !off) ? 1 : 0;
    if (completed) {
      ++t.completed;
      t.limit_fraction_sum += fraction;
    }
    char width[32];
    std::snprintf(width, sizeof width, "%.1f-%.1f", kart::test::json_member_number(report, "track_width_m", "min").value_or(0.0),
                  kart::test::json_member_number(report, "track_width_m", "max").value_or(0.0));
    std::printf("%-20s %7.1f %9s %6.1f %-16s %6.2f %5d %5s %5.0f%% %4d\n", track.c_str(),
                kart::test::json_number(report, "track_length_m").value_or(0.0), width,
                kart::test::json_number(report, "cone_spacing_m").value_or(0.0), result.substr(0, 16).c_str(),
                kart::test::json_number(report, "avg_speed_mps").value_or(0.0), hits, off ? "yes" : "no",
                100.0 * fraction, r.exit_code);
    std::fflush(stdout);
    if (!good) {
      char why[160];
      std::snprintf(why, sizeof why, " %d (%s%s, %d cone hits)", seed, result.c_str(), off ? ", off track" : "", hits);
      t.failures += why;
    }
  }
  std::printf("%s: %d of %d clean, %d off the track, %d with cone hits, %d stopped inside; completed laps at %.0f%% "
              "of the centreline limit on average%s%s\n",
              prefix.c_str(), t.clean, kTestSeeds, t.off_track, t.with_hits, t.stopped_inside,
              t.completed ? 100.0 * t.limit_fraction_sum / t.completed : 0.0, t.failures.empty() ? "" : "; failed:",
              t.failures.c_str());
  return t;
}

TEST(Generalisation, TwentyKartTracksInFastMode) {
  if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  const Tally t = drive_family("generated");
  EXPECT_GE(t.clean, kTestSeeds - 2) << "failed:" << t.failures;
  EXPECT_EQ(t.off_track, 0) << "failed:" << t.failures;
}

TEST(Generalisation, TwentyFormulaStudentTracksInFastMode) {
  if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  const Tally t = drive_family("generated-fs");
  EXPECT_EQ(t.off_track, 0) << "failed:" << t.failures;
  EXPECT_LE(t.with_hits, 1) << "failed:" << t.failures;
  EXPECT_GE(t.clean, kTestSeeds - 4) << "failed:" << t.failures;
}

}  // namespace
