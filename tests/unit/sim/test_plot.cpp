#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "kart/sim/lap.hpp"
#include "kart/sim/plot.hpp"
#include "kart/sim/track_generator.hpp"

namespace fs = std::filesystem;
using namespace kart::sim;

namespace {

struct Counts {
  long red = 0, green = 0, blue = 0, yellow = 0;
};

Counts count_colours(const PlotImage& img) {
  Counts c;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.at(x, y);
      const int b = p[0], g = p[1], r = p[2];
      if (r > 180 && g < 60 && b < 60) ++c.red;
      if (g > 120 && r < 60 && b < 60) ++c.green;
      if (b > 150 && r < 60 && g < 110) ++c.blue;
      if (r > 200 && g > 160 && b < 60) ++c.yellow;
    }
  return c;
}

LapSummary drive_half_lap(const Track& t) {
  const kart::VehicleParams v;
  LapEvaluator eval(t, v);
  double time = 0.0;
  for (double s = 0.0; s < t.length_m / 2; s += 0.1, time += 0.02) {
    const kart::Pose2 c = t.pose_at(s);
    // 1 m left of the centreline so the green path is not hidden under the red line.
    eval.add(time, {c.x_m - std::sin(c.yaw_rad), c.y_m + std::cos(c.yaw_rad), c.yaw_rad}, 3.0 + 2.0 * std::sin(s / 20), 0.0);
  }
  return eval.summary();
}

}  // namespace

TEST(PlotTest, DrawsConesCentrelineAndPathInTheirColours) {
  const Track t = builtin_track();
  const LapSummary s = drive_half_lap(t);
  PlotOptions o;
  o.title = "builtin test";
  const PlotImage img = render_lap_plot(t, s, o);
  ASSERT_EQ(img.width, 1400);
  ASSERT_GT(img.height, 600);
  ASSERT_EQ(img.bgr.size(), static_cast<std::size_t>(img.width) * img.height * 3);
  const Counts c = count_colours(img);
  EXPECT_GT(c.red, 2000);     // the whole centreline
  EXPECT_GT(c.green, 2000);   // half a lap of path plus the speed trace
  EXPECT_GT(c.blue, 2000);    // about 215 cones each side
  EXPECT_GT(c.yellow, 2000);

  // Without a path there is no green beyond the legend swatch.
  const Counts empty = count_colours(render_lap_plot(t, LapSummary{}, o));
  EXPECT_LT(empty.green, 200);
  EXPECT_GT(empty.red, 2000);
}

TEST(PlotTest, WritesAPngAndReportsAnUnwritablePath) {
  const Track t = builtin_track();
  const fs::path dir = fs::temp_directory_path() / ("kart_plot_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path png = dir / "lap.png";
  write_lap_plot(t, drive_half_lap(t), png.string());
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 10000u);
  EXPECT_THROW(write_lap_plot(t, LapSummary{}, (dir / "missing" / "lap.png").string()), std::runtime_error);
  fs::remove_all(dir);
}
