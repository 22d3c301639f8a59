#pragma once
// Writing a cost grid as an image, forward up: image row r shows grid row rows-1-r, image column c grid column c
// (the kart's right is the image's right). Grayscale, pixel = cost * 255 / 100 (cost 0 black, 100 white, as in
// the paper's blurred-costmap figure; `kart plan` reads it back as cost = round(pixel * 100 / 255)). Unknown
// cells (-1) are written white (not drivable). With mark_lidar the image is colour: unknown cells dark blue and
// the LiDAR's cell red.
#include <string>

#include "kart/common/types.hpp"

namespace kart::perception {

struct ImageOptions {
  int scale = 1;            ///< each cell becomes scale x scale pixels (1..16)
  bool mark_lidar = false;  ///< colour image with the LiDAR's cell (rows/2, cols/2) marked
};

/// Writes `grid` to `path` (format from the extension, e.g. .png). Throws std::runtime_error when the grid is
/// malformed or the file cannot be written.
void write_costmap_image(const CostGrid& grid, const std::string& path, const ImageOptions& options = {});

}  // namespace kart::perception
