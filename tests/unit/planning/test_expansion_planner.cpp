// The expansion planner (the paper's prose) on hand-made and blurred-cone grids, and the paper's pseudo-code.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "kart/planning/expansion_planner.hpp"
#include "track_grids.hpp"

namespace kart::planning {
namespace {

using testing::ArcTrack;
using testing::empty_grid;

ExpansionParams params_with(int width, int expansions, TieRule rule = TieRule::lower_neighbourhood) {
  ExpansionParams p;
  p.check_width_cells = width;
  p.max_expansions = expansions;
  p.tie_rule = rule;
  return p;
}

/// One step from (0, 20) into row 1 of a 3-row grid whose row 1 is `row1` (and row 2 `row2`).
Cell one_step(const std::vector<int>& row1, const std::vector<int>& row2, const ExpansionParams& p,
              bool pseudo = false) {
  CostGrid g = empty_grid(3, static_cast<int>(row1.size()));
  for (int c = 0; c < g.cols; ++c) {
    g.at(1, c) = static_cast<std::int8_t>(row1[c]);
    g.at(2, c) = static_cast<std::int8_t>(row2[c]);
  }
  ExpansionPath out;
  ExpansionParams one = p;
  one.max_expansions = 1;
  if (pseudo) paper_pseudocode_plan(g, Cell{0, 20}, 1, one, out);
  else expansion_plan(g, Cell{0, 20}, 1, one, out);
  return out.goal;
}

std::vector<int> row_of(int value, int cols = 41) { return std::vector<int>(cols, value); }

TEST(ExpansionPlannerTest, StraightValleyConvergesToTheFloorAndStaysThere) {
  // Centreline 0.4 m to the right of the kart (4 columns): the first window (half 7) reaches it.
  CostGrid g = testing::straight_track(300, 200, -0.4);
  ExpansionPath out;
  const ExpansionParams p = params_with(15, 120);
  expansion_plan(g, Cell{150, 100}, 1, p, out);
  ASSERT_EQ(out.cells.size(), 121u);
  EXPECT_EQ(out.steps, 120);
  EXPECT_FALSE(out.reached_grid_edge);
  EXPECT_EQ(out.cells.front(), (Cell{150, 100}));
  const int floor_col = g.col_of(-0.4);
  for (std::size_t i = 1; i < out.cells.size(); ++i) {
    EXPECT_EQ(out.cells[i].row, 150 + static_cast<int>(i));
    EXPECT_NEAR(out.cells[i].col, floor_col, 1) << "step " << i;
  }
  EXPECT_EQ(out.goal, out.cells.back());
  EXPECT_NEAR(out.goal_x_m, 0.6 + 12.0, 1e-9);
  EXPECT_DOUBLE_EQ(out.goal_x_m, g.cell_x_m(out.goal.row));
  EXPECT_DOUBLE_EQ(out.goal_y_m, g.cell_y_m(out.goal.col));
  EXPECT_NEAR(out.goal_y_m, -0.4, 0.11);
}

TEST(ExpansionPlannerTest, CurveFollowsTheArcOfTheValley) {
  for (bool left : {true, false}) {
    const ArcTrack track{15.0, 3.0, left};
    CostGrid g = testing::arc_track(300, 300, track);
    ExpansionPath out;
    expansion_plan(g, Cell{150, 150}, 1, params_with(15, 120), out);
    ASSERT_EQ(out.steps, 120);
    double worst = 0.0;
    for (const Cell& c : out.cells) worst = std::max(worst, track.distance_m(g.cell_x_m(c.row), g.cell_y_m(c.col)));
    EXPECT_LT(worst, 0.35) << (left ? "left" : "right") << " turn: path leaves the valley floor";
    // At x = 12.6 m the arc of radius 15 m from x = 3 m is 3.45 m to the side.
    EXPECT_NEAR(std::abs(out.goal_y_m), 15.0 - std::sqrt(15.0 * 15.0 - 9.6 * 9.6), 0.35);
    EXPECT_EQ(out.goal_y_m > 0.0, left);
  }
}

TEST(ExpansionPlannerTest, TiesBreakTowardLeastDeviation) {
  // Two cells of cost 0 in a row of 50: the one closer to the previous node (column 20) wins, on either side.
  std::vector<int> r = row_of(50);
  r[17] = 0;
  r[22] = 0;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 22);
  r = row_of(50);
  r[19] = 0;
  r[24] = 0;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 19);
  // A flat row: straight ahead (deviation 0).
  EXPECT_EQ(one_step(row_of(30), row_of(30), params_with(15, 1)).col, 20);
  // Least cost first: a cheaper cell farther away beats a dearer one close by.
  r = row_of(50);
  r[21] = 10;
  r[26] = 9;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 26);
}

