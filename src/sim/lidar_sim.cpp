#include "kart/common/angles.hpp"
#include "kart/sim/lidar_sim.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "kart/common/check.hpp"
#include "kart/common/log.hpp"

namespace kart::sim {
namespace {

namespace vlp = lidar::vlp16;

constexpr int kBuckets = 720;  // 0.5 deg azimuth buckets in the map frame
constexpr double kBucketRad = kTwoPi / kBuckets;
constexpr double kSequenceS = vlp::kFiringSequencePeriodUs * 1e-6;
constexpr double kLaserS = vlp::kLaserPeriodUs * 1e-6;
constexpr double kHourUs = 3600.0 * 1e6;
// Extra horizontal margin for culling: the lasers' vertical offsets tilted with the kart, and rounding.
constexpr double kCullMarginM = 0.05;


int floor_bucket(double angle_rad) { return static_cast<int>(std::floor(angle_rad / kBucketRad)); }

int wrap_bucket(int b) {
  b %= kBuckets;
  return b < 0 ? b + kBuckets : b;
}

bool finite_pose(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

const char* mode_name(vlp::ReturnMode m) {
  switch (m) {
    case vlp::ReturnMode::strongest: return "strongest";
    case vlp::ReturnMode::last: return "last";
    case vlp::ReturnMode::dual: return "dual";
  }
  return "?";
}

// The entry of a ray into an axis-aligned box: slab test. Returns the entry distance below `best` with the
// entered face's axis and outward sign, or false.
bool enter_box(const double org[3], const double dir[3], const double lo[3], const double hi[3], double best,
               double& t_enter, int& enter_axis, double& enter_sign) {
  t_enter = 0.0;
  double t_exit = best;
  enter_axis = -1;
  enter_sign = 0.0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dir[a]) < 1e-12) {
      if (org[a] < lo[a] || org[a] > hi[a]) return false;
      continue;
    }
    double t0 = (lo[a] - org[a]) / dir[a];
    double t1 = (hi[a] - org[a]) / dir[a];
    double sign = -1.0;  // entering through the low face: normal points to -axis
    if (t0 > t1) {
      std::swap(t0, t1);
      sign = 1.0;
    }
    if (t0 > t_enter) {
      t_enter = t0;
      enter_axis = a;
      enter_sign = sign;
    }
    t_exit = std::min(t_exit, t1);
    if (t_enter > t_exit) return false;
  }
  return enter_axis >= 0 && t_enter > 1e-6 && t_enter < best;
}

// The ray's entry into the box when nearer than `best`: updates best and the hit (normal, reflectivity, object).
bool hit_box(const double org[3], const Eigen::Vector3d& d, const double lo[3], const double hi[3],
             std::uint8_t reflectivity, std::int64_t object, double& best, LidarSim::Hit& hit) {
  const double dir[3] = {d.x(), d.y(), d.z()};
  double t_enter = 0.0, enter_sign = 0.0;
  int enter_axis = -1;
  if (!enter_box(org, dir, lo, hi, best, t_enter, enter_axis, enter_sign)) return false;
  best = t_enter;
  hit.normal = Eigen::Vector3d::Zero();
  hit.normal[enter_axis] = enter_sign;
  hit.reflectivity = reflectivity;
  hit.object = object;
  return true;
}

}  // namespace

ConeShape ConeShape::fs_small(double x_m, double y_m) {
  ConeShape c;
  c.x_m = x_m;
  c.y_m = y_m;
  return c;
}

ConeShape ConeShape::kart_tall(double x_m, double y_m) {
  ConeShape c;
  c.x_m = x_m;
  c.y_m = y_m;
  c.base_radius_m = 0.15;
  c.top_radius_m = 0.025;
  c.height_m = 0.70;
  c.plate_half_width_m = 0.19;
  c.plate_height_m = 0.03;
  c.stripe_bottom_m = 0.30;
  c.stripe_top_m = 0.45;
  return c;
}

