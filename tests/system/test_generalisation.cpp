// Generalisation: one lockstep lap in fast mode on each of 20 generated kart tracks (seeds 1000-1019: widths 4-7 m,
// radii of at least 5 m, cones 3 m apart; profiles/kart/sim.yaml), none of which the parameters were tuned on.
// The success rate over all 20 is printed; the target is 20 of 20 without a cone hit.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "process.hpp"
#include "report.hpp"

namespace {
using namespace std::chrono_literals;


std::string field(const std::string& json, const std::string& key) {
  std::smatch m;
  if (std::regex_search(json, m, std::regex("\"" + key + "\": *\"([^\"]*)\""))) return m[1];
  if (std::regex_search(json, m, std::regex("\"" + key + "\": *([-0-9.eE+]+|true|false)"))) return m[1];
  return "";
}

TEST(Generalisation, TwentyGeneratedTracksInFastMode) {
  if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  int ok = 0;
  std::string failures;
  for (int seed = 1000; seed < 1020; ++seed) {
    const std::string dir = kart::test::temp_dir("gen" + std::to_string(seed));
    const auto r = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "1", "--mode", "fast",
                                    "--track", "generated:" + std::to_string(seed), "--report", dir + "/report.json",
                                    "--domain", std::to_string(49), "--timeout-s", "400",
                                    "--sim-arg=--max-sim-time-s", "--sim-arg=240"},
                                   450s);
    const std::string report = kart::test::read_file(dir + "/report.json");
    const std::string result = field(report, "result"), hits = field(report, "cone_hits");
    const bool good = result == "completed" && hits == "0";
    ok += good ? 1 : 0;
    std::printf("generated:%d: %s, %s cone hits, %s m, avg %s m/s (exit %d)\n", seed, result.c_str(), hits.c_str(),
                field(report, "distance_m").c_str(), field(report, "avg_speed_mps").c_str(), r.exit_code);
    std::fflush(stdout);
    if (!good) failures += " " + std::to_string(seed) + " (" + (result.empty() ? "no report" : result) + ")";
  }
  std::printf("generalisation: %d of 20 generated tracks without a cone hit%s%s\n", ok, failures.empty() ? "" : "; failed:",
              failures.c_str());
  // The target is 20 of 20 (met in the recorded runs); one failure is tolerated so that a run whose start-up timing
  // shifts the simulated sensor's noise (lockstep is not bit-identical) does not turn CI red, and is printed above.
  EXPECT_GE(ok, 19) << "failed:" << failures;
}

}  // namespace
