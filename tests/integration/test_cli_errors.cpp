// Bad setup input gets one clear line naming the problem and a non-zero exit: an unknown YAML key, a missing
// profile name, an XML file that does not parse, and subcommands that are not built yet.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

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
    if (line.find("[not built yet]") != std::string::npos) {
      const auto r = kart::test::run({kart::test::kart_bin(), name}, 30s);
      EXPECT_EQ(r.exit_code, 2) << name;
      EXPECT_NE(r.err.find("kart " + name + ": not built yet"), std::string::npos) << r.err;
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

}  // namespace
