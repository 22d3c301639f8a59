// The perception pipeline: crop -> ground -> flatten -> blur, each timed; bad input gives a marked grid.
#include "kart/common/angles.hpp"
#include "kart/perception/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "kart/perception/mount.hpp"
#include "stages.hpp"

namespace kart::perception {
namespace {
constexpr const char* kLog = "perception";
// Frames a previous plane stays usable as the fallback when the ground is not found (1 s at 10 Hz).
constexpr int kPlaneFallbackFrames = 10;
/// Points the per-point buffers hold from the start: a VLP-16 revolution at its slowest rotation (300 rpm, 5 Hz)
/// with a single return, 300,000 points/s / 5 (the participants' cloud messages use the same bound,
/// dds::kReservedCloudPoints). Grown to each new largest cloud instead, they move; a reservation costs address
/// space, not memory, until the points are there. Larger clouds still work.
constexpr std::size_t kReservedPoints = 60000;
// Seconds per revolution until a cloud's point times measure it: a VLP-16 at its default 600 rpm.
constexpr double kDefaultScanPeriodS = 0.1;
// Registration corrections below a quarter cell and this turn are the cells' quantisation (register_memory).
constexpr double kRegisterMinTurnRad = deg_to_rad(0.1);

enum class Cls : std::uint8_t { ground, obstacle, below, above, isolated };
}  // namespace

struct Pipeline::Impl {
  PerceptionParams params;
  Eigen::Matrix3f R_base_lidar;
  Eigen::Vector3f t_base_lidar;
  int rows, cols;
  double origin_x_m, origin_y_m;
  detail::FastGround fast_ground;
  detail::PclGround pcl_ground;
  detail::LocalGround local_ground;
  detail::CostBlur blur;

  std::vector<Eigen::Vector3f> points;  // base frame, after crop
  std::vector<std::uint32_t> source;    // index into the input cloud
  std::vector<std::uint8_t> inlier_mask;
  std::vector<Cls> cls;
  std::vector<float> heights;  // above the frame's plane
  std::vector<std::uint32_t> obstacle_order;  // obstacle points by ring and time (isolation)
  std::vector<std::pair<std::uint64_t, std::uint32_t>> obstacle_cells;  // (cell, point), sorted
  std::vector<PointLabel> labels;
  std::vector<std::uint8_t> occupancy;
  std::vector<std::uint32_t> occupied;  // indices of the occupied cells
  PointCloud non_ground;

  Eigen::Vector4f last_plane = Eigen::Vector4f(0.f, 0.f, 1.f, 0.f);
  int frames_since_plane = kPlaneFallbackFrames + 1;
  // The mount (GroundParams::find_mount_after_frames): the configured one until the ground says otherwise.
  Eigen::Isometry3d configured_mount;
  bool mount_from_ground = false;
  int frames_without_ground = 0;
  std::vector<Eigen::Vector3f> search_points;
  // A plane tilted against the configured base the same way, frame after frame: reported once.
  int tilted_frames = 0;
  Eigen::Vector3d tilt_normal_sum = Eigen::Vector3d::Zero();
  bool tilt_reported = false;
  std::uint64_t bad_frames = 0;

  // Blind-zone memory (MemoryParams): obstacle positions in the base frame of the last processed cloud.
  std::vector<Eigen::Vector2f> remembered, carried, next;
  // Revolutions since each remembered obstacle was last seen (in step with the vectors above).
  std::vector<std::uint16_t> remembered_age, carried_age, next_age;
  // Revolutions in which each remembered obstacle (or one within a cell of it) was seen, up to 255: an obstacle seen
  // once is kept only for confirm_revolutions (MemoryParams).
  std::vector<std::uint8_t> remembered_hits, carried_hits, next_hits;
  // Index into `next` of each cell this scan sees occupied, -1 elsewhere (reset after each merge).
  std::vector<std::int32_t> seen_index;
  std::uint32_t last_seq = 0;
  Odometry last_odometry;
  double scan_period_s = kDefaultScanPeriodS;
  double memory_radius_m = 0.0;
  bool memory_on() const { return params.memory.enabled && params.uses(method::Addition::blind_zone_memory); }

