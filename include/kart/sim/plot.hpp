#pragma once
// The lap picture: cones, the true centreline (red) and the kart's path (green) seen from above, with the
// speed along the path in a panel below. Rendering needs no OpenCV in the caller.
#include <cstdint>
#include <string>
#include <vector>

#include "kart/sim/lap.hpp"
#include "kart/sim/track.hpp"

namespace kart::sim {

struct PlotOptions {
  int width_px = 1400;          ///< image width; the height follows the track's aspect ratio
  int speed_panel_px = 260;     ///< height of the speed panel (0: none)
  std::string title;            ///< first title line; lap times are added to it
  double limit_lap_s = 0.0;         ///< the centreline limit from standstill (0: not shown) ...
  double limit_flying_lap_s = 0.0;  ///< ... and flying; each lap is shown as its fraction of the limit
  struct Box {
    double x_m = 0.0, y_m = 0.0, half_width_m = 0.25;
  };
  std::vector<Box> obstacles;   ///< stationary obstacles, drawn as grey squares (red outline: touched)
  bool obstacle_hit = false;
};

/// An 8-bit BGR image, row-major.
struct PlotImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> bgr;
  const std::uint8_t* at(int x, int y) const { return &bgr[(static_cast<std::size_t>(y) * width + x) * 3]; }
};

PlotImage render_lap_plot(const Track& track, const LapSummary& summary, const PlotOptions& options = {});
/// Renders and writes a PNG; throws std::runtime_error when the file cannot be written.
void write_lap_plot(const Track& track, const LapSummary& summary, const std::string& png_path,
                    const PlotOptions& options = {});

}  // namespace kart::sim
