#pragma once
// How far along a planned path the track is confirmed: boundary evidence (cones, or the walls the cost grid draws
// between them) on both sides of the path. A reactive planner that finds a free path has not found the track:
// the path may run out through a gap in a boundary (a cone the LiDAR missed, cones 5 m apart while the track is
// 3 m wide) into open ground. Where one side shows no boundary the kart's speed must allow it to stop short of
// that point; the next revolutions either confirm the corridor or the kart stops inside it.
#include <span>

#include "kart/common/types.hpp"
#include "kart/control/path.hpp"

namespace kart::planning {

struct ConfirmParams {
  bool enabled = true;
  /// Cost (0..100) from which a cell is boundary evidence: the core of a blurred cone (its peak is 100).
  int evidence_cost = 70;
  /// m. A boundary cone counts for path stations up to this far along the path from it: half the 5 m largest
  /// cone spacing the Formula Student rules allow, plus a margin, so the middle of every legal gap is covered
  /// and a gap of a missed cone (twice the spacing) is not.
  double along_m = 3.0;
  /// m. How far to either side of the path a boundary is looked for: the half-width of the widest track (7 m)
  /// plus the path's offset from the middle.
  double lateral_m = 4.5;
  /// m. Closest lateral offset that counts (the path's own cells are never evidence of a boundary beside it).
  double min_lateral_m = 0.4;
  /// m. Spacing of the stations along the path at which both sides are checked (each covers +-along_m).
  double station_step_m = 0.5;
  /// m. Stations closer than this to the kart are taken as confirmed: the cones beside the kart are in the
  /// LiDAR's blind zone, and the kart is on the track.
  double start_arc_m = 2.0;

  void validate() const;
};

struct ConfirmResult {
  /// Arc length of the first station without a boundary on one side; the path's end when every station has both.
  double confirmed_arc_m = 0.0;
  bool all_confirmed = true;
  int unconfirmed_side = 0;  ///< +1 left, -1 right, 0 none
};

/// Checks the path's stations in order; the path (base frame, x forward, y left) and its arc lengths as the
/// planner gives them.
ConfirmResult confirm_corridor(const CostGrid& grid, std::span<const control::PathPoint> path,
                               std::span<const double> arc_m, const ConfirmParams& params);

}  // namespace kart::planning
