#include "kart/sim/world.hpp"

#include <cmath>

namespace kart::sim {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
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
