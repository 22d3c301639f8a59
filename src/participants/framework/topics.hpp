#pragma once
// The kart's topics: DDS names (ROS 2 convention `rt/<name>`), registered type names (`pkg::msg::dds_::Type_`)
// and the QoS profile each side uses, gathered in one descriptor per topic (kCmdTopic, ...) that writers and readers
// are made from. The large topics use bounded, wire-identical twins of the ROS types.
#include <string>
#include <tuple>

#include "ackermann_msgs/msg/AckermannDriveStampedPubSubTypes.h"
#include "geometry_msgs/msg/PointStampedPubSubTypes.h"
#include "kart_bounded/msg/OccupancyGridPubSubTypes.h"
#include "kart_bounded/msg/PointCloud2PubSubTypes.h"
#include "kart_msgs/msg/DriverRequestPubSubTypes.h"
#include "kart_msgs/msg/VehicleStatePubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "participant.hpp"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace kart::dds {

namespace topic {
inline constexpr const char* kPoints = "rt/kart/lidar/points";
inline constexpr const char* kPointsNonGround = "rt/kart/perception/nonground";
inline constexpr const char* kCostmap = "rt/kart/perception/costmap";
inline constexpr const char* kPath = "rt/kart/planning/path";
inline constexpr const char* kGoal = "rt/kart/planning/goal";
inline constexpr const char* kCmd = "rt/kart/cmd";
inline constexpr const char* kVehicleState = "rt/kart/vehicle/state";
inline constexpr const char* kDriverRequest = "rt/kart/driver/request";
}  // namespace topic

namespace type_name {
inline constexpr const char* kPointCloud2 = "sensor_msgs::msg::dds_::PointCloud2_";
inline constexpr const char* kOccupancyGrid = "nav_msgs::msg::dds_::OccupancyGrid_";
inline constexpr const char* kPath = "nav_msgs::msg::dds_::Path_";
inline constexpr const char* kPointStamped = "geometry_msgs::msg::dds_::PointStamped_";
inline constexpr const char* kAckermannDriveStamped = "ackermann_msgs::msg::dds_::AckermannDriveStamped_";
inline constexpr const char* kVehicleState = "kart_msgs::msg::dds_::VehicleState_";
inline constexpr const char* kDriverRequest = "kart_msgs::msg::dds_::DriverRequest_";
}  // namespace type_name

namespace profile {
inline constexpr const char* kLargeWriter = "large_sensor_writer";
inline constexpr const char* kLargeReader = "large_sensor_reader";
inline constexpr const char* kSensorWriter = "sensor_writer";
inline constexpr const char* kSensorReader = "sensor_reader";
inline constexpr const char* kCommandWriter = "command_writer";
inline constexpr const char* kCommandReader = "command_reader";
inline constexpr const char* kStateWriter = "state_writer";
inline constexpr const char* kStateReader = "state_reader";
inline constexpr const char* kRequestWriter = "request_writer";
inline constexpr const char* kRequestReader = "request_reader";
}  // namespace profile

// Bounded twins (what the kart's own participants use for the large topics).
using CloudTraits = TypeTraits<kart_bounded::msg::PointCloud2, kart_bounded::msg::PointCloud2PubSubType>;
using GridTraits = TypeTraits<kart_bounded::msg::OccupancyGrid, kart_bounded::msg::OccupancyGridPubSubType>;
// The ROS-shaped unbounded types (what a ROS 2 tool uses).
using RosCloudTraits = TypeTraits<sensor_msgs::msg::PointCloud2, sensor_msgs::msg::PointCloud2PubSubType>;
using RosGridTraits = TypeTraits<nav_msgs::msg::OccupancyGrid, nav_msgs::msg::OccupancyGridPubSubType>;
using PathTraits = TypeTraits<nav_msgs::msg::Path, nav_msgs::msg::PathPubSubType>;
using GoalTraits = TypeTraits<geometry_msgs::msg::PointStamped, geometry_msgs::msg::PointStampedPubSubType>;
using CmdTraits =
    TypeTraits<ackermann_msgs::msg::AckermannDriveStamped, ackermann_msgs::msg::AckermannDriveStampedPubSubType>;