void LidarSimParams::validate() const {
  const std::string w = "lidar";
  config::require_that(rpm >= 300.0 && rpm <= 1200.0, w, "rpm", "must be in [300, 1200] (the VLP-16's range)");
  config::require_that(min_range_m >= 0.0 && min_range_m < 10.0, w, "min_range_m", "must be in [0, 10) m");
  config::require_that(max_range_m > min_range_m && max_range_m <= 130.0, w, "max_range_m",
                       "must be above min_range_m and at most 130 m (the packet's distance field)");
  config::require_that(range_noise_sigma_m >= 0.0 && range_noise_sigma_m <= 1.0, w, "range_noise_sigma_m",
                       "must be in [0, 1] m");
  config::require_that(dropout_probability >= 0.0 && dropout_probability <= 1.0, w, "dropout_probability",
                       "must be in [0, 1]");
  config::require_that(spurious_fraction >= 0.0 && spurious_fraction <= 0.5, w, "spurious_fraction",
                       "must be in [0, 0.5]");
  config::require_that(spurious_max_range_m > min_range_m && spurious_max_range_m <= max_range_m, w,
                       "spurious_max_range_m", "must be above min_range_m and at most max_range_m");
  config::require_that(blocked_from_deg >= 0.0 && blocked_from_deg < 360.0 && blocked_to_deg >= 0.0 &&
                           blocked_to_deg < 360.0,
                       w, "blocked_from_deg", "blocked_from_deg and blocked_to_deg must be in [0, 360)");
  config::require_that(intensity_noise_sigma >= 0.0 && intensity_noise_sigma <= 50.0, w, "intensity_noise_sigma",
                       "must be in [0, 50]");
  config::require_that(incidence_weight >= 0.0 && incidence_weight <= 1.0, w, "incidence_weight",
                       "must be in [0, 1]");
  config::require_that(dual_beam_offset_rad >= 0.0 && dual_beam_offset_rad <= 0.05, w, "dual_beam_offset_deg",
                       "must be in [0, 2.9] deg");
  config::require_that(std::isfinite(initial_azimuth_deg), w, "initial_azimuth_deg", "must be finite");
  config::require_that(std::isfinite(first_packet_time_s), w, "first_packet_time_s", "must be finite");
  config::require_that(std::isfinite(sensor_clock_offset_s) && sensor_clock_offset_s >= 0.0, w,
                       "sensor_clock_offset_s", "must be finite and >= 0");
  config::require_that(return_mode == vlp::ReturnMode::strongest || return_mode == vlp::ReturnMode::last ||
                           return_mode == vlp::ReturnMode::dual,
                       w, "return_mode", "must be strongest, last or dual");
}

LidarSimParams load_lidar_sim_params(config::Reader& r) {
  LidarSimParams p;
  r.get("rpm", p.rpm);
  r.get("max_range_m", p.max_range_m);
  r.get("min_range_m", p.min_range_m);
  r.get("range_noise_sigma_m", p.range_noise_sigma_m);
  r.get("dropout_probability", p.dropout_probability);
  r.get("intensity_noise_sigma", p.intensity_noise_sigma);
  r.get("spurious_fraction", p.spurious_fraction);
  r.get("spurious_max_range_m", p.spurious_max_range_m);
  r.get("blocked_from_deg", p.blocked_from_deg);
  r.get("blocked_to_deg", p.blocked_to_deg);
  r.get("incidence_weight", p.incidence_weight);
  std::string mode = mode_name(p.return_mode);
  r.get("return_mode", mode);
  if (mode == "strongest") p.return_mode = vlp::ReturnMode::strongest;
  else if (mode == "last") p.return_mode = vlp::ReturnMode::last;
  else if (mode == "dual") p.return_mode = vlp::ReturnMode::dual;
  else r.fail("return_mode", "must be 'strongest', 'last' or 'dual', got '" + mode + "'");
  r.get_deg_as_rad("dual_beam_offset_deg", p.dual_beam_offset_rad);
  r.get("initial_azimuth_deg", p.initial_azimuth_deg);
  r.get("first_packet_time_s", p.first_packet_time_s);
  r.get("sensor_clock_offset_s", p.sensor_clock_offset_s);
  r.get("seed", p.seed);
  r.get("cull_cones", p.cull_cones);
  r.finish();
  p.validate();
  return p;
}

LidarSim::LidarSim(const LidarSimParams& params, const Eigen::Isometry3d& T_base_lidar)
    : params_(params), T_base_lidar_(T_base_lidar), rng_(params.seed) {
  params_.validate();
  KART_CHECK(finite_pose(T_base_lidar_), "T_base_lidar must be finite");
  cycles_per_packet_ = params_.return_mode == vlp::ReturnMode::dual ? vlp::kBlocksPerPacket / 2
                                                                     : vlp::kBlocksPerPacket;
  packet_period_s_ = cycles_per_packet_ * vlp::kBlockPeriodUs * 1e-6;
  for (int l = 0; l < vlp::kLasers; ++l) {
    cos_elev_[l] = std::cos(vlp::elevation_rad(l));
    sin_elev_[l] = std::sin(vlp::elevation_rad(l));
    offset_z_m_[l] = vlp::vertical_offset_m(l);
  }
  bucket_start_.assign(kBuckets + 1, 0);
  content_.mode = params_.return_mode;
  content_.product = vlp::kProductVlp16;
}

