#include "kart/common/method.hpp"

#include <algorithm>
#include <stdexcept>

namespace kart::method {
namespace {
constexpr Addition kAll[kAdditionCount] = {
    Addition::fast_ground,       Addition::tuned_blur,      Addition::cone_normalise, Addition::cone_links,
    Addition::valley,            Addition::blind_zone_memory, Addition::turning_expansion,
    Addition::speed_lookahead,   Addition::speed_policy,    Addition::dead_end_stop,  Addition::grid_checks,
    Addition::confirmed_corridor, Addition::footprint_guard};

std::string names_list() {
  std::string s;
  for (Addition a : kAll) s += std::string(s.empty() ? "" : ", ") + name(a);
  return s + ", safety";
}
}  // namespace

const char* name(Addition a) {
  switch (a) {
    case Addition::fast_ground: return "fast-ground";
    case Addition::tuned_blur: return "tuned-blur";
    case Addition::cone_normalise: return "cone-normalise";
    case Addition::cone_links: return "cone-links";
    case Addition::valley: return "valley";
    case Addition::blind_zone_memory: return "blind-zone-memory";
    case Addition::turning_expansion: return "turning-expansion";
    case Addition::speed_lookahead: return "speed-lookahead";
    case Addition::speed_policy: return "speed-policy";
    case Addition::dead_end_stop: return "dead-end-stop";
    case Addition::grid_checks: return "grid-checks";
    case Addition::confirmed_corridor: return "confirmed-corridor";
    case Addition::footprint_guard: return "footprint-guard";
  }
  return "?";
}

const char* description(Addition a) {
  switch (a) {
    case Addition::fast_ground: return "perception: own plane fit on a sample (not PCL's RANSAC), cloud cropped to the grid";
    case Addition::tuned_blur: return "perception: blur widths follow the track width and cone spacing seen";
    case Addition::cone_normalise: return "perception: every cone weighs the same in the blur, near or far";
    case Addition::cone_links: return "perception: neighbouring cones of a boundary joined before the blur (needs tuned-blur)";
    case Addition::valley: return "perception: a wide, low blur slopes the valley floor to the middle";
    case Addition::blind_zone_memory: return "perception: obstacles carried by odometry (under the beams near the kart; anywhere for 3 s)";
    case Addition::turning_expansion: return "planner: the expansion turns its axis with the path (hairpins)";
    case Addition::speed_lookahead: return "planner: pursuit lookahead from speed, not the expansion's goal point";
    case Addition::speed_policy: return "planner: speed from curvature, cost and acceleration limits, not constant";
    case Addition::dead_end_stop: return "planner: a controlled stop before a blocked path (wall, upside-down U)";
    case Addition::grid_checks: return "planner: stop on an empty, degraded or mostly unknown grid, or no boundary";
    case Addition::confirmed_corridor: return "planner: speed that stops short of where a boundary is not seen on both sides";
    case Addition::footprint_guard: return "perception marks the obstacles' own cells; the planner sweeps the body along the steering's arc "
             "against them: another angle or a stop before it touches one";
  }
  return "?";
}

Method parse(std::string_view mode, std::string_view with) {
  Method m;
  if (mode == "fast") m.fast = true;
  else if (mode == "paper") m.fast = false;
  else throw std::invalid_argument("mode must be 'paper' or 'fast', got '" + std::string(mode) + "'");
  if (with.empty()) return m;
  if (m.fast) throw std::invalid_argument("--with adds to --mode paper; --mode fast has every addition already");
  std::size_t pos = 0;
  while (pos <= with.size()) {
    const std::size_t comma = std::min(with.find(',', pos), with.size());
    const std::string word(with.substr(pos, comma - pos));
    pos = comma + 1;
    if (word == "safety") {
      for (Addition a : {Addition::dead_end_stop, Addition::grid_checks, Addition::blind_zone_memory})
        m.with.set(static_cast<unsigned>(a));
      continue;
    }
    bool found = false;
    for (Addition a : kAll) {
      if (word == name(a)) {
        m.with.set(static_cast<unsigned>(a));
        found = true;
      }
    }
    if (!found)
      throw std::invalid_argument("unknown addition '" + word + "' in --with (known: " + names_list() + ")");
  }
  if (m.has(Addition::cone_links) && !m.has(Addition::tuned_blur))
    throw std::invalid_argument("cone-links needs tuned-blur (the links' length comes from the measured spacing)");
  return m;
}

std::string describe(const Method& m) {
  if (m.fast) return "fast (every addition)";
  if (m.with.none()) return "paper (no addition)";
  std::string s = "paper +";
  bool first = true;
  for (Addition a : kAll) {
    if (!m.with.test(static_cast<unsigned>(a))) continue;
    s += std::string(first ? " " : ", ") + name(a);
    first = false;
  }
  return s;
}

std::string help_text() {
  std::string s = "Additions to --mode paper (--with a,b; 'safety' = dead-end-stop,grid-checks,blind-zone-memory):\n";
  for (Addition a : kAll) s += "  " + std::string(name(a)) + ": " + description(a) + "\n";
  return s;
}

}  // namespace kart::method