  Impl(const PerceptionParams& p, const Eigen::Isometry3d& T)
      : params(p),
        R_base_lidar(T.linear().cast<float>()),
        t_base_lidar(T.translation().cast<float>()),
        rows(p.rows()),
        cols(p.cols()),
        origin_x_m(T.translation().x() - (rows / 2 + 0.5) * p.grid.resolution_m),
        origin_y_m(T.translation().y() + (cols / 2 + 0.5) * p.grid.resolution_m),
        fast_ground(p.ground),
        pcl_ground(p.ground),
        local_ground(p.ground.local),
        blur(p.blur, rows, cols, p.grid.resolution_m, rows / 2, cols / 2),
        occupancy(static_cast<std::size_t>(rows) * cols, 0) {
    non_ground.frame_id = "base";
    configured_mount = T;
    // The memory never holds more than one position per cell of its zone; the zone for a LiDAR up to 0.5 m higher
    // than mounted (a plane fitted below the wheels) bounds it, so it does not allocate while running.
    const double r = blind_radius(T.translation().z() + 0.5) + p.grid.resolution_m;
    // With the local map (keep_revolutions > 0), at most one per cell of the grid.
    const auto cells = p.memory.keep_revolutions > 0
                           ? static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) + 16
                           : static_cast<std::size_t>(3.2 * r * r / (p.grid.resolution_m * p.grid.resolution_m)) + 16;
    for (auto* v : {&remembered, &carried, &next}) v->reserve(cells);
    for (auto* v : {&remembered_age, &carried_age, &next_age}) v->reserve(cells);
    for (auto* v : {&remembered_hits, &carried_hits, &next_hits}) v->reserve(cells);
    seen_index.assign(static_cast<std::size_t>(rows) * cols, -1);
    points.reserve(kReservedPoints);
    source.reserve(kReservedPoints);
    inlier_mask.reserve(kReservedPoints);
    cls.reserve(kReservedPoints);
    heights.reserve(kReservedPoints);
    obstacle_order.reserve(kReservedPoints);
    obstacle_cells.reserve(kReservedPoints);
    labels.reserve(kReservedPoints);
    non_ground.points.reserve(kReservedPoints);
    occupied.reserve(static_cast<std::size_t>(rows) * cols);
    for (auto* v : {&remembered, &carried, &next}) detail::prefault(*v);
    for (auto* v : {&remembered_age, &carried_age, &next_age}) detail::prefault(*v);
    for (auto* v : {&remembered_hits, &carried_hits, &next_hits}) detail::prefault(*v);
    detail::prefault(points);
    detail::prefault(source);
    detail::prefault(inlier_mask);
    detail::prefault(cls);
    detail::prefault(heights);
    detail::prefault(obstacle_order);
    detail::prefault(obstacle_cells);
    detail::prefault(labels);
    detail::prefault(non_ground.points);
    detail::prefault(occupied);
  }