void LidarSim::set_ground(const GroundSurface& ground) {
  ground.validate();
  ground_ = ground;
  // Cones stand on the ground: re-derive their heights.
  std::vector<ConeShape> shapes;
  shapes.reserve(cones_.size());
  for (const auto& c : cones_) shapes.push_back(c.shape);
  set_cones(shapes);
  const std::vector<BoxShape> boxes = boxes_;
  set_boxes(boxes);
}

void LidarSim::set_boxes(std::span<const BoxShape> boxes) {
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const BoxShape& b = boxes[i];
    const std::string key = "boxes[" + std::to_string(i) + "]";
    config::require_that(std::isfinite(b.x_m) && std::isfinite(b.y_m), "lidar", key, "position must be finite");
    config::require_that(b.half_width_m > 0.0 && b.half_width_m < 5.0 && b.height_m > 0.0 && b.height_m < 3.0,
                         "lidar", key, "half_width_m must be in (0, 5) m and height_m in (0, 3) m");
  }
  boxes_.assign(boxes.begin(), boxes.end());
  box_z_base_m_.clear();
  for (const BoxShape& b : boxes_) box_z_base_m_.push_back(ground_.height_at(b.x_m, b.y_m));
}

void LidarSim::set_cones(std::span<const ConeShape> cones) {
  std::vector<PreparedCone> prepared;
  prepared.reserve(cones.size());
  for (std::size_t i = 0; i < cones.size(); ++i) {
    const ConeShape& s = cones[i];
    const std::string key = "cones[" + std::to_string(i) + "]";
    config::require_that(std::isfinite(s.x_m) && std::isfinite(s.y_m), "lidar", key, "position must be finite");
    config::require_that(s.base_radius_m > 0.0 && s.base_radius_m < 2.0 && s.height_m > 0.0 && s.height_m < 3.0,
                         "lidar", key, "base_radius_m must be in (0, 2) m and height_m in (0, 3) m");
    config::require_that(s.top_radius_m >= 0.0 && s.top_radius_m <= s.base_radius_m, "lidar", key,
                         "top_radius_m must be in [0, base_radius_m]");
    config::require_that(s.plate_half_width_m >= 0.0 && s.plate_half_width_m < 2.0 && s.plate_height_m >= 0.0 &&
                             s.plate_height_m < s.height_m,
                         "lidar", key, "plate_half_width_m must be in [0, 2) m and plate_height_m below height_m");
    PreparedCone p;
    p.shape = s;
    p.z_base_m = ground_.height_at(s.x_m, s.y_m);
    p.z_top_m = p.z_base_m + s.height_m;
    p.k = (s.base_radius_m - s.top_radius_m) / s.height_m;
    p.z_apex_m = p.k > 0.0 ? p.z_base_m + s.base_radius_m / p.k : p.z_base_m;
    const bool plate = s.plate_half_width_m > 0.0 && s.plate_height_m > 0.0;
    p.extent_m = std::max(s.base_radius_m, plate ? s.plate_half_width_m * std::sqrt(2.0) : 0.0);
    p.stripe_z0_m = p.z_base_m + s.stripe_bottom_m;
    p.stripe_z1_m = p.z_base_m + s.stripe_top_m;
    prepared.push_back(p);
  }
  cones_ = std::move(prepared);
  cone_stamp_.assign(cones_.size(), 0);
  stamp_ = 0;
  candidates_.clear();
  candidates_.reserve(cones_.size());
  near_cones_.clear();
  near_cones_.reserve(cones_.size());
}

double LidarSim::next_packet_time_s() const {
  return params_.first_packet_time_s + static_cast<double>(next_packet_index_) * packet_period_s_;
}

double LidarSim::azimuth_deg_at(double t_s) const {
  double a = std::fmod(params_.initial_azimuth_deg + params_.rpm * 6.0 * t_s, 360.0);
  if (a < 0.0) a += 360.0;
  return a;
}

