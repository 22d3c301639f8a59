#include "kart/perception/mount.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace kart::perception {
namespace {

constexpr double kRadToDeg = 57.29577951308232;

std::uint64_t next_random(std::uint64_t& s) {
  s ^= s >> 12;
  s ^= s << 25;
  s ^= s >> 27;
  return s * 0x2545F4914F6CDD1Dull;
}

// Least-squares plane through the points within `thr` of `plane` (n up in the frame where up is +z).
bool refine(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector4d& plane, double thr, std::size_t& inliers,
            double& rms) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
  std::size_t n = 0;
  for (const auto& p : pts) {
    if (std::abs(plane.head<3>().dot(p) + plane.w()) > thr) continue;
    sum += p;
    sum_sq.noalias() += p * p.transpose();
    ++n;
  }
  if (n < 3) return false;
  const Eigen::Vector3d mean = sum / static_cast<double>(n);
  const Eigen::Matrix3d cov = sum_sq / static_cast<double>(n) - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  if (!normal.allFinite()) return false;
  normal.normalize();
  if (normal.z() < 0.0) normal = -normal;
  plane << normal, -normal.dot(mean);
  inliers = n;
  rms = std::sqrt(std::max(0.0, solver.eigenvalues()(0)));
  return true;
}

}  // namespace

Eigen::Vector3d roll_pitch_yaw(const Eigen::Matrix3d& r) {
  // r = Rz(yaw) Ry(pitch) Rx(roll): r(2,0) = -sin(pitch), r(2,1) = cos(pitch) sin(roll), r(1,0) = sin(yaw) cos(pitch).
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

std::string format_T_base_lidar(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d rpy = roll_pitch_yaw(T.linear());
  char line[256];
  std::snprintf(line, sizeof line,
                "T_base_lidar: {x_m: %.3f, y_m: %.3f, z_m: %.3f, roll_deg: %.2f, pitch_deg: %.2f, yaw_deg: %.2f}",
                T.translation().x(), T.translation().y(), T.translation().z(), rpy.x() * kRadToDeg,
                rpy.y() * kRadToDeg, rpy.z() * kRadToDeg);
  return line;
}

MountEstimate estimate_mount(std::span<const Eigen::Vector3f> points_lidar, const Eigen::Isometry3d& configured,
                             const MountSearchParams& params) {
  MountEstimate est;
  // Work in the LiDAR frame turned by the configured rotation: "up" is then the configured base's z, and the
  // true ground's normal lies within the tilt bound of it.
  const Eigen::Matrix3d R = configured.linear();
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(points_lidar.size());
  const double r2 = params.max_range_m * params.max_range_m;
  for (const Eigen::Vector3f& p : points_lidar) {
    if (!p.allFinite() || p.isZero()) continue;
    const Eigen::Vector3d q = R * p.cast<double>();
    if (q.x() * q.x() + q.y() * q.y() > r2) continue;
    pts.push_back(q);
  }
  est.points = pts.size();
  if (pts.size() < params.min_inliers) {
    est.reason = "too few points within " + std::to_string(static_cast<int>(params.max_range_m)) + " m (" +
                 std::to_string(pts.size()) + ")";
    return est;
  }
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / static_cast<std::size_t>(params.sample_points));
  std::vector<Eigen::Vector3d> sample;
  for (std::size_t i = 0; i < pts.size(); i += stride) sample.push_back(pts[i]);
  const double cos_tol = std::cos(params.max_tilt_rad);
  const double thr = params.distance_threshold_m;
  auto plausible = [&](const Eigen::Vector4d& pl) {
    // The LiDAR (the origin) above the plane at a plausible height, the normal near up.
    return pl.z() >= cos_tol && pl.w() >= params.min_height_m && pl.w() <= params.max_height_m;
  };
  std::uint64_t rng = params.seed;
  Eigen::Vector4d best(0, 0, 1, 0);
  int best_score = -1;
  for (int it = 0; it < params.iterations; ++it) {
    const Eigen::Vector3d& a = sample[next_random(rng) % sample.size()];
    const Eigen::Vector3d& b = sample[next_random(rng) % sample.size()];
    const Eigen::Vector3d& c = sample[next_random(rng) % sample.size()];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (!(n.norm() > 1e-9)) continue;
    n.normalize();
    if (n.z() < 0.0) n = -n;
    const Eigen::Vector4d pl(n.x(), n.y(), n.z(), -n.dot(a));
    if (!plausible(pl)) continue;
    int score = 0;
    for (const auto& p : sample) score += std::abs(n.dot(p) + pl.w()) <= thr;
    if (score > best_score) {
      best_score = score;
      best = pl;
    }
  }
  if (best_score < 3) {
    est.reason = "no plane within the tilt and height bounds";
    return est;
  }
  std::size_t inliers = 0;
  double rms = 0.0;
  for (int pass = 0; pass < 3; ++pass) {
    Eigen::Vector4d next = best;
    if (!refine(pts, next, thr, inliers, rms)) break;
    best = next;
  }
  if (inliers < params.min_inliers || !plausible(best)) {
    est.reason = "the best plane has " + std::to_string(inliers) + " inliers (fewer than " +
                 std::to_string(params.min_inliers) + ") or lies outside the bounds";
    return est;
  }
  // Back to the LiDAR's own frame.
  const Eigen::Vector3d n_lidar = R.transpose() * best.head<3>();
  est.plane_lidar << n_lidar, best.w();
  est.height_m = best.w();
  est.inliers = inliers;
  est.rms_m = rms;
  // R_base_lidar = Rz(yaw) Ry(pitch) Rx(roll) must take the ground's normal to +z; the yaw is the configured one.
  const Eigen::Vector3d rpy_conf = roll_pitch_yaw(R);
  est.yaw_rad = rpy_conf.z();
  est.roll_rad = std::atan2(n_lidar.y(), n_lidar.z());
  est.pitch_rad = std::atan2(-n_lidar.x(), std::hypot(n_lidar.y(), n_lidar.z()));
  est.T_base_lidar = Eigen::Translation3d(configured.translation().x(), configured.translation().y(), est.height_m) *
                     Eigen::AngleAxisd(est.yaw_rad, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(est.pitch_rad, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(est.roll_rad, Eigen::Vector3d::UnitX());
  est.found = true;
  return est;
}

}  // namespace kart::perception
