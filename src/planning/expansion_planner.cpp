#include "kart/planning/expansion_planner.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace kart::planning {

const char* to_string(TieRule rule) {
  switch (rule) {
    case TieRule::lower_neighbourhood: return "lower_neighbourhood";
    case TieRule::previous_step: return "previous_step";
    case TieRule::start_column: return "start_column";
  }
  return "?";
}

void ExpansionParams::validate() const {
  const std::string w = "planner.expansion";
  config::require_that(check_width_cells >= 1 && check_width_cells <= 1001, w, "check_width_cells",
                       "must be in [1, 1001] cells");
  config::require_that(max_expansions >= 1 && max_expansions <= 10000, w, "max_expansions",
                       "must be in [1, 10000] rows");
  config::require_that(unknown_cost >= 0 && unknown_cost <= 1000, w, "unknown_cost", "must be in [0, 1000]");
}

ExpansionParams load_expansion(config::Reader& r) {
  ExpansionParams p;
  r.get("check_width_cells", p.check_width_cells);
  r.get("max_expansions", p.max_expansions);
  std::string rule = to_string(p.tie_rule);
  r.get("tie_rule", rule);
  if (rule == "lower_neighbourhood") p.tie_rule = TieRule::lower_neighbourhood;
  else if (rule == "previous_step") p.tie_rule = TieRule::previous_step;
  else if (rule == "start_column") p.tie_rule = TieRule::start_column;
  else r.fail("tie_rule", "must be lower_neighbourhood, previous_step or start_column, got '" + rule + "'");
  r.get("unknown_cost", p.unknown_cost);
  r.finish();
  p.validate();
  return p;
}

void ExpansionPath::reserve(int max_expansions) {
  cells.reserve(static_cast<std::size_t>(max_expansions) + 1);
  costs.reserve(static_cast<std::size_t>(max_expansions) + 1);
}

namespace {

void check_inputs(const CostGrid& grid, Cell start, int row_step) {
  if (grid.rows <= 0 || grid.cols <= 0 ||
      grid.cost.size() != static_cast<std::size_t>(grid.rows) * static_cast<std::size_t>(grid.cols))
    throw std::invalid_argument("expansion planner: grid size does not match its data");
  if (!grid.inside(start.row, start.col)) throw std::invalid_argument("expansion planner: start cell outside the grid");
  if (row_step != 1 && row_step != -1) throw std::invalid_argument("expansion planner: row_step must be +1 or -1");
}

void begin(const CostGrid& grid, Cell start, const ExpansionParams& params, ExpansionPath& out) {
  out.cells.clear();
  out.costs.clear();
  out.steps = 0;
  out.reached_grid_edge = false;
  out.ties_equal_deviation = 0;
  out.cells.push_back(start);
  out.costs.push_back(planning_cost(grid.at(start.row, start.col), params.unknown_cost));
}

void finish(const CostGrid& grid, const ExpansionParams& params, ExpansionPath& out) {
  out.goal = out.cells.back();
  out.goal_x_m = grid.cell_x_m(out.goal.row);
  out.goal_y_m = grid.cell_y_m(out.goal.col);
  out.reached_grid_edge = out.steps < params.max_expansions;
}

/// Sum of costs over the window centred on `col` in `row` and the row after it (cells outside the grid count as
/// unknown). Used only to break ties.
long neighbourhood_cost(const CostGrid& grid, int row, int row_step, int col, int half, int unknown_cost) {
  long sum = 0;
  for (int r : {row, row + row_step}) {
    for (int c = col - half; c <= col + half; ++c) {
      sum += grid.inside(r, c) ? planning_cost(grid.at(r, c), unknown_cost) : unknown_cost;
    }
  }
  return sum;
}

/// -1 for the left candidate (smaller column), +1 for the right one, 0 if this rule cannot decide.
int decide_tie(TieRule rule, const CostGrid& grid, int row, int row_step, int left, int right, int prev_col,
               int prev_dir, int start_col, int half, int unknown_cost) {
  switch (rule) {
    case TieRule::lower_neighbourhood: {
      const long l = neighbourhood_cost(grid, row, row_step, left, half, unknown_cost);
      const long r = neighbourhood_cost(grid, row, row_step, right, half, unknown_cost);
      return l < r ? -1 : (r < l ? 1 : 0);
    }
    case TieRule::previous_step: return prev_dir;
    case TieRule::start_column: return start_col < prev_col ? -1 : (start_col > prev_col ? 1 : 0);
  }
  return 0;
}

}  // namespace

