#include "kart/common/angles.hpp"
#include "kart/common/vehicle.hpp"

#include <cmath>

namespace kart {
namespace {
}

void VehicleParams::validate() const {
  const std::string w = "vehicle";
  config::require_that(wheelbase_m > 0.2 && wheelbase_m < 5.0, w, "wheelbase_m", "must be in (0.2, 5) m");
  config::require_that(track_m > 0.2 && track_m < 3.0, w, "track_m", "must be in (0.2, 3) m");
  config::require_that(max_steering_rad > 0.0 && max_steering_rad < 1.2, w, "max_steering_deg", "must be in (0, 69) deg");
  config::require_that(max_steering_rate_radps > 0.0, w, "max_steering_rate_degps", "must be positive");
  config::require_that(steering_lag_s >= 0.0 && speed_lag_s >= 0.0 && actuation_delay_s >= 0.0, w,
                       "steering_lag_s/speed_lag_s/actuation_delay_s", "must not be negative");
  config::require_that(max_speed_mps > 0.0 && max_speed_mps < 60.0, w, "max_speed_mps", "must be in (0, 60) m/s");
  config::require_that(max_accel_mps2 > 0.0 && max_decel_mps2 > 0.0 && max_lat_accel_mps2 > 0.0, w,
                       "max_*_mps2", "acceleration limits must be positive");
  config::require_that(vesc.gear_ratio > 0.0 && vesc.wheel_radius_m > 0.0 && vesc.pole_pairs > 0, w, "vesc",
                       "gear_ratio, wheel_radius_m and pole_pairs must be positive");
  config::require_that(vesc.controller_id >= 0 && vesc.controller_id <= 255, w, "vesc.controller_id",
                       "must be 0..255");
}

VehicleParams load_vehicle(config::Reader& r) {
  VehicleParams p;
  r.get("name", p.name);
  r.get("wheelbase_m", p.wheelbase_m);
  r.get("track_m", p.track_m);
  r.get_deg_as_rad("max_steering_deg", p.max_steering_rad);
  r.get_deg_as_rad("max_steering_rate_degps", p.max_steering_rate_radps);
  r.get("steering_lag_s", p.steering_lag_s);
  r.get("speed_lag_s", p.speed_lag_s);
  r.get("actuation_delay_s", p.actuation_delay_s);
  r.get("max_speed_mps", p.max_speed_mps);
  r.get("max_accel_mps2", p.max_accel_mps2);
  r.get("max_decel_mps2", p.max_decel_mps2);
  r.get("max_lat_accel_mps2", p.max_lat_accel_mps2);
  r.get("length_m", p.length_m);
  r.get("width_m", p.width_m);
  r.get("rear_overhang_m", p.rear_overhang_m);
  if (r.has("T_base_lidar")) {
    config::Reader t = r.child("T_base_lidar");
    double x = 0, y = 0, z = 0, roll = 0, pitch = 0, yaw = 0;
    t.get("x_m", x);
    t.get("y_m", y);
    t.get("z_m", z);
    t.get_deg_as_rad("roll_deg", roll);
    t.get_deg_as_rad("pitch_deg", pitch);
    t.get_deg_as_rad("yaw_deg", yaw);
    t.finish();
    p.T_base_lidar = Eigen::Translation3d(x, y, z) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  }
  std::string profile = "dbc";
  r.get("can_profile", profile);
  if (profile == "dbc") p.can_profile = CanProfile::dbc;
  else if (profile == "vesc") p.can_profile = CanProfile::vesc;
  else r.fail("can_profile", "must be 'dbc' or 'vesc', got '" + profile + "'");
  if (r.has("vesc")) {
    config::Reader v = r.child("vesc");
    v.get("controller_id", p.vesc.controller_id);
    v.get("gear_ratio", p.vesc.gear_ratio);
    v.get("wheel_radius_m", p.vesc.wheel_radius_m);
    v.get("pole_pairs", p.vesc.pole_pairs);
    v.get("brake_current_a", p.vesc.brake_current_a);
    v.get("steering_controller_id", p.vesc.steering_controller_id);
    double deg_per_deg = p.vesc.steering_deg_per_rad * kDegToRad;
    v.get("steering_actuator_deg_per_wheel_deg", deg_per_deg);
    p.vesc.steering_deg_per_rad = deg_per_deg / kDegToRad;
    v.finish();
  }
  r.finish();
  p.validate();
  return p;
}

VehicleParams load_vehicle_file(const std::string& path, const std::vector<std::string>& sets) {
  config::Reader root = config::Reader::from_file(path, sets);
  config::Reader v = root.section("vehicle");
  VehicleParams p = load_vehicle(v);
  root.finish();
  return p;
}

}  // namespace kart
