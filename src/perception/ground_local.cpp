// The local ground: a height correction above the frame's plane per azimuth sector and range zone (stages.hpp).
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "kart/common/angles.hpp"

#include "stages.hpp"

namespace kart::perception::detail {
namespace {
constexpr float kTwoPiF = static_cast<float>(kTwoPi);
}  // namespace

LocalGround::LocalGround(const LocalGroundParams& params) : params_(params) {
  const std::size_t bins = static_cast<std::size_t>(params_.sectors) * static_cast<std::size_t>(params_.zones);
  coef_.assign(bins, Eigen::Vector3f::Zero());
  members_.resize(bins);
}

bool LocalGround::fit_bin(std::size_t b, const Eigen::Vector3f& prev, const Eigen::Vector3f* pts, const float* h,
                          float thr, Eigen::Vector3f& out) {
  const float band = static_cast<float>(params_.band_m);
  auto at = [&](const Eigen::Vector3f& c, std::uint32_t j) { return height(c, pts[j]); };
  // Residuals of the candidates against the inner neighbour; their lower quartile is where this bin's ground lies.
  scratch_.clear();
  for (std::uint32_t j : members_[b]) {
    const float r = h[j] - at(prev, j);
    if (std::abs(r) < band) scratch_.push_back(r);
  }
  if (scratch_.size() < static_cast<std::size_t>(params_.min_points)) return false;
  // The lower quartile: what stands on the ground lies above it, never below, and near the LiDAR a cone can put as
  // many points in a bin as the ground does.
  auto q = scratch_.begin() + static_cast<std::ptrdiff_t>(scratch_.size() / 4);
  std::nth_element(scratch_.begin(), q, scratch_.end());
  // The ground is flat at the scale of a bin: most candidates lie close to it. Where they do not, what stands there
  // (a cone's side, near the LiDAR where the ground is hardly seen) fills the bin: left as inherited.
  const float q0 = *q;
  std::size_t near_q = 0;
  for (float r : scratch_) near_q += std::abs(r - q0) <= 2.f * thr;
  if (2 * near_q < scratch_.size() || std::abs(q0) > static_cast<float>(params_.max_step_m)) return false;
  Eigen::Vector3f cur = prev;
  cur.x() += q0;
  // Two passes of least squares over the points within twice the ground threshold of the current estimate.
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    double sum_r = 0.0;
    std::size_t k = 0;
    for (std::uint32_t j : members_[b]) {
      if (std::abs(h[j] - at(cur, j)) > 2.f * thr) continue;
      const Eigen::Vector3d v(1.0, pts[j].x(), pts[j].y());
      A.noalias() += v * v.transpose();
      rhs += v * static_cast<double>(h[j]);
      sum_r += h[j] - at(prev, j);
      ++k;
    }
    if (k < static_cast<std::size_t>(params_.min_points)) break;
    // Least squares with the inner neighbour's slope as a prior (ridge): along a direction in which the points
    // spread by less than half of prior_width (a single ring's arc, seen across) the prior holds, along one in which
    // they spread widely the data decide.
    const double sigma = 0.5 * params_.prior_width_m;
    const double lambda = static_cast<double>(k) * sigma * sigma;
    Eigen::Matrix3d Ar = A;
    Eigen::Vector3d rr = rhs;
    Ar(1, 1) += lambda;
    Ar(2, 2) += lambda;
    rr(1) += lambda * prev.y();
    rr(2) += lambda * prev.z();
    const Eigen::Vector3d c = Ar.ldlt().solve(rr);
    Eigen::Vector3f next = prev;
    next.x() += static_cast<float>(sum_r / static_cast<double>(k));  // offset only, the inner slope kept
    const Eigen::Vector2f slope_change(static_cast<float>(c.y()) - prev.y(), static_cast<float>(c.z()) - prev.z());
    if (c.allFinite() && slope_change.norm() <= params_.max_slope_change) next = c.cast<float>();
    cur = next;
  }
  out = cur;
  return true;
}

void LocalGround::fit(const Eigen::Vector3f* pts, const float* h, std::size_t n, const Eigen::Vector2f& lidar_xy,
                      float thr, const Eigen::Vector3f* under_kart) {
  const int S = params_.sectors, Z = params_.zones;
  const float zone = static_cast<float>(params_.zone_m);
  for (auto& m : members_) m.clear();
  bin_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const float dx = pts[j].x() - lidar_xy.x(), dy = pts[j].y() - lidar_xy.y();
    float a = std::atan2(dy, dx);
    if (a < 0.f) a += kTwoPiF;
    const int s = std::min(S - 1, static_cast<int>(a / kTwoPiF * static_cast<float>(S)));
    const int z = std::min(Z - 1, static_cast<int>(std::sqrt(dx * dx + dy * dy) / zone));
    const auto b = static_cast<std::uint16_t>(s * Z + z);
    bin_[j] = b;
    members_[b].push_back(static_cast<std::uint32_t>(j));
  }
  fitted_ = 0;
  for (int s = 0; s < S; ++s) {
    // The tangent: the ground of the last bin fitted along the sector (the first zone's plane to begin with). A bin
    // that shows no ground (a ring passes every few metres far out) leaves it as it was for the next one.
    Eigen::Vector3f tangent = Eigen::Vector3f::Zero();
    const float mid_az = (static_cast<float>(s) + 0.5f) * kTwoPiF / static_cast<float>(S);
    for (int z = 0; z < Z; ++z) {
      const std::size_t b = static_cast<std::size_t>(s * Z + z);
      if (z == 0) {
        // The first zone is one of two planes, never fitted to its points: there the LiDAR sees little ground
        // (none within about 2.8 m on flat ground) beside the sides of near cones. The frame's plane, or the ground
        // the kart stands on (the base frame's z = 0) where that holds clearly more of the zone's returns: at the
        // foot of a crest or on a bump the frame's plane follows the wider ground round the kart.
        coef_[b] = tangent;
        if (under_kart != nullptr) {
          auto inliers = [&](const Eigen::Vector3f& c) {
            std::size_t k = 0;
            for (std::uint32_t j : members_[b])
              k += std::abs(h[j] - height(c, pts[j])) <= thr;
            return k;
          };
          const std::size_t on_plane = inliers(tangent), on_base = inliers(*under_kart);
          if (on_base >= static_cast<std::size_t>(params_.min_points) && 4 * on_base > 5 * on_plane) {
            coef_[b] = *under_kart;
            tangent = *under_kart;
            ++fitted_;
          }
        }
        continue;
      }
      // Unfitted, a bin carries the tangent's height at its inner edge, level with the frame's plane: a slope
      // fitted over a few metres is not extrapolated further for what stands in the bin.
      const float edge_x = lidar_xy.x() + std::cos(mid_az) * zone * static_cast<float>(z);
      const float edge_y = lidar_xy.y() + std::sin(mid_az) * zone * static_cast<float>(z);
      coef_[b] = Eigen::Vector3f(tangent.x() + tangent.y() * edge_x + tangent.z() * edge_y, 0.f, 0.f);
      Eigen::Vector3f fitted;
      if (fit_bin(b, tangent, pts, h, thr, fitted)) {
        coef_[b] = fitted;
        tangent = fitted;
        ++fitted_;
      }
    }
  }
}

}  // namespace kart::perception::detail
