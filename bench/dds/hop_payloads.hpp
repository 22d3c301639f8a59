#pragma once
// The samples the DDS hop benchmarks move: a realistic VLP-16 revolution (synthetic kart track, 2 cm range noise,
// 3 % dropouts, surroundings at 35 m: about 27,500 points, 660 KB as PointCloud2) and cost grids of the sizes the
// perception publishes (200 x 200 = 40 KB, the shipped 401 x 201 = 80 KB, 400 x 400 = 160 KB as OccupancyGrid).
#include <cstdint>
#include <string>
#include <vector>

#include "framework/topics.hpp"
#include "kart/common/types.hpp"

namespace kart::bench_dds {

enum class PayloadKind { cloud, grid };

struct PayloadSpec {
  std::string name;  ///< cloud, grid_200x200, grid_401x201, grid_400x400
  PayloadKind kind = PayloadKind::cloud;
  int rows = 0, cols = 0;  ///< grids only
};

/// The known payloads, in the order the benchmarks list them.
const std::vector<PayloadSpec>& payload_specs();
/// The spec named `name`; throws std::invalid_argument naming the known ones.
const PayloadSpec& payload_spec(const std::string& name);

/// A VLP-16 revolution in the lidar frame (fixed seed: the same cloud every run).
PointCloud make_cloud();
/// A cost grid in base like the perception's: a blurred track of cones, unknown cells behind the kart.
CostGrid make_grid(int rows, int cols);

/// The bounded message and its CDR serialization (encapsulation included) for a payload.
struct Serialized {
  std::vector<std::uint8_t> bytes;  ///< the whole serialized payload, header first
};
Serialized serialize(kart_bounded::msg::PointCloud2& msg);
Serialized serialize(kart_bounded::msg::OccupancyGrid& msg);

}  // namespace kart::bench_dds
