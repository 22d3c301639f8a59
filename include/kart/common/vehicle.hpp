#pragma once
// The vehicle's parameters, from profiles/kart/vehicle.yaml. One struct, SI units, converted once at load.
#include <Eigen/Geometry>

#include <string>

#include "kart/common/config.hpp"

namespace kart {

/// Which CAN protocol the kart speaks.
enum class CanProfile { dbc, vesc };

struct VescParams {
  int controller_id = 23;            ///< VESC CAN id of the drive motor controller
  double gear_ratio = 4.0;           ///< motor revolutions per wheel revolution
  double wheel_radius_m = 0.14;      ///< driven wheel radius
  int pole_pairs = 7;                ///< motor pole pairs: electrical rpm = mechanical rpm * pole_pairs
  double brake_current_a = 40.0;     ///< SET_CURRENT_BRAKE current for a full controlled stop
  int steering_controller_id = 24;   ///< VESC driving the steering actuator in position mode (SET_POS)
  double steering_deg_per_rad = 57.29577951308232 * 10.0;  ///< actuator degrees per radian of road-wheel angle
};

struct VehicleParams {
  std::string name = "kart";
  double wheelbase_m = 1.05;            ///< rear to front axle
  double track_m = 0.95;                ///< left to right wheel centre
  double max_steering_rad = 0.4363;     ///< road-wheel angle limit (25 deg)
  double max_steering_rate_radps = 1.745;  ///< lock to lock (50 deg) in about 0.5 s
  double steering_lag_s = 0.15;         ///< first-order lag of the steering actuator
  double speed_lag_s = 0.5;             ///< first-order lag of the speed controller
  double actuation_delay_s = 0.02;      ///< dead time from CAN frame to actuator response
  double max_speed_mps = 15.0;          ///< top speed the controllers accept
  double max_accel_mps2 = 3.0;          ///< longitudinal acceleration limit
  double max_decel_mps2 = 6.0;          ///< braking limit used for controlled stops
  double max_lat_accel_mps2 = 8.8;      ///< lateral grip limit (about 0.9 g): beyond it the kart slides
  double length_m = 1.8;                ///< body length (for cone contact)
  double width_m = 1.2;                 ///< body width (for cone contact)
  double rear_overhang_m = 0.3;         ///< body behind the rear axle
  /// T_base_lidar: the LiDAR's pose on the kart (p_base = T_base_lidar * p_lidar).
  Eigen::Isometry3d T_base_lidar = Eigen::Translation3d(0.6, 0.0, 0.75) * Eigen::Isometry3d::Identity();
  CanProfile can_profile = CanProfile::dbc;
  VescParams vesc;

  /// Throws config::ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// Reads the `vehicle:` map (unknown keys rejected). Angles are in degrees in the file.
VehicleParams load_vehicle(config::Reader& reader);
/// `sets`: overrides "vehicle.KEY=VALUE" applied to the file first (config::Reader::from_file).
VehicleParams load_vehicle_file(const std::string& path, const std::vector<std::string>& sets = {});

}  // namespace kart