  Eigen::Isometry3d mount() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R_base_lidar.cast<double>();
    T.translation() = t_base_lidar.cast<double>();
    return T;
  }

  // The ground far from where the mount in use puts it: searches the whole cloud for it and, when found, takes
  // the mount from it. Logs what it found (once per change of mount).
  bool find_mount(const PointCloud& cloud) {
    search_points.clear();
    for (const PointXYZIRT& q : cloud.points) search_points.emplace_back(q.x, q.y, q.z);
    const Eigen::Isometry3d current = mount();
    const MountEstimate est = estimate_mount(search_points, current);
    if (!est.found) {
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "no ground near where T_base_lidar puts it, nor anywhere else: %s",
                            est.reason.c_str());
      return false;
    }
    const Eigen::Vector3d rpy = roll_pitch_yaw(configured_mount.linear());
    KART_LOG_WARN(kLog,
                  "the ground is not where T_base_lidar puts it: the LiDAR stands %.2f m above it (configured %.2f m), "
                  "roll %.2f deg, pitch %.2f deg (configured %.2f, %.2f; %zu ground points, rms %.3f m). Using the "
                  "mount the ground gives; to configure it (kart calibrate lidar measures it): %s",
                  est.height_m, configured_mount.translation().z(), est.roll_rad * 57.29577951308232,
                  est.pitch_rad * 57.29577951308232, rpy.x() * 57.29577951308232, rpy.y() * 57.29577951308232,
                  est.inliers, est.rms_m, format_T_base_lidar(est.T_base_lidar).c_str());
    R_base_lidar = est.T_base_lidar.linear().cast<float>();
    t_base_lidar = est.T_base_lidar.translation().cast<float>();
    mount_from_ground = true;
    fast_ground.reset();
    frames_since_plane = kPlaneFallbackFrames + 1;
    last_plane = Eigen::Vector4f(0.f, 0.f, 1.f, 0.f);
    tilted_frames = 0;
    tilt_normal_sum.setZero();
    return true;
  }

  // A plane found but tilted against the base the same way frame after frame: the mount's roll or pitch is off
  // (a slope changes as the kart drives on). Reported once, with the mount it implies.
  void watch_tilt(const Eigen::Vector4f& plane) {
    if (tilt_reported) return;
    const Eigen::Vector3d n = plane.head<3>().cast<double>().normalized();
    const double thr = params.ground.mount_tilt_report_rad;
    const bool tilted = std::acos(std::clamp(n.z(), -1.0, 1.0)) > thr;
    const bool same_way = tilted_frames == 0 ||
                          std::acos(std::clamp(n.dot(tilt_normal_sum.normalized()), -1.0, 1.0)) < 0.5 * thr;
    if (!tilted || !same_way) {
      tilted_frames = 0;
      tilt_normal_sum.setZero();
      return;
    }
    tilt_normal_sum += n;
    if (++tilted_frames < params.ground.mount_tilt_frames) return;
    tilt_reported = true;
    const Eigen::Vector3d m = tilt_normal_sum.normalized();
    const Eigen::Vector3d n_lidar = R_base_lidar.cast<double>().transpose() * m;
    const double roll = std::atan2(n_lidar.y(), n_lidar.z());
    const double pitch = std::atan2(-n_lidar.x(), std::hypot(n_lidar.y(), n_lidar.z()));
    KART_LOG_WARN(kLog,
                  "the ground has been tilted %.1f deg against the base for %d frames: the LiDAR's mount is likely "
                  "off (the ground gives roll %.2f deg, pitch %.2f deg); the plane found is used. kart calibrate "
                  "lidar measures the mount",
                  std::acos(std::clamp(m.z(), -1.0, 1.0)) * 57.29577951308232, tilted_frames,
                  roll * 57.29577951308232, pitch * 57.29577951308232);
  }

  // The zone under every beam for an obstacle of the configured height, from the LiDAR's height above the ground.
  double blind_radius(double lidar_height_m) const {
    const double h = lidar_height_m - params.memory.min_obstacle_height_m;
    if (!(h > 0.0)) return 0.0;
    return h / std::tan(deg_to_rad(-params.memory.lowest_beam_deg)) + params.memory.margin_m;
  }

  // Moves the memory into this cloud's base frame: the kart's odometry, averaged over the two clouds, integrated over
  // the revolutions between them on the sensor's clock. Without odometry, or across a gap, it starts afresh.
  void carry(const Odometry& odo, std::uint32_t seq, FrameStats& stats) {
    carried.clear();
    carried_age.clear();
    carried_hits.clear();
    const std::uint32_t gap = seq - last_seq;  // wraps like the sequence numbers
    const bool usable = memory_on() && odo.known && last_odometry.known && gap >= 1 &&
                        gap <= static_cast<std::uint32_t>(params.memory.max_gap_revolutions) &&
                        std::isfinite(odo.speed_mps) && std::isfinite(odo.yaw_rate_radps);
    if (usable) {
      const double dt = gap * scan_period_s;
      const double ds = 0.5 * (odo.speed_mps + last_odometry.speed_mps) * dt;
      const double dyaw = 0.5 * (odo.yaw_rate_radps + last_odometry.yaw_rate_radps) * dt;
      // The new base: moved by ds along the mean heading, turned by dyaw. A point p of the old base is at
      // R(-dyaw) (p - d) in the new one.
      const float dx = static_cast<float>(ds * std::cos(0.5 * dyaw)), dy = static_cast<float>(ds * std::sin(0.5 * dyaw));
      const float c = static_cast<float>(std::cos(dyaw)), s = static_cast<float>(std::sin(dyaw));
      for (std::size_t i = 0; i < remembered.size(); ++i) {
        const float x = remembered[i].x() - dx, y = remembered[i].y() - dy;
        carried.emplace_back(c * x + s * y, -s * x + c * y);
        carried_age.push_back(static_cast<std::uint16_t>(std::min<std::uint32_t>(remembered_age[i] + gap, 60000)));
        carried_hits.push_back(remembered_hits[i]);
      }
    } else if (!remembered.empty()) {
      stats.memory_reset = true;
    }
    last_seq = seq;
    last_odometry = odo;
  }

  // Carried obstacles stay even where they land on the kart's own outline: that happens when the odometry
  // overstates the motion (braking, the speed lags), and an obstacle a little too close is the safe error.
  bool in_zone(const Eigen::Vector2f& q, double radius_m) const {
    const float ex = q.x() - t_base_lidar.x(), ey = q.y() - t_base_lidar.y();
    return ex * ex + ey * ey <= radius_m * radius_m;
  }

  // Whether a carried obstacle stays: seen in one revolution only, for confirm_revolutions (a return of the ground
  // taken for an obstacle, rain, a ring's arc across a slope seldom recurs where it was); confirmed, always in the
  // blind zone (the scan cannot see there) and elsewhere (the local map) for keep_revolutions after it was last seen.
  bool keeps(const Eigen::Vector2f& q, std::uint16_t age, std::uint8_t hits) const {
    const int confirm = params.memory.confirm_revolutions;
    if (confirm > 0 && hits < 2) return age <= confirm;
    return in_zone(q, memory_radius_m) || age <= params.memory.keep_revolutions;
  }

  // Scan-to-map registration (MemoryParams::register_scan): a 2D rigid ICP of the carried points against the
  // occupied cells of this scan, nearest cell within the gate, closed-form (centroids and the cross-covariance)
  // at each iteration. The blind zone's points are left out of the match (the scan cannot see there) but are
  // moved with the rest.
  void register_memory(double lidar_height_m, FrameStats& stats) {
    const MemoryParams& mp = params.memory;
    if (!memory_on() || !mp.register_scan || carried.empty() || occupied.empty()) return;
    const double res = params.grid.resolution_m, inv_res = 1.0 / res;
    const double zone_m = blind_radius(lidar_height_m);
    const int reach = std::max(1, static_cast<int>(std::ceil(mp.register_gate_m * inv_res)));
    const double gate2 = mp.register_gate_m * mp.register_gate_m;
    double th = 0.0, tx = 0.0, ty = 0.0;  // the correction so far: p' = R(th) p + t
    std::size_t matches = 0;
    for (int it = 0; it < mp.register_iterations; ++it) {
      const double c = std::cos(th), s = std::sin(th);
      double sp_x = 0, sp_y = 0, sq_x = 0, sq_y = 0, spp = 0, sxx = 0, sxy = 0;
      std::size_t n = 0;
      for (std::size_t i = 0; i < carried.size(); ++i) {
        if (!keeps(carried[i], carried_age[i], carried_hits[i])) continue;
        const Eigen::Vector2f& q0 = carried[i];
        if (in_zone(q0, zone_m)) continue;
        const double px = c * q0.x() - s * q0.y() + tx, py = s * q0.x() + c * q0.y() + ty;
        const int row = static_cast<int>(std::floor((px - origin_x_m) * inv_res));
        const int col = static_cast<int>(std::floor((origin_y_m - py) * inv_res));
        double best = gate2, bx = 0, by = 0;
        for (int r = std::max(0, row - reach); r <= std::min(rows - 1, row + reach); ++r) {
          const std::uint8_t* line = occupancy.data() + static_cast<std::size_t>(r) * cols;
          const double cx = origin_x_m + (r + 0.5) * res;
          for (int k = std::max(0, col - reach); k <= std::min(cols - 1, col + reach); ++k) {
            if (!line[k]) continue;
            const double cy = origin_y_m - (k + 0.5) * res;
            const double d2 = (cx - px) * (cx - px) + (cy - py) * (cy - py);
            if (d2 < best) {
              best = d2;
              bx = cx;
              by = cy;
            }
          }
        }
        if (best >= gate2) continue;
        ++n;
        sp_x += px;
        sp_y += py;
        sq_x += bx;
        sq_y += by;
        spp += px * px + py * py;
        sxx += px * bx + py * by;  // sum of p . q
        sxy += px * by - py * bx;  // sum of p x q
      }
      matches = n;
      if (n < static_cast<std::size_t>(mp.register_min_matches)) break;
      const double inv_n = 1.0 / static_cast<double>(n);
      const double mpx = sp_x * inv_n, mpy = sp_y * inv_n, mqx = sq_x * inv_n, mqy = sq_y * inv_n;
      const double a = sxx - n * (mpx * mqx + mpy * mqy);  // centred sum of p . q
      const double b = sxy - n * (mpx * mqy - mpy * mqx);  // centred sum of p x q
      const double spread = spp * inv_n - (mpx * mpx + mpy * mpy);
      // Points bunched together (one cone) fix no rotation: then the shift alone.
      const double dth = spread > 1.0 ? std::atan2(b, a) : 0.0;
      const double cd = std::cos(dth), sd = std::sin(dth);
      const double dx = mqx - (cd * mpx - sd * mpy), dy = mqy - (sd * mpx + cd * mpy);
      // Compose: p'' = R(dth) (R(th) p + t) + d.
      const double ntx = cd * tx - sd * ty + dx, nty = sd * tx + cd * ty + dy;
      th += dth;
      tx = ntx;
      ty = nty;
      if (std::abs(dth) < 1e-4 && std::hypot(dx, dy) < 0.005) break;
    }
    stats.memory_matches = matches;
    if (matches < static_cast<std::size_t>(mp.register_min_matches)) return;
    // Not trusted: the odometry alone.
    if (std::hypot(tx, ty) > mp.register_max_shift_m || std::abs(th) > mp.register_max_turn_rad) return;
    // Below a cell's quarter and a tenth of a degree the fit is the cells' quantisation, not the odometry's
    // error: taken every revolution, it would walk the points the scan cannot see (the blind zone while the kart
    // stands) away from where they are.
    if (std::hypot(tx, ty) < 0.25 * res && std::abs(th) < kRegisterMinTurnRad) return;
    const float c = static_cast<float>(std::cos(th)), s = static_cast<float>(std::sin(th));
    for (auto& q : carried) q = Eigen::Vector2f(c * q.x() - s * q.y() + static_cast<float>(tx),
                                                s * q.x() + c * q.y() + static_cast<float>(ty));
    stats.memory_shift_m = std::hypot(tx, ty);
    stats.memory_turn_rad = th;
  }

  // Adds the carried obstacles the scan does not show to the occupancy, and keeps every occupied cell of the zone
  // (and, with the local map, of the whole grid).
  void merge(double lidar_height_m, FrameStats& stats) {
    next.clear();
    next_age.clear();
    next_hits.clear();
    if (!memory_on()) {
      remembered.clear();
      remembered_age.clear();
      remembered_hits.clear();
      return;
    }
    memory_radius_m = blind_radius(lidar_height_m);
    stats.memory_radius_m = memory_radius_m;
    const double res = params.grid.resolution_m;
    for (const std::uint32_t cell : occupied) {
      const int row = static_cast<int>(cell / static_cast<std::uint32_t>(cols));
      const int col = static_cast<int>(cell % static_cast<std::uint32_t>(cols));
      const Eigen::Vector2f q(static_cast<float>(origin_x_m + (row + 0.5) * res),
                              static_cast<float>(origin_y_m - (col + 0.5) * res));
      if (params.memory.keep_revolutions > 0 || in_zone(q, memory_radius_m)) {
        seen_index[cell] = static_cast<std::int32_t>(next.size());
        next.push_back(q);
        next_age.push_back(0);
        next_hits.push_back(1);
      }
    }
    const std::size_t seen_cells = occupied.size();  // the scan's own cells; the carried ones are appended below
    const double inv_res = 1.0 / res;
    for (std::size_t i = 0; i < carried.size(); ++i) {
      const Eigen::Vector2f& q = carried[i];
      const int row = static_cast<int>(std::floor((q.x() - origin_x_m) * inv_res));
      const int col = static_cast<int>(std::floor((origin_y_m - q.y()) * inv_res));
      // Seen again within a cell of where it is carried (the odometry's error between two revolutions): it counts
      // one more sighting, and the cells seen now take its count.
      bool again = false;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int r = row + dr, c = col + dc;
          if (r < 0 || r >= rows || c < 0 || c >= cols) continue;
          const std::int32_t k = seen_index[static_cast<std::size_t>(r) * cols + c];
          if (k < 0) continue;
          again = true;
          next_hits[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(
              std::max<int>(next_hits[static_cast<std::size_t>(k)], std::min(255, carried_hits[i] + 1)));
        }
      if (again) carried_hits[i] = static_cast<std::uint8_t>(std::min(255, carried_hits[i] + 1));
      if (!keeps(q, carried_age[i], carried_hits[i])) continue;  // too old, or never confirmed: the scan decides
      if (row < 0 || row >= rows || col < 0 || col >= cols) continue;
      const std::size_t cell = static_cast<std::size_t>(row) * cols + col;
      if (occupancy[cell]) continue;  // seen now, or already carried there
      occupancy[cell] = 1;
      occupied.push_back(static_cast<std::uint32_t>(cell));
      next.push_back(q);
      next_age.push_back(carried_age[i]);
      next_hits.push_back(carried_hits[i]);
      ++stats.remembered_cells;
    }
    for (std::size_t k = 0; k < seen_cells; ++k) seen_index[occupied[k]] = -1;
    remembered.swap(next);
    remembered_age.swap(next_age);
    remembered_hits.swap(next_hits);
  }

  void fill_empty(CostGrid& grid, FrameStats& stats, const char* reason) {
    std::fill(grid.cost.begin(), grid.cost.end(), std::int8_t{-1});
    std::fill(occupancy.begin(), occupancy.end(), std::uint8_t{0});
    grid.quality = GridQuality::empty;
    stats.quality = GridQuality::empty;
    stats.reason = reason;
  }

  // The stages of Pipeline::process, in order.

  // The grid's and the obstacle cloud's header from the cloud.
  void start_frame(const PointCloud& cloud, CostGrid& grid) {
    grid.rows = rows;
    grid.cols = cols;
    grid.resolution_m = params.grid.resolution_m;
    grid.origin_x_m = origin_x_m;
    grid.origin_y_m = origin_y_m;
    grid.stamp_ns = cloud.stamp_ns;
    grid.seq = cloud.seq;
    grid.cost.resize(static_cast<std::size_t>(rows) * cols);
    non_ground.stamp_ns = cloud.stamp_ns;
    non_ground.sensor_stamp_ns = cloud.sensor_stamp_ns;
    non_ground.seq = cloud.seq;
    non_ground.points.clear();
  }

  // A frame without a grid: all cells unknown, counted and logged. Returns false (the grid is not ok).
  bool finish_bad(const PointCloud& cloud, CostGrid& grid, FrameStats& stats, std::int64_t t0, const char* reason) {
    // The memory rides through a frame without a grid (in the zone of the last good one).
    remembered.clear();
    remembered_age.clear();
    remembered_hits.clear();
    for (std::size_t i = 0; i < carried.size(); ++i)
      if (keeps(carried[i], carried_age[i], carried_hits[i])) {
        remembered.push_back(carried[i]);
        remembered_age.push_back(carried_age[i]);
        remembered_hits.push_back(carried_hits[i]);
      }
    fill_empty(grid, stats, reason);
    ++bad_frames;
    stats.total_ns = clock::mono_ns() - t0;
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "cloud seq %u: empty cost grid: %s (%zu points in)",
                          static_cast<unsigned>(cloud.seq), reason, stats.input_points);
    return false;
  }

  // Crop: the points of a non-empty cloud (every stride-th of an oversized one) into base, without invalid points,
  // the kart itself and, with the fast ground, what lies outside the region of interest. Returns how many are kept
  // in `points` (with their index in the cloud in `source`).
  std::size_t crop_points(const PointCloud& cloud_lidar, FrameStats& stats) {
    const PerceptionParams& p = params;
    const std::size_t n_in = cloud_lidar.points.size();
    const std::size_t stride = n_in > p.max_input_points ? (n_in + p.max_input_points - 1) / p.max_input_points : 1;
    stats.decimated = stride > 1;
    const std::size_t n_max = (n_in + stride - 1) / stride;
    if (points.size() < n_max) {
      points.resize(n_max);
      source.resize(n_max);
    }
    if (stats.decimated) labels.clear();
    else labels.assign(n_in, PointLabel::invalid);

    const bool crop = p.uses(method::Addition::fast_ground);
    const float half_len = static_cast<float>(0.5 * p.grid.length_m);
    const float half_wid = static_cast<float>(0.5 * p.grid.width_m);
    const float lx = t_base_lidar.x(), ly = t_base_lidar.y();
    const float z_min = static_cast<float>(p.roi.z_min_m), z_max = static_cast<float>(p.roi.z_max_m);
    const float sx0 = static_cast<float>(p.roi.self_x_min_m), sx1 = static_cast<float>(p.roi.self_x_max_m);
    const float sy = static_cast<float>(p.roi.self_y_half_m);
    std::size_t n = 0, valid = 0;
    float earliest_s = 0.f;
    for (std::size_t i = 0; i < n_in; i += stride) {
      const PointXYZIRT& q = cloud_lidar.points[i];
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || (q.x == 0.f && q.y == 0.f && q.z == 0.f))
        continue;
      ++valid;
      if (q.time < earliest_s) earliest_s = q.time;
      const Eigen::Vector3f pb = R_base_lidar * Eigen::Vector3f(q.x, q.y, q.z) + t_base_lidar;
      const bool on_kart = pb.x() >= sx0 && pb.x() <= sx1 && std::abs(pb.y()) <= sy && pb.z() <= z_max;
      const bool outside = crop && (std::abs(pb.x() - lx) > half_len || std::abs(pb.y() - ly) > half_wid ||
                                    pb.z() < z_min || pb.z() > z_max);
      if (on_kart || outside) {
        if (!stats.decimated) labels[i] = PointLabel::cropped;
        continue;
      }
      points[n] = pb;
      source[n] = static_cast<std::uint32_t>(i);
      ++n;
    }
    stats.valid_points = valid;
    stats.cropped_points = n;
    // The span of a whole revolution's point times is the sensor's period (on its own clock, so also in lockstep).
    if (-earliest_s > 0.02f && -earliest_s < 0.5f) scan_period_s = -earliest_s;
    return n;
  }

  // Ground: this frame's plane, or when none is found the previous one (for kPlaneFallbackFrames) or the nominal
  // z_base = 0. Returns false when the ground gave a new mount instead: the frame is to be processed again.
  bool fit_ground(const PointCloud& cloud_lidar, std::size_t n, detail::GroundFit& fit, FrameStats& stats) {
    const PerceptionParams& p = params;
    const bool paper = !p.uses(method::Addition::fast_ground);  // PCL's RANSAC on the whole cloud, as the paper
    if (paper) fit = pcl_ground.fit(points.data(), n, inlier_mask);
    else fit = fast_ground.fit(points.data(), n);
    if (fit.found && std::abs(fit.plane.w()) > p.ground.max_height_error_m) fit.found = false;
    frames_without_ground = fit.found ? 0 : frames_without_ground + 1;
    if (!fit.found && !paper && p.ground.find_mount_after_frames > 0 &&
        frames_without_ground >= p.ground.find_mount_after_frames) {
      frames_without_ground = 0;  // found or not, the next search waits as long again
      if (find_mount(cloud_lidar)) return false;
    }
    if (fit.found && !paper) watch_tilt(fit.plane);
    if (fit.found) {
      last_plane = fit.plane;
      frames_since_plane = 0;
    } else {
      if (++frames_since_plane > kPlaneFallbackFrames) last_plane = Eigen::Vector4f(0.f, 0.f, 1.f, 0.f);
      fit.plane = last_plane;
      if (paper) std::fill(inlier_mask.begin(), inlier_mask.end(), std::uint8_t{0});
    }
    const Eigen::Vector4f& plane = fit.plane;
    stats.plane_found = fit.found;
    stats.mount_from_ground = mount_from_ground;
    stats.plane_from_previous = fit.from_previous;
    stats.plane_base = plane.cast<double>();
    stats.lidar_height_m = plane.head<3>().cast<double>().dot(t_base_lidar.cast<double>()) + plane.w();
    stats.plane_tilt_rad = std::acos(std::clamp(static_cast<double>(plane.z()), -1.0, 1.0));
    return true;
  }

  // Every kept point's class by its height above the ground (the plane, with the local ground's corrections).
  void classify_points(const PointCloud& cloud_lidar, std::size_t n, const detail::GroundFit& fit, FrameStats& stats) {
    const PerceptionParams& p = params;
    const bool paper = !p.uses(method::Addition::fast_ground);
    const Eigen::Vector4f plane = fit.plane;
    const float thr = static_cast<float>(p.ground.distance_threshold_m);
    const float h_max = static_cast<float>(p.grid.max_obstacle_height_m);
    if (cls.size() < n) cls.resize(n);
    if (heights.size() < n) heights.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3f& q = points[j];
      heights[j] = plane.x() * q.x() + plane.y() * q.y() + plane.z() * q.z() + plane.w();
    }
    // The local ground where one plane does not hold it (fast path, with a plane found this frame).
    const bool local = !paper && fit.found && p.ground.local.enabled;
    // The ground under the kart: the base frame's z = 0, as a height above the frame's plane.
    const Eigen::Vector3f under_kart(plane.w(), plane.x(), plane.y());
    if (local) local_ground.fit(points.data(), heights.data(), n, t_base_lidar.head<2>(), thr, &under_kart);
    stats.local_ground_bins = local ? local_ground.fitted_bins() : 0;
    std::size_t n_ground = 0, n_obstacle = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3f& q = points[j];
      const float h = local ? heights[j] - local_ground.correction(j, q) : heights[j];
      Cls c;
      const bool is_ground = paper && fit.found ? inlier_mask[j] != 0 : std::abs(h) <= thr;
      if (is_ground) c = Cls::ground;
      else if (h > h_max) c = Cls::above;
      else if (h > thr) c = Cls::obstacle;
      else c = h < 0.f ? Cls::below : Cls::obstacle;  // paper path: a non-inlier within the band above the plane
      cls[j] = c;
      n_ground += c == Cls::ground;
      n_obstacle += c == Cls::obstacle;
    }
    // Rain and dust: an obstacle return with no obstacle return next to it along its ring is dropped.
    if (!paper && p.isolation.enabled && n_obstacle > 0) {
      stats.isolated_points = drop_isolated(cloud_lidar, n);
      n_obstacle -= stats.isolated_points;
    }
    stats.ground_points = n_ground;
    stats.obstacle_points = n_obstacle;
  }

  // Marks the obstacle returns without a neighbour as isolated (RoiParams isolation); returns how many.
  std::size_t drop_isolated(const PointCloud& cloud_lidar, std::size_t n) {
    const PerceptionParams& p = params;
    auto& order = obstacle_order;
    order.clear();
    for (std::size_t j = 0; j < n; ++j)
      if (cls[j] == Cls::obstacle) order.push_back(static_cast<std::uint32_t>(j));
    const auto& src = cloud_lidar.points;
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      const PointXYZIRT& pa = src[source[a]];
      const PointXYZIRT& pb = src[source[b]];
      return pa.ring != pb.ring ? pa.ring < pb.ring : pa.time < pb.time;
    });
    // The firing order is the points' time along each ring: a cloud without per-point times (a file from another
    // source) cannot say which returns are neighbours, and keeps them all.
    const float t_first = src[source[order.front()]].time;
    bool timed = false;
    for (std::uint32_t j : order) timed = timed || src[source[j]].time != t_first;
    if (!timed) order.clear();
    const float base = static_cast<float>(p.isolation.base_m), per = static_cast<float>(p.isolation.per_m);
    const Eigen::Vector3f lidar = t_base_lidar;
    const float both_r2 = static_cast<float>(p.isolation.both_within_m * p.isolation.both_within_m);
    // The obstacle returns by cell of 0.25 m, for the search across rings.
    constexpr float kCell = 0.25f;
    auto cell_key = [&](const Eigen::Vector3f& q) {
      const auto cx = static_cast<std::int64_t>(std::floor(q.x() / kCell)) & 0xFFFFF;
      const auto cy = static_cast<std::int64_t>(std::floor(q.y() / kCell)) & 0xFFFFF;
      return static_cast<std::uint64_t>((cx << 20) | cy);
    };
    auto& by_cell = obstacle_cells;
    by_cell.clear();
    for (std::uint32_t j : order) by_cell.emplace_back(cell_key(points[j]), j);
    std::sort(by_cell.begin(), by_cell.end());
    auto supported_across_rings = [&](std::uint32_t a) {
      const Eigen::Vector3f& q = points[a];
      const int ring = src[source[a]].ring;
      const float lim = static_cast<float>(p.isolation.base_m + p.isolation.per_m * (q - t_base_lidar).norm());
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          const std::uint64_t key = cell_key(q + Eigen::Vector3f(dx * kCell, dy * kCell, 0.f));
          auto it = std::lower_bound(by_cell.begin(), by_cell.end(), std::make_pair(key, std::uint32_t{0}));
          for (; it != by_cell.end() && it->first == key; ++it) {
            const std::uint32_t b = it->second;
            if (std::abs(static_cast<int>(src[source[b]].ring) - ring) != 1) continue;
            if ((points[b].head<2>() - q.head<2>()).squaredNorm() <= lim * lim) return true;
          }
        }
      }
      return false;
    };
    auto close = [&](std::uint32_t a, std::uint32_t b) {
      if (src[source[a]].ring != src[source[b]].ring) return false;
      const float r = (points[a] - lidar).norm();
      const float lim = base + per * r;
      return (points[a] - points[b]).squaredNorm() <= lim * lim;
    };
    // Runs of neighbouring returns along each ring: near the LiDAR an object puts many returns side by side and
    // a run needs three (two particles side by side are not rare enough), further out two.
    std::size_t isolated = 0;
    for (std::size_t k0 = 0; k0 < order.size();) {
      std::size_t k1 = k0 + 1;
      while (k1 < order.size() && close(order[k1 - 1], order[k1])) ++k1;
      const bool near = (points[order[k0]] - lidar).squaredNorm() < both_r2;
      if (k1 - k0 < (near ? 3u : 2u)) {
        // Beyond the near zone a lone return is kept where the ring above or below has one at the same place (a
        // small cone far off, hit once by each of two rings).
        bool supported = false;
        for (std::size_t k = k0; k < k1 && !near && !supported; ++k) supported = supported_across_rings(order[k]);
        if (!supported) {
          for (std::size_t k = k0; k < k1; ++k) cls[order[k]] = Cls::isolated;
          isolated += k1 - k0;
        }
      }
      k0 = k1;
    }
    return isolated;
  }

  // Flatten: the labels of the input points, and the obstacle points into the occupancy grid and the obstacle
  // cloud.
  void flatten(const PointCloud& cloud_lidar, std::size_t n, bool decimated) {
    std::fill(occupancy.begin(), occupancy.end(), std::uint8_t{0});
    occupied.clear();
    const double inv_res = 1.0 / params.grid.resolution_m;
    for (std::size_t j = 0; j < n; ++j) {
      const Cls c = cls[j];
      const std::uint32_t i = source[j];
      if (!decimated) {
        labels[i] = c == Cls::ground     ? PointLabel::ground
                    : c == Cls::obstacle ? PointLabel::obstacle
                    : c == Cls::below    ? PointLabel::below_ground
                    : c == Cls::isolated ? PointLabel::isolated
                                         : PointLabel::above_band;
      }
      if (c != Cls::obstacle) continue;
      const Eigen::Vector3f& q = points[j];
      const int row = static_cast<int>(std::floor((q.x() - origin_x_m) * inv_res));
      const int col = static_cast<int>(std::floor((origin_y_m - q.y()) * inv_res));
      if (row >= 0 && row < rows && col >= 0 && col < cols) {
        const std::size_t cell = static_cast<std::size_t>(row) * cols + col;
        if (!occupancy[cell]) occupied.push_back(static_cast<std::uint32_t>(cell));
        occupancy[cell] = 1;
      }
      PointXYZIRT out = cloud_lidar.points[i];
      out.x = q.x();
      out.y = q.y();
      out.z = q.z();
      non_ground.points.push_back(out);
    }
  }

  // Blur: the occupancy into the cost grid.
  void run_blur(CostGrid& grid, FrameStats& stats) {
    detail::BlurResult br;
    detail::BlurSwitches switches;
    switches.tuned = params.uses(method::Addition::tuned_blur);
    switches.normalise = params.uses(method::Addition::cone_normalise);
    switches.links = params.uses(method::Addition::cone_links);
    switches.valley = params.uses(method::Addition::valley);
    switches.obstacles = params.uses(method::Addition::footprint_guard);
    blur.run(occupancy.data(), occupied, switches, grid.cost.data(), br);
    stats.sigma_along_m = br.sigma_along_m;
    stats.sigma_across_m = br.sigma_across_m;
    stats.track_width_m = br.track_width_m;
    stats.cone_spacing_m = br.cone_spacing_m;
    stats.cone_links = br.cone_links;
    stats.blur_measured = br.measured;
  }

  // The grid's quality: degraded (counted and logged) when the plane was assumed or the cloud decimated, which
  // then names the reason; else ok. Returns whether it is ok.
  bool finish_frame(const PointCloud& cloud_lidar, CostGrid& grid, FrameStats& stats) {
    if (stats.plane_found && !stats.decimated) {
      grid.quality = GridQuality::ok;
      stats.quality = GridQuality::ok;
      return true;
    }
    const char* reason = stats.decimated ? "cloud larger than max_input_points: decimated"
                                         : "no ground plane found: obstacles are heights above an assumed plane";
    grid.quality = GridQuality::degraded;
    stats.quality = GridQuality::degraded;
    stats.reason = reason;
    ++bad_frames;
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "cloud seq %u: degraded cost grid: %s (%zu points in, %zu valid)",
                          static_cast<unsigned>(cloud_lidar.seq), reason, stats.input_points, stats.valid_points);
    return false;
  }
};