void LidarSim::build_buckets(std::size_t ref_pose, std::size_t pose_count) {
  // Reference point: the LiDAR's position at seq_poses_[ref_pose]; every other position of the interval lies
  // within `motion_m` of it. A cone is listed in every bucket its bearing can take from any of those positions.
  ref_xy_ = seq_poses_[ref_pose].translation().head<2>();
  double motion_m = 0.0;
  for (std::size_t i = 0; i < pose_count; ++i) {
    if (!finite_pose(seq_poses_[i])) continue;
    motion_m = std::max(motion_m, (seq_poses_[i].translation().head<2>() - ref_xy_).norm());
  }
  motion_m += kCullMarginM;

  near_cones_.clear();
  std::fill(bucket_start_.begin(), bucket_start_.end(), 0u);
  const double reach_m = params_.max_range_m + motion_m;
  // Pass 1 counts, pass 2 fills (CSR layout, no per-bucket allocation).
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (int b = 0; b < kBuckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
      bucket_cones_.resize(bucket_start_[kBuckets]);
      // bucket_start_[b] now serves as the write cursor of bucket b; restored below.
    }
    for (std::uint32_t i = 0; i < cones_.size(); ++i) {
      const PreparedCone& c = cones_[i];
      const double dx = c.shape.x_m - ref_xy_.x();
      const double dy = c.shape.y_m - ref_xy_.y();
      const double d = std::hypot(dx, dy);
      if (d - c.extent_m > reach_m) continue;
      if (d <= c.extent_m + motion_m + 1e-6) {
        if (pass == 0) near_cones_.push_back(i);
        continue;
      }
      const double half_rad =
          std::asin(std::min(1.0, c.extent_m / (d - motion_m))) + std::asin(std::min(1.0, motion_m / d)) + 1e-3;
      const double bearing = std::atan2(dy, dx);
      const int b0 = floor_bucket(bearing - half_rad);
      const int b1 = floor_bucket(bearing + half_rad);
      if (b1 - b0 + 1 >= kBuckets) {
        if (pass == 0) near_cones_.push_back(i);
        continue;
      }
      for (int b = b0; b <= b1; ++b) {
        const int wb = wrap_bucket(b);
        if (pass == 0) {
          ++bucket_start_[wb + 1];
        } else {
          bucket_cones_[bucket_start_[wb]++] = i;
        }
      }
    }
  }
  // After pass 2 each start[b] points at the end of bucket b = start of bucket b + 1: shift back.
  for (int b = kBuckets; b > 0; --b) bucket_start_[b] = bucket_start_[b - 1];
  bucket_start_[0] = 0;
}

void LidarSim::gather_candidates(const Eigen::Matrix3d& R_map_lidar, double az0_rad, double az1_rad) {
  candidates_.clear();
  if (cones_.empty()) return;
  if (++stamp_ == 0) {
    std::fill(cone_stamp_.begin(), cone_stamp_.end(), 0u);
    stamp_ = 1;
  }
  if (!params_.cull_cones) {
    for (std::uint32_t i = 0; i < cones_.size(); ++i) candidates_.push_back(i);
    return;
  }
  for (std::uint32_t i : near_cones_) {
    cone_stamp_[i] = stamp_;
    candidates_.push_back(i);
  }
  // Map bearings of the sequence's extreme rays (lowest and highest elevation, first and last azimuth).
  const double ce = std::cos(15.0 * kDegToRad);
  const double se = std::sin(15.0 * kDegToRad);
  double base = 0.0;
  double lo = 0.0;
  double hi = 0.0;
  bool first = true;
  for (double az : {az0_rad, az1_rad}) {
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Vector3d d = R_map_lidar * Eigen::Vector3d(ce * std::cos(az), -ce * std::sin(az), sign * se);
      const double bearing = std::atan2(d.y(), d.x());
      if (first) {
        base = bearing;
        first = false;
      } else {
        const double rel = wrap_pi(bearing - base);
        lo = std::min(lo, rel);
        hi = std::max(hi, rel);
      }
    }
  }
  const double pad_rad = 0.2 * kDegToRad;
  const int b0 = floor_bucket(base + lo - pad_rad);
  const int b1 = floor_bucket(base + hi + pad_rad);
  for (int b = b0; b <= b1; ++b) {
    const int wb = wrap_bucket(b);
    for (std::uint32_t j = bucket_start_[wb]; j < bucket_start_[wb + 1]; ++j) {
      const std::uint32_t i = bucket_cones_[j];
      if (cone_stamp_[i] == stamp_) continue;
      cone_stamp_[i] = stamp_;
      candidates_.push_back(i);
    }
  }
}

