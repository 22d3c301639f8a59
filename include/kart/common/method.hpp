#pragma once
// The driving method: the paper's pipeline (Hall et al., "Occupancy Grid Based Reactive Planner") and the named
// additions this project makes to it. `--mode paper` is the paper's method with no addition: PCL RANSAC ground
// removal, the occupancy grid, one isotropic Gaussian, the row-by-row expansion, pure pursuit of the expansion's
// goal point, constant speed. `--mode paper --with a,b` adds the named ones; `--mode fast` has every addition.
#include <bitset>
#include <string>
#include <string_view>

namespace kart::method {

enum class Addition : unsigned {
  fast_ground,        ///< perception: its own plane fit on a sample of points, the cloud cropped to the grid
  tuned_blur,         ///< perception: blur widths from the track width and cone spacing seen in the grid
  cone_normalise,     ///< perception: every cone weighs the same in the blur, near or far
  cone_links,         ///< perception: neighbouring cones of one boundary joined before the blur (needs tuned-blur)
  valley,             ///< perception: a wide, low blur that slopes the valley floor to the middle
  blind_zone_memory,  ///< perception: obstacles carried by odometry: under every beam near the kart, and the local
                      ///< map (anywhere in the grid, memory.keep_revolutions after last seen)
  turning_expansion,  ///< planner: the expansion turns its axis with the path (hairpins)
  speed_lookahead,    ///< planner: pure pursuit's lookahead scheduled with speed instead of the goal point
  speed_policy,       ///< planner: speed from curvature, cost and acceleration limits instead of constant speed
  dead_end_stop,      ///< planner: a controlled stop before a blocked path (a wall across, an upside-down U)
  grid_checks,        ///< planner: stop on a grid marked empty or degraded, mostly unknown, or with no boundary
  confirmed_corridor, ///< planner: never faster than stops short of where a boundary is not seen on both sides
  footprint_guard,    ///< perception: the obstacles' own cells 100, the blur at most 99; planner: the kart's
                      ///< body swept along the steering's arc against those cells, another angle or a stop
};
inline constexpr unsigned kAdditionCount = 13;

/// The switch's name on the command line (`dead-end-stop`).
const char* name(Addition a);
/// One line on what the addition does.
const char* description(Addition a);

struct Method {
  bool fast = true;                  ///< --mode fast: every addition
  std::bitset<kAdditionCount> with;  ///< --mode paper: the additions named by --with

  bool has(Addition a) const { return fast || with.test(static_cast<unsigned>(a)); }
  static Method paper() { return Method{false, {}}; }
  static Method all() { return Method{true, {}}; }
};

/// `mode` is "paper" or "fast"; `with` a comma-separated list of addition names, or the group "safety"
/// (dead-end-stop, grid-checks, blind-zone-memory). Throws std::invalid_argument naming the bad word and listing
/// the valid ones; `with` is refused with fast (it has them all) and cone-links without tuned-blur.
Method parse(std::string_view mode, std::string_view with);
/// "fast (every addition)", "paper (no addition)" or "paper + dead-end-stop, grid-checks".
std::string describe(const Method& m);
/// Every switch with its description, one per line (for --help).
std::string help_text();

}  // namespace kart::method