void expansion_plan(const CostGrid& grid, Cell start, int row_step, const ExpansionParams& params,
                    ExpansionPath& out) {
  check_inputs(grid, start, row_step);
  begin(grid, start, params, out);
  const int half = params.check_width_cells / 2;
  const int uc = params.unknown_cost;
  Cell prev = start;
  int prev_dir = 0;
  while (out.steps < params.max_expansions) {
    const int row = prev.row + row_step;
    if (row < 0 || row >= grid.rows) break;
    const std::int8_t* cost_row = grid.cost.data() + static_cast<std::size_t>(row) * grid.cols;
    const int c0 = std::max(0, prev.col - half);
    const int c1 = std::min(grid.cols - 1, prev.col + half);
    // Pass 1: the least cost in the clipped window.
    int least = std::numeric_limits<int>::max();
    for (int c = c0; c <= c1; ++c) least = std::min(least, planning_cost(cost_row[c], uc));
    // Pass 2: the least deviation among the cells of least cost (searched outwards from the previous column).
    int chosen = prev.col;
    for (int d = 0; d <= half; ++d) {
      const int l = prev.col - d, r = prev.col + d;
      const bool l_ok = l >= c0 && planning_cost(cost_row[l], uc) == least;
      const bool r_ok = d > 0 && r <= c1 && planning_cost(cost_row[r], uc) == least;
      if (!l_ok && !r_ok) continue;
      if (l_ok && r_ok) {
        ++out.ties_equal_deviation;
        int side = decide_tie(params.tie_rule, grid, row, row_step, l, r, prev.col, prev_dir, start.col, half, uc);
        if (side == 0) side = prev_dir;
        if (side == 0) side = start.col < prev.col ? -1 : (start.col > prev.col ? 1 : 0);
        if (side == 0) side = -1;  // last resort: the smaller column index
        chosen = side < 0 ? l : r;
      } else {
        chosen = l_ok ? l : r;
      }
      break;
    }
    prev_dir = chosen < prev.col ? -1 : (chosen > prev.col ? 1 : prev_dir);
    prev = Cell{row, chosen};
    out.cells.push_back(prev);
    out.costs.push_back(least);
    ++out.steps;
  }
  finish(grid, params, out);
}

void paper_pseudocode_plan(const CostGrid& grid, Cell start, int row_step, const ExpansionParams& params,
                           ExpansionPath& out) {
  check_inputs(grid, start, row_step);
  begin(grid, start, params, out);
  const int half = params.check_width_cells / 2;
  int x = start.col, y = start.row;
  while (out.steps < params.max_expansions) {
    const int y_next = y + row_step;
    if (y_next < 0 || y_next >= grid.rows) break;
    int x_next = x;
    int least_cost = std::numeric_limits<int>::max();
    int least_dev = std::numeric_limits<int>::max();
    int taken_cost = 0;
    for (int c = -half; c <= half; ++c) {
      const int ex = x + c;
      if (ex < 0 || ex >= grid.cols) continue;
      const int cost = planning_cost(grid.at(y_next, ex), params.unknown_cost);
      const int dev = std::abs(x - ex);
      if (cost <= least_cost && dev < least_dev) {
        least_cost = cost;
        least_dev = dev;
        x_next = ex;
        taken_cost = cost;
      }
    }
    x = x_next;
    y = y_next;
    out.cells.push_back(Cell{y, x});
    out.costs.push_back(taken_cost);
    ++out.steps;
  }
  finish(grid, params, out);
}

}  // namespace kart::planning
