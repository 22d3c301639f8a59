// Gaussian blur of the occupancy grid into the cost grid (OpenCV), and the track estimate that tunes it.
//
// Cost = min(100, cell_peak_cost * 2 pi sx sy * (G * occupancy)), sx, sy in cells: one isolated occupied cell
// peaks at cell_peak_cost, a wall of several cells saturates, and between two walls the costs fall into a valley.
// In fast mode each occupied cell is first divided by the occupied cells around it (cone normalisation), so a
// whole cone, rather than each of its cells, peaks at cell_peak_cost.
// Auto-tuning: sigma_across = width_gain * w keeps the centre a minimum (it is one only while sigma < w/2), and
// sigma_along = max(sigma_across, spacing_gain * s) keeps the wall continuous between cones s apart. The grid's
// rows run forward, so on the segment ahead "along" is the row direction and "across" the column direction.
// When sigma spans many cells the blur runs on a grid coarsened by an integer factor (block mean), with the sigma
// reduced by the variance the block mean and the bilinear interpolation back add (f^2/12 + f^2/6 cells^2).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "kart/common/angles.hpp"

#include "stages.hpp"

namespace kart::perception::detail {
namespace {

constexpr int kMaxCones = 256;
// The spacing estimate looks for a cone's two neighbours along its boundary among its nearest few cones, and takes
// two cones as opposite when they are more than 140 deg apart as seen from it (a boundary bending at 2 m spacing
// round a 3.2 m radius, a kart hairpin's inner edge, is 144 deg).
constexpr int kSpacingNeighbours = 6;
constexpr double kOppositeCos = -0.766;  // cos(140 deg)

struct Cone {
  double fwd_m;   // ahead of the LiDAR
  double left_m;  // left of the LiDAR
  double area;    // cells
};

double median_of(double* values, int n) {
  std::nth_element(values, values + n / 2, values + n);
  return values[n / 2];
}

/// The value below which a share `q` of the values lie (nearest rank).
double quantile_of(double* values, int n, double q) {
  const int k = std::clamp(static_cast<int>(q * n), 0, n - 1);
  std::nth_element(values, values + k, values + n);
  return values[k];
}

double point_segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double vx = bx - ax, vy = by - ay;
  const double len2 = vx * vx + vy * vy;
  double t = len2 > 0.0 ? ((px - ax) * vx + (py - ay) * vy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double dx = px - (ax + t * vx), dy = py - (ay + t * vy);
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace

struct CostBlur::Impl {
  BlurParams params;
  int rows, cols;
  double resolution_m;
  int lidar_row, lidar_col;
  cv::Mat occupancy_f, neighbours, coarse, coarse_blurred, padded, blurred;
  // Storage for the coarse and padded grids at their largest (coarsening factor 2 for the coarse ones, the largest
  // factor for the padded one): each frame's Mats are views of the size its factor needs, so a factor that changes
  // from frame to frame never frees and allocates them (about 320 KiB for the padded one) again.
  std::vector<float> coarse_store, coarse_blurred_store, padded_store;
  cv::Mat labels, stats, centroids;
  std::array<Cone, kMaxCones> cones{};
  std::array<int, kMaxCones> side{};
  std::array<double, 2 * kMaxCones> samples{};
  bool have_width = false, have_spacing = false;
  double width_m = 0.0, spacing_m = 0.0;

  std::vector<float> weights;  // per occupied cell
  // Cone links: the cones of the whole grid, and the occupied cells plus the cells of the links with their weights.
  cv::Mat all_labels, all_stats, all_centroids;
  std::array<Cone, kMaxCones> grid_cones{};
  std::array<std::array<int, 2>, kMaxCones> nearest{};
  std::array<std::array<int, 2>, kMaxCones> pair{};
  std::array<double, kMaxCones> pair_score{};
  std::array<std::array<int, 2>, kMaxCones> repaired{};
  std::array<double, kMaxCones> repaired_score{};
  std::array<int, kMaxCones> loose_end_link{};
  std::vector<std::uint32_t> linked_cells;
  std::vector<float> linked_weights;
  /// Links of the boundary-pair rule alone (row0, col0, row1, col1 in cells): drawn on the cost after the blur.
  std::vector<cv::Vec4d> thin_links;
  std::vector<cv::Vec4d> all_links;   // every link, centroid to centroid (row, col, row, col), for the obstacles' marks

  TrackEstimate estimate(const cv::Mat& occ8);
  /// The boundary pair of cone i among the first n grid cones, leaving out skip_a and skip_b (-1: none): the two
  /// within link_pair_max_m on the most nearly opposite sides of it, nearer ones first; its score (lower is
  /// straighter), 1e18 and {-1, -1} when there is none.
  double choose_pair(int i, int n, int skip_a, int skip_b, std::array<int, 2>& out) const;
  int add_links(const cv::Mat& occ8, const std::vector<std::uint32_t>& occupied, double max_link_m, double sx,
                double sy);
  void blur(const std::vector<std::uint32_t>& occupied, double sigma_along_cells, double sigma_across_cells);
};

double CostBlur::Impl::choose_pair(int i, int n, int skip_a, int skip_b, std::array<int, 2>& out) const {
  out = {-1, -1};
  const double pair_cells = params.link_pair_max_m / resolution_m;
  if (pair_cells <= 0.0) return 1e18;
  const double pair_cos = std::cos(params.link_pair_min_angle_deg * kTwoPi / 360.0);
  // Candidates: the cones within reach (a boundary cone has a handful).
  constexpr int kMaxCandidates = 16;
  int cand[kMaxCandidates];
  double cr[kMaxCandidates], cc[kMaxCandidates], cd[kMaxCandidates];
  int k = 0;
  for (int a = 0; a < n && k < kMaxCandidates; ++a) {
    if (a == i || a == skip_a || a == skip_b) continue;
    const double ar = grid_cones[a].fwd_m - grid_cones[i].fwd_m, ac = grid_cones[a].left_m - grid_cones[i].left_m;
    const double da = std::sqrt(ar * ar + ac * ac);
    if (da > pair_cells || da < 1.0) continue;
    cand[k] = a, cr[k] = ar, cc[k] = ac, cd[k] = da;
    ++k;
  }
  // The straightest continuation first, then the nearest: score = summed distance over the reach plus twice
  // (1 + cos angle), 0 for cones exactly opposite. Cones 2 m apart pick their neighbours over the cones 4 m
  // away on the same line; across a 3 m track with cones 5 m apart, a cone's pair of its boundary neighbours
  // (180 deg) beats a neighbour and a cone of the other side (about 130 deg, though nearer).
  double best = 1e18;
  for (int a = 0; a < k; ++a)
    for (int b = a + 1; b < k; ++b) {
      const double cos_ab = (cr[a] * cr[b] + cc[a] * cc[b]) / (cd[a] * cd[b]);
      if (cos_ab > pair_cos) continue;  // not opposite enough
      const double score = (cd[a] + cd[b]) / pair_cells + 2.0 * (1.0 + cos_ab);
      if (score >= best) continue;
      best = score;
      out = {cand[a], cand[b]};
    }
  return best;
}

TrackEstimate CostBlur::Impl::estimate(const cv::Mat& occ8) {
  TrackEstimate est;
  // Only the window around the LiDAR (a large grid need not be labelled whole).
  const int wr = static_cast<int>(std::ceil(params.window_m / resolution_m));
  const int wc = static_cast<int>(std::ceil(params.track_width_max_m / resolution_m));
  const int r0 = std::max(0, lidar_row - wr), r1 = std::min(rows, lidar_row + wr + 1);
  const int c0 = std::max(0, lidar_col - wc), c1 = std::min(cols, lidar_col + wc + 1);
  const cv::Mat window = occ8(cv::Range(r0, r1), cv::Range(c0, c1));
  const int n_labels = cv::connectedComponentsWithStats(window, labels, stats, centroids, 8, CV_32S);
  const double cell_area_m2 = resolution_m * resolution_m;
  int n = 0;
  for (int i = 1; i < n_labels && n < kMaxCones; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area * cell_area_m2 > params.max_cone_area_m2) continue;
    const double col = centroids.at<double>(i, 0) + c0, row = centroids.at<double>(i, 1) + r0;
    const double fwd = (row - lidar_row) * resolution_m;
    const double left = (lidar_col - col) * resolution_m;
    if (std::abs(fwd) > params.window_m || std::abs(left) > params.track_width_max_m) continue;
    // Merge with a blob of the same cone (several beams, a split arc).
    bool merged = false;
    for (int j = 0; j < n; ++j) {
      const double dx = cones[j].fwd_m - fwd, dy = cones[j].left_m - left;
      if (dx * dx + dy * dy < params.cone_merge_distance_m * params.cone_merge_distance_m) {
        const double w = cones[j].area + area;
        cones[j].fwd_m = (cones[j].fwd_m * cones[j].area + fwd * area) / w;
        cones[j].left_m = (cones[j].left_m * cones[j].area + left * area) / w;
        cones[j].area = w;
        merged = true;
        break;
      }
    }
    if (!merged) cones[n++] = Cone{fwd, left, static_cast<double>(area)};
  }
  if (n < 4) return est;
  std::sort(cones.begin(), cones.begin() + n, [](const Cone& a, const Cone& b) { return a.fwd_m < b.fwd_m; });

  // Sides: walk forward from the rearmost cone keeping the middle between the latest left and right cones
  // (it starts on the kart's axis: the kart is on the track).
  double centre = 0.0;
  bool seen[2] = {false, false};
  double last[2] = {0.0, 0.0};
  for (int i = 0; i < n; ++i) {
    const int s = cones[i].left_m > centre ? 0 : 1;
    side[i] = s;
    seen[s] = true;
    last[s] = cones[i].left_m;
    if (seen[0] && seen[1]) centre = 0.5 * (last[0] + last[1]);
  }

  // Spacing: a cone inside a boundary has its two neighbours along it on either side of it, nearly opposite
  // (more than 140 deg apart as seen from it); a sample is their mean distance, from the pair of the smallest
  // sum. No side assignment and no ordering is needed, so a boundary that runs across the grid (a hairpin's far
  // wall, whose cones would alternate between "left" and "right" of the running centre) gives its true spacing,
  // and a track narrower than its spacing (Formula Student: 3 m wide, cones 5 m apart) is never measured across.
  int ns = 0;
  const double max_d2 = params.cone_spacing_max_m * params.cone_spacing_max_m;
  for (int i = 0; i < n; ++i) {
    int near[kSpacingNeighbours];
    double near_d[kSpacingNeighbours];
    int k = 0;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double dx = cones[j].fwd_m - cones[i].fwd_m, dy = cones[j].left_m - cones[i].left_m;
      const double d2 = dx * dx + dy * dy;
      if (d2 > max_d2) continue;
      // Insertion into the kSpacingNeighbours nearest, kept sorted.
      int at = std::min(k, kSpacingNeighbours - 1);
      if (k == kSpacingNeighbours && d2 >= near_d[at]) continue;
      while (at > 0 && near_d[at - 1] > d2) {
        near[at] = near[at - 1];
        near_d[at] = near_d[at - 1];
        --at;
      }
      near[at] = j;
      near_d[at] = d2;
      k = std::min(k + 1, kSpacingNeighbours);
    }
    double best = 1e18;
    for (int a = 0; a < k; ++a) {
      const double ax = cones[near[a]].fwd_m - cones[i].fwd_m, ay = cones[near[a]].left_m - cones[i].left_m;
      const double da = std::sqrt(near_d[a]);
      for (int b = a + 1; b < k; ++b) {
        const double bx = cones[near[b]].fwd_m - cones[i].fwd_m, by = cones[near[b]].left_m - cones[i].left_m;
        const double db = std::sqrt(near_d[b]);
        if ((ax * bx + ay * by) > kOppositeCos * da * db) continue;  // not opposite enough
        best = std::min(best, da + db);
      }
    }
    const double d = 0.5 * best;
    if (d >= params.cone_spacing_min_m && d <= params.cone_spacing_max_m) samples[ns++] = d;
  }
  if (ns >= 2) {
    est.spacing_valid = true;
    est.spacing_m = median_of(samples.data(), ns);
  }

