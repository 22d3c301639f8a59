#include "synthetic_scene.hpp"

#include <cmath>
#include <limits>
#include <random>

namespace kart::perception::synthetic {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

double ground_z(const SceneSpec& spec, double x_m, double y_m) {
  const double g = std::tan(spec.slope_rad);
  return g * (x_m * std::cos(spec.slope_direction_rad) + y_m * std::sin(spec.slope_direction_rad));
}

Scene render(const SceneSpec& spec) {
  Scene scene;
  scene.hits_per_cone.assign(spec.cones.size(), 0);
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, spec.range_noise_m);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const Eigen::Matrix3d R = spec.T_base_lidar.linear();
  const Eigen::Vector3d o = spec.T_base_lidar.translation();
  const double g = std::tan(spec.slope_rad);
  const Eigen::Vector3d gn =
      Eigen::Vector3d(-g * std::cos(spec.slope_direction_rad), -g * std::sin(spec.slope_direction_rad), 1.0).normalized();
  const int n_az = static_cast<int>(std::lround(360.0 / spec.azimuth_step_deg));
  scene.cloud_lidar.points.reserve(static_cast<std::size_t>(n_az) * spec.beams);
  for (int a = 0; a < n_az; ++a) {
    const double az = a * spec.azimuth_step_deg * kDeg;
    for (int b = 0; b < spec.beams; ++b) {
      const double el = (spec.beams == 1 ? spec.min_elevation_deg
                                         : spec.min_elevation_deg + (spec.max_elevation_deg - spec.min_elevation_deg) *
                                                                        b / (spec.beams - 1)) *
                        kDeg;
      const Eigen::Vector3d d_l(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d d = R * d_l;
      double t_best = spec.max_range_m;
      int hit = -2;  // -2 nothing, -1 ground, -3 surroundings, >= 0 cone
      double hit_h = 0.0;
      if (spec.ground) {
        const double den = gn.dot(d);
        if (den < -1e-9) {
          const double t = -gn.dot(o) / den;  // plane through the base origin
          if (t > 0.0 && t < t_best) {
            t_best = t;
            hit = -1;
          }
        }
      }
      if (spec.surround_radius_m > 0.0) {
        // Cylinder about the sensor's vertical axis, radius varying with azimuth like a row of buildings.
        const double radius = spec.surround_radius_m * (1.0 + 0.15 * std::sin(3.0 * az) + 0.05 * std::sin(11.0 * az));
        const double exy = std::sqrt(d.x() * d.x() + d.y() * d.y());
        if (exy > 1e-9) {
          const double t = radius / exy;
          const double z = o.z() + t * d.z();
          if (t < t_best && z >= ground_z(spec, o.x() + t * d.x(), o.y() + t * d.y()) && z <= spec.surround_height_m) {
            t_best = t;
            hit = -3;
          }
        }
      }
      for (std::size_t c = 0; c < spec.cones.size(); ++c) {
        const Cone& cone = spec.cones[c];
        const double zb = ground_z(spec, cone.x_m, cone.y_m);
        const double k = (cone.base_radius_m - cone.top_radius_m) / cone.height_m;
        const double qx = o.x() - cone.x_m, qy = o.y() - cone.y_m;
        // Quick reject: the ray's closest horizontal approach must come within the base radius.
        const double exy2 = d.x() * d.x() + d.y() * d.y();
        if (exy2 < 1e-12) continue;
        const double t_close = -(qx * d.x() + qy * d.y()) / exy2;
        const double cx = qx + t_close * d.x(), cy = qy + t_close * d.y();
        if (cx * cx + cy * cy > cone.base_radius_m * cone.base_radius_m || t_close <= 0.0) continue;
        const double A = cone.base_radius_m - k * (o.z() - zb), B = k * d.z();
        const double qa = exy2 - B * B, qb = 2.0 * (qx * d.x() + qy * d.y() + A * B), qc = qx * qx + qy * qy - A * A;
        const double disc = qb * qb - 4.0 * qa * qc;
        if (disc < 0.0 || std::abs(qa) < 1e-12) continue;
        const double sq = std::sqrt(disc);
        for (double t : {(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)}) {
          if (t <= 0.0 || t >= t_best) continue;
          const double h = o.z() + t * d.z() - zb;
          if (h < 0.0 || h > cone.height_m || A - B * t < 0.0) continue;
          t_best = t;
          hit = static_cast<int>(c);
          hit_h = h;
          break;
        }
      }
      if (hit == -2) continue;
      if (uni(rng) < spec.dropout) continue;
      const double r = t_best + noise(rng);
      if (r <= 0.3) continue;
      PointXYZIRT p;
      p.x = static_cast<float>(d_l.x() * r);
      p.y = static_cast<float>(d_l.y() * r);
      p.z = static_cast<float>(d_l.z() * r);
      p.intensity = hit >= 0 ? 80.f : 20.f;
      p.ring = static_cast<std::uint16_t>(b);
      p.time = static_cast<float>(-0.1 + 0.1 * a / n_az);
      scene.cloud_lidar.points.push_back(p);
      if (hit == -1 || hit == -3) {
        scene.truth.push_back(hit == -1 ? Truth::ground : Truth::surround);
        scene.cone_of_point.push_back(-1);
      } else {
        const bool base = hit_h < spec.dont_care_height_m;
        scene.truth.push_back(base ? Truth::cone_base : Truth::cone);
        scene.cone_of_point.push_back(hit);
        if (!base) ++scene.hits_per_cone[static_cast<std::size_t>(hit)];
      }
    }
  }
  scene.cloud_lidar.stamp_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(spec.seed) * 100'000'000;
  scene.cloud_lidar.seq = static_cast<std::uint32_t>(spec.seed);
  return scene;
}

std::vector<Cone> straight_track(double width_m, double spacing_m, double x_from_m, double x_to_m, bool fs_cones) {
  std::vector<Cone> cones;
  for (double x = x_from_m; x <= x_to_m + 1e-9; x += spacing_m) {
    for (double side : {1.0, -1.0}) {
      cones.push_back(fs_cones ? fs_cone(x, side * width_m / 2) : Cone{x, side * width_m / 2});
    }
  }
  return cones;
}

std::vector<Cone> arc_track(double radius_m, double width_m, double spacing_m, double s_from_m, double s_to_m,
                            bool fs_cones) {
  std::vector<Cone> cones;
  const double R = std::abs(radius_m), sgn = radius_m > 0 ? 1.0 : -1.0;
  for (double side : {1.0, -1.0}) {
    // Left edge (side +1) is inside a left turn.
    const double r = R - sgn * side * width_m / 2;
    const double dphi = spacing_m / r;
    for (double phi = s_from_m / R; phi <= s_to_m / R + 1e-9; phi += dphi) {
      const double x = r * std::sin(phi), y = sgn * (R - r * std::cos(phi));
      cones.push_back(fs_cones ? fs_cone(x, y) : Cone{x, y});
    }
  }
  return cones;
}

double arc_centre_y(double radius_m, double x_m) {
  const double R = std::abs(radius_m), sgn = radius_m > 0 ? 1.0 : -1.0;
  return sgn * (R - std::sqrt(R * R - x_m * x_m));
}

}  // namespace kart::perception::synthetic