TEST(ExpansionPlannerTest, EqualDeviationTieGoesToTheLowerCostNeighbourhood) {
  std::vector<int> r = row_of(60);
  r[18] = 0;
  r[22] = 0;
  std::vector<int> next(41, 90);
  for (int c = 0; c < 20; ++c) next[c] = 10;  // the left is open in the row after
  ExpansionParams p = params_with(15, 1);
  EXPECT_EQ(one_step(r, next, p).col, 18);
  std::reverse(next.begin(), next.end());  // now the right is open
  EXPECT_EQ(one_step(r, next, p).col, 22);
}

TEST(ExpansionPlannerTest, EqualDeviationTieFallsBackToThePreviousStepThenTheSmallerColumn) {
  // Step 1 is forced one column right (only cheap cell); step 2 has an equal-deviation tie around column 21
  // with identical neighbourhoods, so the lower_neighbourhood rule cannot decide and the previous step does.
  CostGrid g = empty_grid(4, 41, 0.1, 50);
  g.at(1, 21) = 0;
  g.at(2, 19) = 0;
  g.at(2, 23) = 0;
  for (int c = 0; c < 41; ++c) g.at(3, c) = 50;
  ExpansionPath out;
  expansion_plan(g, Cell{0, 20}, 1, params_with(15, 2), out);
  EXPECT_EQ(out.cells[1].col, 21);
  EXPECT_EQ(out.cells[2].col, 23);
  EXPECT_EQ(out.ties_equal_deviation, 1);
  // The start_column rule sends the same tie back towards the start column (20).
  expansion_plan(g, Cell{0, 20}, 1, params_with(15, 2, TieRule::start_column), out);
  EXPECT_EQ(out.cells[2].col, 19);
  // No previous sideways step and the node on the start column: the smaller column index.
  CostGrid h = empty_grid(3, 41, 0.1, 50);
  h.at(1, 18) = 0;
  h.at(1, 22) = 0;
  expansion_plan(h, Cell{0, 20}, 1, params_with(15, 1, TieRule::previous_step), out);
  EXPECT_EQ(out.goal.col, 18);
}

TEST(ExpansionPlannerTest, WindowEdgeIsInclusiveAndNothingBeyondItIsSeen) {
  // half = 7: column 27 is the window's right edge, column 28 is outside it.
  std::vector<int> r = row_of(50);
  r[27] = 0;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 27);
  r = row_of(50);
  r[28] = 0;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 20);
  r = row_of(50);
  r[13] = 0;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 13);
  r[13] = 50;
  r[12] = 0;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 20);
  // An even width has the paper's half_width = width / 2 either side.
  r = row_of(50);
  r[27] = 0;
  EXPECT_EQ(one_step(r, row_of(0), params_with(14, 1)).col, 27);
}

TEST(ExpansionPlannerTest, WallsAtTheWindowEdgeAreNeverEntered) {
  // A flat corridor whose walls (100) stand exactly on the window's edges around the start column, with a cheap
  // slot behind each wall that is one column out of reach: the path stays inside the corridor.
  CostGrid g = empty_grid(60, 41, 0.1, 20);
  for (int r = 0; r < g.rows; ++r) {
    g.at(r, 13) = 100;
    g.at(r, 27) = 100;
    g.at(r, 12) = 0;
    g.at(r, 28) = 0;
  }
  ExpansionPath out;
  expansion_plan(g, Cell{0, 20}, 1, params_with(15, 50), out);
  for (const Cell& c : out.cells) {
    EXPECT_GT(c.col, 13);
    EXPECT_LT(c.col, 27);
  }
}

