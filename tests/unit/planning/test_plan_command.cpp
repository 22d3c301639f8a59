// `kart plan` run as a process on PNG files the test writes (a minimal PNG encoder: stored deflate blocks).
// Needs the binary at $KART_BIN; skipped without it.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "kart/planning/expansion_planner.hpp"
#include "track_grids.hpp"

namespace kart::planning {
namespace {

std::uint32_t crc32(const unsigned char* data, std::size_t n, std::uint32_t crc = 0xFFFFFFFFu) {
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc;
}

void put32(std::vector<unsigned char>& v, std::uint32_t x) {
  for (int s = 24; s >= 0; s -= 8) v.push_back(static_cast<unsigned char>(x >> s));
}

void chunk(std::vector<unsigned char>& png, const char* type, const std::vector<unsigned char>& data) {
  put32(png, static_cast<std::uint32_t>(data.size()));
  std::vector<unsigned char> body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  png.insert(png.end(), body.begin(), body.end());
  put32(png, crc32(body.data(), body.size()) ^ 0xFFFFFFFFu);
}

/// Writes an 8-bit PNG: `channels` 1 (grayscale) or 3 (RGB); pixels row-major.
void write_png(const std::string& path, int w, int h, int channels, const std::vector<unsigned char>& pixels) {
  std::vector<unsigned char> raw;
  for (int r = 0; r < h; ++r) {
    raw.push_back(0);  // filter: none
    raw.insert(raw.end(), pixels.begin() + static_cast<long>(r) * w * channels,
               pixels.begin() + static_cast<long>(r + 1) * w * channels);
  }
  std::vector<unsigned char> z = {0x78, 0x01};
  std::uint32_t a = 1, b = 0;
  for (unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  for (std::size_t off = 0; off < raw.size() || off == 0; off += 65535) {
    const std::size_t len = std::min<std::size_t>(65535, raw.size() - off);
    z.push_back(off + len >= raw.size() ? 1 : 0);
    z.push_back(static_cast<unsigned char>(len & 0xFF));
    z.push_back(static_cast<unsigned char>(len >> 8));
    z.push_back(static_cast<unsigned char>(~len & 0xFF));
    z.push_back(static_cast<unsigned char>((~len >> 8) & 0xFF));
    z.insert(z.end(), raw.begin() + static_cast<long>(off), raw.begin() + static_cast<long>(off + len));
    if (raw.empty()) break;
  }
  put32(z, (b << 16) | a);
  std::vector<unsigned char> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<unsigned char> ihdr;
  put32(ihdr, static_cast<std::uint32_t>(w));
  put32(ihdr, static_cast<std::uint32_t>(h));
  ihdr.insert(ihdr.end(), {8, static_cast<unsigned char>(channels == 1 ? 0 : 2), 0, 0, 0});
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", {});
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), static_cast<long>(png.size()));
}

struct CommandResult {
  int status = -1;
  std::string out, err;
};

CommandResult run(const std::string& args) {
  const char* bin = std::getenv("KART_BIN");
  const std::string err_file = (std::filesystem::temp_directory_path() / "kart_plan_test_err.txt").string();
  CommandResult r;
  const std::string cmd = std::string(bin) + " plan " + args + " 2>" + err_file;
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(f);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream e(err_file);
  r.err.assign(std::istreambuf_iterator<char>(e), {});
  return r;
}

class PlanCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* bin = std::getenv("KART_BIN");
    if (!bin || !std::filesystem::exists(bin)) GTEST_SKIP() << "KART_BIN not set or missing: kart plan not tested";
    dir = std::filesystem::temp_directory_path() / ("kart_plan_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
  }
  void TearDown() override {
    if (!dir.empty()) std::filesystem::remove_all(dir);
  }
  std::filesystem::path dir;
};

/// An image of a blurred track turning right as it goes up: forward is up (row decreases).
std::vector<unsigned char> track_image(int w, int h) {
  // Build it as a CostGrid (rows forward) and flip the rows: image row = h - 1 - grid row.
  CostGrid g = testing::arc_track(h, w, testing::ArcTrack{9.0, 1.0, false});
  std::vector<unsigned char> img(static_cast<std::size_t>(w) * h);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      img[static_cast<std::size_t>(h - 1 - r) * w + c] = static_cast<unsigned char>(std::lround(g.at(r, c) * 2.55));
  return img;
}