  // Width: distance from each cone to the polyline of the other side's cones.
  int nw = 0;
  for (int i = 0; i < n; ++i) {
    double best = 1e9;
    int prev = -1;
    for (int j = 0; j < n; ++j) {
      if (side[j] == side[i]) continue;
      best = std::min(best, std::hypot(cones[i].fwd_m - cones[j].fwd_m, cones[i].left_m - cones[j].left_m));
      if (prev >= 0 && std::hypot(cones[j].fwd_m - cones[prev].fwd_m, cones[j].left_m - cones[prev].left_m) <=
                           params.cone_spacing_max_m) {
        best = std::min(best, point_segment_distance(cones[i].fwd_m, cones[i].left_m, cones[prev].fwd_m,
                                                     cones[prev].left_m, cones[j].fwd_m, cones[j].left_m));
      }
      prev = j;
    }
    if (best >= params.track_width_min_m && best <= params.track_width_max_m) samples[nw++] = best;
  }
  if (nw >= 2) {
    est.width_valid = true;
    // A lower quantile, not the median: beside a hairpin's other leg (or any parallel stretch of track) the cones
    // of the far walls are also "on the other side", and their distances would widen the estimate, thickening
    // the walls just where the kart has least room.
    est.width_m = quantile_of(samples.data(), nw, 0.3);
  }
  return est;
}

int CostBlur::Impl::add_links(const cv::Mat& occ8, const std::vector<std::uint32_t>& occupied, double max_link_m,
                              double sx, double sy) {
  thin_links.clear();
  all_links.clear();
  linked_cells.assign(occupied.begin(), occupied.end());
  linked_weights.assign(weights.begin(), weights.end());
  const int n_labels = cv::connectedComponentsWithStats(occ8, all_labels, all_stats, all_centroids, 8, CV_32S);
  const double cell_area_m2 = resolution_m * resolution_m;
  int n = 0;
  for (int i = 1; i < n_labels && n < kMaxCones; ++i) {
    const int area = all_stats.at<int>(i, cv::CC_STAT_AREA);
    if (area * cell_area_m2 > params.max_cone_area_m2) continue;  // a wall or a vehicle: no gaps to close
    const double col = all_centroids.at<double>(i, 0), row = all_centroids.at<double>(i, 1);
    bool merged = false;
    for (int j = 0; j < n && !merged; ++j) {
      const double dr = (grid_cones[j].fwd_m - row) * resolution_m, dc = (grid_cones[j].left_m - col) * resolution_m;
      if (dr * dr + dc * dc < params.cone_merge_distance_m * params.cone_merge_distance_m) {
        const double w = grid_cones[j].area + area;
        grid_cones[j].fwd_m = (grid_cones[j].fwd_m * grid_cones[j].area + row * area) / w;
        grid_cones[j].left_m = (grid_cones[j].left_m * grid_cones[j].area + col * area) / w;
        grid_cones[j].area = w;
        merged = true;
      }
    }
    // Here fwd_m / left_m hold the centroid's row / column (cells).
    if (!merged) grid_cones[n++] = Cone{row, col, static_cast<double>(area)};
  }
  // The two nearest cones of each cone.
  for (int i = 0; i < n; ++i) {
    double d1 = 1e18, d2 = 1e18;
    int n1 = -1, n2 = -1;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double dr = grid_cones[j].fwd_m - grid_cones[i].fwd_m, dc = grid_cones[j].left_m - grid_cones[i].left_m;
      const double d = dr * dr + dc * dc;
      if (d < d1) {
        d2 = d1, n2 = n1;
        d1 = d, n1 = j;
      } else if (d < d2) {
        d2 = d, n2 = j;
      }
    }
    nearest[i] = {n1, n2};
  }
  // The boundary pair of each cone: two cones on nearly opposite sides of it (see BlurParams::link_pair_max_m).
  for (int i = 0; i < n; ++i) pair_score[i] = choose_pair(i, n, -1, -1, pair[i]);
  // A cone whose chosen partner has a pair of its own without it asks again without that partner. At a bend the
  // straightest line through a boundary cone can run across the track: at a bend of the shared layout `thin` a left
  // cone B's two left neighbours lie 128 degrees apart as seen from it, while its next left neighbour and a right
  // cone 4.5 m away lie 169 degrees apart, so B picked those two; the left cone before B picked B, B did not pick
  // it, and the boundary had a 4 m gap the planned path went through. The right cone keeps its own boundary's
  // neighbours and never picks B, so B asks again without it and takes its boundary neighbours. The first pass's
  // choices decide who refuses whom, so the order of the cones does not matter.
  for (int i = 0; i < n; ++i) {
    repaired[i] = pair[i];
    repaired_score[i] = pair_score[i];
    int refused[2] = {-1, -1};
    for (int k = 0; k < 2; ++k) {
      const int j = pair[i][k];
      if (j >= 0 && pair[j][0] >= 0 && pair[j][0] != i && pair[j][1] != i) refused[k] = j;
    }
    if (refused[0] < 0 && refused[1] < 0) continue;
    repaired_score[i] = choose_pair(i, n, refused[0], refused[1], repaired[i]);
  }
  for (int i = 0; i < n; ++i) pair[i] = repaired[i], pair_score[i] = repaired_score[i];
  const auto picks = [&](int i, int j) { return pair[i][0] == j || pair[i][1] == j; };
  // A cone without a pair is the last of its boundary in view: it continues one boundary only. Two cones that
  // picked it lie less than link_pair_min_angle_deg apart as seen from it (or it would have paired them), so they
  // cannot both be its boundary neighbours; at the far end of the view they are typically its own predecessor and
  // the last cone of the other side, whose link would close the corridor. It keeps the one whose own pair is the
  // straightest (lowest score).
  for (int j = 0; j < n; ++j) loose_end_link[j] = -1;
  for (int i = 0; i < n; ++i)
    for (const int j : pair[i])
      if (j >= 0 && pair[j][0] < 0 &&
          (loose_end_link[j] < 0 || pair_score[i] < pair_score[loose_end_link[j]]))
        loose_end_link[j] = i;
  const auto pair_link = [&](int i, int j) {
    // i picked j, and j picked i, or j has no pair and i is the cone it continues.
    return picks(i, j) && (picks(j, i) || (pair[j][0] < 0 && loose_end_link[j] == i));
  };
  const double max_cells = max_link_m / resolution_m;
  int links = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (j <= i) continue;  // each pair once
      // The mutual-nearest rule, vetoed where a boundary pair says otherwise: a cone with a pair is joined to its
      // pair only (mutual nearest cones across a track narrower than its spacing are not a boundary).
      const bool vetoed = (pair[i][0] >= 0 && !picks(i, j)) || (pair[j][0] >= 0 && !picks(j, i));
      const bool near_pair = !vetoed && (nearest[i][0] == j || nearest[i][1] == j) &&
                             (nearest[j][0] == i || nearest[j][1] == i);
      const double lr = grid_cones[j].fwd_m - grid_cones[i].fwd_m, lc = grid_cones[j].left_m - grid_cones[i].left_m;
      const bool short_enough = lr * lr + lc * lc <= max_cells * max_cells;
      if (!(near_pair && short_enough) && !pair_link(i, j) && !pair_link(j, i)) continue;
      all_links.push_back({grid_cones[i].fwd_m, grid_cones[i].left_m, grid_cones[j].fwd_m, grid_cones[j].left_m});
      if (!(near_pair && short_enough)) {
        // A pair link may run across the rows at any spacing up to 5.5 m: blurred with the kernel's width along
        // the rows (2 m and more at a 5 m spacing) it would be a wall as thick as that and close a 3-5 m corridor
        // beside it. It is drawn after the blur instead, as thick as a cone's blur across the rows.
        thin_links.push_back({grid_cones[i].fwd_m, grid_cones[i].left_m, grid_cones[j].fwd_m, grid_cones[j].left_m});
        ++links;
        continue;
      }
      const double r0 = grid_cones[i].fwd_m, c0 = grid_cones[i].left_m;
      const double dr = grid_cones[j].fwd_m - r0, dc = grid_cones[j].left_m - c0;
      const double len = std::sqrt(dr * dr + dc * dc);
      if (len < 1.0) continue;
      // The two cones alone give 2 * peak * exp(-len^2 q / 8) at the link's middle, q = u' S^-1 u for the blur's
      // covariance S (sy^2 along the rows, sx^2 across) and the link's direction u: enough along the rows, where
      // the blur is wide, too little across them. The link adds what is missing up to link_cost; a line of
      // weight lambda per cell gives peak * lambda * sqrt(2 pi / q) on its axis.
      const double q = (dr * dr / (sy * sy) + dc * dc / (sx * sx)) / (len * len);
      const double from_cones = 2.0 * params.cell_peak_cost * std::exp(-len * len * q / 8.0);
      const double missing = params.link_cost - from_cones;
      if (missing <= 0.0) continue;
      const double per_cell = missing / (params.cell_peak_cost * std::sqrt(kTwoPi / q));
      const int n_samples = static_cast<int>(std::ceil(len));
      const float w = static_cast<float>(per_cell * len / n_samples);
      for (int k = 1; k < n_samples; ++k) {
        const double t = static_cast<double>(k) / n_samples;
        const int r = static_cast<int>(std::lround(r0 + t * dr)), c = static_cast<int>(std::lround(c0 + t * dc));
        if (r < 0 || r >= rows || c < 0 || c >= cols) continue;
        linked_cells.push_back(static_cast<std::uint32_t>(r * cols + c));
        linked_weights.push_back(w);
      }
      ++links;
    }
  }
  return links;
}

