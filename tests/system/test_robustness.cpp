// Robustness: one lockstep lap of the built-in track per case, with the simulated world differing from the stack's
// configuration as `scripts/robustness` makes it (`kart sim --plant-set vehicle.KEY=V` for the simulated kart,
// `--set sim.KEY=V` for its world; the stack keeps profiles/kart as it is). A subset of the matrix in
// scripts/robustness, the cases that guard what was fixed for them: the local map's registration against the
// scans (the odometry cases: with a 1 deg steering offset every lap stopped before it), the grip margin (a kart
// with 0.7 g where 0.9 g is configured ran wide into the hairpin with 0.8 of the configured grip), and the
// mount and sensor cases perception must take (rain and dust: the isolated-return filter; bumps: the local
// ground; the configured mount 0.5 m below the true one: the ground found anyway). Each case must end in a clean lap (exit 0: completed, no cone hit,
// never off the track) no more than 15 % slower than the nominal lap of the same test run.
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "process.hpp"
#include "report.hpp"

namespace {
using namespace std::chrono_literals;

struct Case {
  const char* name;
  std::vector<std::string> sim_args;  // passed to `kart sim` through `kart up --sim-arg`
};

std::vector<std::string> plant(const std::string& kv) { return {"--plant-set", "vehicle." + kv}; }
std::vector<std::string> world(const std::string& kv) { return {"--set", "sim." + kv}; }
std::vector<std::string> join(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> all = {
      {"nominal", {}},
      {"grip_0.7g", plant("max_lat_accel_mps2=6.87")},
      {"steering_offset_1deg", world("feedback.steering_offset_deg=1")},
      {"speed_scale_+5%", world("feedback.speed_scale=1.05")},
      {"steering_noise_0.5deg", world("feedback.steering_noise_sigma_deg=0.5")},
      {"mount_pitch_+2deg", world("mount.pitch_deg=2")},
      {"dropout_10%", world("lidar.dropout_probability=0.1")},
      {"spurious_0.5%", world("lidar.spurious_fraction=0.005")},
      {"bumps_3cm", join(world("ground.bumps.height_m=0.03"), world("ground.bumps.wavelength_m=2"))},
      {"config_0.5m_low", world("mount.z_m=0.5")},
  };
  return all;
}

struct Lap {
  int exit_code = -1;
  std::string result, err;
  std::optional<double> lap_s;
  int hits = -1;
  bool off = true;
};

Lap drive(const Case& c) {
  const std::string dir = kart::test::temp_dir(std::string("robust-") + c.name);
  std::vector<std::string> argv = {kart::test::kart_bin(), "up", "--sim", "--lockstep", "--laps", "1", "--mode",
                                   "fast", "--report", dir + "/report.json", "--domain", "47", "--timeout-s", "300",
                                   "--sim-arg=--max-sim-time-s", "--sim-arg=150"};
  for (const auto& a : c.sim_args) argv.push_back("--sim-arg=" + a);
  const auto r = kart::test::run(argv, 360s);
  const std::string report = kart::test::read_file(dir + "/report.json");
  Lap lap;
  lap.exit_code = r.exit_code;
  lap.err = r.err;
  lap.result = kart::test::json_text(report, "result").value_or("no report");
  lap.hits = static_cast<int>(kart::test::json_number(report, "cone_hits").value_or(-1));
  lap.off = kart::test::json_bool(report, "off_track").value_or(true);
  const auto laps = kart::test::json_numbers(report, "lap_times_s");
  if (!laps.empty()) lap.lap_s = laps.front();
  std::printf("%-24s exit %d, %s, lap %s s, %d cone hits, %s\n", c.name, lap.exit_code, lap.result.c_str(),
              lap.lap_s ? std::to_string(*lap.lap_s).c_str() : "-", lap.hits, lap.off ? "OFF the track" : "on the track");
  std::fflush(stdout);
  return lap;
}

class Robustness : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
  }
};

TEST_F(Robustness, EachCaseDrivesACleanLapWithin15PercentOfNominal) {
  std::optional<double> nominal_s;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const Lap lap = drive(c);
    EXPECT_EQ(lap.exit_code, 0) << lap.result << ", " << lap.hits << " cone hits, off track " << lap.off << "\n"
                                << lap.err.substr(lap.err.size() > 3000 ? lap.err.size() - 3000 : 0);
    ASSERT_TRUE(lap.lap_s.has_value()) << "no lap time";
    if (!nominal_s) {
      nominal_s = lap.lap_s;  // the first case is the nominal one
      continue;
    }
    EXPECT_LE(*lap.lap_s, 1.15 * *nominal_s) << "nominal " << *nominal_s << " s";
  }
}

}  // namespace
