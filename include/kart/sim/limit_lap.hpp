#pragma once
// The fastest the vehicle could drive the track's true centreline: a speed profile bounded by its grip, top speed,
// acceleration and braking limits. A yardstick for laps (how close to the limit a lap was), not a racing line: a
// racing line that uses the width is faster still.
#include <vector>

#include "kart/common/vehicle.hpp"
#include "kart/sim/track.hpp"

namespace kart::sim {

struct CentrelineLimit {
  double standing_lap_s = 0.0;  ///< from standstill at the start (as the first lap is driven); open track: to its end
  double flying_lap_s = 0.0;    ///< a lap entered at the speed the lap ends with (a closed track's later laps)
  double max_speed_mps = 0.0;   ///< the highest speed of the profile
  std::vector<double> speed_mps;  ///< the flying profile, one value per centreline point (the standing one on an open track)
};

/// Speed profile along the centreline: v <= sqrt(max_lat_accel / |curvature|) (curvature over +-1 m), v <= max_speed,
/// accelerating at most max_accel and braking at most max_decel. Throws std::invalid_argument for a track with fewer
/// than 3 centreline points or non-positive limits.
CentrelineLimit centreline_limit(const Track& track, const VehicleParams& vehicle);

/// Limit lap time over a driven lap time (1 = at the limit); `first_lap` compares with the standing lap. 0 for a
/// lap time that is not positive.
double limit_fraction(const CentrelineLimit& limit, double lap_time_s, bool first_lap);

}  // namespace kart::sim
