// The main of every GoogleTest program: runs the tests, then tells ctest what happened by the exit code.
//   0  every case that ran passed and none was skipped
//   1  a case failed, or (under CI=true) a case was skipped that tests/allowed-skips.txt does not list
//   77 a case was skipped (GTEST_SKIP: a tool, a privilege or the shared data missing); ctest shows the program as
//      "Skipped" (SKIP_RETURN_CODE 77), never as passed
// The skipped cases are listed with their reasons at the end of the output.
#include <fnmatch.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#ifndef KART_ALLOWED_SKIPS_FILE
#error "KART_ALLOWED_SKIPS_FILE must name tests/allowed-skips.txt"
#endif

namespace {

struct Allowed {
  std::string pattern;
  std::string reason;
};

// Lines "PATTERN: reason"; PATTERN is a ctest name or a GoogleTest Suite.Case, with * and ? as in a shell.
std::vector<Allowed> read_allowed(const std::string& path) {
  std::vector<Allowed> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto colon = line.find(": ");
    if (colon == std::string::npos || colon == 0) continue;
    std::string reason = line.substr(colon + 2);
    if (reason.find_first_not_of(' ') == std::string::npos) continue;  // a listed skip needs its reason
    out.push_back({line.substr(0, colon), reason});
  }
  return out;
}

std::string skip_reason(const testing::TestResult& r) {
  for (int i = 0; i < r.total_part_count(); ++i) {
    const auto& part = r.GetTestPartResult(i);
    if (part.skipped()) return part.message();
  }
  return "(no reason given)";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  const testing::UnitTest& u = *testing::UnitTest::GetInstance();
  if (u.skipped_test_count() == 0) return rc;
  const bool ci = [] {
    const char* v = std::getenv("CI");
    return v && std::string(v) == "true";
  }();
  const auto allowed = read_allowed(KART_ALLOWED_SKIPS_FILE);
  int unlisted = 0;
  std::printf("\nKART-SKIPPED: %d case(s) did not run:\n", u.skipped_test_count());
  for (int s = 0; s < u.total_test_suite_count(); ++s) {
    const testing::TestSuite& suite = *u.GetTestSuite(s);
    for (int t = 0; t < suite.total_test_count(); ++t) {
      const testing::TestInfo& info = *suite.GetTestInfo(t);
      if (!info.should_run() || !info.result()->Skipped()) continue;
      const std::string name = std::string(suite.name()) + "." + info.name();
      const Allowed* listed = nullptr;
      for (const auto& a : allowed)
        if (fnmatch(a.pattern.c_str(), name.c_str(), 0) == 0) listed = &a;
      std::string reason = skip_reason(*info.result());
      while (!reason.empty() && (reason.back() == '\n' || reason.back() == ' ')) reason.pop_back();
      std::printf("  %s: %s%s\n", name.c_str(), reason.c_str(),
                  listed ? (" [allowed: " + listed->reason + "]").c_str() : "");
      if (!listed) ++unlisted;
    }
  }
  std::fflush(stdout);
  if (rc != 0) return rc;
  if (ci && unlisted > 0) {
    std::printf("KART-SKIPPED: under CI a skip is a failure unless listed in %s with its reason (%d unlisted)\n",
                KART_ALLOWED_SKIPS_FILE, unlisted);
    return 1;
  }
  return 77;
}
