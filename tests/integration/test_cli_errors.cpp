// Bad setup input gets one clear line naming the problem and a non-zero exit: an unknown YAML key, a missing
// profile name, an XML file that does not parse, and subcommands that a program does not have.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "kart/common/config.hpp"
#include "kart/common/vehicle.hpp"
#include "process.hpp"

namespace {
using namespace std::chrono_literals;

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(ConfigTest, UnknownKeyIsRejectedWithItsName) {
  auto r = kart::config::Reader::from_string("vehicle:\n  wheelbase_m: 1.05\n  wheel_base_m: 1.1\n", "inline.yaml");
  auto v = r.child("vehicle");
  try {
    kart::load_vehicle(v);
    FAIL() << "an unknown key was accepted";
  } catch (const kart::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'wheel_base_m'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
}

TEST(ConfigTest, AKeyThatIsNotAPlainNameIsRejectedNotACrash) {
  // Found by the config fuzzer: a map used as a key.
  auto r = kart::config::Reader::from_string("vehicle:\n  ? {a: 1}\n  : 2\n", "inline.yaml");
  auto v = r.child("vehicle");
  try {
    kart::load_vehicle(v);
    FAIL() << "a map key was accepted";
  } catch (const kart::config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("a key must be a plain name"), std::string::npos) << e.what();
  }
}

TEST(ConfigTest, DegreesAreReadAsRadiansAndRangesAreChecked) {
  auto r = kart::config::Reader::from_string("vehicle:\n  max_steering_deg: 20\n", "inline.yaml");
  auto v = r.child("vehicle");
  EXPECT_NEAR(kart::load_vehicle(v).max_steering_rad, 20.0 * 3.14159265358979 / 180.0, 1e-9);
  auto bad = kart::config::Reader::from_string("vehicle:\n  wheelbase_m: -1\n", "inline.yaml");
  auto bv = bad.child("vehicle");
  EXPECT_THROW(kart::load_vehicle(bv), kart::config::ConfigError);
  auto wrong_type = kart::config::Reader::from_string("vehicle:\n  wheelbase_m: long\n", "inline.yaml");
  auto wv = wrong_type.child("vehicle");
  EXPECT_THROW(kart::load_vehicle(wv), kart::config::ConfigError);
}

TEST(ConfigTest, ShippedVehicleProfileLoads) {
  const auto v = kart::load_vehicle_file(std::string(KART_SOURCE_DIR) + "/profiles/kart/vehicle.yaml");
  EXPECT_DOUBLE_EQ(v.wheelbase_m, 1.05);
  EXPECT_NEAR(v.T_base_lidar.translation().z(), 0.75, 1e-12);
}

class CliErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kart::test::kart_bin().empty()) GTEST_SKIP() << "KART_BIN is not set";
    dir_ = kart::test::temp_dir("cli");
  }
  std::string dir_;
};