using StateTraits = TypeTraits<kart_msgs::msg::VehicleState, kart_msgs::msg::VehicleStatePubSubType>;
using RequestTraits = TypeTraits<kart_msgs::msg::DriverRequest, kart_msgs::msg::DriverRequestPubSubType>;

// One descriptor per topic: what every writer and reader of it is made from.
inline constexpr TopicSpec<CloudTraits> kPointsTopic{topic::kPoints, type_name::kPointCloud2, profile::kLargeWriter,
                                                     profile::kLargeReader};
inline constexpr TopicSpec<CloudTraits> kPointsNonGroundTopic{topic::kPointsNonGround, type_name::kPointCloud2,
                                                              profile::kLargeWriter, profile::kLargeReader};
inline constexpr TopicSpec<GridTraits> kCostmapTopic{topic::kCostmap, type_name::kOccupancyGrid, profile::kLargeWriter,
                                                     profile::kLargeReader};
inline constexpr TopicSpec<PathTraits> kPathTopic{topic::kPath, type_name::kPath, profile::kStateWriter,
                                                  profile::kStateReader};
inline constexpr TopicSpec<GoalTraits> kGoalTopic{topic::kGoal, type_name::kPointStamped, profile::kStateWriter,
                                                  profile::kStateReader};
inline constexpr TopicSpec<CmdTraits> kCmdTopic{topic::kCmd, type_name::kAckermannDriveStamped, profile::kCommandWriter,
                                                profile::kCommandReader};
inline constexpr TopicSpec<StateTraits> kVehicleStateTopic{topic::kVehicleState, type_name::kVehicleState,
                                                           profile::kStateWriter, profile::kStateReader};
inline constexpr TopicSpec<RequestTraits> kDriverRequestTopic{topic::kDriverRequest, type_name::kDriverRequest,
                                                              profile::kRequestWriter, profile::kRequestReader};

// The large topics as a ROS 2 tool sees them: the unbounded ROS-shaped types, with the sensor profiles.
inline constexpr TopicSpec<RosCloudTraits> kRosPointsTopic{topic::kPoints, type_name::kPointCloud2,
                                                           profile::kSensorWriter, profile::kSensorReader};
inline constexpr TopicSpec<RosCloudTraits> kRosPointsNonGroundTopic{topic::kPointsNonGround, type_name::kPointCloud2,
                                                                    profile::kSensorWriter, profile::kSensorReader};
inline constexpr TopicSpec<RosGridTraits> kRosCostmapTopic{topic::kCostmap, type_name::kOccupancyGrid,
                                                           profile::kSensorWriter, profile::kSensorReader};

/// Every kart topic, for the tools that take one by name (kart topic).
inline constexpr std::tuple kKartTopics{kPointsTopic, kPointsNonGroundTopic, kCostmapTopic,      kPathTopic, kGoalTopic,
                                        kCmdTopic,    kVehicleStateTopic,    kDriverRequestTopic};
/// The topics a ROS 2 tool reads with the unbounded types.
inline constexpr std::tuple kRosTopics{kRosPointsTopic, kRosPointsNonGroundTopic, kRosCostmapTopic};

/// Calls `f` with the descriptor of `topics` (a tuple of TopicSpec) named `name`; false when none is.
template <typename Topics, typename F>
bool with_topic(const Topics& topics, const std::string& name, F&& f) {
  return std::apply([&](const auto&... spec) { return ((name == spec.name && (f(spec), true)) || ...); }, topics);
}

/// Calls `f` with every descriptor of `topics`, in order.
template <typename Topics, typename F>
void for_each_topic(const Topics& topics, F&& f) {
  std::apply([&](const auto&... spec) { (f(spec), ...); }, topics);
}

}  // namespace kart::dds
