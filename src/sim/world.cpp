#include "kart/common/angles.hpp"
#include "kart/sim/world.hpp"

#include <cmath>

namespace kart::sim {
namespace {
constexpr double kDeg = kDegToRad;
}

Eigen::Isometry3d MountError::true_mount(const Eigen::Isometry3d& configured) const {
  Eigen::Isometry3d t = configured;
  t.translation() += Eigen::Vector3d(x_m, y_m, z_m);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  t.linear() = configured.linear() * r;
  return t;
}

void MountError::validate() const {
  const std::string w = "sim.mount";
  for (double v : {x_m, y_m, z_m})
    config::require_that(std::isfinite(v) && std::abs(v) <= 2.0, w, "x_m/y_m/z_m", "must be within 2 m");
  for (double v : {roll_rad, pitch_rad, yaw_rad})
    config::require_that(std::isfinite(v) && std::abs(v) <= 30.0 * kDeg, w, "roll_deg/pitch_deg/yaw_deg",
                         "must be within 30 deg");
}

void BodyMotionParams::validate() const {
  const std::string w = "sim.body";
  config::require_that(std::isfinite(pitch_rad_per_mps2) && std::abs(pitch_rad_per_mps2) <= 3.0 * kDeg, w,
                       "pitch_deg_per_mps2", "must be within 3 deg per m/s2");
  config::require_that(std::isfinite(roll_rad_per_mps2) && std::abs(roll_rad_per_mps2) <= 3.0 * kDeg, w,
                       "roll_deg_per_mps2", "must be within 3 deg per m/s2");
  config::require_that(std::isfinite(time_constant_s) && time_constant_s >= 0.0 && time_constant_s <= 2.0, w,
                       "time_constant_s", "must be in [0, 2] s");
}

void BodyAttitude::step(double dt_s, double accel_mps2, double lat_accel_mps2) {
  if (!(dt_s > 0.0)) return;
  const double pitch = -p_.pitch_rad_per_mps2 * accel_mps2;  // braking (accel < 0): nose down (+ pitch)
  const double roll = p_.roll_rad_per_mps2 * lat_accel_mps2;  // a left turn: the body leans right (+ roll)
  const double k = p_.time_constant_s > 0.0 ? 1.0 - std::exp(-dt_s / p_.time_constant_s) : 1.0;
  pitch_rad_ += k * (pitch - pitch_rad_);
  roll_rad_ += k * (roll - roll_rad_);
}

Eigen::Matrix3d BodyAttitude::rotation() const {
  return (Eigen::AngleAxisd(pitch_rad_, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad_, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void FeedbackErrorParams::validate() const {
  const std::string w = "sim.feedback";
  config::require_that(std::isfinite(speed_noise_sigma_mps) && speed_noise_sigma_mps >= 0.0 &&
                           speed_noise_sigma_mps <= 2.0,
                       w, "speed_noise_sigma_mps", "must be in [0, 2] m/s");
  config::require_that(std::isfinite(speed_scale) && speed_scale >= 0.5 && speed_scale <= 1.5, w, "speed_scale",
                       "must be in [0.5, 1.5]");
  config::require_that(std::isfinite(steering_noise_sigma_rad) && steering_noise_sigma_rad >= 0.0 &&
                           steering_noise_sigma_rad <= 5.0 * kDeg,
                       w, "steering_noise_sigma_deg", "must be in [0, 5] deg");
  config::require_that(std::isfinite(steering_offset_rad) && std::abs(steering_offset_rad) <= 5.0 * kDeg, w,
                       "steering_offset_deg", "must be within 5 deg");
}

double FeedbackErrors::reported_speed(double true_mps) {
  // A wheel-speed sensor standing still counts no pulses: it reports 0 exactly, noise or not.
  if (std::abs(true_mps) < 0.05) return 0.0;
  double v = true_mps * p_.speed_scale;
  if (p_.speed_noise_sigma_mps > 0.0) v += p_.speed_noise_sigma_mps * normal_(rng_);
  return v;
}

double FeedbackErrors::reported_steering(double true_wheel_rad) {
  double d = true_wheel_rad - p_.steering_offset_rad;
  if (p_.steering_noise_sigma_rad > 0.0) d += p_.steering_noise_sigma_rad * normal_(rng_);
  return d;
}

void WorldParams::validate() const {
  mount.validate();
  body.validate();
  feedback.validate();
}

void ObstacleSpec::validate() const {
  const std::string w = "sim.obstacle";
  config::require_that(size_m >= 0.0 && size_m <= 5.0, w, "size_m", "must be in [0, 5] m (0: no obstacle)");
  config::require_that(height_m > 0.0 && height_m < 3.0, w, "height_m", "must be in (0, 3) m");
  config::require_that(at_m >= 0.0 && std::isfinite(at_m), w, "at_m", "must be a distance >= 0 along the track");
  config::require_that(std::isfinite(offset_m) && std::abs(offset_m) <= 20.0, w, "offset_m",
                       "must be within +-20 m of the centreline");
}

void load_obstacle(config::Reader& sim, ObstacleSpec& out) {
  if (!sim.has("obstacle")) return;
  auto b = sim.child("obstacle");
  b.get("at_m", out.at_m);
  b.get("offset_m", out.offset_m);
  b.get("size_m", out.size_m);
  b.get("height_m", out.height_m);
  b.finish();
  out.validate();
}

BoxShape place_obstacle(const Track& track, const ObstacleSpec& spec) {
  spec.validate();
  if (!track.has_lap && spec.at_m > track.length_m)
    throw config::ConfigError("sim.obstacle.at_m: " + std::to_string(spec.at_m) + " m lies past the open track's end (" +
                              std::to_string(track.length_m) + " m)");
  const Pose2 p = track.pose_at(spec.at_m);
  BoxShape box;
  box.x_m = p.x_m - std::sin(p.yaw_rad) * spec.offset_m;
  box.y_m = p.y_m + std::cos(p.yaw_rad) * spec.offset_m;
  box.half_width_m = 0.5 * spec.size_m;
  box.height_m = spec.height_m;
  if (!track.inside(box.x_m, box.y_m, -box.half_width_m))
    throw config::ConfigError("sim.obstacle: a box at " + std::to_string(spec.at_m) + " m, " +
                              std::to_string(spec.offset_m) + " m off the centreline, does not lie inside the track");
  return box;
}

void load_world_params(config::Reader& sim, WorldParams& out) {
  if (sim.has("mount")) {
    auto m = sim.child("mount");
    m.get("x_m", out.mount.x_m);
    m.get("y_m", out.mount.y_m);
    m.get("z_m", out.mount.z_m);
    m.get_deg_as_rad("roll_deg", out.mount.roll_rad);
    m.get_deg_as_rad("pitch_deg", out.mount.pitch_rad);
    m.get_deg_as_rad("yaw_deg", out.mount.yaw_rad);
    m.finish();
  }
  if (sim.has("body")) {
    auto b = sim.child("body");
    b.get_deg_as_rad("pitch_deg_per_mps2", out.body.pitch_rad_per_mps2);
    b.get_deg_as_rad("roll_deg_per_mps2", out.body.roll_rad_per_mps2);
    b.get("time_constant_s", out.body.time_constant_s);
    b.finish();
  }
  if (sim.has("feedback")) {
    auto f = sim.child("feedback");
    f.get("speed_noise_sigma_mps", out.feedback.speed_noise_sigma_mps);
    f.get("speed_scale", out.feedback.speed_scale);
    f.get_deg_as_rad("steering_noise_sigma_deg", out.feedback.steering_noise_sigma_rad);
    f.get_deg_as_rad("steering_offset_deg", out.feedback.steering_offset_rad);
    f.get("seed", out.feedback.seed);
    f.finish();
  }
  out.validate();
}

}  // namespace kart::sim