Pipeline::Pipeline(const PerceptionParams& params, const Eigen::Isometry3d& T_base_lidar) {
  params.validate();
  impl_ = std::make_unique<Impl>(params, T_base_lidar);
}

Pipeline::~Pipeline() = default;
Pipeline::Pipeline(Pipeline&&) noexcept = default;
Pipeline& Pipeline::operator=(Pipeline&&) noexcept = default;

const PointCloud& Pipeline::non_ground_base() const { return impl_->non_ground; }
Eigen::Isometry3d Pipeline::T_base_lidar() const { return impl_->mount(); }
bool Pipeline::mount_from_ground() const { return impl_->mount_from_ground; }
const std::vector<PointLabel>& Pipeline::labels() const { return impl_->labels; }
const std::vector<std::uint8_t>& Pipeline::occupancy() const { return impl_->occupancy; }
const std::vector<Eigen::Vector2f>& Pipeline::remembered() const { return impl_->remembered; }
const PerceptionParams& Pipeline::params() const { return impl_->params; }
std::uint64_t Pipeline::bad_frames() const { return impl_->bad_frames; }

void Pipeline::reset() {
  impl_->fast_ground.reset();
  impl_->blur.reset();
  impl_->frames_since_plane = kPlaneFallbackFrames + 1;
  impl_->remembered.clear();
  impl_->remembered_age.clear();
  impl_->remembered_hits.clear();
  impl_->last_odometry = Odometry{};  // nothing carried into the next frame
}

