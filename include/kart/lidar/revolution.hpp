#pragma once
// Revolution assembly: data packets in, one point cloud per turn of the head out.
//
// Where the cut is, and why. The VLP-16 head spins clockwise seen from above, so the azimuth (clockwise,
// 0 = forward = +x, 90 = right = -y, 180 = back, 270 = left = +y) grows with time. A revolution that ends at
// azimuth C holds, oldest first, the firings from C round to C again; the sector just before C is the freshest
// and the sector just after C the stalest, a full turn (100 ms at 10 Hz) older. Cutting at 0 would put that seam
// straight ahead, with the freshest and the stalest data side by side where the planner looks. The default
// C = 90 deg puts the seam on the kart's right side: each turn is published as right, back, left, then the
// whole forward half last, so at publish time the front (azimuth 0) is a quarter turn old (25 ms at 10 Hz) and
// the forward half (270..360..90) is at most half a turn old, while the seam is perpendicular to the direction of
// travel, where a forward planner is least affected by it.
//
// Cut rule. Every firing (and every group's first firing, even when it has no return) is tested in time order:
// with rel = (azimuth - C) mod 360, the revolution ends before the firing whose rel is more than 180 deg below
// the previous firing's rel (the azimuth passed C). A packet straddling the cut is split at that firing: no firing
// is lost or duplicated. Jitter of the block azimuths cannot trigger a cut (it is far below 180 deg).
//
// Stamps. `stamp_ns` is the host clock passed with the packet that completed the revolution (its receive time).
// `sensor_stamp_ns` is the same instant on the sensor clock: that packet's timestamp plus its acquisition time
// (1327.104 us, dual 663.552 us), i.e. the end of its last firing group. Point times are relative to
// sensor_stamp_ns and so are <= 0. The sensor's timestamp counts microseconds past the hour and rolls over from
// 3,599,999,999 to 0; the builder counts roll-overs: a packet whose timestamp is more than half an hour below the
// previous one starts the next hour. The sensor timeline is
//   sensor_stamp_ns = hour_base_ns + (hours rolled over since the first packet) * 3600 s + timestamp
// where hour_base_ns is 0 (so stamps count from the top of the hour before the first packet) until a position
// packet with a valid GPS RMC fix arrives: then hour_base_ns is set once to the UTC top of that hour, and stamps are
// UTC (with a PPS-locked sensor, to the microsecond).
//
// Gaps. A timestamp that goes back by less than 100 ms is a reordered or duplicated packet: dropped and counted.
// One that jumps forward or back by more than 100 ms (lost link, sensor restart, a replay loop) ends the
// revolution in progress as partial (stamped with the last packet before the jump) and starts a new one.
//
// Steady state. Pass the same `out` every time: its point buffer is swapped with the builder's, so once both
// buffers have grown to the largest revolution seen (the first few revolutions) nothing is allocated.
//
// Stalls. A revolution holds at most kMaxRevolutionPoints points (a VLP-16 at 5 Hz in dual mode makes about
// 116,000) and lasts at most kMaxRevolutionNs on the sensor clock (2.5 turns at the slowest rate, 5 Hz): a head
// that stopped turning, or one whose azimuths never pass the cut, is cut at whichever limit comes first, as
// partial. The time limit also keeps point times (float seconds) exact to well under a microsecond.
#include <cstdint>
#include <span>
#include <vector>

#include "kart/common/types.hpp"
#include "kart/lidar/params.hpp"
#include "kart/lidar/vlp16_decoder.hpp"

