#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <unistd.h>

#include "kart/sim/track_loaders.hpp"

namespace fs = std::filesystem;
using namespace kart::sim;

namespace {

fs::path tracks_dir() {
  const char* env = std::getenv("KART_DATA_DIR");
  return fs::path(env && *env ? env : KART_DATA_DIR_DEFAULT) / "tracks";
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<Point2> centre_points(const Track& t) {
  std::vector<Point2> c;
  for (const auto& p : t.centreline) c.push_back({p.x_m, p.y_m});
  return c;
}

/// Checks what every loaded track must satisfy; `fs_widths` for Formula Student layouts.
void expect_plausible(const Track& t, bool fs_widths) {
  SCOPED_TRACE(t.name);
  ASSERT_GE(t.centreline.size(), 20u);
  EXPECT_GT(t.length_m, 40.0);
  EXPECT_GE(t.left_boundary.size(), 3u);
  EXPECT_GE(t.right_boundary.size(), 3u);
  // Ordered boundaries: no long jumps between successive points and no crossing of the two sides.
  for (const auto* side : {&t.left_boundary, &t.right_boundary}) {
    for (std::size_t i = 1; i < side->size(); ++i)
      EXPECT_LT(std::hypot((*side)[i].x_m - (*side)[i - 1].x_m, (*side)[i].y_m - (*side)[i - 1].y_m), 12.0) << i;
  }
  EXPECT_FALSE(geometry::polylines_intersect(t.left_boundary, t.has_lap, t.right_boundary, t.has_lap));
  EXPECT_FALSE(geometry::self_intersects(centre_points(t), t.has_lap));
  // Centreline spacing about 0.5 m, s increasing.
  for (std::size_t i = 1; i < t.centreline.size(); ++i) {
    EXPECT_GT(t.centreline[i].s_m, t.centreline[i - 1].s_m);
    EXPECT_NEAR(t.centreline[i].s_m - t.centreline[i - 1].s_m, 0.5, 0.1);
  }
  // The start lies in the corridor, and the centreline heads the way the car faces.
  EXPECT_TRUE(t.inside(t.start.x_m, t.start.y_m, 1.0));
  const TrackProjection p = t.project(t.start.x_m, t.start.y_m);
  EXPECT_GT(std::cos(p.heading_rad - t.start.yaw_rad), 0.7);
  if (fs_widths) {
    std::vector<double> widths;
    for (const auto& c : t.centreline) {
      if (!t.has_lap && (c.s_m < 2.0 || c.s_m > t.length_m - 2.0)) continue;  // end walls of open tracks
      widths.push_back(c.width_left_m + c.width_right_m);
      EXPECT_GE(c.width_left_m + c.width_right_m, 2.5) << "at s=" << c.s_m;
      EXPECT_LE(c.width_left_m + c.width_right_m, 8.0) << "at s=" << c.s_m;
    }
    std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
    EXPECT_GE(widths[widths.size() / 2], 2.5);
    EXPECT_LE(widths[widths.size() / 2], 6.0);
  }
}

struct Expected {
  const char* file;
  bool closed;
  double min_length_m, max_length_m;
};

// What each shared layout really is (looked at in the plots): all closed circuits but the acceleration run,
// which is a 75 m straight with a braking zone ending in a wall of cones.
const Expected kExpected[] = {
    {"eufs/B_shape_02_03_2023.csv", true, 110, 135},  {"eufs/FSDS_Training.csv", true, 360, 400},
    {"eufs/Hairpin_02_03_2023.csv", true, 45, 60},    {"eufs/Jellybean_02_03_2023.csv", true, 55, 70},
    {"eufs/QR_Nov_2022.csv", true, 115, 140},         {"eufs/peanut.csv", true, 95, 115},
    {"eufs/small_oval.csv", true, 90, 110},           {"eufs/small_track.csv", true, 135, 160},
    {"fssim/FSG.yaml", true, 290, 320},               {"fssim/FSI.yaml", true, 200, 230},
    {"fssim/thin.yaml", true, 170, 200},              {"fssim/acceleration.yaml", false, 170, 180},
};

}  // namespace

TEST(TrackLoaderTest, LoadsEverySharedTrackFile) {
  if (!fs::exists(tracks_dir())) GTEST_SKIP() << "no shared track data at " << tracks_dir();
  for (const Expected& e : kExpected) {
    SCOPED_TRACE(e.file);
    const Track t = load_track_file((tracks_dir() / e.file).string());
    EXPECT_EQ(t.has_lap, e.closed);
    EXPECT_GE(t.length_m, e.min_length_m);
    EXPECT_LE(t.length_m, e.max_length_m);
    expect_plausible(t, true);
  }
}

TEST(TrackLoaderTest, SkidpadFigureEightIsRejectedAsNotOneCorridor) {
  const fs::path p = tracks_dir() / "fssim/skidpad.yaml";
  if (!fs::exists(p)) GTEST_SKIP() << "no shared track data at " << p;
  try {
    load_track_file(p.string());
    FAIL() << "skidpad loaded as a single corridor";
  } catch (const TrackError& e) {
    EXPECT_NE(std::string(e.what()).find("skidpad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cross"), std::string::npos) << e.what();
  }
}

TEST(TrackLoaderTest, ShuffledConesRecoverTheSameCentreline) {
  if (!fs::exists(tracks_dir())) GTEST_SKIP() << "no shared track data at " << tracks_dir();
  std::mt19937 rng(1234);
  for (const char* file : {"eufs/FSDS_Training.csv", "eufs/small_track.csv", "eufs/peanut.csv", "eufs/B_shape_02_03_2023.csv"}) {
    SCOPED_TRACE(file);
    const std::string text = read(tracks_dir() / file);
    const Track original = load_track_text(text, TrackFormat::cone_csv, {}, file);
    std::vector<std::string> lines;
    std::istringstream in(text);
    std::string header, line;
    std::getline(in, header);
    while (std::getline(in, line))
      if (!line.empty()) lines.push_back(line);
    std::shuffle(lines.begin(), lines.end(), rng);
    std::string shuffled;  // no header this time: it is optional
    for (const auto& l : lines) shuffled += l + "\n";
    const Track t = load_track_text(shuffled, TrackFormat::cone_csv, {}, "shuffled");
    EXPECT_EQ(t.has_lap, original.has_lap);
    EXPECT_NEAR(t.length_m, original.length_m, 0.01 * original.length_m);
    const std::vector<Point2> ref = centre_points(original);
    double worst = 0.0;
    for (const auto& c : t.centreline) worst = std::max(worst, geometry::distance_to_polyline(ref, {c.x_m, c.y_m}, true));
    EXPECT_LT(worst, 0.15);
  }
}

TEST(TrackLoaderTest, FssimYamlFromMemoryMatchesTheFile) {
  const fs::path p = tracks_dir() / "fssim/FSG.yaml";
  if (!fs::exists(p)) GTEST_SKIP() << "no shared track data at " << p;
  const Track a = load_track_file(p.string());
  const Track b = load_track_text(read(p), TrackFormat::automatic, {}, "mem");
  EXPECT_EQ(a.cones.size(), b.cones.size());
  EXPECT_DOUBLE_EQ(a.length_m, b.length_m);
  EXPECT_EQ(std::count_if(a.cones.begin(), a.cones.end(), [](const Cone& c) { return c.kind == ConeKind::big_orange; }), 4);
}

namespace {
/// An FSSIM acceleration layout: a straight 3.8 m wide, cones every 5 m up to a wall of orange cones at 100 m,
/// photocells at 0 m and at `finish_x` (none with a negative value).
std::string acceleration_yaml(double finish_x) {
  std::string left = "cones_left:\n", right = "cones_right:\n", wall = "cones_orange:\n";
  for (int x = 0; x <= 95; x += 5) {
    left += "  - [" + std::to_string(x) + ", 1.9]\n";
    right += "  - [" + std::to_string(x) + ", -1.9]\n";
  }
  for (double y : {-1.9, -0.95, 0.0, 0.95, 1.9}) wall += "  - [100.0, " + std::to_string(y) + "]\n";
  std::string tk = "tk_device:\n  - [0.0, 2.4]\n  - [0.0, -2.4]\n";
  if (finish_x >= 0.0)
    tk += "  - [" + std::to_string(finish_x) + ", 2.4]\n  - [" + std::to_string(finish_x) + ", -2.4]\n";
  return left + right + wall + tk + "starting_pose_front_wing: [-2.0, 0.0, 0.0]\n";
}
}  // namespace

TEST(TrackLoaderTest, AnOpenFssimLayoutsLastPhotocellLineIsItsFinishWithTheBrakingZoneBehind) {
  const Track t = load_track_text(acceleration_yaml(40.0), TrackFormat::fssim_yaml, {}, "accel");
  ASSERT_FALSE(t.has_lap);
  EXPECT_NEAR(t.finish_s_m, t.project(40.0, 0.0).s_m, 0.2);
  EXPECT_GT(t.finish_s_m, 30.0);
  EXPECT_LT(t.finish_s_m, t.length_m - 40.0);
  // Without a photocell line before the end, the end is the finish.
  EXPECT_EQ(load_track_text(acceleration_yaml(-1.0), TrackFormat::fssim_yaml, {}, "accel").finish_s_m, -1.0);
  // A photocell given as anything but [x, y] is refused, with its line.
  std::string bad = acceleration_yaml(-1.0);
  bad.replace(bad.find("tk_device:\n  - [0.0, 2.4]"), std::string("tk_device:\n  - [0.0, 2.4]").size(),
              "tk_device:\n  - [0.0]");
  EXPECT_THROW(load_track_text(bad, TrackFormat::fssim_yaml, {}, "accel"), TrackError);
}

namespace {
std::string error_of(const std::string& text, TrackFormat format) {
  try {
    load_track_text(text, format, {}, "bad.txt");
  } catch (const TrackError& e) {
    return e.what();
  }
  return "";
}
std::string ring_csv(int per_side, double radius_m = 20.0) {
  std::ostringstream o;
  o << "tag,x,y,direction,x_variance,y_variance,xy_covariance\n";
  for (int i = 0; i < per_side; ++i) {
    const double a = 2 * M_PI * i / per_side - M_PI / 2;
    o << "blue," << (radius_m - 2) * std::cos(a) << "," << (radius_m - 2) * std::sin(a) + radius_m << ",0,0,0,0\n";
    o << "yellow," << (radius_m + 2) * std::cos(a) << "," << (radius_m + 2) * std::sin(a) + radius_m << ",0,0,0,0\n";
  }
  o << "car_start,0,0,0,0,0,0\n";
  return o.str();
}
}  // namespace

TEST(TrackLoaderTest, MalformedConeCsvNamesTheLineAndReason) {
  std::string e = error_of("tag,x,y,direction,x_variance,y_variance,xy_covariance\nblue,1,2,0,0,0,0\nblue,1.5,abc,0,0,0,0\n",
                           TrackFormat::cone_csv);
  EXPECT_NE(e.find("bad.txt:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("bad number 'abc'"), std::string::npos) << e;
  e = error_of("blue,1,2\n\nred,3,4\n", TrackFormat::cone_csv);
  EXPECT_NE(e.find("bad.txt:3: unknown tag 'red'"), std::string::npos) << e;
  e = error_of("blue,1,2\nyellow,1\n", TrackFormat::cone_csv);
  EXPECT_NE(e.find("bad.txt:2: missing column"), std::string::npos) << e;
  e = error_of("blue,1,2\nblue,2,2\nyellow,1,-2\nyellow,2,-2\ncar_start,0,0,0\n", TrackFormat::cone_csv);
  EXPECT_NE(e.find("too few cones"), std::string::npos) << e;
  e = error_of("blue,1,2\nyellow,1,-2,nan\n", TrackFormat::cone_csv);
  EXPECT_NE(e.find("bad.txt:2: bad number 'nan'"), std::string::npos) << e;
  e = error_of("car_start,0,0,0\ncar_start,1,0,0\n", TrackFormat::cone_csv);
  EXPECT_NE(e.find("bad.txt:2: a second car_start"), std::string::npos) << e;
}

TEST(TrackLoaderTest, HeaderRepeatedInsideTheFileIsSkippedOtherTagRowsAreNot) {
  // Published EUFS layouts joined from two files carry the header again in the middle.
  const std::string full = ring_csv(40);
  const std::string header = "tag,x,y,direction,x_variance,y_variance,xy_covariance\n";
  const std::size_t mid = full.find('\n', full.size() / 2) + 1;
  const std::string twice = full.substr(0, mid) + header + full.substr(mid);
  const Track a = load_track_text(full, TrackFormat::cone_csv, {}, "ring");
  const Track b = load_track_text(twice, TrackFormat::cone_csv, {}, "ring-twice");
  EXPECT_EQ(a.cones.size(), b.cones.size());
  EXPECT_DOUBLE_EQ(a.length_m, b.length_m);
  // A shorter header (tag,x,y) is a header too, in any letter case.
  EXPECT_EQ(load_track_text(full.substr(0, mid) + "TAG,X,Y\n" + full.substr(mid), TrackFormat::cone_csv, {}, "r")
                .cones.size(),
            a.cones.size());
  // A row that starts with "tag" but names other columns is refused with its line.
  std::string bad = full.substr(0, mid) + "tag,y,x\n" + full.substr(mid);
  const std::size_t bad_line = static_cast<std::size_t>(std::count(full.begin(), full.begin() + mid, '\n')) + 1;
  const std::string e = error_of(bad, TrackFormat::cone_csv);
  EXPECT_NE(e.find("bad.txt:" + std::to_string(bad_line) + ": a header row whose columns"), std::string::npos) << e;
}

TEST(TrackLoaderTest, SidesThatCannotBeOrderedAreRejected) {
  // The left side has a 60 m hole: no walk along it reaches the far cones.
  std::string text = "car_start,0,0,0\n";
  for (int i = 0; i < 6; ++i) text += "blue," + std::to_string(2 * i) + ",2\n";
  for (int i = 0; i < 6; ++i) text += "blue," + std::to_string(70 + 2 * i) + ",2\n";
  for (int i = 0; i < 40; ++i) text += "yellow," + std::to_string(2 * i) + ",-2\n";
  const std::string e = error_of(text, TrackFormat::cone_csv);
  EXPECT_NE(e.find("left cones cannot be ordered"), std::string::npos) << e;
}

TEST(TrackLoaderTest, RingOfConesBecomesAClosedCircuit) {
  const Track t = load_track_text(ring_csv(40), TrackFormat::cone_csv, {}, "ring");
  EXPECT_TRUE(t.has_lap);
  // The cones are on circles of 18 and 22 m: the centreline is near the 20 m circle (polygon chords shorten it).
  EXPECT_NEAR(t.length_m, 2 * M_PI * 20.0, 1.5);
  for (const auto& c : t.centreline) {
    EXPECT_NEAR(std::hypot(c.x_m, c.y_m - 20.0), 20.0, 0.25);
    EXPECT_NEAR(c.width_left_m + c.width_right_m, 4.0, 0.3);
  }
  EXPECT_NEAR(t.centreline.front().x_m, 0.0, 0.5);  // starts at the car
  const TrackProjection p = t.project(0.0, 41.0);  // top of the ring, 1 m outside the centre: to the right
  EXPECT_NEAR(p.lateral_m, -1.0, 0.1);
  EXPECT_NEAR(p.s_m, t.length_m / 2, 1.0);
  EXPECT_TRUE(t.inside(0.0, 41.0));
  EXPECT_FALSE(t.inside(0.0, 43.5));
  EXPECT_NEAR(t.cross_track_error_m(0.0, 38.5), 1.5, 0.1);
  const auto k = t.nearest_cone(0.0, 22.0 + 20.0 + 0.1);
  ASSERT_TRUE(k.has_value());
  EXPECT_EQ(t.cones[*k].kind, ConeKind::right);
}

TEST(TrackLoaderTest, MalformedFssimYamlNamesTheLine) {
  std::string e = error_of("cones_left:\n- [1.0, 2.0]\n- [x, 2.0]\ncones_right: []\n", TrackFormat::fssim_yaml);
  EXPECT_NE(e.find("bad.txt:3: bad number 'x'"), std::string::npos) << e;
  e = error_of("cones_left: [[1, 2]]\ncones_right: [[1, -2]]\nbogus: 1\n", TrackFormat::fssim_yaml);
  EXPECT_NE(e.find("bad.txt:3: unknown key 'bogus'"), std::string::npos) << e;
  e = error_of("cones_left: [[1, 2]\n", TrackFormat::fssim_yaml);
  EXPECT_NE(e.find("YAML does not parse"), std::string::npos) << e;
  e = error_of("cones_left:\n- [1.0]\ncones_right: []\n", TrackFormat::fssim_yaml);
  EXPECT_NE(e.find("bad.txt:2: a cone must be [x, y]"), std::string::npos) << e;
  e = error_of("cones_left: [[1, 2], [2, 2]]\ncones_right: [[1, -2], [2, -2]]\n", TrackFormat::fssim_yaml);
  EXPECT_NE(e.find("too few cones"), std::string::npos) << e;
}

TEST(TrackLoaderTest, CentrelineCsvWithScaleAndConeSpacing) {
  std::ostringstream o;
  o << "# x_m,y_m,w_tr_right_m,w_tr_left_m\n";
  for (int i = 0; i < 72; ++i) {
    const double a = 2 * M_PI * i / 72;
    o << 60 * std::cos(a) << "," << 60 * std::sin(a) << ",6.0,5.0\n";
  }
  TrackLoadOptions opt;
  opt.scale = 0.5;
  opt.cone_spacing_m = 2.5;
  const Track t = load_track_text(o.str(), TrackFormat::automatic, opt, "circle.csv");
  EXPECT_TRUE(t.has_lap);
  EXPECT_NEAR(t.length_m, 2 * M_PI * 30.0, 0.5);
  EXPECT_NEAR(t.min_width_m(), 5.5, 1e-6);
  // Cones on both boundaries about 2.5 m apart (counter-clockwise: left is inside).
  const auto left = std::count_if(t.cones.begin(), t.cones.end(), [](const Cone& c) { return c.kind == ConeKind::left; });
  EXPECT_NEAR(static_cast<double>(left), 2 * M_PI * 27.5 / 2.5, 2.0);
  for (const Cone& c : t.cones) {
    const double r = std::hypot(c.x_m, c.y_m);
    EXPECT_NEAR(r, c.kind == ConeKind::left ? 27.5 : 33.0, 0.1);
  }
  opt.closed = 0;
  EXPECT_FALSE(load_track_text(o.str(), TrackFormat::centreline_csv, opt, "circle.csv").has_lap);
  const std::string e = error_of("1,2,3,4\n2,2,3\n", TrackFormat::centreline_csv);
  EXPECT_NE(e.find("bad.txt:2: missing column"), std::string::npos) << e;
  EXPECT_NE(error_of("# c\n1,2,3,4\n2,y,3,4\n3,3,3,3\n", TrackFormat::centreline_csv).find("bad.txt:3: bad number 'y'"),
            std::string::npos);
}

TEST(TrackLoaderTest, FormatByExtensionAndUnreadableFile) {
  EXPECT_THROW(load_track_file("/nonexistent/track.csv"), TrackError);
  EXPECT_THROW(parse_track_format("xml"), TrackError);
  EXPECT_EQ(parse_track_format("fssim"), TrackFormat::fssim_yaml);
  const fs::path dir = fs::temp_directory_path() / ("kart_track_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream(dir / "ring.csv") << ring_csv(30);
  }
  const Track t = load_track_file((dir / "ring.csv").string());
  EXPECT_EQ(t.name, "ring");
  EXPECT_TRUE(t.has_lap);
  // Round trip through the CSV writer.
  const Track back = load_track_text(to_cone_csv(t), TrackFormat::cone_csv, {}, "back");
  EXPECT_NEAR(back.length_m, t.length_m, 0.05);
  fs::remove_all(dir);
}
