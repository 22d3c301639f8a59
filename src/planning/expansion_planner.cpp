#include "kart/common/angles.hpp"
#include "kart/planning/expansion_planner.hpp"

#include <algorithm>
#include <cmath>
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
  config::require_that(turn_window_cells >= 2 && turn_window_cells <= 100, w, "turn_window_cells",
                       "must be in [2, 100] cells");
  config::require_that(turn_probe_cells >= 1 && turn_probe_cells <= 1000, w, "turn_probe_cells",
                       "must be in [1, 1000] cells");
  config::require_that(turn_probe_ratio > 0.0 && turn_probe_ratio < 1.0, w, "turn_probe_ratio", "must be in (0, 1)");
  config::require_that(u_turn_min_cells >= 0 && u_turn_min_cells <= 1000, w, "u_turn_min_cells",
                       "must be in [0, 1000] cells");
  config::require_that(turn_angle_deg > 45.0 && turn_angle_deg < 90.0, w, "turn_angle_deg",
                       "must be in (45, 90) deg: past 45 deg another axis is nearer, at 90 the window cannot follow");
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
  r.get("follow_turns", p.follow_turns);
  r.get("turn_window_cells", p.turn_window_cells);
  r.get("turn_angle_deg", p.turn_angle_deg);
  r.get("turn_probe_cells", p.turn_probe_cells);
  r.get("turn_probe_ratio", p.turn_probe_ratio);
  r.get("u_turn_min_cells", p.u_turn_min_cells);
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

void turning_expansion_plan(const CostGrid& grid, Cell start, const ExpansionParams& params, ExpansionPath& out) {
  check_inputs(grid, start, +1);
  begin(grid, start, params, out);
  const int half = params.check_width_cells / 2;
  const int uc = params.unknown_cost;
  auto cost_at = [&](int r, int c) { return grid.inside(r, c) ? planning_cost(grid.at(r, c), uc) : uc; };
  const double tan_turn = std::tan(deg_to_rad(params.turn_angle_deg));
  // Sum of the costs of the next turn_probe_cells cells straight along (dr, dc); -1 if that leaves the grid.
  auto probe = [&](const Cell& from, int dr, int dc) -> long {
    long sum = 0;
    for (int k = 1; k <= params.turn_probe_cells; ++k) {
      const int r = from.row + k * dr, c = from.col + k * dc;
      if (!grid.inside(r, c)) return -1;
      sum += planning_cost(grid.at(r, c), uc);
    }
    return sum;
  };
  int ar = 1, ac = 0;  // marching direction (rows, cols)
  int br0 = 0, bc0 = 0;  // the direction before the last turn (none yet)
  int last_turn = 0;   // step of the last turn of the axis
  Cell turn_cell = start;  // where it was
  Cell prev = start;
  int prev_dir = 0;
  while (out.steps < params.max_expansions) {
    // The window: cells base + k * (pr, pc), k in [-half, half], across the marching direction.
    const int br = prev.row + ar, bc = prev.col + ac;
    const int pr = ac != 0 ? 1 : 0, pc = ar != 0 ? 1 : 0;
    if ((ar != 0 && (br < 0 || br >= grid.rows)) || (ac != 0 && (bc < 0 || bc >= grid.cols))) break;
    int k0 = -half, k1 = half;
    if (pr) {
      k0 = std::max(k0, -br);
      k1 = std::min(k1, grid.rows - 1 - br);
    } else {
      k0 = std::max(k0, -bc);
      k1 = std::min(k1, grid.cols - 1 - bc);
    }
    int least = std::numeric_limits<int>::max();
    for (int k = k0; k <= k1; ++k) least = std::min(least, cost_at(br + k * pr, bc + k * pc));
    int chosen = 0;
    for (int d = 0; d <= half; ++d) {
      const bool l_ok = -d >= k0 && cost_at(br - d * pr, bc - d * pc) == least;
      const bool r_ok = d > 0 && d <= k1 && cost_at(br + d * pr, bc + d * pc) == least;
      if (!l_ok && !r_ok) continue;
      if (l_ok && r_ok) {
        ++out.ties_equal_deviation;
        // Lower neighbourhood: the window around each candidate, in its line and the next one.
        long sum_l = 0, sum_r = 0;
        for (int step = 0; step <= 1; ++step) {
          for (int j = -half; j <= half; ++j) {
            sum_l += cost_at(br + step * ar + (j - d) * pr, bc + step * ac + (j - d) * pc);
            sum_r += cost_at(br + step * ar + (j + d) * pr, bc + step * ac + (j + d) * pc);
          }
        }
        int side = sum_l < sum_r ? -1 : (sum_r < sum_l ? 1 : prev_dir);
        if (side == 0) side = -1;
        chosen = side * d;
      } else {
        chosen = l_ok ? -d : d;
      }
      break;
    }
    if (chosen != 0) prev_dir = chosen < 0 ? -1 : 1;
    prev = Cell{br + chosen * pr, bc + chosen * pc};
    out.cells.push_back(prev);
    out.costs.push_back(least);
    ++out.steps;
    // Turn the axis when the path has left it by more than the turn angle over the last window of steps, or
    // when marching straight on along it is much costlier than marching to one side (the far wall of a corner:
    // every cell of the next line costs the same there, so the step rule alone never moves sideways).
    const int w = params.turn_window_cells;
    if (out.steps - last_turn >= w) {
      const Cell& back = out.cells[out.cells.size() - 1 - static_cast<std::size_t>(w)];
      const int vr = prev.row - back.row, vc = prev.col - back.col;
      const int along = vr * ar + vc * ac, across = vr * pr + vc * pc;
      int sign = 0;
      if (std::abs(across) > tan_turn * std::max(along, 0)) {
        sign = across > 0 ? 1 : -1;
      } else {
        const long ahead = probe(prev, ar, ac);
        if (ahead >= 0) {
          const long left = probe(prev, -pr, -pc), right = probe(prev, pr, pc);
          const long side_cost = left < 0 ? right : (right < 0 ? left : std::min(left, right));
          if (side_cost >= 0 && side_cost < params.turn_probe_ratio * ahead &&
              ahead - side_cost > static_cast<long>(params.turn_probe_cells) * 10)
            sign = side_cost == left ? -1 : 1;
        }
      }
      // A U-turn (the reverse of the direction before the last turn) needs a sideways leg of u_turn_min_cells.
      if (sign != 0 && sign * pr == -br0 && sign * pc == -bc0 &&
          (prev.row - turn_cell.row) * ar + (prev.col - turn_cell.col) * ac < params.u_turn_min_cells)
        sign = 0;
      if (sign != 0) {
        br0 = ar;
        bc0 = ac;
        ar = sign * pr;
        ac = sign * pc;
        prev_dir = 0;
        last_turn = out.steps;
        turn_cell = prev;
      }
    }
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