namespace kart::lidar {

inline constexpr std::size_t kMaxRevolutionPoints = 131072;
inline constexpr std::int64_t kMaxRevolutionNs = 500'000'000;

/// What the builder saw, beyond the decoder's counts.
struct RevolutionStats {
  std::uint64_t revolutions = 0;          ///< clouds returned
  std::uint64_t partial_dropped = 0;      ///< partial revolutions dropped (publish_partial_revolutions false)
  std::uint64_t partial_published = 0;    ///< partial revolutions returned (publish_partial_revolutions true)
  std::uint64_t out_of_order = 0;         ///< packets dropped: timestamp not after the previous one
  std::uint64_t restarts = 0;             ///< sensor clock jumps of more than 100 ms
  std::uint64_t hour_rollovers = 0;       ///< sensor clock roll-overs at the top of the hour
  std::uint64_t merged_cuts = 0;          ///< a second cut within one packet (only with garbage azimuths): not split
  std::uint64_t overflow_cuts = 0;        ///< revolutions cut at kMaxRevolutionPoints
  std::uint64_t overflow_points_dropped = 0;  ///< points dropped because a second overflow came within one packet
  std::uint64_t stall_cuts = 0;           ///< revolutions cut at kMaxRevolutionNs (the azimuth did not pass the cut)
  bool utc_anchored = false;              ///< sensor stamps are UTC (a GPS RMC fix was seen)
};

/// Facts about the last cloud returned.
struct RevolutionInfo {
  bool complete = false;        ///< started at the cut (a full turn), as opposed to a partial revolution
  std::uint32_t packets = 0;    ///< data packets that contributed points
  float first_azimuth_deg = 0;  ///< azimuth of the first firing
  float last_azimuth_deg = 0;   ///< azimuth of the last firing
};

class RevolutionBuilder {
 public:
  /// Throws config::ConfigError for invalid params.
  explicit RevolutionBuilder(const LidarParams& params);

  /// Feeds one UDP payload: a data packet (1206 bytes) or a position packet (512 bytes; used to anchor the
  /// sensor clock to UTC). Returns true when a revolution completed: `out` then holds it (points in the lidar
  /// frame, time relative to sensor_stamp_ns). Bad packets are counted in stats() and dropped. Never throws.
  bool add_packet(std::span<const std::uint8_t> payload, std::int64_t host_receive_ns, kart::PointCloud& out);
  /// Counts and logs a packet rejected before it got here (e.g. a datagram cut short by a capture's snap length).
  void count_bad(BadPacket reason, std::size_t size_bytes) { decoder_.count_bad(reason, size_bytes); }
  /// Returns the revolution in progress, if it has points (end of a file). It is partial by nature: it is
  /// returned even when publish_partial_revolutions is false.
  bool flush(kart::PointCloud& out);

  /// When on, decoded_points() holds, for the last cloud returned, the decoded points in the same order as
  /// `out.points` (for azimuth and return type, e.g. the CSV of `kart decode`). Off by default.
  void keep_decoded_points(bool on);
  const std::vector<DecodedPoint>& decoded_points() const { return done_decoded_; }

  const DecodeStats& stats() const { return decoder_.stats(); }
  const RevolutionStats& revolution_stats() const { return rev_stats_; }
  const RevolutionInfo& last_info() const { return done_info_; }
  /// The last position packet seen (valid when stats().position_packets > 0).
  const PositionPacket& last_position() const { return position_; }
  const LidarParams& params() const { return decoder_.params(); }

 private:
  enum class Boundary { cut, restart, overflow, stall };
  // Ends the revolution in progress. Returns true when it went to `out`.
  bool finish(Boundary why, kart::PointCloud& out);
  void start_new(bool at_cut, std::int64_t origin_ns);
  // Tests the firing at `azimuth_deg` for the cut; ends the revolution when it is crossed.
  void visit(float azimuth_deg, kart::PointCloud& out);
  void anchor_utc(const PositionPacket& position);

  Vlp16Decoder decoder_;
  float cut_deg_;
  bool publish_partial_;
  bool keep_decoded_ = false;

  PacketInfo info_;
  std::vector<DecodedPoint> scratch_;
  PositionPacket position_;

  // Revolution in progress. Point times are stored relative to origin_ns_ until the cloud is stamped.
  std::vector<PointXYZIRT> points_;
  std::vector<DecodedPoint> decoded_;
  std::int64_t origin_ns_ = 0;
  bool started_at_cut_ = false;
  std::uint32_t packets_ = 0;
  bool packet_counted_ = false;  ///< the current packet is counted in packets_
  float first_az_deg_ = 0.f;
  float last_az_deg_ = 0.f;
  float prev_rel_deg_ = -1.f;  ///< < 0: no firing seen yet

  // Per call.
  bool emitted_this_call_ = false;
  std::int64_t call_host_ns_ = 0;
  std::int64_t call_end_sensor_ns_ = 0;
  std::int64_t call_start_sensor_ns_ = 0;

  // Sensor clock.
  bool have_ts_ = false;
  std::uint32_t last_ts_us_ = 0;
  std::int64_t hours_ = 0;
  std::int64_t hour_base_ns_ = 0;

  std::uint32_t seq_ = 0;
  std::vector<DecodedPoint> done_decoded_;
  RevolutionInfo done_info_;
  RevolutionStats rev_stats_;
};

}  // namespace kart::lidar
