#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kart/common/config.hpp"
#include "kart/planning/confirmed_corridor.hpp"
#include "track_grids.hpp"

using kart::CostGrid;
using kart::control::PathPoint;
using namespace kart::planning;

namespace {

/// 25 m ahead, 10 m wide, 0.1 m cells, the base 5 m from the rear edge.
CostGrid empty_grid() { return kart::planning::testing::grid_at(300, 100, -5.0, 5.0); }

/// Cones every `spacing` metres along y = `y` from x0 to x1, each the core of a blurred cone: cost 70 and more
/// within 0.25 m (0.85 sigma for the narrowest blur perception uses, 0.3 m).
void cone_line(CostGrid& g, double y, double x0, double x1, double spacing) {
  for (double x = x0; x <= x1 + 1e-9; x += spacing)
    for (double dx = -0.25; dx <= 0.2501; dx += 0.05)
      for (double dy = -0.25; dy <= 0.2501; dy += 0.05)
        if (dx * dx + dy * dy <= 0.25 * 0.25) g.at(g.row_of(x + dx), g.col_of(y + dy)) = 100;
}

struct Path {
  std::vector<PathPoint> points;
  std::vector<double> arc;
};
Path straight_path(double y, double length) {
  Path p;
  for (double x = 0.0; x <= length + 1e-9; x += 0.1) {
    p.points.push_back({x, y});
    p.arc.push_back(x);
  }
  return p;
}

}  // namespace

TEST(ConfirmedCorridor, BothBoundariesInViewConfirmTheWholePath) {
  CostGrid g = empty_grid();
  cone_line(g, 2.0, -2.0, 24.0, 5.0);  // cones 5 m apart: the Formula Student rules' largest spacing
  cone_line(g, -2.0, 0.5, 24.5, 5.0);  // staggered on the other side
  const Path p = straight_path(0.0, 20.0);
  const ConfirmResult r = confirm_corridor(g, p.points, p.arc, ConfirmParams{});
  EXPECT_TRUE(r.all_confirmed);
  EXPECT_DOUBLE_EQ(r.confirmed_arc_m, 20.0);
}

TEST(ConfirmedCorridor, ABoundaryThatEndsLimitsWhatIsConfirmed) {
  CostGrid g = empty_grid();
  cone_line(g, 2.0, -2.0, 24.0, 4.0);
  cone_line(g, -2.0, -2.0, 10.0, 4.0);  // the right boundary's last cone seen is 10 m ahead
  const Path p = straight_path(0.0, 20.0);
  const ConfirmParams params;
  const ConfirmResult r = confirm_corridor(g, p.points, p.arc, params);
  EXPECT_FALSE(r.all_confirmed);
  EXPECT_EQ(r.unconfirmed_side, -1);
  // The last cone covers stations up to along_m beyond it (its core reaches 0.25 m further), to a station step.
  EXPECT_NEAR(r.confirmed_arc_m, 10.0 + params.along_m + 0.25, params.station_step_m);
}

TEST(ConfirmedCorridor, AGapOfAMissedConeIsNotConfirmedALegalGapIs) {
  // Cones 4 m apart on the left, one of them missing (an 8 m gap from 6 to 14 m): the stations in the middle of
  // the gap are more than along_m from any cone.
  CostGrid g = empty_grid();
  cone_line(g, 2.0, -2.0, 6.0, 4.0);
  cone_line(g, 2.0, 14.0, 24.0, 4.0);
  cone_line(g, -2.0, -2.0, 24.0, 4.0);
  const Path p = straight_path(0.0, 20.0);
  const ConfirmResult r = confirm_corridor(g, p.points, p.arc, ConfirmParams{});
  EXPECT_FALSE(r.all_confirmed);
  EXPECT_EQ(r.unconfirmed_side, +1);
  EXPECT_GT(r.confirmed_arc_m, 8.5);
  EXPECT_LT(r.confirmed_arc_m, 10.5);
  // A path away from both boundaries (outside the track, 6 m to the left) is confirmed nowhere past the start.
  const Path outside = straight_path(4.8, 20.0);
  CostGrid lone = empty_grid();
  cone_line(lone, -2.0, -2.0, 24.0, 4.0);
  const ConfirmResult o = confirm_corridor(lone, outside.points, outside.arc, ConfirmParams{});
  EXPECT_FALSE(o.all_confirmed);
  EXPECT_NEAR(o.confirmed_arc_m, ConfirmParams{}.start_arc_m, 0.11);
}

TEST(ConfirmedCorridor, OffConfirmsEverythingAndBadParamsAreRefused) {
  const CostGrid g = empty_grid();  // no boundary at all
  const Path p = straight_path(0.0, 20.0);
  ConfirmParams params;
  params.enabled = false;
  EXPECT_TRUE(confirm_corridor(g, p.points, p.arc, params).all_confirmed);
  params.enabled = true;
  EXPECT_FALSE(confirm_corridor(g, p.points, p.arc, params).all_confirmed);
  params.lateral_m = params.min_lateral_m;
  EXPECT_THROW(params.validate(), kart::config::ConfigError);
  params = {};
  params.evidence_cost = 0;
  EXPECT_THROW(params.validate(), kart::config::ConfigError);
}