TEST(ExpansionPlannerTest, WindowIsClippedAtTheGridSides) {
  // Start next to the left edge with the cheapest column at 0: the clipped window still finds it, and the
  // path runs along column 0 without reading outside the grid.
  CostGrid g = empty_grid(30, 20, 0.1, 40);
  for (int r = 0; r < g.rows; ++r) g.at(r, 0) = 5;
  ExpansionPath out;
  expansion_plan(g, Cell{0, 2}, 1, params_with(15, 20), out);
  for (std::size_t i = 1; i < out.cells.size(); ++i) EXPECT_EQ(out.cells[i].col, 0);
  for (int r = 0; r < g.rows; ++r) g.at(r, 19) = 1;  // and the right edge
  expansion_plan(g, Cell{0, 17}, 1, params_with(15, 20), out);
  for (std::size_t i = 1; i < out.cells.size(); ++i) EXPECT_EQ(out.cells[i].col, 19);
}

TEST(ExpansionPlannerTest, LastRowEndsTheExpansionEarly) {
  CostGrid g = empty_grid(10, 20, 0.1, 0);
  ExpansionPath out;
  expansion_plan(g, Cell{5, 10}, 1, params_with(5, 20), out);
  EXPECT_EQ(out.steps, 4);
  EXPECT_TRUE(out.reached_grid_edge);
  EXPECT_EQ(out.goal, (Cell{9, 10}));
  expansion_plan(g, Cell{5, 10}, -1, params_with(5, 20), out);  // forward is up in an image
  EXPECT_EQ(out.steps, 5);
  EXPECT_EQ(out.goal, (Cell{0, 10}));
  expansion_plan(g, Cell{5, 10}, -1, params_with(5, 5), out);
  EXPECT_FALSE(out.reached_grid_edge);
}

TEST(ExpansionPlannerTest, UnknownCellsCostAsMuchAsAnObstacle) {
  std::vector<int> r = row_of(99);
  r[20] = -1;
  EXPECT_NE(one_step(r, row_of(0), params_with(15, 1)).col, 20);  // 99 beats unknown (100)
  r = row_of(100);
  r[20] = -1;
  r[21] = -1;
  EXPECT_EQ(one_step(r, row_of(0), params_with(15, 1)).col, 20);  // unknown ties with 100: least deviation
  ExpansionParams lenient = params_with(15, 1);
  lenient.unknown_cost = 50;
  r = row_of(60);
  r[25] = -1;
  EXPECT_EQ(one_step(r, row_of(0), lenient).col, 25);
}

TEST(ExpansionPlannerTest, PseudocodeMissesACheapCellRightOfThePreviousNode) {
  // Previous node at column 20 costs 50 ahead; column 23 costs 0; the rest 80. The prose takes the cheapest
  // cell (23). Algorithm 1 scans left to right: after it has taken column 20 (deviation 0) no cell on the right
  // can satisfy `deviation < least deviation`, however cheap.
  std::vector<int> r = row_of(80);
  r[20] = 50;
  r[23] = 0;
  const ExpansionParams p = params_with(15, 1);
  EXPECT_EQ(one_step(r, row_of(0), p).col, 23);
  EXPECT_EQ(one_step(r, row_of(0), p, true).col, 20);
  // Mirrored to the left, both agree: the asymmetry is the pseudo-code's.
  r = row_of(80);
  r[20] = 50;
  r[17] = 0;
  EXPECT_EQ(one_step(r, row_of(0), p).col, 17);
  EXPECT_EQ(one_step(r, row_of(0), p, true).col, 17);
}

TEST(ExpansionPlannerTest, PseudocodeDrivesStraightIntoTheWallOfARightTurn) {
  // On a right turn every row's cheaper cells lie right of the previous node: the pseudo-code never moves right.
  const ArcTrack track{12.0, 2.0, false};
  CostGrid g = testing::arc_track(300, 300, track);
  ExpansionPath prose, pseudo;
  expansion_plan(g, Cell{150, 150}, 1, params_with(15, 100), prose);
  paper_pseudocode_plan(g, Cell{150, 150}, 1, params_with(15, 100), pseudo);
  const int prose_max = *std::max_element(prose.costs.begin(), prose.costs.end());
  const int pseudo_max = *std::max_element(pseudo.costs.begin(), pseudo.costs.end());
  EXPECT_LT(prose_max, 40);
  EXPECT_GE(pseudo_max, 80) << "the pseudo-code should run into the outer wall";
  EXPECT_LT(pseudo.goal.col, prose.goal.col - 20) << "the pseudo-code should fall behind on the right turn";
}

