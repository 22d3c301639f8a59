// Fast ground fit: a few RANSAC hypotheses on a small subsample, seeded with the previous frame's plane, then
// least-squares refinement over all candidates (Eigen). The classification by point-to-plane distance is done by
// the pipeline with the returned plane.
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "stages.hpp"

namespace kart::perception::detail {
namespace {

std::uint64_t next_random(std::uint64_t& s) {
  // xorshift64*: deterministic, cheap, good enough to pick sample triples.
  s ^= s >> 12;
  s ^= s << 25;
  s ^= s >> 27;
  return s * 0x2545F4914F6CDD1Dull;
}

inline float signed_distance(const Eigen::Vector4f& plane, const Eigen::Vector3f& p) {
  return plane.x() * p.x() + plane.y() * p.y() + plane.z() * p.z() + plane.w();
}

}  // namespace

FastGround::FastGround(const GroundParams& params) : params_(params) {
  sample_.reserve(static_cast<std::size_t>(params_.fast_sample_points));
}

bool FastGround::refine(const Eigen::Vector4f& plane, Eigen::Vector4f& out, std::size_t& inliers) const {
  const float thr = static_cast<float>(params_.distance_threshold_m);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
  std::size_t n = 0;
  for (const Eigen::Vector3f& p : candidates_) {
    if (std::abs(signed_distance(plane, p)) > thr) continue;
    const Eigen::Vector3d q = p.cast<double>();
    sum += q;
    sum_sq.noalias() += q * q.transpose();
    ++n;
  }
  inliers = n;
  if (n < 3) return false;
  const Eigen::Vector3d mean = sum / static_cast<double>(n);
  const Eigen::Matrix3d cov = sum_sq / static_cast<double>(n) - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);  // smallest eigenvalue first
  if (!normal.allFinite() || normal.norm() < 0.5) return false;
  normal.normalize();
  if (normal.z() < 0.0) normal = -normal;
  if (normal.z() < std::cos(params_.axis_tolerance_rad)) return false;
  out << normal.cast<float>(), static_cast<float>(-normal.dot(mean));
  return true;
}

GroundFit FastGround::fit(const Eigen::Vector3f* points, std::size_t count) {
  GroundFit result;
  const Eigen::Vector4f expected = has_previous_ ? previous_ : Eigen::Vector4f(0.f, 0.f, 1.f, 0.f);
  const float band = static_cast<float>(params_.fast_candidate_band_m);
  const float thr = static_cast<float>(params_.distance_threshold_m);
  const float cos_tol = static_cast<float>(std::cos(params_.axis_tolerance_rad));

  candidates_.clear();
  if (candidates_.capacity() < count) candidates_.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    if (std::abs(signed_distance(expected, points[i])) < band) candidates_.push_back(points[i]);
  }
  if (candidates_.size() < 3) return result;

  const std::size_t want = static_cast<std::size_t>(params_.fast_sample_points);
  const std::size_t stride = std::max<std::size_t>(1, candidates_.size() / want);
  sample_.clear();
  for (std::size_t i = 0; i < candidates_.size() && sample_.size() < want; i += stride) sample_.push_back(candidates_[i]);
  const std::size_t ns = sample_.size();

  auto score = [&](const Eigen::Vector4f& plane) {
    int n = 0;
    for (const Eigen::Vector3f& p : sample_) n += std::abs(signed_distance(plane, p)) <= thr;
    return n;
  };

  Eigen::Vector4f best = expected;
  int best_score = has_previous_ ? score(previous_) : -1;
  bool best_is_previous = has_previous_;
  for (int it = 0; it < params_.fast_iterations; ++it) {
    const Eigen::Vector3f& a = sample_[next_random(rng_state_) % ns];
    const Eigen::Vector3f& b = sample_[next_random(rng_state_) % ns];
    const Eigen::Vector3f& c = sample_[next_random(rng_state_) % ns];
    Eigen::Vector3f n = (b - a).cross(c - a);
    const float norm = n.norm();
    if (!(norm > 1e-6f)) continue;
    n /= norm;
    if (n.z() < 0.f) n = -n;
    if (n.z() < cos_tol) continue;
    const Eigen::Vector4f plane(n.x(), n.y(), n.z(), -n.dot(a));
    const int s = score(plane);
    if (s > best_score) {
      best_score = s;
      best = plane;
      best_is_previous = false;
    }
  }
  if (best_score < 3) return result;

  std::size_t inliers = 0;
  Eigen::Vector4f refined = best;
  for (int pass = 0; pass < std::max(1, params_.fast_refine_passes); ++pass) {
    Eigen::Vector4f next;
    if (!refine(refined, next, inliers)) {
      if (pass == 0) return result;
      break;
    }
    refined = next;
  }
  if (params_.fast_refine_passes == 0) refined = best;
  // Inliers of the final plane over all candidates.
  inliers = 0;
  for (const Eigen::Vector3f& p : candidates_) inliers += std::abs(signed_distance(refined, p)) <= thr;
  if (inliers < static_cast<std::size_t>(params_.min_inliers)) return result;

  result.found = true;
  result.plane = refined;
  result.from_previous = best_is_previous;
  result.inliers = inliers;
  previous_ = refined;
  has_previous_ = true;
  return result;
}

}  // namespace kart::perception::detail
