#pragma once
// The simulated VLP-16: ray-casts the 16 lasers at their true firing times against the ground (kart/sim/ground.hpp) and cones and
// encodes real 1206-byte data packets with the shared encoder (kart/lidar/vlp16_packet.hpp).
//
// Geometry (the convention the VLP-16 decoders use): laser `l` (firing order) starts at (0, 0, vertical_offset_m(l))
// in the lidar frame and points along (cos e cos a, -cos e sin a, sin e), e = elevation_rad(l), a = the head's
// azimuth at the firing instant, measured clockwise from +x seen from above. The reported distance is the length
// along the ray from that origin.
//
// Timing: packet k's first firing is at sim time first_packet_time_s + k * period (1327.104 us in single-return
// modes, 663.552 us in dual mode, where a packet holds 6 firing cycles as block pairs). The firing (cycle c,
// sequence s, laser l) is at packet time + firing_offset_us(c, s, l); in single modes c is the block index, in dual
// mode c = block / 2. The head turns continuously at `rpm`, so every firing has its own azimuth; a block carries
// the azimuth of its first firing. The packet timestamp is the sensor time (sim time + sensor_clock_offset_s) of
// the first firing, in microseconds past the hour. The LiDAR pose of each firing is
// T_map_base(t) * T_base_lidar, with T_map_base given by a callback, so the kart's motion during a revolution is
// in the data. (The callback is evaluated at the start of each firing sequence; within a sequence of 35 us the
// position is interpolated linearly, the rotation held.)
//
// Returns: strongest and last mode give the nearest surface along the ray. Dual mode casts a second ray offset by
// dual_beam_offset_rad in azimuth (the beam's width): where it hits another object (a cone's edge with the ground
// behind) the last block carries the farther and the strongest block the stronger return, otherwise both carry the
// same. Range noise is Gaussian, dropouts remove a return with a probability, all from one seeded std::mt19937_64.
#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <random>
#include <span>
#include <vector>

#include "kart/common/config.hpp"
#include "kart/common/types.hpp"
#include "kart/sim/ground.hpp"
#include "kart/lidar/vlp16_packet.hpp"

namespace kart::sim {

/// A traffic cone standing upright on the ground: a truncated cone (frustum) with an optional square base plate,
/// in the map frame. The plate is axis-aligned with the map.
struct ConeShape {
  double x_m = 0.0;                 ///< map x of the base centre
  double y_m = 0.0;                 ///< map y of the base centre
  double base_radius_m = 0.114;     ///< body radius at the ground (FS small cone: 228 mm wide)
  double top_radius_m = 0.02;       ///< body radius at the top (the tip is flattened)
  double height_m = 0.325;          ///< body height (FS small cone: 325 mm)
  double plate_half_width_m = 0.0;  ///< half side of a square base plate; 0 = no plate
  double plate_height_m = 0.0;      ///< plate thickness
  std::uint8_t reflectivity = 70;          ///< calibrated reflectivity of the body
  std::uint8_t stripe_reflectivity = 100;  ///< reflectivity of the stripe band
  double stripe_bottom_m = 0.12;    ///< stripe band above the base; bottom >= top means no stripe
  double stripe_top_m = 0.20;

  /// The Formula Student small cone (228 x 228 x 325 mm) at (x, y).
  static ConeShape fs_small(double x_m, double y_m);
  /// A 0.7 m road cone of the kind kart tracks use, with a 0.38 m square base plate, at (x, y).
  static ConeShape kart_tall(double x_m, double y_m);
};

/// A box standing on the ground (a stationary obstacle on the track), aligned with the map's axes.
struct BoxShape {
  double x_m = 0.0;              ///< map x of the base centre
  double y_m = 0.0;
  double half_width_m = 0.25;    ///< half its side (a square footprint)
  double height_m = 0.5;
  std::uint8_t reflectivity = 40;
};

struct LidarSimParams {
  double rpm = 600.0;                   ///< head speed, rev/min: 600 = 10 Hz as on the kart
  double max_range_m = 100.0;           ///< VLP-16 rated range
  double min_range_m = 0.3;             ///< nothing is returned closer than this (the sensor's blind zone)
  double range_noise_sigma_m = 0.02;    ///< Gaussian range noise; the manual's accuracy is +-3 cm
  double dropout_probability = 0.0;     ///< chance that a return is lost, 0..1
  /// Rain or dust: the share of firings that return from a particle at a random range in
  /// [min_range_m, spurious_max_range_m] instead of what the ray would hit, with a low reflectivity.
  double spurious_fraction = 0.0;
  double spurious_max_range_m = 4.0;
  /// A blocked sector of the head's azimuth (a mast in the way): firings with the head in [from, to) degrees
  /// (clockwise from the sensor's +x; to < from wraps through 0) return nothing. Equal: nothing blocked.
  double blocked_from_deg = 0.0;
  double blocked_to_deg = 0.0;
  double intensity_noise_sigma = 2.0;   ///< Gaussian noise on the reflectivity value
  double incidence_weight = 0.3;        ///< 0..1: reflectivity * ((1 - w) + w * |cos(incidence)|)
  lidar::vlp16::ReturnMode return_mode = lidar::vlp16::ReturnMode::strongest;  ///< the sensor's default
  double dual_beam_offset_rad = 0.0015; ///< dual mode: second ray offset, about half the beam width (3 mrad)
  double initial_azimuth_deg = 0.0;     ///< head azimuth at sim time 0
  double first_packet_time_s = 0.0;     ///< sim time of packet 0's first firing: the stream's phase
  double sensor_clock_offset_s = 0.0;   ///< sensor time = sim time + this (>= 0); sets the timestamps' hour phase
  std::uint64_t seed = 1;               ///< seed of the noise generator
  bool cull_cones = true;               ///< false tests every cone on every ray: the slow reference for tests

