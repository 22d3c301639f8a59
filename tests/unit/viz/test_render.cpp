// The live view's renderer on a known scene: where the path, the goal, the kart and the unknown cells must appear,
// which grey the costs get, and that bad scene content is shown as such instead of crashing.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "kart/viz/render.hpp"

namespace {
using kart::CostGrid;
using kart::viz::PointBase;
namespace colour = kart::viz::colour;

// An 81 x 21 grid of 0.1 m laid out as perception lays its grid: centred on the LiDAR (base x 0.6 m), odd counts so
// that the LiDAR is in cell (40, 10). Free everywhere, a wall of cost 100 along each side (columns 2 and 18, rows
// 5..75), a block of unknown cells at the far left corner (rows 76..80, columns 0..4).
constexpr double kLidarX_m = 0.6;
CostGrid corridor() {
  CostGrid g;
  g.rows = 81;
  g.cols = 21;
  g.resolution_m = 0.1;
  g.origin_x_m = kLidarX_m - (g.rows / 2 + 0.5) * g.resolution_m;
  g.origin_y_m = 0.0 + (g.cols / 2 + 0.5) * g.resolution_m;
  g.cost.assign(static_cast<std::size_t>(g.rows) * g.cols, 0);
  for (int r = 5; r <= 75; ++r) g.at(r, 2) = g.at(r, 18) = 100;
  for (int r = 76; r < 81; ++r)
    for (int c = 0; c <= 4; ++c) g.at(r, c) = -1;
  g.quality = kart::GridQuality::ok;
  g.stamp_ns = 1'700'000'000'000'000'000LL;
  return g;
}

// A straight path from the LiDAR's cell forward along the middle column, as the planner gives it (cell centres).
std::vector<PointBase> straight_path(const CostGrid& g, int last_row) {
  std::vector<PointBase> path;
  for (int r = g.rows / 2; r <= last_row; ++r) path.push_back({g.cell_x_m(r), g.cell_y_m(g.cols / 2)});
  return path;
}

cv::Vec3b at(const cv::Mat& img, cv::Point p) { return img.at<cv::Vec3b>(p.y, p.x); }
bool is_grey(const cv::Vec3b& v) { return v[0] == v[1] && v[1] == v[2]; }

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    options_.scale = 4;
    grid_ = corridor();
    path_ = straight_path(grid_, 70);
    scene_.grid = &grid_;
    scene_.grid_age_s = 0.042;
    scene_.path_base = path_;
    scene_.goal_base = path_.back();
    scene_.state = kart::viz::KartState{5.2, 0.05, true, kart::viz::StopState::armed, "", 0, 0.01};
    scene_.command = kart::viz::DriveCommand{6.0, 0.04, 0.5, 0.02};
    scene_.frame = 17;
  }
  kart::viz::RenderOptions options_;
  CostGrid grid_;
  std::vector<PointBase> path_;
  kart::viz::Scene scene_;
};

TEST_F(RenderTest, LayoutIsTheScaledGridWithThePanelOnItsRight) {
  kart::viz::Renderer r(options_);
  const cv::Mat& img = r.render(scene_);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.rows, 81 * 4);
  EXPECT_EQ(img.cols, 21 * 4 + options_.panel_width_px);
  EXPECT_EQ(r.layout().grid_px, cv::Rect(0, 0, 84, 324));
  EXPECT_EQ(r.layout().panel_px, cv::Rect(84, 0, options_.panel_width_px, 324));
}

TEST_F(RenderTest, PathGoalKartAndUnknownCellsAreWhereTheyMustBe) {
  kart::viz::Renderer r(options_);
  const cv::Mat& img = r.render(scene_);
  const int s = options_.scale;
  // The path, between the kart marker (its apex 0.8 m ahead of the LiDAR) and the goal ring (0.4 m radius), on top
  // of the steering lines that start at the apex.
  for (int row : {52, 56, 60}) EXPECT_EQ(at(img, kart::viz::cell_pixel(grid_, s, row, 10)), colour::kPath) << row;
  // Nothing of the path's colour beside it, half a metre to the left (the wall is further out).
  EXPECT_NE(at(img, kart::viz::cell_pixel(grid_, s, 56, 5)), colour::kPath);
  // The goal's cross at its centre, over the path's end.
  EXPECT_EQ(at(img, kart::viz::cell_pixel(grid_, s, 70, 10)), colour::kGoal);
  // The kart marker on the LiDAR's cell, (rows/2, cols/2): a triangle 1.2 m long, its centroid there, apex forward.
  EXPECT_EQ(kart::viz::lidar_row(grid_), 40);
  EXPECT_EQ(kart::viz::lidar_col(grid_), 10);
  EXPECT_EQ(at(img, kart::viz::cell_pixel(grid_, s, 40, 10)), colour::kKart);
  EXPECT_EQ(at(img, kart::viz::cell_pixel(grid_, s, 46, 10)), colour::kKart);
  EXPECT_EQ(at(img, kart::viz::cell_pixel(grid_, s, 37, 12)), colour::kKart) << "wide at its base, behind";
  EXPECT_NE(at(img, kart::viz::cell_pixel(grid_, s, 47, 12)), colour::kKart) << "narrow at its apex, ahead";
  EXPECT_NE(at(img, kart::viz::cell_pixel(grid_, s, 34, 10)), colour::kKart) << "nothing behind the marker";
  // Unknown cells: every pixel of the block, and none elsewhere.
  for (int row = 76; row < 81; ++row)
    for (int col = 0; col <= 4; ++col)
      EXPECT_EQ(at(img, kart::viz::cell_pixel(grid_, s, row, col)), colour::kUnknown) << row << "," << col;
  EXPECT_NE(at(img, kart::viz::cell_pixel(grid_, s, 75, 0)), colour::kUnknown);
}