/// A corridor as a blurred track looks: cost 10 per cell of distance from its centreline (saturating at 100, the
/// walls), the centreline running forward from (0, start_col) to (turn_row, start_col), then to the right (+cols)
/// to `right_col`, and with `back` from there back towards row 0 (a hairpin).
CostGrid corridor(int rows, int cols, int start_col, int turn_row, int right_col, bool back) {
  CostGrid g = empty_grid(rows, cols);
  std::vector<std::array<int, 4>> segments = {{0, start_col, turn_row, start_col}, {turn_row, start_col, turn_row, right_col}};
  if (back) segments.push_back({turn_row, right_col, 0, right_col});
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      double best = 1e9;
      for (const auto& s : segments) {
        const double vr = s[2] - s[0], vc = s[3] - s[1];
        const double t = std::clamp(((r - s[0]) * vr + (c - s[1]) * vc) / (vr * vr + vc * vc), 0.0, 1.0);
        best = std::min(best, std::hypot(r - (s[0] + t * vr), c - (s[1] + t * vc)));
      }
      g.at(r, c) = static_cast<std::int8_t>(std::min(100.0, 10.0 * best));
    }
  }
  return g;
}

TEST(TurningExpansionTest, FollowsARightAngleTheRowByRowExpansionCannot) {
  const CostGrid g = corridor(200, 200, 60, 80, 199, false);
  ExpansionParams p = params_with(15, 190);
  ExpansionPath rows_only;
  expansion_plan(g, Cell{20, 60}, 1, p, rows_only);
  p.follow_turns = true;
  ExpansionPath turning;
  turning_expansion_plan(g, Cell{20, 60}, p, turning);
  // Row by row, the path runs into the end wall of the corridor; turning, it follows the corridor to the right.
  int worst_rows = 0, worst_turning = 0;
  for (int c : rows_only.costs) worst_rows = std::max(worst_rows, c);
  for (int c : turning.costs) worst_turning = std::max(worst_turning, c);
  EXPECT_EQ(worst_rows, 100);
  EXPECT_LE(worst_turning, 50) << "the corner was cut through its wall";
  EXPECT_GT(turning.goal.col, 60 + 60) << "the goal should lie far along the right arm";
  EXPECT_NEAR(turning.goal.row, 80, 10);
}

TEST(TurningExpansionTest, GoesRoundAHairpinAndComesBack) {
  // A hairpin 6 m across (60 cells between the legs), as the built-in track's.
  const CostGrid g = corridor(200, 200, 60, 120, 120, true);
  ExpansionParams p = params_with(15, 300);
  p.follow_turns = true;
  ExpansionPath out;
  turning_expansion_plan(g, Cell{20, 60}, p, out);
  for (std::size_t i = 0; i < out.costs.size(); ++i) ASSERT_LE(out.costs[i], 50) << "step " << i << " hit the wall";
  // The return leg: the goal is on the far side, heading back towards row 0.
  EXPECT_GT(out.goal.col, 60 + 50);
  EXPECT_LT(out.goal.row, 120 - 40);
  const Cell& before = out.cells[out.cells.size() - 11];
  EXPECT_LT(out.goal.row, before.row) << "the last steps should run back";
}

