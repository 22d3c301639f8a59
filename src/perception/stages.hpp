#pragma once
// Internal stages of the perception pipeline. PCL and OpenCV types stay in their .cpp files.
#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "kart/perception/params.hpp"

namespace kart::perception::detail {

/// Writes every element a vector has reserved and empties it again, keeping the capacity: its pages are resident
/// from the start. Reserved memory is only address space until it is written, so without this the first frame that
/// uses more of a buffer than any before faults its pages in mid-run: the resident size steps up once, hundreds of
/// KiB at a time for the per-cell lists, at whatever minute that frame comes (the lockstep soak's step).
template <typename Vector>
void prefault(Vector& v) {
  v.resize(v.capacity());
  v.clear();
}

/// A ground plane n . p + d = 0 (|n| = 1, n.z > 0) and how it was found.
struct GroundFit {
  bool found = false;
  Eigen::Vector4f plane = Eigen::Vector4f(0.f, 0.f, 1.f, 0.f);
  bool from_previous = false;
  std::size_t inliers = 0;
};

/// Fast ground fit: candidates near the expected plane (previous frame's, else z_base = 0); RANSAC on an evenly
/// strided subsample, seeded with the previous plane; least-squares refinement over all candidates.
class FastGround {
 public:
  explicit FastGround(const GroundParams& params);
  GroundFit fit(const Eigen::Vector3f* points_base, std::size_t count);
  void reset() { has_previous_ = false; }

 private:
  bool refine(const Eigen::Vector4f& plane, Eigen::Vector4f& out, std::size_t& inliers) const;

  GroundParams params_;
  bool has_previous_ = false;
  Eigen::Vector4f previous_ = Eigen::Vector4f(0.f, 0.f, 1.f, 0.f);
  std::vector<Eigen::Vector3f> candidates_;
  std::vector<Eigen::Vector3f> sample_;
  std::uint64_t rng_state_ = 0x9E3779B97F4A7C15ull;
};

/// The ground near and far, where one plane does not hold it (a crest, a dip, the kart pitching on bumps during a
/// revolution): a height correction above the frame's plane, h = a + b x + c y, fitted per bin of azimuth sector
/// (around the LiDAR) and range zone, from the inside out: each bin's candidates lie within `band` of its inner
/// neighbour's correction, the bin starts from the median of their residuals (the ground outnumbers what stands
/// on it), refines by least squares over the points within the ground threshold, and falls back to an offset
/// only, or to its inner neighbour, where its points do not determine a slope or change it too much.
class LocalGround {
 public:
  explicit LocalGround(const LocalGroundParams& params);
  /// Fits the bins; `h` holds each point's height above the frame's plane. Keeps the points' bins. `under_kart`,
  /// when given, is the ground the kart stands on (the base frame's z = 0) as a correction above the frame's plane:
  /// the first zone may start from it instead of the plane.
  void fit(const Eigen::Vector3f* points_base, const float* h, std::size_t count, const Eigen::Vector2f& lidar_xy,
           float threshold_m, const Eigen::Vector3f* under_kart = nullptr);
  /// The ground's height above the plane under point j of the last fit.
  float correction(std::size_t j, const Eigen::Vector3f& p) const { return height(coef_[bin_[j]], p); }
  /// Bins whose correction was fitted (not inherited) in the last fit.
  int fitted_bins() const { return fitted_; }

 private:
  LocalGroundParams params_;
  std::vector<std::uint16_t> bin_;
  std::vector<Eigen::Vector3f> coef_;
  std::vector<std::vector<std::uint32_t>> members_;
  /// A correction's height under point p: c = (height at the base origin, slope along x, slope along y).
  static float height(const Eigen::Vector3f& c, const Eigen::Vector3f& p) { return c.x() + c.y() * p.x() + c.z() * p.y(); }
  /// Fits bin b from its inner neighbour's ground `prev`; false when the bin's candidates do not show the ground.
  bool fit_bin(std::size_t b, const Eigen::Vector3f& prev, const Eigen::Vector3f* pts, const float* h, float thr,
               Eigen::Vector3f& out);
  std::vector<float> scratch_;
  int fitted_ = 0;
};

/// The plain PCL call: SACSegmentation, SACMODEL_PERPENDICULAR_PLANE about +z, RANSAC, optimised coefficients.
class PclGround {
 public:
  explicit PclGround(const GroundParams& params);
  ~PclGround();
  PclGround(PclGround&&) noexcept;
  PclGround& operator=(PclGround&&) noexcept;
  /// `inlier_mask` is resized to `count` and set to 1 for the plane's inliers.
  GroundFit fit(const Eigen::Vector3f* points_base, std::size_t count, std::vector<std::uint8_t>& inlier_mask);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What the blur stage used and estimated.
struct BlurResult {
  double sigma_along_m = 0.0;
  double sigma_across_m = 0.0;
  double track_width_m = 0.0;
  double cone_spacing_m = 0.0;
  bool measured = false;
  int cone_links = 0;  ///< cone pairs joined before the blur
};

/// Track width and cone spacing from cone-sized blobs of the occupancy grid (cells, lidar-relative).
struct TrackEstimate {
  bool width_valid = false;
  bool spacing_valid = false;
  double width_m = 0.0;
  double spacing_m = 0.0;
};

/// Which of the blur's additions to the paper's fixed isotropic Gaussian run (each also needs its own flag in
/// BlurParams: auto_tune, cone_normalize, link_cones, valley_cost > 0).
struct BlurSwitches {
  bool tuned = false;      ///< sigmas from the measured track width and cone spacing
  bool normalise = false;  ///< cone normalisation
  bool links = false;      ///< cone links (needs tuned)
  bool valley = false;     ///< the valley term
  bool obstacles = false;  ///< the occupied cells 100, every other cell at most 99 (for the footprint guard)
};

/// Gaussian blur of the occupancy grid into 0..100 costs; with auto-tuning, the sigmas follow the track.
class CostBlur {
 public:
  CostBlur(const BlurParams& params, int rows, int cols, double resolution_m, int lidar_row, int lidar_col);
  ~CostBlur();
  CostBlur(CostBlur&&) noexcept;
  CostBlur& operator=(CostBlur&&) noexcept;
  /// occupancy: rows*cols 0/1; occupied: the indices (row * cols + col) of its occupied cells; cost_out: rows*cols.
  /// switches: the additions to run, as configured; none: the paper's fixed blur of the binary grid.
  void run(const std::uint8_t* occupancy, const std::vector<std::uint32_t>& occupied, const BlurSwitches& switches,
           std::int8_t* cost_out, BlurResult& result);
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kart::perception::detail