TEST_F(RenderTest, FreeAndOccupiedCellsAreDifferentGreys) {
  kart::viz::Renderer r(options_);
  const cv::Mat& img = r.render(scene_);
  const cv::Vec3b free = at(img, kart::viz::cell_pixel(grid_, options_.scale, 10, 6));
  const cv::Vec3b wall_left = at(img, kart::viz::cell_pixel(grid_, options_.scale, 10, 2));
  const cv::Vec3b wall_right = at(img, kart::viz::cell_pixel(grid_, options_.scale, 30, 18));
  EXPECT_TRUE(is_grey(free));
  EXPECT_TRUE(is_grey(wall_left));
  EXPECT_EQ(free[0], kart::viz::grey_of_cost(0));
  EXPECT_EQ(wall_left[0], kart::viz::grey_of_cost(100));
  EXPECT_EQ(wall_right, wall_left);
  EXPECT_GT(wall_left[0] - free[0], 200) << "occupied must stand out from free";
  // Intermediate costs get intermediate greys, in order.
  EXPECT_LT(kart::viz::grey_of_cost(20), kart::viz::grey_of_cost(60));
  EXPECT_EQ(kart::viz::grey_of_cost(120), kart::viz::grey_of_cost(100));
  // No colour of the markers is a grey, so a grey pixel is always a cost.
  for (const cv::Vec3b& c : {colour::kUnknown, colour::kPath, colour::kGoal, colour::kKart, colour::kSteering,
                             colour::kCommand, colour::kPanel})
    EXPECT_FALSE(is_grey(c));
}

TEST_F(RenderTest, PathPixelsFollowTheCurve) {
  // A path curving right (negative y): its colour must appear right of the centre column at its far end.
  std::vector<PointBase> curve;
  for (int i = 0; i <= 14; ++i) {
    const double x = kLidarX_m + 0.1 * i;
    curve.push_back({x, -0.004 * i * i});
  }
  scene_.path_base = curve;
  scene_.goal_base.reset();
  kart::viz::Renderer r(options_);
  const cv::Mat& img = r.render(scene_);
  const cv::Point2d end = kart::viz::base_to_pixel(grid_, options_.scale, curve.back());
  EXPECT_GT(end.x, kart::viz::cell_pixel(grid_, options_.scale, 20, 10).x + 4 * options_.scale);
  EXPECT_EQ(at(img, cv::Point(static_cast<int>(std::lround(end.x)), static_cast<int>(std::lround(end.y)))),
            colour::kPath);
}

TEST_F(RenderTest, PanelHasTextAndTheGridAreaDoesNotLeakIntoIt) {
  kart::viz::Renderer r(options_);
  const cv::Mat& img = r.render(scene_);
  const cv::Mat panel = img(r.layout().panel_px);
  int text_pixels = 0;
  for (int y = 0; y < panel.rows; ++y)
    for (int x = 0; x < panel.cols; ++x) text_pixels += panel.at<cv::Vec3b>(y, x) != colour::kPanel;
  EXPECT_GT(text_pixels, 500) << "the panel has no text";
  // The panel's first column is background where no text runs (text starts 10 px in).
  EXPECT_EQ(panel.at<cv::Vec3b>(panel.rows / 2, 0), colour::kPanel);
}

TEST_F(RenderTest, RenderingAgainReusesTheImage) {
  kart::viz::Renderer r(options_);
  const uchar* first = r.render(scene_).data;
  scene_.frame = 18;
  EXPECT_EQ(r.render(scene_).data, first);
}

TEST_F(RenderTest, NoGridYetShowsThePlaceholderArea) {
  options_.placeholder_rows = 11;
  options_.placeholder_cols = 7;
  kart::viz::Renderer r(options_);
  scene_.grid = nullptr;
  const cv::Mat& img = r.render(scene_);
  EXPECT_EQ(img.rows, 11 * 4);
  EXPECT_EQ(img.cols, 7 * 4 + options_.panel_width_px);
  EXPECT_EQ(at(img, cv::Point(5, 5)), colour::kNoGrid);
  EXPECT_EQ(at(img, cv::Point(27, 43)), colour::kNoGrid) << "no path or kart without a grid";
}

TEST_F(RenderTest, AMalformedGridOrNonFinitePointsAreNotDrawnAndDoNotCrash) {
  CostGrid bad = grid_;
  bad.cost.resize(10);  // fewer costs than cells
  scene_.grid = &bad;
  kart::viz::Renderer r(options_);
  const cv::Mat& img = r.render(scene_);
  EXPECT_EQ(at(img, cv::Point(2, 2)), colour::kNoGrid);

  scene_.grid = &grid_;
  std::vector<PointBase> broken = path_;
  broken[5] = {NAN, 0.0};
  broken[6] = {INFINITY, 1.0};
  scene_.path_base = broken;
  scene_.goal_base = PointBase{NAN, NAN};
  scene_.state->steering_rad = NAN;
  const cv::Mat& img2 = r.render(scene_);
  // The segments either side of the gap are drawn; the goal is not.
  EXPECT_EQ(at(img2, kart::viz::cell_pixel(grid_, options_.scale, 60, 10)), colour::kPath);
  EXPECT_NE(at(img2, kart::viz::cell_pixel(grid_, options_.scale, 70, 10)), colour::kGoal);
}

TEST(RenderOptionsTest, BadOptionsAreRejectedWithTheirName) {
  kart::viz::RenderOptions o;
  o.scale = 0;
  try {
    kart::viz::Renderer r(o);
    FAIL() << "scale 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scale"), std::string::npos) << e.what();
  }
  o.scale = 2;
  o.panel_width_px = 20;
  EXPECT_THROW(kart::viz::Renderer{o}, std::invalid_argument);
}

}  // namespace