void CostBlur::Impl::blur(const std::vector<std::uint32_t>& occupied, double sigma_along_cells, double sigma_across_cells) {
  // Coarsening factor: keep at least 2.5 cells of sigma on the coarse grid; it must divide the grid.
  const double sigma_min_cells = std::min(sigma_along_cells, sigma_across_cells);
  // A grid that the factor does not divide is padded to whole coarse cells and cropped back after the blur.
  const int f = std::clamp(static_cast<int>(std::floor(sigma_min_cells / 2.5)), 1, params.max_downsample);
  if (f == 1) {
    occupancy_f.setTo(0.f);
    for (std::size_t k = 0; k < occupied.size(); ++k) {
      occupancy_f.ptr<float>(static_cast<int>(occupied[k] / cols))[occupied[k] % cols] += weights[k];
    }
    cv::GaussianBlur(occupancy_f, blurred, cv::Size(0, 0), sigma_across_cells, sigma_along_cells, cv::BORDER_CONSTANT);
    return;
  }
  // Block means of the (weighted) occupancy, accumulated straight from the occupied cells.
  const double extra = f * f / 4.0;  // block mean (f^2/12) + linear interpolation (f^2/6), fine cells^2
  const double sx = std::sqrt(std::max(sigma_across_cells * sigma_across_cells - extra, 0.25)) / f;
  const double sy = std::sqrt(std::max(sigma_along_cells * sigma_along_cells - extra, 0.25)) / f;
  const int coarse_rows = (rows + f - 1) / f, coarse_cols = (cols + f - 1) / f;
  coarse = cv::Mat(coarse_rows, coarse_cols, CV_32F, coarse_store.data());
  coarse_blurred = cv::Mat(coarse_rows, coarse_cols, CV_32F, coarse_blurred_store.data());
  coarse.setTo(0.f);
  const float inv_area = 1.f / static_cast<float>(f * f);
  for (std::size_t k = 0; k < occupied.size(); ++k) {
    const int r = static_cast<int>(occupied[k] / cols), c = static_cast<int>(occupied[k] % cols);
    coarse.ptr<float>(r / f)[c / f] += weights[k] * inv_area;
  }
  cv::GaussianBlur(coarse, coarse_blurred, cv::Size(0, 0), sx, sy, cv::BORDER_CONSTANT);
  if (coarse_rows * f == rows && coarse_cols * f == cols) {
    cv::resize(coarse_blurred, blurred, cv::Size(cols, rows), 0, 0, cv::INTER_LINEAR);
  } else {
    padded = cv::Mat(coarse_rows * f, coarse_cols * f, CV_32F, padded_store.data());
    cv::resize(coarse_blurred, padded, cv::Size(coarse_cols * f, coarse_rows * f), 0, 0, cv::INTER_LINEAR);
    padded(cv::Rect(0, 0, cols, rows)).copyTo(blurred);
  }
}

