// Feeds arbitrary bytes to the cone CSV, FSSIM YAML and centreline CSV parsers. Any TrackError is a correct
// rejection; anything else (a crash, a sanitizer report, another exception) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "kart/sim/track_loaders.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  kart::sim::TrackLoadOptions options;
  for (auto format : {kart::sim::TrackFormat::cone_csv, kart::sim::TrackFormat::fssim_yaml,
                      kart::sim::TrackFormat::centreline_csv, kart::sim::TrackFormat::automatic}) {
    try {
      const kart::sim::Track t = kart::sim::load_track_text(text, format, options, "fuzz");
      // A loaded track must answer queries.
      if (!t.centreline.empty()) {
        (void)t.project(t.start.x_m, t.start.y_m);
        (void)t.inside(0.0, 0.0);
        (void)t.pose_at(t.length_m / 2);
      }
    } catch (const kart::sim::TrackError&) {
    }
  }
  return 0;
}
