#pragma once
// Parameters of the perception pipeline (profiles/kart/perception.yaml, top-level `perception:` map).
// SI units in code; angles are in degrees in the file and converted where they are read.
#include <cstddef>
#include <string>

#include "kart/common/config.hpp"
#include "kart/common/method.hpp"

namespace kart::perception {

/// `paper`: the reference pipeline of the paper (PCL RANSAC on the whole cloud, fixed isotropic blur).
/// `fast`: region-of-interest crop, RANSAC seeded from the previous frame on a subsample with Eigen
/// classification, and (with blur.auto_tune) a blur tuned to the observed track.
enum class Mode { paper, fast };

const char* to_string(Mode mode);

/// Rain and dust (fast path): obstacle returns are kept in runs along their ring, each within base_m + per_m *
/// range of the next: runs of at least 3 within both_within_m of the LiDAR, of at least 2 further out. A cone or a box puts several
/// returns side by side on every ring that hits it (0.2 deg apart: 7 mm at 2 m, 7 cm at 20 m); a drop of rain
/// or a grain of dust is one return with the surface far behind it on both sides.
struct IsolationParams {
  bool enabled = true;
  double base_m = 0.1;     ///< the range noise (VLP-16: 3 cm) with a margin
  double per_m = 0.007;    ///< twice the azimuth step of 0.2 deg at 10 Hz, per metre of range
  /// Within this range of the LiDAR a run needs 3 returns, m: two particles side by side are not rare enough near
  /// the sensor, and out to 4.5 m even the 5 cm top of a small cone spans 3 azimuth steps (0.2 deg: 1.6 cm there);
  /// further out such a top puts 2 on a ring.
  double both_within_m = 4.5;
};

struct RoiParams {
  /// Base-frame height band kept by the crop, m. Ground lies near z = 0 in base; -1.5..2.5 m keeps a few
  /// degrees of slope over 10 m and tall obstacles while dropping overhead structures and multipath below ground.
  double z_min_m = -1.5;
  double z_max_m = 2.5;
  /// Self-filter box in base (returns from the kart's own body), m. The kart is 1.8 m long with 0.3 m rear
  /// overhang and 1.2 m wide; the box adds a 0.1 m margin.
  double self_x_min_m = -0.4;
  double self_x_max_m = 1.6;
  double self_y_half_m = 0.7;
};

/// The local ground (fast path): corrections to the frame's plane per azimuth sector and range zone.
struct LocalGroundParams {
  bool enabled = true;
  /// Azimuth sectors round the LiDAR. 12 sectors of 30 deg are each scanned in 8 ms at 10 Hz: the kart's attitude
  /// (pitching on bumps) hardly changes within one.
  int sectors = 12;
  /// Range zones of this depth from the LiDAR, m (the last zone reaches beyond). A 1 m crest over 30 m (curvature
  /// up to 0.022 /m) departs from a chord by 0.1 m over 6 m and 0.025 m over 3 m: inside the ground threshold.
  double zone_m = 3.0;
  int zones = 8;
  /// A bin's candidates lie within this height of its inner neighbour's correction, m.
  double band_m = 0.4;
  /// Largest change of height from the inner neighbour's correction (extrapolated) to a bin's, m: a 1 m crest
  /// over 30 m bends away from a tangent by 0.1 m over 3 m.
  double max_step_m = 0.15;
  /// Fewest candidates for a bin to be fitted (else it inherits its inner neighbour).
  int min_points = 40;
  /// The slope prior's width: along a direction in which a bin's points spread less than half this, the inner
  /// neighbour's slope holds (ridge regression), m.
  double prior_width_m = 2.0;
  /// Largest change of slope from the inner neighbour (grade per grade): more is taken as an offset only.
  double max_slope_change = 0.15;
};

struct GroundParams {
  /// RANSAC iterations of the PCL path (paper mode). PCL also stops early once 99 % confidence is reached.
  int max_iterations = 100;
  /// A point within this distance of the plane is ground, m. The VLP-16's range noise (about 2 cm, 1 sigma)
  /// projects onto the plane normal with sin(elevation) <= 0.26, so ground lies well inside 5 cm.
  double distance_threshold_m = 0.05;
  /// Largest angle between the plane's normal and +z_base, rad (file: degrees). A kart drives on slopes of
  /// a few degrees; 10 deg rejects walls and ramps while keeping any drivable surface.
  double axis_tolerance_rad = 0.17453292519943295;
  /// Fewest ground inliers for a plane to count as found. A VLP-16 frame puts several thousand returns on
  /// the ground within 10 m; fewer than 200 means the ground is not seen (walls only, sensor blocked).
  int min_inliers = 200;
  /// Largest distance of the plane from the base origin, m. Base sits on the ground under the rear axle, so the
  /// true ground passes within a few cm (suspension, bumps); a "plane" 0.3 m off is a table, a kerb or a slice of
  /// a wall, not the ground.
  double max_height_error_m = 0.3;
  // --- fast path ---
  /// Points drawn (evenly strided) from the ground candidates for the RANSAC hypotheses. 512 points of a
  /// plane with 80 % inliers estimate the inlier count to about 2 %: plenty to rank hypotheses.
  int fast_sample_points = 512;
  /// Random hypotheses on the subsample in addition to the previous frame's plane. With inlier ratio 0.5
  /// among candidates, 24 triples miss a clean one with probability 0.875^24 = 4 %; the previous plane and
  /// the refinement make up for it.
  int fast_iterations = 24;
  /// Ground candidates: points within this height of the expected plane (previous frame's, else z_base = 0), m.
  double fast_candidate_band_m = 0.5;
  /// Least-squares refinements of the best hypothesis over all candidates (inliers re-selected each pass).
  int fast_refine_passes = 2;
  /// Fast path: when the ground is not found near where T_base_lidar puts it for this many frames in a row, search
  /// the whole cloud for it (kart/perception/mount.hpp: tilt up to 15 deg, height 0.15-4 m) and, when found, take
  /// the mount from it (the configured x, y and yaw kept) and log the discrepancy once. 0: never.
  int find_mount_after_frames = 3;
  /// A plane found within the axis tolerance but tilted more than this against the configured base, in the same
  /// way for mount_tilt_frames frames in a row, is reported once as a mounting error (a slope does not stay), rad.
  double mount_tilt_report_rad = 0.03490658503988659;
  int mount_tilt_frames = 50;
  LocalGroundParams local;
};

struct GridParams {
  /// Grid extent forward (rows) and sideways (columns), m, centred on the LiDAR. 20 m covers 10 m of look-ahead
  /// at 0.1 m: the range where a VLP-16 still puts two beams on a 0.7 m cone.
  double length_m = 20.0;
  double width_m = 20.0;
  /// Cell size, m. 0.1 m resolves a cone (0.2-0.3 m base) and the planner's lateral choices.
  double resolution_m = 0.1;
  /// Non-ground points with a height above the plane up to this are obstacles, m (cones 0.3-0.7 m,
  /// karts, walls). Higher returns (trees, gantries) are ignored. The lower bound is the ground threshold.
  double max_obstacle_height_m = 1.5;
};

struct BlurParams {
  /// Fixed isotropic Gaussian sigma, m: the paper's blur, and the fast path's blur when auto_tune is off.
  /// 1.0 m joins cones 2 m apart (midpoint keeps 88 % of the on-cone response) and leaves a valley on a 6 m track.
  double sigma_m = 1.0;
  /// Fast mode: tune the blur to the track width and cone spacing seen in the grid.
  bool auto_tune = true;
  /// Cost of the centre of one isolated occupied cell after the blur (0..100): the gain. 100 makes every
  /// obstacle lethal at its own cell; walls of several cells saturate and the valley between them stays below.
  double cell_peak_cost = 100.0;
  /// Fast mode: weigh each occupied cell by 1 / (occupied cells within cone_radius_m), so that every cone
  /// carries about the same mass whatever its range (a near cone fills ten cells, a far one one or two). The
  /// valley's depth then depends on the track, not on how close the cones are; continuous walls still saturate.
  bool cone_normalize = true;
  double cone_radius_m = 0.3;
  /// sigma across the track = width_gain * track width. For two walls at +-w/2 the centre is a minimum only
  /// when sigma < w/2; w/5 leaves a clear valley whose slope the integer cost still resolves at 0.3 m.
  double width_gain = 0.2;
  /// sigma along the track = max(sigma across, spacing_gain * cone spacing). With cone normalisation each cone
  /// peaks at cell_peak_cost; midway between two cones s apart the sum is 2 exp(-(s/2)^2 / (2 sigma^2)) of that:
  /// 0.92 at sigma = s/2.5, 1.08 at s/2.2. 0.45 (s/2.2) keeps the wall saturated between cones with margin.
  double spacing_gain = 0.45;
  double sigma_min_m = 0.3;
  double sigma_max_m = 2.5;
  /// Track width and cone spacing used until the first estimate, m (the evGrandPrix kart track).
  double default_track_width_m = 6.0;
  double default_cone_spacing_m = 2.0;
  /// Accepted ranges of the estimates, m; measurements outside are dropped.
  double track_width_min_m = 2.0;
  double track_width_max_m = 12.0;
  double cone_spacing_min_m = 0.8;
  double cone_spacing_max_m = 8.0;
  /// Cones within this distance ahead of and behind the LiDAR feed the estimate, m (with cones 5 m apart only
  /// two or three per side are in view ahead); exponential smoothing weight of a new estimate (0..1].
  double window_m = 10.0;
  double smoothing = 0.3;
  /// Blobs larger than this are not cones (walls, vehicles) and do not count for the spacing, m^2.
  double max_cone_area_m2 = 0.5;
  /// Blobs closer than this merge into one cone (a cone hit by several beams), m.
  double cone_merge_distance_m = 0.5;
  /// The blur runs on a grid coarsened by up to this factor when sigma spans enough cells (each coarse cell
  /// still gets >= 2.5 cells of sigma), then is interpolated back. 1 disables it.
  int max_downsample = 4;
  /// Fast mode: a second, wide blur adds a low "valley" term so the floor between thin walls still slopes towards
  /// the middle (the paper's single blur must be wide for that, which makes its walls thick). The term is scaled
  /// so that a line of cones contributes valley_cost at the line; 0 turns it off.
  double valley_cost = 20.0;
  /// sigma of the valley blur = valley_gain * track width (m).
  double valley_gain = 0.25;
  /// Fast mode: join neighbouring cones of one boundary by a line before the blur, so that a wall stays closed
  /// whichever way it runs through the grid (the blur is widest along the rows; a wall that runs across them, the
  /// outer wall of a corner ahead, would otherwise keep gaps the width of the cone spacing). Two cones are joined
  /// when each is one of the other's two nearest cones and they are closer than the smallest of
  /// link_spacing_gain * cone spacing, link_width_fraction * track width and link_max_m: cones across the track
  /// are at least a track width apart, so they are never joined while the spacing is below the width.
  bool link_cones = true;
  double link_spacing_gain = 1.5;
  double link_width_fraction = 0.85;
  double link_max_m = 4.0;
  /// A second rule that needs no spacing below the width: a cone inside a boundary has its two neighbours along it
  /// on nearly opposite sides of it, while two cones across the track never are (seen from a cone, the cones of
  /// the other boundary lie on one side of it). Each cone picks, among the pairs of cones within link_pair_max_m
  /// that are at least link_pair_min_angle_deg apart as seen from it, the straightest continuation first and the
  /// nearest second, and is joined to both when they pick it too (or pick no pair: a boundary's last cone in
  /// view). 5.5 m: the 5 m largest spacing the Formula Student rules allow, with a margin; 0 turns the rule off.
  /// 120 deg: along a boundary the angle is 180 deg less spacing / radius, 116-120 deg round the outer wall of a
  /// Formula Student hairpin (cones 5 m apart on a 4.5 m radius), where a wall across the rows most needs its
  /// links; a neighbour and a cone across a 3 m track make about 130 deg but lose to the 180 deg pair.
  double link_pair_max_m = 5.5;
  double link_pair_min_angle_deg = 120.0;
  /// Cost a link brings the middle of its gap up to: it adds only what the two cones' blur leaves missing there
  /// (nothing along the rows, where the blur is wide; most across them), so walls do not thicken.
  double link_cost = 100.0;
};

/// Short-term memory of obstacles in the LiDAR's blind zone. A VLP-16's lowest laser looks 15 degrees down, so an
/// obstacle of height h closer than (LiDAR height - h) / tan(15 deg) is under every beam: a cone 1.7 m from a LiDAR
/// 0.75 m up vanishes from the grid, and a kart standing before a wall of cones would see a way through it. Occupied
/// cells are carried from frame to frame with the kart's odometry while they lie inside that zone, and only there:
/// outside it the live scan alone decides, so the memory can never keep what the sensor sees to be gone. Frames
/// without odometry (or after a gap) start the memory afresh.
struct MemoryParams {
  bool enabled = true;
  /// Elevation of the lowest laser, degrees (negative: below the horizon). VLP-16: -15.
  double lowest_beam_deg = -15.0;
  /// Height of the smallest obstacle the zone is computed for, m: the top of a kart cone (0.3 m).
  double min_obstacle_height_m = 0.3;
  /// Added to the computed radius, m: cells near its edge get few hits.
  double margin_m = 0.3;
  /// Longest gap between two processed clouds, in revolutions, across which the memory is carried.
  int max_gap_revolutions = 5;
  /// The local map: obstacles anywhere in the grid are carried for this many revolutions after they were last
  /// seen (0: only those of the blind zone, which stay while the memory runs). One revolution sees a boundary of
  /// small cones up to 5 m apart as a few isolated cones; the revolutions before it fill in the rest. 30 (3 s,
  /// 20-30 m of driving): on the tuning tracks 10, 20 and 30 did alike on the kart family; 30 had the fewest runs
  /// off the track on the Formula Student family.
  int keep_revolutions = 30;
  /// An obstacle seen in one revolution only (not again within a cell of where the odometry carries it) is kept
  /// for at most this many revolutions, in the blind zone too: a ring's arc of ground taken for an obstacle on a
  /// slope, a splash of rain, a return of dust seldom recurs at one place, a cone does as the kart comes nearer.
  /// 0: every obstacle is kept as if confirmed. On the tuning sets 10 kept the Formula Student family (small cones
  /// seen now and then: 14 of 20 with 10, 13 with 0, 9 with 5) and a 1 m dip (7 of 8; 5 of 8 with 0).
  int confirm_revolutions = 10;
  /// Scan-to-map registration: before the carried obstacles are merged, they are aligned (a 2D rigid ICP) with
  /// the obstacles this revolution sees, so that the odometry's errors (a wrong wheel radius, a steering actuator
  /// off centre, noise) do not build up in the local map: a 1 deg steering offset at 10 m/s turns the carried map
  /// 0.17 rad/s against the world, 0.5 rad over the 3 s it is kept. Each remembered point is matched with the
  /// nearest occupied cell within register_gate_m; the correction is taken when at least register_min_matches
  /// points match and it is within register_max_shift_m and register_max_turn (else the odometry alone).
  bool register_scan = true;
  double register_gate_m = 0.5;
  int register_iterations = 3;
  int register_min_matches = 15;
  double register_max_shift_m = 0.6;
  double register_max_turn_rad = 0.06981317007977318;  ///< 4 deg (`register_max_turn_deg` in the file)
};

struct PerceptionParams {
  Mode mode = Mode::fast;
  /// Paper mode: the project's perception additions put back on top of the paper's pipeline (`--with`); fast
  /// mode has every addition its own flags (blur.*, memory.enabled) enable.
  std::bitset<method::kAdditionCount> paper_with;