bool Pipeline::process(const PointCloud& cloud_lidar, CostGrid& grid, FrameStats& stats) {
  return process(cloud_lidar, Odometry{}, grid, stats);
}

bool Pipeline::process(const PointCloud& cloud_lidar, const Odometry& odometry, CostGrid& grid, FrameStats& stats) {
  Impl& m = *impl_;
  const std::int64_t t0 = clock::mono_ns();
  stats = FrameStats{};
  m.start_frame(cloud_lidar, grid);
  m.carry(odometry, cloud_lidar.seq, stats);

  // --- crop: to base, drop invalid points, the kart itself and everything outside the region of interest ---
  stats.input_points = cloud_lidar.points.size();
  if (stats.input_points == 0) {
    m.labels.clear();
    return m.finish_bad(cloud_lidar, grid, stats, t0, "empty cloud");
  }
  const std::size_t n = m.crop_points(cloud_lidar, stats);
  const std::int64_t t1 = clock::mono_ns();
  stats.crop_ns = t1 - t0;
  if (stats.valid_points == 0)
    return m.finish_bad(cloud_lidar, grid, stats, t0, "no valid points (all non-finite or zero)");
  if (n < m.params.min_points)
    return m.finish_bad(cloud_lidar, grid, stats, t0, "too few points in the region of interest");

  // --- ground: fit the plane, classify every point by its height above it ---
  detail::GroundFit fit;
  // The ground gave a new mount instead: this frame again, with it.
  if (!m.fit_ground(cloud_lidar, n, fit, stats)) return process(cloud_lidar, odometry, grid, stats);
  m.classify_points(cloud_lidar, n, fit, stats);
  const std::int64_t t2 = clock::mono_ns();
  stats.ground_ns = t2 - t1;

  // --- flatten: obstacle points into the occupancy grid, then the memory of earlier frames ---
  m.flatten(cloud_lidar, n, stats.decimated);
  m.register_memory(stats.lidar_height_m, stats);
  m.merge(stats.lidar_height_m, stats);
  const std::int64_t t3 = clock::mono_ns();
  stats.flatten_ns = t3 - t2;

  // --- blur: the cost grid ---
  m.run_blur(grid, stats);
  const std::int64_t t4 = clock::mono_ns();
  stats.blur_ns = t4 - t3;
  stats.total_ns = t4 - t0;
  return m.finish_frame(cloud_lidar, grid, stats);
}

}  // namespace kart::perception