TEST_F(PlanCommandTest, PrintsTheExpectedJsonForATrackImage) {
  const int w = 161, h = 200;  // kart at row 100, column 80
  const std::vector<unsigned char> img = track_image(w, h);
  const std::string png = (dir / "track.png").string();
  write_png(png, w, h, 1, img);
  const CommandResult r = run(png + " --check-width 15 --max-expansions 60 --resolution 0.1");
  ASSERT_EQ(r.status, 0) << r.err;
  // Exactly one JSON object on one line: {"goal": {"row", "col"}, "path": [{"row", "col"}, ...]}.
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << r.out;
  EXPECT_EQ(r.out.rfind("{\"goal\":", 0), 0u) << r.out;
  nlohmann::json out;
  ASSERT_NO_THROW(out = nlohmann::json::parse(r.out)) << r.out;
  ASSERT_TRUE(out.is_object()) << r.out;
  EXPECT_EQ(out.size(), 2u) << r.out;
  const auto cell_of = [](const nlohmann::json& j) {
    EXPECT_EQ(j.size(), 2u) << j;
    return Cell{j.at("row").get<int>(), j.at("col").get<int>()};
  };
  std::vector<Cell> cells = {cell_of(out.at("goal"))};
  for (const auto& c : out.at("path")) cells.push_back(cell_of(c));
  ASSERT_EQ(cells.size(), 62u);  // the goal, then start + 60 steps
  const Cell goal = cells.front();
  cells.erase(cells.begin());
  EXPECT_EQ(cells.front(), (Cell{100, 80}));
  EXPECT_EQ(goal, cells.back());
  EXPECT_EQ(goal.row, 100 - 60);
  for (std::size_t i = 1; i < cells.size(); ++i) {
    EXPECT_EQ(cells[i].row, cells[i - 1].row - 1);
    EXPECT_LE(std::abs(cells[i].col - cells[i - 1].col), 7);
  }
  // The track turns right going up: the goal lies right of the kart, near the centreline 6 m ahead:
  // x = 6.6 m on the arc from x = 1 m with radius 9 m: 9 - sqrt(81 - 5.6^2) = 1.95 m to the right.
  EXPECT_NEAR((goal.col - 80) * 0.1, 1.95, 0.4);
  // The same as the library on the same costs (cost = round(pixel * 100 / 255)).
  CostGrid g = testing::empty_grid(h, w);
  for (std::size_t i = 0; i < img.size(); ++i) g.cost[i] = static_cast<std::int8_t>(std::lround(img[i] * 100.0 / 255.0));
  ExpansionPath lib;
  ExpansionParams p;
  p.check_width_cells = 15;
  p.max_expansions = 60;
  expansion_plan(g, Cell{100, 80}, -1, p, lib);
  EXPECT_EQ(cells, lib.cells);
}

TEST_F(PlanCommandTest, DrawsThePathIntoAPng) {
  const int w = 81, h = 80;
  const std::string png = (dir / "t.png").string(), out = (dir / "drawn.png").string();
  write_png(png, w, h, 1, track_image(w, h));
  const CommandResult r = run(png + " --check-width 9 --max-expansions 30 --draw " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream f(out, std::ios::binary);
  std::vector<unsigned char> head(24);
  f.read(reinterpret_cast<char*>(head.data()), 24);
  ASSERT_TRUE(f.good());
  EXPECT_EQ(head[1], 'P');
  const std::uint32_t width = (head[16] << 24) | (head[17] << 16) | (head[18] << 8) | head[19];
  EXPECT_EQ(width % static_cast<std::uint32_t>(w), 0u);  // drawn at an integer scale
}

TEST_F(PlanCommandTest, UserErrorsExitWithOneClearLine) {
  const std::string gray = (dir / "g.png").string(), rgb = (dir / "rgb.png").string();
  write_png(gray, 21, 20, 1, std::vector<unsigned char>(21 * 20, 10));
  write_png(rgb, 21, 20, 3, std::vector<unsigned char>(21 * 20 * 3, 10));
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {(dir / "missing.png").string() + " --check-width 5 --max-expansions 5", "no such file"},
      {rgb + " --check-width 5 --max-expansions 5", "8-bit grayscale"},
      {gray + " --check-width abc --max-expansions 5", "not an integer"},
      {gray + " --check-width 5 --max-expansions 5x", "not an integer"},
      {gray + " --check-width 0 --max-expansions 5", "--check-width"},
      {gray + " --check-width 5 --max-expansions 11", "--max-expansions"},  // only 10 rows above the kart
      {gray + " --check-width 5 --max-expansions 5 --resolution -1", "--resolution"},
      {gray + " --check-width 5 --max-expansions 5 --resolution nan", "--resolution"},
  };
  for (const Case& c : cases) {
    const CommandResult r = run(c.args);
    EXPECT_EQ(r.status, 1) << c.args;
    EXPECT_TRUE(r.out.empty()) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  // Exactly as many expansions as rows above the kart works.
  EXPECT_EQ(run(gray + " --check-width 5 --max-expansions 10").status, 0);
}

}  // namespace
}  // namespace kart::planning
