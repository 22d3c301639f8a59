#pragma once
// Conversions between the core types (kart/common/types.hpp) and the IDL messages, done once at the boundary.
#include <cstddef>
#include <cstdint>

#include "kart/common/types.hpp"
#include "topics.hpp"

namespace kart::dds {

builtin_interfaces::msg::Time to_time(std::int64_t stamp_ns);
std::int64_t from_time(const builtin_interfaces::msg::Time& t);

/// Fills a PointCloud2 (x, y, z, intensity: float32; ring: uint16; time: float32; point_step 24; height 1).
/// Reuses msg's buffers: no allocation once they have grown.
void to_msg(const PointCloud& cloud, kart_bounded::msg::PointCloud2& msg);
/// Reads a PointCloud2 into a cloud. Fields are found by name and type; returns false with a reason when the layout
/// lacks x, y or z as float32, or sizes do not add up (the cloud is then left empty).
bool from_msg(const kart_bounded::msg::PointCloud2& msg, PointCloud& cloud, const char** reason);

/// Points a cloud buffer holds from the start: a VLP-16 revolution at its slowest rotation (300 rpm, 5 Hz) with a
/// single return, 300,000 points/s / 5. Buffers reserved for it never reallocate as the clouds vary in size (each
/// new largest cloud would otherwise move them, and the heap's resident size creeps up in steps); the pages a
/// reservation leaves untouched cost address space, not memory.
inline constexpr std::size_t kReservedCloudPoints = 60000;
/// Reserves the cloud's buffers for `points` points (message: 24 bytes each).
void reserve(kart_bounded::msg::PointCloud2& msg, std::size_t points = kReservedCloudPoints);
void reserve(PointCloud& cloud, std::size_t points = kReservedCloudPoints);

/// The cost grid as an OccupancyGrid in `base`: width = cols, height = rows, origin yaw -90 deg (see CostGrid).
void to_msg(const CostGrid& grid, kart_bounded::msg::OccupancyGrid& msg);
/// Reads an OccupancyGrid; returns false with a reason when it is not a grid the planner may use
/// (sizes that do not match the data length, non-positive or NaN resolution, an origin not in the expected
/// orientation). Unknown cells (-1) stay -1.
bool from_msg(const kart_bounded::msg::OccupancyGrid& msg, CostGrid& grid, const char** reason);

}  // namespace kart::dds