  /// Throws config::ConfigError naming the field.
  void validate() const;
};

/// Reads a `lidar:` map (unknown keys rejected; return_mode "strongest" | "last" | "dual") and validates it.
LidarSimParams load_lidar_sim_params(config::Reader& reader);

/// T_map_base at sim time t_s.
using BasePoseFn = std::function<Eigen::Isometry3d(double t_s)>;
/// Receives each packet with the sim time of its first firing.
using PacketSink = std::function<void(const lidar::vlp16::DataPacket& packet, double stamp_s)>;

struct GeneratedPacket {
  lidar::vlp16::DataPacket bytes{};
  double stamp_s = 0.0;  ///< sim time of the first firing
};

class LidarSim {
 public:
  /// Validates the parameters (throws config::ConfigError).
  LidarSim(const LidarSimParams& params, const Eigen::Isometry3d& T_base_lidar);

  /// The ground the rays hit and the cones stand on (validated: throws config::ConfigError).
  void set_ground(const GroundSurface& ground);
  /// Replaces the boxes (setup: allocates); every box is tested on every ray (a few at most). Rejects non-positive
  /// sizes with ConfigError.
  void set_boxes(std::span<const BoxShape> boxes);
  /// Replaces the cones (setup: allocates). Cones with non-positive size are rejected with ConfigError.
  void set_cones(std::span<const ConeShape> cones);

  /// Generates every packet of the stream whose first firing lies in [t0_s, t1_s) and that was not generated yet,
  /// in order, and hands each to `sink`. Consecutive calls continue the stream seamlessly; packets whose time
  /// lies before t0_s and were never generated are skipped (counted). Returns the number generated.
  /// Does not allocate once its buffers have grown to the longest interval seen.
  std::size_t generate(double t0_s, double t1_s, const BasePoseFn& T_map_base, const PacketSink& sink);
  /// The same, appending to `out`.
  std::size_t generate(double t0_s, double t1_s, const BasePoseFn& T_map_base, std::vector<GeneratedPacket>& out);

  double packet_period_s() const { return packet_period_s_; }
  /// Sim time of the next packet's first firing.
  double next_packet_time_s() const;
  /// Head azimuth at sim time t_s, degrees in [0, 360).
  double azimuth_deg_at(double t_s) const;
  /// Duration of one revolution, s.
  double revolution_period_s() const { return 60.0 / params_.rpm; }

  std::uint64_t packets_generated() const { return packets_generated_; }
  std::uint64_t packets_skipped() const { return packets_skipped_; }
  const LidarSimParams& params() const { return params_; }

  /// A cone with its derived geometry (internal).
  struct PreparedCone {
    ConeShape shape;
    double z_base_m = 0.0;   // ground height at the cone centre
    double z_top_m = 0.0;    // top of the body
    double z_apex_m = 0.0;   // apex of the infinite cone through the body's side
    double k = 0.0;          // radius shrink per metre of height
    double extent_m = 0.0;   // horizontal radius that bounds cone and plate
    double stripe_z0_m = 0.0, stripe_z1_m = 0.0;
  };
  /// The nearest surface along a ray (internal).
  struct Hit {
    double range_m = 0.0;
    Eigen::Vector3d normal{0.0, 0.0, 1.0};
    std::uint8_t reflectivity = 0;
    std::int64_t object = -1;  // -1 ground, else cone index
  };

 private:
  struct Ray {
    Eigen::Vector3d origin;
    Eigen::Vector3d dir;
  };
  void build_buckets(std::size_t ref_pose, std::size_t pose_count);
  void gather_candidates(const Eigen::Matrix3d& R_map_lidar, double az0_rad, double az1_rad);
  bool cast(const Ray& ray, Hit& hit) const;
  /// The first crossing of the ray with a ground that is not a plane, at a distance below max_t.
  bool cast_relief(const Ray& ray, double max_t, double& t) const;
  lidar::vlp16::Return measure(const Hit& hit, bool hit_any);
  /// Whether the head azimuth (rad, clockwise from +x) lies in the blocked sector.
  bool blocked(double az_rad) const;

  LidarSimParams params_;
  Eigen::Isometry3d T_base_lidar_;
  GroundSurface ground_;
  std::vector<PreparedCone> cones_;
  std::vector<BoxShape> boxes_;
  std::vector<double> box_z_base_m_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};

  double packet_period_s_ = 0.0;
  int cycles_per_packet_ = 12;
  std::int64_t next_packet_index_ = 0;
  std::uint64_t packets_generated_ = 0;
  std::uint64_t packets_skipped_ = 0;

  // Laser tables (firing order).
  double cos_elev_[lidar::vlp16::kLasers]{};
  double sin_elev_[lidar::vlp16::kLasers]{};
  double offset_z_m_[lidar::vlp16::kLasers]{};

  // Per-call work buffers (grow, then reused).
  std::vector<Eigen::Isometry3d> seq_poses_;  // T_map_lidar at each firing sequence start (+1 at the end)
  std::vector<std::uint32_t> bucket_start_;  // CSR over azimuth buckets of the map frame
  std::vector<std::uint32_t> bucket_cones_;
  std::vector<std::uint32_t> near_cones_;    // cones that may be seen in every direction
  std::vector<std::uint32_t> candidates_;
  std::vector<std::uint32_t> cone_stamp_;
  std::uint32_t stamp_ = 0;
  Eigen::Vector2d ref_xy_{0.0, 0.0};
  lidar::vlp16::PacketContent content_{};
  lidar::vlp16::DataPacket packet_{};
};

}  // namespace kart::sim