bool LidarSim::cast_relief(const Ray& ray, double max_t, double& t_hit) const {
  // Marches along the ray with steps that cannot pass through the ground: the gap above the ground closes at most
  // as fast as the ray falls against the plane plus the relief's steepest slope, so a step of gap / that rate
  // stays above it. Steps are at least kMinStep (a crossing is then bracketed and bisected); the march runs only
  // where the ray lies within the relief's height band above the plane.
  constexpr double kMinStepM = 0.2;
  constexpr double kHitM = 0.002;
  constexpr int kMaxSteps = 400;
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.dir;
  const double a = d.z() - ground_.slope_x * d.x() - ground_.slope_y * d.y();  // height change against the plane
  const double b = ground_.max_relief_slope() * std::hypot(d.x(), d.y());     // fastest rise of the relief
  const double z0 = o.z() - ground_.plane_height_at(o.x(), o.y());            // start height above the plane
  const double lo = ground_.min_relief_m(), hi = ground_.max_relief_m();
  // The part of the ray inside the band [lo, hi] above the plane.
  double t0 = 0.0, t1 = max_t;
  if (std::abs(a) < 1e-12) {
    if (z0 > hi || z0 < lo) return false;
  } else {
    const double ta = (hi - z0) / a, tb = (lo - z0) / a;
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  if (t0 >= t1) return false;
  auto gap = [&](double t) {
    return o.z() + t * d.z() - ground_.height_at(o.x() + t * d.x(), o.y() + t * d.y());
  };
  double t = t0;
  double g = gap(t);
  if (g <= 0.0) {
    if (t > 0.0) {
      t_hit = t;
      return true;
    }
    return false;  // starts below the ground
  }
  const double rate = b - a;  // the gap shrinks at most this fast per metre along the ray
  if (rate <= 0.0) return false;
  for (int i = 0; i < kMaxSteps && t < t1; ++i) {
    if (g < kHitM) {
      t_hit = t;
      return true;
    }
    const double t_next = std::min(t1, t + std::max(g / rate, kMinStepM));
    const double g_next = gap(t_next);
    if (g_next <= 0.0) {
      double lo_t = t, hi_t = t_next;
      for (int k = 0; k < 30 && hi_t - lo_t > 1e-4; ++k) {
        const double mid = 0.5 * (lo_t + hi_t);
        (gap(mid) > 0.0 ? lo_t : hi_t) = mid;
      }
      t_hit = hi_t;
      return true;
    }
    t = t_next;
    g = g_next;
  }
  return false;
}

bool LidarSim::cast(const Ray& ray, Hit& hit) const {
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.dir;
  double best = params_.max_range_m + 5.0 * params_.range_noise_sigma_m;
  bool found = false;

  // The ground.
  if (ground_.planar()) {
    const double denom = d.z() - ground_.slope_x * d.x() - ground_.slope_y * d.y();
    if (denom < -1e-12) {
      const double t = (ground_.plane_height_at(o.x(), o.y()) - o.z()) / denom;
      if (t > 0.0 && t < best) {
        best = t;
        found = true;
        hit.normal = ground_.normal_at(o.x() + t * d.x(), o.y() + t * d.y());
        hit.reflectivity = ground_.reflectivity;
        hit.object = -1;
      }
    }
  } else {
    double t = 0.0;
    if (cast_relief(ray, best, t)) {
      best = t;
      found = true;
      hit.normal = ground_.normal_at(o.x() + t * d.x(), o.y() + t * d.y());
      hit.reflectivity = ground_.reflectivity;
      hit.object = -1;
    }
  }

  const double dxy2 = d.x() * d.x() + d.y() * d.y();
  for (std::uint32_t ci : candidates_) {
    const PreparedCone& c = cones_[ci];
    const double qx = o.x() - c.shape.x_m;
    const double qy = o.y() - c.shape.y_m;
    // Early out: the ray's horizontal line passes farther from the axis than the cone reaches, or runs away.
    if (dxy2 > 1e-12) {
      const double ts = -(qx * d.x() + qy * d.y()) / dxy2;
      const double ex = qx + ts * d.x();
      const double ey = qy + ts * d.y();
      if (ex * ex + ey * ey > c.extent_m * c.extent_m) continue;
      if (ts < 0.0 && qx * qx + qy * qy > c.extent_m * c.extent_m) continue;
    } else if (qx * qx + qy * qy > c.extent_m * c.extent_m) {
      continue;
    }

    // Side of the frustum: (x - cx)^2 + (y - cy)^2 = k^2 (z - z_apex)^2, z in [z_base, z_top].
    const double k2 = c.k * c.k;
    const double qz = o.z() - c.z_apex_m;
    const double A = dxy2 - k2 * d.z() * d.z();
    const double B = 2.0 * (qx * d.x() + qy * d.y() - k2 * qz * d.z());
    const double C = qx * qx + qy * qy - k2 * qz * qz;
    double roots[2];
    int n_roots = 0;
    if (std::abs(A) < 1e-12) {
      if (std::abs(B) > 1e-12) roots[n_roots++] = -C / B;
    } else {
      const double disc = B * B - 4.0 * A * C;
      if (disc >= 0.0) {
        const double sq = std::sqrt(disc);
        const double r0 = (-B - sq) / (2.0 * A);
        const double r1 = (-B + sq) / (2.0 * A);
        roots[n_roots++] = std::min(r0, r1);
        roots[n_roots++] = std::max(r0, r1);
      }
    }
    for (int r = 0; r < n_roots; ++r) {
      const double t = roots[r];
      if (!(t > 1e-6 && t < best)) continue;
      const double z = o.z() + t * d.z();
      if (z < c.z_base_m || z > c.z_top_m) continue;
      const double px = qx + t * d.x();
      const double py = qy + t * d.y();
      const double rad = std::hypot(px, py);
      best = t;
      found = true;
      hit.normal = rad > 1e-9 ? Eigen::Vector3d(px / rad, py / rad, c.k).normalized() : Eigen::Vector3d::UnitZ();
      hit.reflectivity = (z >= c.stripe_z0_m && z <= c.stripe_z1_m) ? c.shape.stripe_reflectivity
                                                                     : c.shape.reflectivity;
      hit.object = ci;
      break;
    }

    // Flat top.
    if (c.shape.top_radius_m > 0.0 && std::abs(d.z()) > 1e-12) {
      const double t = (c.z_top_m - o.z()) / d.z();
      if (t > 1e-6 && t < best) {
        const double px = qx + t * d.x();
        const double py = qy + t * d.y();
        if (px * px + py * py <= c.shape.top_radius_m * c.shape.top_radius_m) {
          best = t;
          found = true;
          hit.normal = Eigen::Vector3d::UnitZ();
          hit.reflectivity = c.shape.reflectivity;
          hit.object = ci;
        }
      }
    }

    // Square base plate: slab test on the axis-aligned box.
    if (c.shape.plate_half_width_m > 0.0 && c.shape.plate_height_m > 0.0) {
      const double w = c.shape.plate_half_width_m;
      const double lo[3] = {-w, -w, c.z_base_m};
      const double hi[3] = {w, w, c.z_base_m + c.shape.plate_height_m};
      const double org[3] = {qx, qy, o.z()};
      found |= hit_box(org, d, lo, hi, c.shape.reflectivity, ci, best, hit);
    }
  }
  for (std::size_t bi = 0; bi < boxes_.size(); ++bi) {
    const BoxShape& b = boxes_[bi];
    const double z0 = box_z_base_m_[bi];
    const double lo[3] = {b.x_m - b.half_width_m, b.y_m - b.half_width_m, z0 - 0.05};  // sunk a little: no gap
    const double hi[3] = {b.x_m + b.half_width_m, b.y_m + b.half_width_m, z0 + b.height_m};
    const double org[3] = {o.x(), o.y(), o.z()};
    found |= hit_box(org, d, lo, hi, b.reflectivity, static_cast<std::int64_t>(cones_.size() + bi), best, hit);
  }
  if (found) hit.range_m = best;
  return found;
}

bool LidarSim::blocked(double az_rad) const {
  const double from = params_.blocked_from_deg, to = params_.blocked_to_deg;
  if (from == to) return false;
  double a = std::fmod(az_rad / kDegToRad, 360.0);
  if (a < 0.0) a += 360.0;
  return from < to ? (a >= from && a < to) : (a >= from || a < to);
}

vlp::Return LidarSim::measure(const Hit& hit, bool hit_any) {
  vlp::Return ret;
  if (!hit_any) return ret;
  if (params_.dropout_probability > 0.0 && uniform_(rng_) < params_.dropout_probability) return ret;
  double range_m = hit.range_m;
  if (params_.range_noise_sigma_m > 0.0) range_m += params_.range_noise_sigma_m * normal_(rng_);
  if (range_m < params_.min_range_m || range_m > params_.max_range_m) return ret;
  ret.distance_m = static_cast<float>(range_m);
  // The incidence factor is already in hit.reflectivity (see generate()).
  double refl = hit.reflectivity;
  if (params_.intensity_noise_sigma > 0.0) refl += params_.intensity_noise_sigma * normal_(rng_);
  ret.reflectivity = static_cast<std::uint8_t>(std::clamp(std::lround(refl), 0l, 255l));
  return ret;
}

std::size_t LidarSim::generate(double t0_s, double t1_s, const BasePoseFn& T_map_base,
                               std::vector<GeneratedPacket>& out) {
  return generate(t0_s, t1_s, T_map_base, [&out](const vlp::DataPacket& p, double stamp_s) {
    out.push_back(GeneratedPacket{p, stamp_s});
  });
}

std::size_t LidarSim::generate(double t0_s, double t1_s, const BasePoseFn& T_map_base, const PacketSink& sink) {
  if (!std::isfinite(t0_s) || !std::isfinite(t1_s) || !(t1_s > t0_s) || !T_map_base || !sink) return 0;
  const double period = packet_period_s_;
  const double origin = params_.first_packet_time_s;
  // First packet index at or after t0 (a small tolerance keeps boundaries that equal a packet time stable).
  const auto k_first = static_cast<std::int64_t>(std::ceil((t0_s - origin) / period - 1e-9));
  if (k_first > next_packet_index_) {
    packets_skipped_ += static_cast<std::uint64_t>(k_first - next_packet_index_);
    next_packet_index_ = k_first;
  }
  const auto packet_time = [&](std::int64_t k) { return origin + static_cast<double>(k) * period; };
  std::int64_t k_end = next_packet_index_;
  while (packet_time(k_end) < t1_s) ++k_end;
  const std::size_t n_packets = static_cast<std::size_t>(k_end - next_packet_index_);
  if (n_packets == 0) return 0;

  // LiDAR poses at every firing-sequence start (uniformly 55.296 us apart), plus the next packet's start.
  const int seqs = 2 * cycles_per_packet_;
  const std::size_t n_poses = n_packets * static_cast<std::size_t>(seqs) + 1;
  if (seq_poses_.size() < n_poses) seq_poses_.resize(n_poses);
  std::size_t bad_poses = 0;
  for (std::size_t i = 0; i < n_poses; ++i) {
    const std::int64_t k = next_packet_index_ + static_cast<std::int64_t>(i / seqs);
    const double t = packet_time(k) + static_cast<double>(i % seqs) * kSequenceS;
    seq_poses_[i] = T_map_base(t) * T_base_lidar_;
    if (!finite_pose(seq_poses_[i])) ++bad_poses;
  }
  if (bad_poses > 0) {
    KART_LOG_RATE_LIMITED(log::Level::warn, "sim",
                          "lidar sim: the pose callback gave %zu non-finite poses; those firings return nothing",
                          bad_poses);
  }
  // Culling reference: the pose in the middle of the interval, or any finite one.
  std::size_t ref = n_poses / 2;
  if (!finite_pose(seq_poses_[ref])) {
    for (std::size_t i = 0; i < n_poses; ++i) {
      if (finite_pose(seq_poses_[i])) {
        ref = i;
        break;
      }
    }
  }
  if (finite_pose(seq_poses_[ref])) build_buckets(ref, n_poses);

  const double omega_rad_per_s = params_.rpm * kTwoPi / 60.0;
  const double az_origin_rad = params_.initial_azimuth_deg * kDegToRad;
  const auto azimuth_rad = [&](double t) { return az_origin_rad + omega_rad_per_s * t; };
  const bool dual = params_.return_mode == vlp::ReturnMode::dual;

  for (std::size_t j = 0; j < n_packets; ++j) {
    const std::int64_t k = next_packet_index_ + static_cast<std::int64_t>(j);
    const double t_packet = packet_time(k);
    for (int seq_idx = 0; seq_idx < seqs; ++seq_idx) {
      const int cycle = seq_idx / 2;
      const int sequence = seq_idx % 2;
      const std::size_t pi = j * static_cast<std::size_t>(seqs) + static_cast<std::size_t>(seq_idx);
      const Eigen::Isometry3d& P0 = seq_poses_[pi];
      const Eigen::Isometry3d& P1 = seq_poses_[pi + 1];
      const double t_seq = t_packet + static_cast<double>(seq_idx) * kSequenceS;
      const int block_a = dual ? 2 * cycle : cycle;
      if (sequence == 0) {
        double az_deg = azimuth_deg_at(t_seq);
        if (az_deg >= 359.995) az_deg = 0.0;  // would round to 360.00
        content_.azimuth_deg[block_a] = az_deg;
        if (dual) content_.azimuth_deg[block_a + 1] = az_deg;
      }
      auto& ret_a = content_.returns[block_a];
      auto& ret_b = content_.returns[dual ? block_a + 1 : block_a];
      const bool pose_ok = finite_pose(P0) && finite_pose(P1);
      if (!pose_ok) {
        for (int l = 0; l < vlp::kLasers; ++l) ret_a[sequence * 16 + l] = ret_b[sequence * 16 + l] = vlp::Return{};
        continue;
      }
      const Eigen::Matrix3d R = P0.linear();
      const double az_first = azimuth_rad(t_seq);
      const double az_last = azimuth_rad(t_seq + (vlp::kLasers - 1) * kLaserS) + (dual ? params_.dual_beam_offset_rad : 0.0);
      gather_candidates(R, az_first, az_last);
      const Eigen::Vector3d p0 = P0.translation();
      const Eigen::Vector3d dp = P1.translation() - p0;
      for (int l = 0; l < vlp::kLasers; ++l) {
        const double t_fire = t_seq + l * kLaserS;
        const double frac = (l * kLaserS) / kSequenceS;
        const double az = azimuth_rad(t_fire);
        Ray ray;
        ray.origin = p0 + frac * dp + R.col(2) * offset_z_m_[l];
        ray.dir = R * Eigen::Vector3d(cos_elev_[l] * std::cos(az), -cos_elev_[l] * std::sin(az), sin_elev_[l]);
        const int ch = sequence * 16 + l;
        if (blocked(az)) {
          ret_a[ch] = ret_b[ch] = vlp::Return{};
          continue;
        }
        if (params_.spurious_fraction > 0.0 && uniform_(rng_) < params_.spurious_fraction) {
          vlp::Return r;
          r.distance_m = static_cast<float>(params_.min_range_m +
                                            uniform_(rng_) * (params_.spurious_max_range_m - params_.min_range_m));
          r.reflectivity = static_cast<std::uint8_t>(1 + (rng_() % 8));  // a droplet or a grain: faint
          ret_a[ch] = ret_b[ch] = r;
          continue;
        }
        Hit h1;
        const bool got1 = cast(ray, h1);
        if (got1) {
          const double cos_inc = std::abs(h1.normal.dot(ray.dir));
          h1.reflectivity = static_cast<std::uint8_t>(std::lround(
              h1.reflectivity * ((1.0 - params_.incidence_weight) + params_.incidence_weight * cos_inc)));
        }
        const vlp::Return r1 = measure(h1, got1);
        if (!dual) {
          ret_a[ch] = r1;
          continue;
        }
        Ray ray2 = ray;
        const double az2 = az + params_.dual_beam_offset_rad;
        ray2.dir = R * Eigen::Vector3d(cos_elev_[l] * std::cos(az2), -cos_elev_[l] * std::sin(az2), sin_elev_[l]);
        Hit h2;
        const bool got2 = cast(ray2, h2);
        if (!got2 || !got1 || h2.object == h1.object) {
          ret_a[ch] = ret_b[ch] = r1;  // one surface: last and strongest are the same return
          continue;
        }
        const double cos_inc2 = std::abs(h2.normal.dot(ray2.dir));
        h2.reflectivity = static_cast<std::uint8_t>(std::lround(
            h2.reflectivity * ((1.0 - params_.incidence_weight) + params_.incidence_weight * cos_inc2)));
        const vlp::Return r2 = measure(h2, got2);
        const bool v1 = r1.distance_m > 0.f;
        const bool v2 = r2.distance_m > 0.f;
        if (!v1 || !v2) {
          ret_a[ch] = ret_b[ch] = v1 ? r1 : r2;
          continue;
        }
        ret_a[ch] = r1.distance_m >= r2.distance_m ? r1 : r2;        // last
        ret_b[ch] = r1.reflectivity >= r2.reflectivity ? r1 : r2;    // strongest
      }
    }
    double stamp_us = std::fmod(std::round((t_packet + params_.sensor_clock_offset_s) * 1e6), kHourUs);
    if (stamp_us < 0.0) stamp_us += kHourUs;
    content_.timestamp_us = static_cast<std::uint32_t>(stamp_us);
    content_.mode = params_.return_mode;
    vlp::encode(content_, packet_);
    ++packets_generated_;
    sink(packet_, t_packet);
  }
  next_packet_index_ = k_end;
  return n_packets;
}

}  // namespace kart::sim
