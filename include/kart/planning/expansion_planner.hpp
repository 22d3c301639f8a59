#pragma once
// The paper's expansion planner, as its prose describes it (section "Path Planning"):
//   from a start cell, take one row per step in the direction `row_step` (+1 in a CostGrid, where rows grow
//   forward; -1 in an image where forward is up). In each new row look at the window of columns
//   [prev - half, prev + half], half = check_width_cells / 2 (integer division, as the paper's half_width), centred
//   on the previous node; take the cell of least cost; among equal costs the one of least deviation |col - prev|.
//   After max_expansions steps the last node is the goal.
//
// Rules the paper leaves open, decided here:
// * Tie at equal deviation on both sides (prev - d and prev + d cost the same and nothing closer is as cheap):
//   TieRule picks the side (see below); when that rule cannot decide, the side the previous step moved to, then
//   the side of the start column, then the smaller column index.
// * Grid edge, sideways: the window is clipped to the grid's columns (cells outside the grid do not exist, they
//   are not candidates).
// * Grid edge, ahead: when the next row would leave the grid before max_expansions steps, the expansion stops
//   there; the last node reached is the goal and `reached_grid_edge` says so (steps < max_expansions).
// * Unknown cells (-1) and any value outside 0..100 cost `unknown_cost` (default 100, the same as an obstacle).
//
// An even check_width_cells gives a window of check_width_cells + 1 cells (the paper's half_width either side);
// use odd widths for a window of exactly check_width_cells.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "kart/common/config.hpp"
#include "kart/common/types.hpp"

namespace kart::planning {

/// A grid cell, (row, col) as in CostGrid.
struct Cell {
  int row = 0;
  int col = 0;
  bool operator==(const Cell&) const = default;
};

/// How a tie at equal deviation on both sides is broken.
enum class TieRule : std::uint8_t {
  /// Default. The side whose neighbourhood is cheaper: the sum of costs over the window centred on each candidate,
  /// in the candidate's row and the row after it. It points the path into the more open side of the track
  /// (e.g. past a single cone standing in the middle of the valley).
  lower_neighbourhood,
  /// The side the last sideways step moved to (keeps the path's curvature consistent through a turn).
  previous_step,
  /// The side of the start column (the kart's heading): keeps the path near the middle of the grid.
  start_column,
};

const char* to_string(TieRule rule);

struct ExpansionParams {
  /// cells. Width of the window searched in each row. 15 cells = 1.5 m at 0.1 m: half = 7 cells, so the path can
  /// move sideways up to 7 cells per row (a heading of up to about 80 deg), enough to follow a 6 m radius turn
  /// across the whole horizon, while a 0.7 m reach cannot jump a blurred cone wall (about 1 m thick) in one row.
  int check_width_cells = 15;
  /// rows. Steps forward: 190 rows = 19 m at 0.1 m, within the VLP-16's reliable range for 0.7 m cones and
  /// inside the 20 m forward half of the default 401-row grid; the speed policy needs this horizon to stop from 10 m/s.
  int max_expansions = 190;
  TieRule tie_rule = TieRule::lower_neighbourhood;
  /// Cost given to unknown cells (-1) and to out-of-range values: 100 = as bad as an obstacle.
  int unknown_cost = 100;
  /// Fast mode: the expansion turns its marching axis with the path (turning_expansion_plan). Off: the paper's
  /// row-by-row expansion, which cannot follow a turn of more than about 80 degrees (a hairpin).
  bool follow_turns = false;
  /// The axis turns when the path, over the last turn_window_cells steps, heads more than turn_angle_deg away from it.
  int turn_window_cells = 10;
  double turn_angle_deg = 55.0;
  /// ... or when the turn_probe_cells straight ahead cost more than 1 / turn_probe_ratio times those straight to
  /// one side (and by more than 10 per cell): 30 cells = 3 m, about half a kart track's width, so that in a
  /// straight the sideways probe reaches the wall and at the far wall of a corner the forward one does.
  int turn_probe_cells = 30;
  double turn_probe_ratio = 0.5;
  /// A turn back onto the reverse of the axis before the last turn (forward, sideways, back: a hairpin) only after
  /// the path has marched this far along the sideways axis. Inside a tight corner the window's least cost can drag
  /// the path round after one short sideways stretch and send it back down the corridor the kart is in; a real
  /// hairpin's legs lie at least twice its radius apart (a 3 m radius still gives more than 4 m on the sideways
  /// leg between the two 55 deg turns), so 25 cells = 2.5 m refuses the first and keeps the second.
  int u_turn_min_cells = 25;