CostBlur::CostBlur(const BlurParams& params, int rows, int cols, double resolution_m, int lidar_row, int lidar_col)
    : impl_(std::make_unique<Impl>()) {
  impl_->params = params;
  impl_->rows = rows;
  impl_->cols = cols;
  impl_->resolution_m = resolution_m;
  impl_->lidar_row = lidar_row;
  impl_->lidar_col = lidar_col;
  // Written once here so that their pages are resident from the start (see prefault): the full-resolution grid is
  // written only on frames whose blur is too narrow to coarsen, and the first such frame, minutes into a run, put
  // 315 KiB into the resident size at once (the lockstep soak's step).
  impl_->occupancy_f.create(rows, cols, CV_32F);
  impl_->occupancy_f.setTo(0.f);
  impl_->blurred.create(rows, cols, CV_32F);
  impl_->blurred.setTo(0.f);
  // And that full-resolution blur once, at the widest sigma: OpenCV's filter takes its row buffers from the heap
  // on each call, and the first call at full resolution grew the heap by about 140 KiB for good, minutes in.
  const double widest = params.sigma_max_m / resolution_m;
  cv::GaussianBlur(impl_->occupancy_f, impl_->blurred, cv::Size(0, 0), widest, widest, cv::BORDER_CONSTANT);
  const int largest_f = std::max(1, params.max_downsample);
  const std::size_t coarse_cells = static_cast<std::size_t>((rows + 1) / 2) * static_cast<std::size_t>((cols + 1) / 2);
  impl_->coarse_store.assign(coarse_cells, 0.f);
  impl_->coarse_blurred_store.assign(coarse_cells, 0.f);
  // The per-cell lists at their largest (every cell occupied, and the cells of every link: two per cone, each at
  // most link_pair_max_m long), so that a frame with more occupied cells than any before does not move them.
  const std::size_t cells = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  const std::size_t link_cells = static_cast<std::size_t>(kMaxCones) * 2 *
                                 static_cast<std::size_t>(std::ceil(params.link_pair_max_m / resolution_m) + 2);
  impl_->weights.reserve(cells + link_cells);
  impl_->linked_cells.reserve(cells + link_cells);
  impl_->linked_weights.reserve(cells + link_cells);
  // A cone joins its nearest two and its boundary pair at most.
  impl_->thin_links.reserve(static_cast<std::size_t>(kMaxCones) * 4);
  impl_->all_links.reserve(static_cast<std::size_t>(kMaxCones) * 4);
  prefault(impl_->linked_cells);
  prefault(impl_->weights);
  prefault(impl_->linked_weights);
  prefault(impl_->thin_links);
  prefault(impl_->all_links);
  // The padded grid at any factor up to the largest: (rows + f - 1) / f * f <= rows + f - 1.
  const std::size_t padded_rows = static_cast<std::size_t>(rows + largest_f - 1);
  impl_->padded_store.assign(padded_rows * static_cast<std::size_t>(cols + largest_f - 1), 0.f);
}

