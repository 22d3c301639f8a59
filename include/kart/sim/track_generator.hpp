#pragma once
// Seeded generator of closed kart tracks, and the built-in track.
#include <cstdint>

#include "kart/common/config.hpp"
#include "kart/sim/track.hpp"

namespace kart::sim {

struct TrackGeneratorParams {
  double length_m = 434.2;       ///< centreline length (m); default: the paper's lap
  double min_width_m = 4.0;      ///< corridor width range (m); the evGrandPrix rules ask for at least 4.57
  double max_width_m = 7.0;
  double min_radius_m = 5.0;     ///< tightest centreline radius (m); the kart turns down to about 2.3 m
  double cone_spacing_m = 3.0;      ///< along each boundary (m): the smallest spacing a track of the family gets
  double cone_spacing_max_m = 3.0;  ///< the largest; each track draws its own spacing in [cone_spacing_m, this]
  int hairpins = 2;              ///< lobes whose ends turn back on themselves (0 = a gently wobbling loop)
  int max_attempts = 200;        ///< sub-seeds tried before giving up

  /// Throws config::ConfigError naming the field.
  void validate() const;
};

/// Reads a `track_generator:` style map (unknown keys rejected) over the given defaults.
TrackGeneratorParams load_track_generator_params(config::Reader& reader, TrackGeneratorParams defaults = {});

/// The two families of generated tracks (`--track generated:SEED` and `--track generated-fs:SEED`).
enum class TrackFamily {
  kart,             ///< kart tracks: 4-7 m wide, cones 2-5 m apart, tall kart cones
  formula_student,  ///< Formula Student rules: 3-5 m wide, cones 3-5 m apart, hairpins down to about 9 m outer
                    ///< diameter, small 0.325 m cones
};
/// The family's generator defaults.
TrackGeneratorParams track_family_defaults(TrackFamily family);

/// A closed track with a smooth centreline, no self-intersection, boundaries that do not cross, and blue/yellow
/// cones along the boundaries. Same seed, same track. Throws TrackError when no valid track is found.
Track generate_track(const TrackGeneratorParams& params, std::uint64_t seed);

/// The built-in kart track: about 434 m, 5-6.6 m wide, cones 2 m apart, a tight hairpin of 6 m radius.
/// Hand-defined from straights and arcs; always the same.
Track builtin_track();

}  // namespace kart::sim
