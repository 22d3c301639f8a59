#include "kart/common/angles.hpp"
#include "kart/sim/ground.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kart::sim {
namespace {
}  // namespace

double GroundSurface::height_at(double x_m, double y_m) const {
  double z = plane_height_at(x_m, y_m);
  if (hill_height_m != 0.0) {
    const double r = std::hypot(x_m - hill_x_m, y_m - hill_y_m);
    if (r < 0.5 * hill_diameter_m) z += hill_height_m * 0.5 * (1.0 + std::cos(2.0 * kPi * r / hill_diameter_m));
  }
  if (bump_height_m != 0.0) {
    const double k = 2.0 * kPi / bump_wavelength_m;
    z += 0.25 * bump_height_m * (std::sin(k * x_m) + std::sin(k * y_m));
  }
  return z;
}

Eigen::Vector2d GroundSurface::gradient_at(double x_m, double y_m) const {
  Eigen::Vector2d g(slope_x, slope_y);
  if (hill_height_m != 0.0) {
    const double dx = x_m - hill_x_m, dy = y_m - hill_y_m;
    const double r = std::hypot(dx, dy);
    if (r > 1e-9 && r < 0.5 * hill_diameter_m) {
      const double w = 2.0 * kPi / hill_diameter_m;
      const double dh_dr = -hill_height_m * 0.5 * w * std::sin(w * r);
      g += Eigen::Vector2d(dx / r, dy / r) * dh_dr;
    }
  }
  if (bump_height_m != 0.0) {
    const double k = 2.0 * kPi / bump_wavelength_m;
    g += 0.25 * bump_height_m * k * Eigen::Vector2d(std::cos(k * x_m), std::cos(k * y_m));
  }
  return g;
}

Eigen::Vector3d GroundSurface::normal_at(double x_m, double y_m) const {
  const Eigen::Vector2d g = gradient_at(x_m, y_m);
  return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}

double GroundSurface::min_relief_m() const { return std::min(0.0, hill_height_m) - 0.5 * std::abs(bump_height_m); }
double GroundSurface::max_relief_m() const { return std::max(0.0, hill_height_m) + 0.5 * std::abs(bump_height_m); }

double GroundSurface::max_relief_slope() const {
  double s = 0.0;
  if (hill_height_m != 0.0) s += std::abs(hill_height_m) * kPi / hill_diameter_m;
  if (bump_height_m != 0.0) s += 0.25 * std::abs(bump_height_m) * (2.0 * kPi / bump_wavelength_m) * std::sqrt(2.0);
  return s;
}

void GroundSurface::validate() const {
  const std::string w = "ground";
  config::require_that(std::isfinite(height_m) && std::abs(height_m) < 1000.0, w, "height_m",
                       "must be finite, below 1000 m");
  config::require_that(std::isfinite(slope_x) && std::isfinite(slope_y) && std::abs(slope_x) < 0.5 &&
                           std::abs(slope_y) < 0.5,
                       w, "slope_x_deg/slope_y_deg", "must be below 26.5 deg (a grade under 50 %)");
  config::require_that(std::isfinite(hill_height_m) && std::abs(hill_height_m) <= 10.0, w, "hill.height_m",
                       "must be within +-10 m");
  config::require_that(std::isfinite(hill_diameter_m) && hill_diameter_m >= 2.0 && hill_diameter_m <= 1000.0, w,
                       "hill.diameter_m", "must be in [2, 1000] m");
  config::require_that(std::isfinite(hill_x_m) && std::isfinite(hill_y_m), w, "hill", "centre must be finite");
  config::require_that(std::isfinite(bump_height_m) && bump_height_m >= 0.0 && bump_height_m <= 0.5, w,
                       "bumps.height_m", "must be in [0, 0.5] m");
  config::require_that(std::isfinite(bump_wavelength_m) && bump_wavelength_m >= 0.2 && bump_wavelength_m <= 100.0,
                       w, "bumps.wavelength_m", "must be in [0.2, 100] m");
  // A kart drives on it: the steepest point, plane and relief together, stays below 30 % (17 deg).
  config::require_that(std::hypot(slope_x, slope_y) + max_relief_slope() < 0.3, w, "hill/bumps",
                       "the steepest slope (plane, hill and bumps together) must stay below 30 %");
}

