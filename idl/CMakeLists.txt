# ROS 2 message layouts and names (DDS type `pkg::msg::dds_::Name_`), the project's own messages, and bounded
# wire-identical twins of the large ROS messages (registered under the ROS names) for data-sharing.
kart_generate_idl(TARGET kart_dds_types IDL_ROOT ${CMAKE_CURRENT_SOURCE_DIR} IDLS
  builtin_interfaces/msg/Time.idl
  std_msgs/msg/Header.idl
  sensor_msgs/msg/PointField.idl
  sensor_msgs/msg/PointCloud2.idl
  geometry_msgs/msg/Point.idl
  geometry_msgs/msg/Quaternion.idl
  geometry_msgs/msg/Pose.idl
  geometry_msgs/msg/PoseStamped.idl
  geometry_msgs/msg/PointStamped.idl
  nav_msgs/msg/MapMetaData.idl
  nav_msgs/msg/OccupancyGrid.idl
  nav_msgs/msg/Path.idl
  ackermann_msgs/msg/AckermannDrive.idl
  ackermann_msgs/msg/AckermannDriveStamped.idl
  kart_msgs/msg/VehicleState.idl
  kart_msgs/msg/DriverRequest.idl
  kart_bounded/msg/Header.idl
  kart_bounded/msg/PointCloud2.idl
  kart_bounded/msg/OccupancyGrid.idl)
