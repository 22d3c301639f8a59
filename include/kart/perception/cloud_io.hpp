#pragma once
// Reading clouds for offline runs (kart perceive, tests): PCD files and the CSV that `kart decode` writes.
// Clouds are returned in the frame they were stored in (the lidar frame for both formats).
#include <stdexcept>
#include <string>

#include "kart/common/types.hpp"

namespace kart::perception {

/// A file that cannot be read as a cloud; the message names the file and the problem.
class CloudFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads a PCD file (ASCII or binary) with at least x, y, z; intensity is read when present.
PointCloud read_pcd(const std::string& path);

/// Reads a `kart decode` CSV (header `revolution,x,y,z,intensity,ring,azimuth_deg,time_s,return`) and returns one
/// revolution: `revolution` >= 0 picks that revolution number; -1 picks the first one with returns in at least
/// 300 of the 360 one-degree azimuth sectors (the first revolution of a capture is usually partial; a full one
/// may still lack returns where the view is blocked or open).
PointCloud read_decoded_csv(const std::string& path, int revolution = -1);

}  // namespace kart::perception
