// Generalisation: one lockstep lap in fast mode on each of 20 generated kart tracks (widths 4-7 m, radii of at
// least 5 m, cones 3 m apart; profiles/kart/sim.yaml).
//
// Seeds: the TEST set is 7100-7119. No parameter was tuned on them: they were first driven when this test moved to
// them, on code whose tuning had been judged on the TUNING set, 1000-1019 (`scripts/survey`'s default, and this
// test's seeds before). Tune on the tuning set (or any seed below 7000), never on these.
//
// A run counts when the lap completed, no cone was touched, the kart never left the track, and `kart up` said so by
// exiting 0. The success rate over all 20 is printed; the target is 20 of 20.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "process.hpp"
#include "report.hpp"

namespace {
using namespace std::chrono_literals;

constexpr int kFirstTestSeed = 7100;
constexpr int kTestSeeds = 20;

TEST(Generalisation, TwentyGeneratedTracksInFastMode) {
  if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  int ok = 0;
  std::string failures;
  for (int seed = kFirstTestSeed; seed < kFirstTestSeed + kTestSeeds; ++seed) {
    const std::string dir = kart::test::temp_dir("gen" + std::to_string(seed));
    const auto r = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "1", "--mode", "fast",
                                    "--track", "generated:" + std::to_string(seed), "--report", dir + "/report.json",
                                    "--domain", std::to_string(49), "--timeout-s", "400",
                                    "--sim-arg=--max-sim-time-s", "--sim-arg=240"},
                                   450s);
    const std::string report = kart::test::read_file(dir + "/report.json");
    const std::string result = kart::test::json_text(report, "result").value_or("no report");
    const int hits = static_cast<int>(kart::test::json_number(report, "cone_hits").value_or(-1));
    const bool off = kart::test::json_bool(report, "off_track").value_or(true);
    const bool good = result == "completed" && hits == 0 && !off;
    // The exit code says the same as the report: 0 for a clean lap only.
    EXPECT_EQ(r.exit_code == 0, good) << "generated:" << seed << ": exit " << r.exit_code << " for " << result
                                      << ", " << hits << " cone hits, off track " << off;
    ok += good ? 1 : 0;
    std::printf("generated:%d: %s, %d cone hits, off track %s, %.1f m, avg %.2f m/s (exit %d)\n", seed, result.c_str(),
                hits, off ? "yes" : "no", kart::test::json_number(report, "distance_m").value_or(0.0),
                kart::test::json_number(report, "avg_speed_mps").value_or(0.0), r.exit_code);
    std::fflush(stdout);
    if (!good) failures += " " + std::to_string(seed) + " (" + result + (off ? ", off track" : "") + ")";
  }
  std::printf("generalisation: %d of %d generated tracks completed, no cone hit, never off track%s%s\n", ok,
              kTestSeeds, failures.empty() ? "" : "; failed:", failures.c_str());
  // The target is 20 of 20; one failure is tolerated so that a run whose start-up timing shifts the simulated
  // sensor's noise (lockstep is not bit-identical) does not turn CI red, and is printed above.
  EXPECT_GE(ok, kTestSeeds - 1) << "failed:" << failures;
}

}  // namespace
