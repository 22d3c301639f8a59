#pragma once
// Where the simulated world differs from the stack's configuration: the LiDAR's true mount against the configured
// T_base_lidar, the body's pitch and roll under acceleration, errors in the CAN feedback, and a steering actuator
// that is off centre. The simulated kart's own vehicle parameters (grip, lags, delay) are a separate file, the
// plant (`kart sim --plant`). Every field defaults to "as configured", so a sim.yaml without these sections runs
// the nominal world.
#include <Eigen/Geometry>
#include <cstdint>
#include <random>

#include "kart/common/config.hpp"
#include "kart/sim/lidar_sim.hpp"
#include "kart/sim/track.hpp"

namespace kart::sim {

/// The LiDAR's true mount, against the configured one: offsets along the base frame's axes and a rotation about
/// the LiDAR's own axes (roll about x, pitch about y, + = nose down as in ROS, yaw about z, + = to the left).
struct MountError {
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;
  double roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;
  /// T_base_lidar of the real sensor, given the configured one.
  Eigen::Isometry3d true_mount(const Eigen::Isometry3d& configured) const;
  void validate() const;
};

/// The body's attitude on its suspension and tyres: it pitches nose down when braking and rolls toward the outside
/// of a turn, proportionally to the acceleration, following it with a first-order lag.
struct BodyMotionParams {
  double pitch_rad_per_mps2 = 0.0;  ///< nose-down pitch per m/s2 of deceleration
  double roll_rad_per_mps2 = 0.0;   ///< outward roll per m/s2 of lateral acceleration
  double time_constant_s = 0.15;    ///< the body's lag behind the acceleration
  bool none() const { return pitch_rad_per_mps2 == 0.0 && roll_rad_per_mps2 == 0.0; }
  void validate() const;
};

class BodyAttitude {
 public:
  explicit BodyAttitude(const BodyMotionParams& p = {}) : p_(p) {}
  /// Advances by dt with the kart's longitudinal (+ = speeding up) and lateral (+ = to the left) acceleration.
  void step(double dt_s, double accel_mps2, double lat_accel_mps2);
  double pitch_rad() const { return pitch_rad_; }
  double roll_rad() const { return roll_rad_; }
  /// The body's rotation in the base frame (about the base's origin).
  Eigen::Matrix3d rotation() const;

 private:
  BodyMotionParams p_;
  double pitch_rad_ = 0.0, roll_rad_ = 0.0;
};

/// Errors of what the kart reports on CAN, and of its steering actuator.
struct FeedbackErrorParams {
  double speed_noise_sigma_mps = 0.0;    ///< Gaussian noise on the reported speed while moving (0 stays 0)
  double speed_scale = 1.0;              ///< reported = true * scale (a wrong wheel radius: 1.05 = 5 % high)
  double steering_noise_sigma_rad = 0.0; ///< Gaussian noise on the reported steering angle
  /// The road wheels stand this far left of what the actuator is told (+ = left); the steering sensor reads the
  /// actuator, so the report does not show it: the kart pulls to one side.
  double steering_offset_rad = 0.0;
  std::uint64_t seed = 7;
  void validate() const;
};

class FeedbackErrors {
 public:
  explicit FeedbackErrors(const FeedbackErrorParams& p = {}) : p_(p), rng_(p.seed) {}
  double reported_speed(double true_mps);
  double reported_steering(double true_wheel_rad);
  /// The wheel angle that a commanded actuator angle gives.
  double wheel_angle(double commanded_rad) const { return commanded_rad + p_.steering_offset_rad; }

 private:
  FeedbackErrorParams p_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

struct WorldParams {
  MountError mount;
  BodyMotionParams body;
  FeedbackErrorParams feedback;
  void validate() const;
};

/// Reads the sections `mount:`, `body:` and `feedback:` of the sim map (each optional; angles in degrees).
void load_world_params(config::Reader& sim, WorldParams& out);

/// A stationary obstacle on the track: a box placed by its distance along the centreline and its offset from it.
struct ObstacleSpec {
  double at_m = 0.0;      ///< arc length along the centreline from the start
  double offset_m = 0.0;  ///< from the centreline, + = left
  double size_m = 0.0;    ///< side of the box's square footprint; 0: no obstacle
  double height_m = 0.5;
  bool none() const { return size_m <= 0.0; }
  void validate() const;
};

/// Reads the sim map's optional `obstacle:` section.
void load_obstacle(config::Reader& sim, ObstacleSpec& out);

/// The box where `spec` puts it on `track`. Throws config::ConfigError when it lies past an open track's end or
/// not wholly inside the track.
BoxShape place_obstacle(const Track& track, const ObstacleSpec& spec);

}  // namespace kart::sim