TEST_F(CliErrors, MissingParticipantProfileIsNamed) {
  const auto r = kart::test::run({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--count", "1",
                                  "--dds-participant-profile", "no_such_profile"},
                                 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no participant profile named 'no_such_profile'"), std::string::npos) << r.err;
}

TEST_F(CliErrors, XmlThatDoesNotParseIsAOneLineError) {
  const std::string bad = dir_ + "/broken.xml";
  std::ofstream(bad) << "<dds><profiles><participant profile_name=\"x\">\n  <rtps>\n</dds>\n";
  const auto r = kart::test::run({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--count", "1",
                                  "--dds-profiles", bad},
                                 60s);
  EXPECT_EQ(r.exit_code, 1);
  const auto pos = r.err.find("kart: error: " + bad + ": Fast DDS could not parse the XML profiles");
  EXPECT_NE(pos, std::string::npos) << r.err;
}

TEST_F(CliErrors, MissingProfilesFileIsNamed) {
  const auto r = kart::test::run({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--dds-profiles",
                                  dir_ + "/absent.xml"},
                                 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot open DDS profiles file"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
}

TEST_F(CliErrors, MultiHostProfileWithoutInterfaceSaysWhatIsMissing) {
  const auto r = kart::test::run({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--dds-profiles",
                                  kart::test::profiles_dir() + "/dds/multi_host.xml"},
                                 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--dds-interface"), std::string::npos) << r.err;
  const auto r2 = kart::test::run({kart::test::kart_bin(), "topic", "echo", "rt/kart/cmd", "--dds-profiles",
                                   kart::test::profiles_dir() + "/dds/multi_host.xml", "--dds-interface", "nope0"},
                                  60s);
  EXPECT_EQ(r2.exit_code, 1);
  EXPECT_NE(r2.err.find("network interface 'nope0' does not exist"), std::string::npos) << r2.err;
}

TEST_F(CliErrors, UnknownYamlKeyInAParticipantConfigStopsIt) {
  const std::string cfg = dir_ + "/vehicle.yaml";
  std::ofstream(cfg) << "vehicle:\n  wheelbase_m: 1.05\n  turbo: true\n";
  const auto r = kart::test::run({kart::test::kart_bin(), "check-config", "--vehicle", cfg}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown key 'turbo'"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
}

TEST_F(CliErrors, AFileWithoutItsSectionIsRefusedNotReadAsDefaults) {
  // An empty file, or a file of another kind, would otherwise leave every parameter at its built-in default.
  const std::string empty = dir_ + "/empty.yaml";
  std::ofstream(empty) << "";
  const std::string other = dir_ + "/other.yaml";
  std::ofstream(other) << "perception:\n  mode: fast\n";
  for (const std::string& f : {empty, other}) {
    const auto r = kart::test::run({kart::test::kart_bin(), "check-config", "--vehicle", f}, 60s);
    EXPECT_EQ(r.exit_code, 1) << f;
    EXPECT_NE(r.err.find("the file needs a top-level 'vehicle:' map"), std::string::npos) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
  }
  const auto r = kart::test::run({kart::test::kart_bin(), "sim", "--plant", empty, "--max-sim-time-s", "1"}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("the file needs a top-level 'vehicle:' map"), std::string::npos) << r.err;
}

TEST_F(CliErrors, SimulatorOverridesAndThePlantAreCheckedBeforeAnythingRuns) {
  const std::string kart = kart::test::kart_bin();
  // An override that names no key the simulator reads: refused with its name, in one line.
  auto r = kart::test::run({kart, "sim", "--set", "sim.mount.pich_deg=2", "--max-sim-time-s", "1"}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown key 'pich_deg'"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  r = kart::test::run({kart, "sim", "--set", "sim.mount.pitch_deg", "--max-sim-time-s", "1"}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("must be KEY.PATH=VALUE"), std::string::npos) << r.err;
  r = kart::test::run({kart, "sim", "--plant-set", "vehicle.max_lat_accel_mps2=-1", "--max-sim-time-s", "1"}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("acceleration limits must be positive"), std::string::npos) << r.err;
  r = kart::test::run({kart, "sim", "--plant", dir_ + "/absent.yaml", "--max-sim-time-s", "1"}, 60s);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("absent.yaml: cannot open the file"), std::string::npos) << r.err;
  // The plant is the simulated kart's: without the simulator there is none.
  r = kart::test::run({kart, "up", "--plant", kart::test::profiles_dir() + "/kart/vehicle.yaml"}, 60s);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("--plant is the simulated kart's: it needs --sim"), std::string::npos) << r.err;
}

TEST_F(CliErrors, SubcommandsNotBuiltSaySo) {
  // Every subcommand listed either works (answers --help) or says plainly that it is not built; none pretends to
  // work. Every planned subcommand of the product is built by now, so the list itself is checked too: each of the
  // product's subcommands must be listed (a build that dropped one, or a planned one that disappeared from the
  // help, fails here).
  const auto help = kart::test::run({kart::test::kart_bin(), "--help"}, 30s);
  ASSERT_EQ(help.exit_code, 0);
  std::istringstream in(help.out);
  std::set<std::string> listed;
  int built = 0;
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string name;
    words >> name;
    if (line.rfind("  ", 0) != 0 || name.empty() || name[0] == '-') continue;
    listed.insert(name);
    if (line.find("[not in this program]") != std::string::npos) {
      const auto r = kart::test::run({kart::test::kart_bin(), name}, 30s);
      EXPECT_EQ(r.exit_code, 2) << name;
      EXPECT_NE(r.err.find("kart " + name + ": not in this program"), std::string::npos) << r.err;
    } else {
      ++built;
      const auto r = kart::test::run({kart::test::kart_bin(), name, "--help"}, 30s);
      EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    }
  }
  EXPECT_GT(built, 0);
  for (const char* name : {"driver", "perception", "planner", "sim", "up", "view", "decode", "perceive", "plan",
                           "topic", "request", "check-config"})
    EXPECT_EQ(listed.count(name), 1u) << "kart " << name << " is not listed in kart --help:\n" << help.out;
}

// kart-driver, the kart computer's program (beside kart in the build's bin folder), has the driver and the
// operator's tools and names the other commands as not in it: it runs them nowhere, and says so.
TEST_F(CliErrors, KartDriverHasTheDriverAndTheToolsOnly) {
  const std::string driver_bin =
      (std::filesystem::path(kart::test::kart_bin()).parent_path() / "kart-driver").string();
  if (!std::filesystem::exists(driver_bin)) GTEST_SKIP() << driver_bin << " is not built";
  for (const char* name : {"driver", "topic", "request"}) {
    const auto r = kart::test::run({driver_bin, name, "--help"}, 30s);
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
  }
  for (const char* name : {"perception", "planner", "sim", "up"}) {
    const auto r = kart::test::run({driver_bin, name}, 30s);
    EXPECT_EQ(r.exit_code, 2) << name;
    EXPECT_NE(r.err.find(std::string("kart-driver ") + name + ": not in this program"), std::string::npos) << r.err;
  }
}

}  // namespace

namespace {
using namespace std::chrono_literals;

// The exit codes a script relies on: listed by --help of both commands that drive a run.
// `kart topic pub --replay` reads JSON lines: one that is not JSON, or lacks a field, or has one of the wrong
// kind, stops it with the file, the line and what is wrong, before anything is sent.
TEST_F(CliErrors, ARecordingThatIsNotRightIsRefusedWithItsLine) {
  const std::string guid = "01.0f.00.00.00.00.00.00.00.00.00.01|0.0.1.3";
  const std::string good = "{\"stamp_ns\":1700000000000000000,\"frame_id\":\"base\",\"steering_rad\":0.01,"
                           "\"steering_velocity\":0,\"speed_mps\":6.85,\"accel_mps2\":-0.5,\"jerk\":0,"
                           "\"source\":\"" + guid + "\",\"source_seq\":12}";
  auto with = [&](const std::string& from, const std::string& to) {
    std::string line = good;
    const auto at = line.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? line : line.replace(at, from.size(), to);
  };
  struct Case {
    std::string text;
    std::string error;
  };
  const std::vector<Case> cases = {
      {good + "\n{\"stamp_ns\": 17,", ":2: not JSON: [json.exception.parse_error"},
      {"\n\n[\"not\", \"an\", \"object\"]\n", ":3: not a JSON object: [\"not\",\"an\",\"object\"]"},
      {good + " trailing\n", ":1: not JSON:"},
      {with(",\"jerk\":0", "") + "\n", ":1: no \"jerk\" in the line"},
      {with("\"speed_mps\":6.85", "\"speed_mps\":\"fast\"") + "\n", ":1: \"speed_mps\" is not a number: \"fast\""},
      {with("\"source\":\"" + guid + "\"", "\"source\":7") + "\n", ":1: \"source\" is not a string: 7"},
      {with(guid, "nobody") + "\n", ":1: \"source\" is not a GUID: 'nobody'"},
      {with("1700000000000000000", "1.7e18") + "\n", ":1: \"stamp_ns\" is not an integer: 1.7e+18"},
      {with("\"source_seq\":12", "\"source_seq\":-1") + "\n", ":1: \"source_seq\" is out of range: -1"},
      {with("\"frame_id\":\"base\"", "\"frame_id\":[]") + "\n", ":1: \"frame_id\" is not a string: []"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string file = dir_ + "/recording" + std::to_string(i) + ".jsonl";
    std::ofstream(file) << cases[i].text;
    const auto r = kart::test::run({kart::test::kart_bin(), "topic", "pub", "rt/kart/cmd", "--replay", file,
                                    "--wait-readers", "0", "--timeout-s", "5"},
                                   60s);
    EXPECT_EQ(r.exit_code, 1) << cases[i].text << "\n" << r.err;
    EXPECT_NE(r.err.find("kart: error: " + file + cases[i].error), std::string::npos) << cases[i].text << "\n" << r.err;
    EXPECT_EQ(r.out.find("\"event\":\"sent\""), std::string::npos) << "sent from a bad recording:\n" << r.out;
  }
  // The good line is sent, with its stamp to the nanosecond.
  const std::string file = dir_ + "/recording.jsonl";
  std::ofstream(file) << with("1700000000000000000", "1700000000000000123") << "\n";
  const auto r = kart::test::run({kart::test::kart_bin(), "topic", "pub", "rt/kart/cmd", "--replay", file,
                                  "--wait-readers", "0", "--timeout-s", "5"},
                                 60s);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("{\"event\":\"sent\",\"topic\":\"rt/kart/cmd\",\"index\":0,\"stamp_ns\":1700000000000000123,"),
            std::string::npos)
      << r.out << r.err;
}

TEST_F(CliErrors, SimAndUpListTheirExitCodes) {
  for (const char* cmd : {"sim", "up"}) {
    const auto r = kart::test::run({kart::test::kart_bin(), cmd, "--help"}, 30s);
    EXPECT_EQ(r.exit_code, 0) << cmd;
    for (const char* text : {"Exit codes: 0 every lap completed", "3 the kart stopped before finishing",
                             "4 the simulated-time or wall-clock limit", "5 the kart left the track",
                             "6 the kart touched a cone"})
      EXPECT_NE(r.out.find(text), std::string::npos) << "kart " << cmd << " --help lacks '" << text << "':\n" << r.out;
  }
}

// --mode paper is the paper's method; --with names additions, and a wrong one is refused before anything starts.
TEST_F(CliErrors, MethodSwitchesAreCheckedAndListed) {
  const auto help = kart::test::run({kart::test::kart_bin(), "up", "--help"}, 30s);
  for (const char* name : {"fast-ground", "tuned-blur", "cone-normalise", "cone-links", "valley", "blind-zone-memory",
                           "turning-expansion", "speed-lookahead", "speed-policy", "dead-end-stop", "grid-checks",
                           "confirmed-corridor", "footprint-guard"})
    EXPECT_NE(help.out.find(std::string("  ") + name + ": "), std::string::npos) << name << "\n" << help.out;
  const auto bad = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--mode", "paper", "--with", "turbo",
                                    "--domain", "12"},
                                   30s);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("unknown addition 'turbo' in --with (known: fast-ground,"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find("started"), std::string::npos) << "a participant started:\n" << bad.err;
  const auto fast = kart::test::run({kart::test::kart_bin(), "up", "--sim", "--mode", "fast", "--with",
                                     "dead-end-stop", "--domain", "12"},
                                    30s);
  EXPECT_EQ(fast.exit_code, 1);
  EXPECT_NE(fast.err.find("--mode fast has every addition already"), std::string::npos) << fast.err;
  const auto links = kart::test::run({kart::test::kart_bin(), "planner", "--mode", "paper", "--with", "cone-links",
                                      "--domain", "12"},
                                     30s);
  EXPECT_EQ(links.exit_code, 1);
  EXPECT_NE(links.err.find("cone-links needs tuned-blur"), std::string::npos) << links.err;
}

}  // namespace