TEST(TurningExpansionTest, TurnsBackOnlyAfterASidewaysLegOfUTurnMinCells) {
  // Inside a tight corner the least-cost window can drag the path round after a short sideways stretch and send it
  // back down beside its own start: here a corridor forward to row 30, right for only 15 cells (1.5 m) and back
  // towards row 0, its return leg merging with the leg the path started in. Turning back there is refused; a real
  // hairpin (the test above: 60 cells between the legs) still gets its turn back.
  const CostGrid g = corridor(200, 200, 60, 30, 75, true);
  ExpansionParams p = params_with(15, 120);
  p.follow_turns = true;
  ExpansionPath guarded, unguarded;
  turning_expansion_plan(g, Cell{10, 60}, p, guarded);
  p.u_turn_min_cells = 0;
  turning_expansion_plan(g, Cell{10, 60}, p, unguarded);
  int lowest_guarded = 1000, lowest_unguarded = 1000;
  for (std::size_t i = 15; i < guarded.cells.size(); ++i) lowest_guarded = std::min(lowest_guarded, guarded.cells[i].row);
  for (std::size_t i = 15; i < unguarded.cells.size(); ++i)
    lowest_unguarded = std::min(lowest_unguarded, unguarded.cells[i].row);
  EXPECT_LT(lowest_unguarded, 15) << "without the guard the path should run back beside its start";
  EXPECT_GE(lowest_guarded, 22) << "the path ran back down the corridor it started in";
}

TEST(TurningExpansionTest, OnAStraightValleyItIsTheRowByRowExpansion) {
  const CostGrid g = testing::straight_track(300, 200, -0.4);
  ExpansionParams p = params_with(15, 120);
  ExpansionPath rows_only, turning;
  expansion_plan(g, Cell{150, 100}, 1, p, rows_only);
  p.follow_turns = true;
  turning_expansion_plan(g, Cell{150, 100}, p, turning);
  EXPECT_EQ(turning.cells, rows_only.cells);
}

TEST(ExpansionPlannerTest, RejectsMalformedInput) {
  CostGrid g = empty_grid(10, 10);
  ExpansionPath out;
  const ExpansionParams p = params_with(5, 3);
  EXPECT_THROW(expansion_plan(g, Cell{10, 5}, 1, p, out), std::invalid_argument);
  EXPECT_THROW(expansion_plan(g, Cell{5, -1}, 1, p, out), std::invalid_argument);
  EXPECT_THROW(expansion_plan(g, Cell{5, 5}, 0, p, out), std::invalid_argument);
  g.cost.pop_back();
  EXPECT_THROW(expansion_plan(g, Cell{5, 5}, 1, p, out), std::invalid_argument);
  EXPECT_THROW(paper_pseudocode_plan(g, Cell{5, 5}, 1, p, out), std::invalid_argument);
}

TEST(ExpansionPlannerTest, ParamsAreValidatedAndLoadedStrictly) {
  auto r = config::Reader::from_string("check_width_cells: 9\nmax_expansions: 40\ntie_rule: start_column\n");
  const ExpansionParams p = load_expansion(r);
  EXPECT_EQ(p.check_width_cells, 9);
  EXPECT_EQ(p.max_expansions, 40);
  EXPECT_EQ(p.tie_rule, TieRule::start_column);
  auto bad_key = config::Reader::from_string("check_width: 9\n");
  EXPECT_THROW(load_expansion(bad_key), config::ConfigError);
  auto bad_rule = config::Reader::from_string("tie_rule: coin_toss\n");
  EXPECT_THROW(load_expansion(bad_rule), config::ConfigError);
  auto zero = config::Reader::from_string("max_expansions: 0\n");
  EXPECT_THROW(load_expansion(zero), config::ConfigError);
  auto u_turn = config::Reader::from_string("u_turn_min_cells: 40\n");
  EXPECT_EQ(load_expansion(u_turn).u_turn_min_cells, 40);
  auto bad_u_turn = config::Reader::from_string("u_turn_min_cells: -1\n");
  EXPECT_THROW(load_expansion(bad_u_turn), config::ConfigError);
  auto turns = config::Reader::from_string("follow_turns: true\nturn_window_cells: 12\nturn_angle_deg: 60\n");
  const ExpansionParams t = load_expansion(turns);
  EXPECT_TRUE(t.follow_turns);
  EXPECT_EQ(t.turn_window_cells, 12);
  EXPECT_DOUBLE_EQ(t.turn_angle_deg, 60.0);
  auto flat_angle = config::Reader::from_string("turn_angle_deg: 40\n");
  EXPECT_THROW(load_expansion(flat_angle), config::ConfigError);
}

}  // namespace
}  // namespace kart::planning