  void validate() const;
};

/// Reads an `expansion:` map (check_width_cells, max_expansions, tie_rule, unknown_cost). Unknown keys rejected.
ExpansionParams load_expansion(config::Reader& reader);

/// The planner's result: cells from the start to the goal (start first).
struct ExpansionPath {
  std::vector<Cell> cells;
  std::vector<int> costs;      ///< cost of each cell as the planner saw it (unknown -> unknown_cost)
  Cell goal;                   ///< the last cell
  int steps = 0;               ///< expansions done (== max_expansions unless reached_grid_edge)
  bool reached_grid_edge = false;
  int ties_equal_deviation = 0;  ///< how many steps needed the tie rule
  double goal_x_m = 0.0;       ///< goal in `base` (CostGrid::cell_x_m / cell_y_m)
  double goal_y_m = 0.0;

  /// Reserves room for max_expansions + 1 cells so that planning does not allocate.
  void reserve(int max_expansions);
};

/// The cost the planner uses for a stored value: 0..100 as is, anything else (-1 unknown) `unknown_cost`.
inline int planning_cost(std::int8_t value, int unknown_cost) {
  return (value >= 0 && value <= 100) ? int(value) : unknown_cost;
}

/// The prose algorithm. Requires a well-formed grid (rows * cols == cost.size()) and `start` inside it;
/// row_step must be +1 or -1. Throws std::invalid_argument otherwise (callers validate first).
/// Does not allocate when `out` has been reserved for params.max_expansions.
void expansion_plan(const CostGrid& grid, Cell start, int row_step, const ExpansionParams& params,
                    ExpansionPath& out);

/// Algorithm 1 of the paper as printed: one combined condition `cost <= least_cost and |dev| < least_dev`,
/// scanning the window left to right, so a cell right of the previous node is taken only if it is closer than the
/// best cell already taken on its left, however cheap it is. Kept to show the difference. The only changes:
/// the window is clipped to the grid, the loop does max_expansions steps (the printed `0 to max_expansions`
/// would do one more) and it stops at the grid's last row, like expansion_plan.
/// The expansion with a turning axis: the same step rule (the least cost in a window across the marching
/// direction, then the least deviation), but the marching direction is one of the grid's four axes (forward, left,
/// right, back) and turns to the one nearest to the path's heading whenever the path, over the last
/// turn_window_cells steps, heads more than turn_angle_deg away from the current one, or when straight on costs far
/// more than to one side (turn_probe_cells, turn_probe_ratio); at most one turn per window, and a turn back onto the
/// reverse of the axis before the last turn only after u_turn_min_cells along the current one.
/// In a row-forward CostGrid it starts forward (+rows). A hairpin becomes forward, sideways, back. Stops at
/// max_expansions steps or at the grid's edge (reached_grid_edge). Ties: lower neighbourhood (over the line and the
/// next one), then the side the last step moved to, then the first side.
void turning_expansion_plan(const CostGrid& grid, Cell start, const ExpansionParams& params, ExpansionPath& out);

void paper_pseudocode_plan(const CostGrid& grid, Cell start, int row_step, const ExpansionParams& params,
                           ExpansionPath& out);

}  // namespace kart::planning
