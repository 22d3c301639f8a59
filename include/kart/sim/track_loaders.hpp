#pragma once
// Track files: EUFS/FSDS cone CSV, FSSIM YAML and centreline CSV with widths. Every loader accepts text in
// memory as well as a file; malformed input throws TrackError "<file>:<line>: <reason>".
#include <string>
#include <vector>

#include "kart/sim/track.hpp"

namespace kart::sim {

enum class TrackFormat { automatic, cone_csv, fssim_yaml, centreline_csv };
/// "auto", "cones", "fssim", "centreline"; throws TrackError otherwise.
TrackFormat parse_track_format(const std::string& name);

/// How cones become boundaries, and the options of the centreline format.
struct TrackLoadOptions {
  TrackFormat format = TrackFormat::automatic;  ///< automatic: by extension (.yaml/.yml FSSIM; .csv by header)
  /// Largest gap between successive cones of one side; beyond it the side is broken (m). FS tracks place
  /// cones up to about 5 m apart, more on straights; 12 m leaves room without bridging across a hairpin.
  double max_cone_gap_m = 12.0;
  double resample_step_m = 0.5;     ///< centreline spacing (m)
  int smoothing_passes = 4;         ///< passes of a [1 2 1]/4 filter over the centreline
  /// First and last cone of a side closer than this: the side closes on itself (m).
  double closing_gap_m = 12.0;
  // Centreline CSV only:
  double scale = 1.0;               ///< multiplies positions and widths (a file in other units, or a kart-sized copy)
  double cone_spacing_m = 3.0;      ///< cones placed along each boundary at this spacing (m)
  /// Centreline CSV: -1 decide from the data (first and last point within closing_gap_m), 0 open, 1 closed.
  int closed = -1;

  void validate() const;
};

/// Loads a file; the format comes from `options.format` or the extension. The track's name is the file's stem.
Track load_track_file(const std::string& path, const TrackLoadOptions& options = {});
/// Parses text in memory; `where` names the source in errors.
Track load_track_text(const std::string& text, TrackFormat format, const TrackLoadOptions& options = {},
                      const std::string& where = "<text>");

/// Parsers for one format each (text in memory).
Track parse_cone_csv(const std::string& text, const TrackLoadOptions& options, const std::string& where);
Track parse_fssim_yaml(const std::string& text, const TrackLoadOptions& options, const std::string& where);
Track parse_centreline_csv(const std::string& text, const TrackLoadOptions& options, const std::string& where);

/// Recovers ordered boundaries, the centreline and has_lap from `track.cones` and `track.start`; the cones
/// may come in any order. Throws TrackError "<where>: <reason>" when a side cannot be ordered.
void recover_geometry(Track& track, const TrackLoadOptions& options, const std::string& where);

/// Writes the cones as an EUFS cone CSV (with a car_start row), e.g. to save a generated track.
std::string to_cone_csv(const Track& track);

}  // namespace kart::sim