  /// Whether the pipeline uses an addition: fast mode, or paper mode with the addition named.
  bool uses(method::Addition a) const { return mode == Mode::fast || paper_with.test(static_cast<unsigned>(a)); }
  /// The mode and additions of a method (`kart perception --mode --with`).
  void apply(const method::Method& m) {
    mode = m.fast ? Mode::fast : Mode::paper;
    paper_with = m.with;
  }
  /// Larger clouds are decimated evenly to this many points (bounded time and memory); the grid is marked
  /// degraded. A 128-beam LiDAR gives about 260k points per revolution.
  std::size_t max_input_points = 500000;
  /// Fewer valid points than this in the region of interest: empty grid (the sensor is blocked or absent).
  std::size_t min_points = 100;
  RoiParams roi;
  GroundParams ground;
  IsolationParams isolation;
  GridParams grid;
  BlurParams blur;
  MemoryParams memory;

  int rows() const;
  int cols() const;
  /// Throws config::ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// Reads the `perception:` map's content (unknown keys rejected) and validates.
PerceptionParams load_perception(config::Reader& reader);
/// Reads a file with a top-level `perception:` map.
PerceptionParams load_perception_file(const std::string& path);
/// The effective configuration as YAML text (printed at start).
std::string describe(const PerceptionParams& params);

}  // namespace kart::perception
