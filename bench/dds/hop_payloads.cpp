#include "hop_payloads.hpp"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "synthetic_scene.hpp"

namespace kart::bench_dds {

const std::vector<PayloadSpec>& payload_specs() {
  static const std::vector<PayloadSpec> specs = {
      {"cloud", PayloadKind::cloud, 0, 0},
      {"grid_200x200", PayloadKind::grid, 200, 200},
      {"grid_401x201", PayloadKind::grid, 401, 201},
      {"grid_400x400", PayloadKind::grid, 400, 400},
  };
  return specs;
}

const PayloadSpec& payload_spec(const std::string& name) {
  std::string known;
  for (const auto& s : payload_specs()) {
    if (s.name == name) return s;
    known += (known.empty() ? "" : ", ") + s.name;
  }
  throw std::invalid_argument("unknown payload '" + name + "' (known: " + known + ")");
}

PointCloud make_cloud() {
  perception::synthetic::SceneSpec s;  // VLP-16: 16 beams, 1800 firings each
  s.cones = perception::synthetic::arc_track(30.0, 6.0, 2.0, -30.0, 60.0, false);
  s.seed = 7;
  PointCloud cloud = perception::synthetic::render(s).cloud_lidar;
  cloud.frame_id = "lidar";
  return cloud;
}

CostGrid make_grid(int rows, int cols) {
  CostGrid g;
  g.rows = rows;
  g.cols = cols;
  g.resolution_m = 0.1;
  g.origin_x_m = -(rows / 2) * g.resolution_m;
  g.origin_y_m = (cols / 2) * g.resolution_m;
  g.quality = GridQuality::ok;
  g.cost.assign(static_cast<std::size_t>(rows) * cols, 0);
  // Two blurred walls 6 m apart along the rows, unknown cells behind the LiDAR's blind ring.
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double y = g.cell_y_m(c);
      const double d = std::min(std::abs(y - 3.0), std::abs(y + 3.0));
      const int cost = static_cast<int>(std::lround(100.0 * std::exp(-0.5 * d * d / 0.36)));
      g.at(r, c) = static_cast<std::int8_t>(r < rows / 8 ? -1 : std::min(100, cost));
    }
  }
  return g;
}

namespace {
template <typename PubSub, typename Msg>
Serialized serialize_with(Msg& msg) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&msg)());
  if (!type.serialize(&msg, &payload)) throw std::runtime_error("could not serialize the payload");
  Serialized out;
  out.bytes.assign(payload.data, payload.data + payload.length);
  return out;
}
}  // namespace

Serialized serialize(kart_bounded::msg::PointCloud2& msg) {
  return serialize_with<kart_bounded::msg::PointCloud2PubSubType>(msg);
}
Serialized serialize(kart_bounded::msg::OccupancyGrid& msg) {
  return serialize_with<kart_bounded::msg::OccupancyGridPubSubType>(msg);
}

}  // namespace kart::bench_dds
