#pragma once
// Conversions between the core types and the IDL messages, done once at the boundary: every participant maps a
// message here and nowhere else. The planning, drive and perception types are used as plain data (their headers
// only), so kart_dds links none of those libraries.
//
// Bad input. A from_msg rejects what it cannot map (sizes that do not match, an enum outside the IDL's constants,
// a layout it does not know) by returning false with a reason. Values it can map but a consumer must not use (NaN
// or infinite speeds, angles, points) are copied as they arrive, each function says so: the core that consumes
// them refuses them with a stop (the watchdog trips on a non-finite command, the supervisor does not place a path
// with a non-finite point, the planner stops on a non-finite state), and a drop here would leave that consumer
// on the previous sample instead.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "kart/common/types.hpp"
#include "kart/control/path.hpp"
#include "kart/drive/supervisor.hpp"
#include "kart/perception/pipeline.hpp"
#include "kart/planning/planner.hpp"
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
/// orientation). Unknown cells (-1) stay -1. A refused grid keeps what the message says of itself, for the consumer
/// to report: rows = height, cols = width and the stamp, with no cells and quality empty (resolution, origin and
/// seq are left as they were).
bool from_msg(const kart_bounded::msg::OccupancyGrid& msg, CostGrid& grid, const char** reason);

/// The planner's command: stamped `stamp_ns` (the source cloud's stamp), frame `base`; steering, speed and
/// acceleration as planned, as float; steering velocity and jerk 0 (the driver uses neither).
void to_msg(const planning::PlanOutput& out, std::int64_t stamp_ns, ackermann_msgs::msg::AckermannDriveStamped& msg);
/// Reads a command: steering, speed, acceleration and stamp. The sequence and the source are the sample's, not the
/// message's: the caller fills them in. Non-finite values are copied: the watchdog refuses the command and trips
/// (drive::TripCause::bad_command).
void from_msg(const ackermann_msgs::msg::AckermannDriveStamped& msg, drive::CommandIn& command);

/// The planned path in `base`, stamped `stamp_ns`: one pose per point, each with the path's header, z 0 and no
/// rotation. Reuses msg's poses: no allocation once they have grown.
void to_msg(std::span<const control::PathPoint> path_base, std::int64_t stamp_ns, nav_msgs::msg::Path& msg);
/// Reads a path's points (the poses' x and y; frame `base` assumed, as the planner writes it) into `points_base`,
/// reusing its storage, and its stamp. Non-finite points are copied: the supervisor does not place such a path
/// (drive::SupervisorStats::paths_unplaced).
void from_msg(const nav_msgs::msg::Path& msg, std::vector<control::PathPoint>& points_base, std::int64_t& stamp_ns);

/// The goal point in `base`, stamped `stamp_ns`, z 0.
void to_msg(const control::PathPoint& goal_base, std::int64_t stamp_ns, geometry_msgs::msg::PointStamped& msg);
/// Reads the goal's x and y (frame `base` assumed, as the planner writes it) and its stamp. Non-finite values are
/// copied: the viewer does not draw such a goal (viz::Renderer).
void from_msg(const geometry_msgs::msg::PointStamped& msg, control::PathPoint& goal_base, std::int64_t& stamp_ns);

/// The driver's state: stamped `stamp_ns` (wall clock when it is published), frame `base`; mode MODE_AUTONOMOUS
/// while armed, else MODE_MANUAL. `frames_sent` is the CAN bus's count, which the supervisor does not keep.
void to_msg(const drive::VehicleStatus& status, std::uint32_t frames_sent, std::int64_t stamp_ns,
            kart_msgs::msg::VehicleState& msg);
/// Reads a state back into the supervisor's terms (all but the stamp and frames_sent). Returns false with a reason
/// when mode or stop_state is not one of the IDL's constants (status is then left as it was). Speeds and angles
/// are copied as they arrive, NaN included.
bool from_msg(const kart_msgs::msg::VehicleState& msg, drive::VehicleStatus& status, const char** reason);
/// The planner's view of a state: measured speed, steering and the stamp. Non-finite values are copied: the
/// planner answers them with a stop (planning::StopReason::state_invalid).
void from_msg(const kart_msgs::msg::VehicleState& msg, planning::VehicleStateInput& state);
/// Perception's odometry from a state: the measured speed, and the yaw rate of a kinematic bicycle,
/// speed * tan(steering) / wheelbase. `known` is false when speed or steering is not finite.
void from_msg(const kart_msgs::msg::VehicleState& msg, double wheelbase_m, perception::Odometry& odometry);

/// A request to the driver, stamped `stamp_ns` (wall clock when it is sent), frame_id empty (a request is of no
/// frame). The kind is copied as its value: the driver answers one that is not STOP or REARM as unknown
/// (drive::RequestVerdict::unknown_kind).
void to_msg(const drive::Request& request, std::int64_t stamp_ns, kart_msgs::msg::DriverRequest& msg);

}  // namespace kart::dds