CostBlur::~CostBlur() = default;
CostBlur::CostBlur(CostBlur&&) noexcept = default;
CostBlur& CostBlur::operator=(CostBlur&&) noexcept = default;

void CostBlur::reset() {
  impl_->have_width = false;
  impl_->have_spacing = false;
}

void CostBlur::run(const std::uint8_t* occupancy, const std::vector<std::uint32_t>& occupied,
                   const BlurSwitches& switches, std::int8_t* cost_out, BlurResult& result) {
  Impl& m = *impl_;
  const BlurParams& p = m.params;
  const cv::Mat occ8(m.rows, m.cols, CV_8U, const_cast<std::uint8_t*>(occupancy));
  double sigma_along_m = p.sigma_m, sigma_across_m = p.sigma_m;
  result = BlurResult{};
  const bool auto_tune = switches.tuned && p.auto_tune;
  if (auto_tune) {
    const TrackEstimate est = m.estimate(occ8);
    if (est.width_valid) {
      m.width_m = m.have_width ? m.width_m + p.smoothing * (est.width_m - m.width_m) : est.width_m;
      m.have_width = true;
    }
    if (est.spacing_valid) {
      m.spacing_m = m.have_spacing ? m.spacing_m + p.smoothing * (est.spacing_m - m.spacing_m) : est.spacing_m;
      m.have_spacing = true;
    }
    result.measured = est.width_valid || est.spacing_valid;
    const double w = m.have_width ? m.width_m : p.default_track_width_m;
    const double s = m.have_spacing ? m.spacing_m : p.default_cone_spacing_m;
    result.track_width_m = w;
    result.cone_spacing_m = s;
    sigma_across_m = std::clamp(p.width_gain * w, p.sigma_min_m, p.sigma_max_m);
    sigma_along_m = std::clamp(std::max(sigma_across_m, p.spacing_gain * s), p.sigma_min_m, p.sigma_max_m);
  } else {
    result.track_width_m = p.default_track_width_m;
    result.cone_spacing_m = p.default_cone_spacing_m;
  }
  result.sigma_along_m = sigma_along_m;
  result.sigma_across_m = sigma_across_m;

  const double sy = sigma_along_m / m.resolution_m, sx = sigma_across_m / m.resolution_m;
  // Cell weights: 1, or with cone normalisation 1 / (occupied cells within cone_radius_m).
  m.weights.resize(occupied.size());
  if (switches.normalise && p.cone_normalize) {
    const int k = static_cast<int>(std::lround(p.cone_radius_m / m.resolution_m));
    for (std::size_t i = 0; i < occupied.size(); ++i) {
      const int r = static_cast<int>(occupied[i] / m.cols), c = static_cast<int>(occupied[i] % m.cols);
      int count = 0;
      for (int rr = std::max(0, r - k); rr <= std::min(m.rows - 1, r + k); ++rr) {
        const std::uint8_t* row = occupancy + static_cast<std::size_t>(rr) * m.cols;
        for (int cc = std::max(0, c - k); cc <= std::min(m.cols - 1, c + k); ++cc) count += row[cc];
      }
      m.weights[i] = 1.f / static_cast<float>(std::max(count, 1));
    }
  } else {
    std::fill(m.weights.begin(), m.weights.end(), 1.f);
  }
  m.thin_links.clear();
  m.all_links.clear();
  if (auto_tune && switches.links && p.link_cones) {
    const double max_link_m = std::min({p.link_spacing_gain * result.cone_spacing_m,
                                        p.link_width_fraction * result.track_width_m, p.link_max_m});
    result.cone_links = m.add_links(occ8, occupied, max_link_m, sx, sy);
    // The blur reads `weights` in step with the cells it is given.
    std::swap(m.weights, m.linked_weights);
    m.blur(m.linked_cells, sy, sx);
    std::swap(m.weights, m.linked_weights);
  } else {
    m.blur(occupied, sy, sx);
  }
  // With the obstacles' marks (below) the blur, the links and the valley stop at 99: 100 is the marks' alone.
  const float ceiling = switches.obstacles ? 99.f : 100.f;
  const float gain = static_cast<float>(p.cell_peak_cost * kTwoPi * sx * sy);
  for (int r = 0; r < m.rows; ++r) {
    const float* src = m.blurred.ptr<float>(r);
    std::int8_t* dst = cost_out + static_cast<std::size_t>(r) * m.cols;
    for (int c = 0; c < m.cols; ++c) {
      const float v = std::min(ceiling, std::max(0.f, src[c] * gain) + 0.5f);
      dst[c] = static_cast<std::int8_t>(v);
    }
  }
  if (!m.thin_links.empty()) {
    // As thick as a cone's blur across the rows (two sigmas), at the link's cost.
    cv::Mat cost(m.rows, m.cols, CV_8SC1, cost_out);
    const int thickness = std::max(1, static_cast<int>(std::lround(2.0 * sx)));
    const double value = std::min(static_cast<double>(ceiling), p.link_cost);
    for (const cv::Vec4d& l : m.thin_links)
      cv::line(cost, cv::Point(static_cast<int>(std::lround(l[1])), static_cast<int>(std::lround(l[0]))),
               cv::Point(static_cast<int>(std::lround(l[3])), static_cast<int>(std::lround(l[2]))), cv::Scalar(value),
               thickness, cv::LINE_8);
  }
  if (switches.valley && p.valley_cost > 0.0) {
    // The valley term: a wide isotropic blur. A cone's weight (1 with normalisation) peaks at g; a line of cones
    // `s` apart sums to about g * sqrt(2 pi) * sigma / s at the line, which is made valley_cost.
    const double sv_m = std::clamp(p.valley_gain * result.track_width_m, p.sigma_min_m, 4.0);
    const double sv = sv_m / m.resolution_m;
    m.blur(occupied, sv, sv);
    const double per_cone = p.valley_cost * result.cone_spacing_m / (std::sqrt(kTwoPi) * sv_m);
    const float gain_v = static_cast<float>(per_cone * kTwoPi * sv * sv);
    for (int r = 0; r < m.rows; ++r) {
      const float* src = m.blurred.ptr<float>(r);
      std::int8_t* dst = cost_out + static_cast<std::size_t>(r) * m.cols;
      for (int c = 0; c < m.cols; ++c) {
        const float v = std::min(ceiling, static_cast<float>(dst[c]) + std::max(0.f, src[c] * gain_v) + 0.5f);
        dst[c] = static_cast<std::int8_t>(v);
      }
    }
  }
  if (switches.obstacles) {
    // What the body must never touch is 100 and nothing else is: the cells that hold an obstacle's returns, and
    // the line that joins two cones of one boundary (the boundary itself, one cell wide). What the blur and the
    // links' thickness make around them stopped at 99 (`ceiling`), so a reader tells them from the cost about them
    // (lethal against inflated, as a costmap has it). Without the cap the blur of cones 2 m apart saturates over a
    // band 1.3 m wide, and a check of the body against 100 took that whole band for the boundary.
    for (const std::uint32_t cell : occupied) cost_out[cell] = 100;
    if (!m.all_links.empty()) {
      cv::Mat cost(m.rows, m.cols, CV_8SC1, cost_out);
      for (const cv::Vec4d& l : m.all_links)
        cv::line(cost, cv::Point(static_cast<int>(std::lround(l[1])), static_cast<int>(std::lround(l[0]))),
                 cv::Point(static_cast<int>(std::lround(l[3])), static_cast<int>(std::lround(l[2]))), cv::Scalar(100),
                 1, cv::LINE_8);
    }
  }
}

}  // namespace kart::perception::detail