Eigen::Isometry3d base_pose_on_ground(const Pose2& pose_map, const GroundSurface& ground,
                                      const WheelContacts& wheels) {
  const double c = std::cos(pose_map.yaw_rad);
  const double s = std::sin(pose_map.yaw_rad);
  const double hw = 0.5 * wheels.track_m;
  // The four contact points: rear axle at the base, front axle one wheelbase ahead.
  auto at = [&](double fx, double fy) {
    return ground.height_at(pose_map.x_m + c * fx - s * fy, pose_map.y_m + s * fx + c * fy);
  };
  const double rl = at(0.0, hw), rr = at(0.0, -hw);
  const double fl = at(wheels.wheelbase_m, hw), fr = at(wheels.wheelbase_m, -hw);
  const double z_rear = 0.5 * (rl + rr);
  const double grade = (0.5 * (fl + fr) - z_rear) / wheels.wheelbase_m;  // rise per metre forward
  const double bank = (0.5 * (rl + fl) - 0.5 * (rr + fr)) / wheels.track_m;  // rise per metre to the left
  const Eigen::Vector3d fwd(c, s, 0.0), left(-s, c, 0.0);
  const Eigen::Vector3d x_axis = (fwd + grade * Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y_dir = left + bank * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d z_axis = x_axis.cross(y_dir).normalized();
  const Eigen::Vector3d y_axis = z_axis.cross(x_axis);
  Eigen::Isometry3d T_map_base = Eigen::Isometry3d::Identity();
  T_map_base.linear().col(0) = x_axis;
  T_map_base.linear().col(1) = y_axis;
  T_map_base.linear().col(2) = z_axis;
  T_map_base.translation() = Eigen::Vector3d(pose_map.x_m, pose_map.y_m, z_rear);
  return T_map_base;
}

GroundSurface load_ground(config::Reader& g, double& hill_at_m) {
  GroundSurface s;
  g.get("height_m", s.height_m);
  double slope_x_deg = 0.0, slope_y_deg = 0.0;
  g.get("slope_x_deg", slope_x_deg);
  g.get("slope_y_deg", slope_y_deg);
  config::require_that(std::isfinite(slope_x_deg) && std::abs(slope_x_deg) < 26.5, "ground", "slope_x_deg",
                       "must be below 26.5 deg");
  config::require_that(std::isfinite(slope_y_deg) && std::abs(slope_y_deg) < 26.5, "ground", "slope_y_deg",
                       "must be below 26.5 deg");
  s.slope_x = std::tan(deg_to_rad(slope_x_deg));
  s.slope_y = std::tan(deg_to_rad(slope_y_deg));
  hill_at_m = std::numeric_limits<double>::quiet_NaN();
  if (g.has("hill")) {
    auto h = g.child("hill");
    h.get("height_m", s.hill_height_m);
    h.get("diameter_m", s.hill_diameter_m);
    const bool by_arc = h.has("at_m");
    if (by_arc) {
      h.get("at_m", hill_at_m);
      if (h.has("x_m") || h.has("y_m")) h.fail("at_m", "give either at_m or x_m/y_m, not both");
      if (!std::isfinite(hill_at_m) || hill_at_m < 0.0) h.fail("at_m", "must be a distance >= 0 along the track");
    }
    h.get("x_m", s.hill_x_m);
    h.get("y_m", s.hill_y_m);
    h.finish();
  }
  if (g.has("bumps")) {
    auto b = g.child("bumps");
    b.get("height_m", s.bump_height_m);
    b.get("wavelength_m", s.bump_wavelength_m);
    b.finish();
  }
  g.finish();
  s.validate();
  return s;
}

}  // namespace kart::sim
