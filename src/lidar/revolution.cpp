#include "kart/lidar/revolution.hpp"

#include <cmath>

#include "kart/common/log.hpp"

namespace kart::lidar {
namespace {
constexpr std::int64_t kHourUs = 3600LL * 1000000LL;
constexpr std::int64_t kHourNs = kHourUs * 1000LL;
constexpr std::int64_t kHalfHourUs = kHourUs / 2;
constexpr std::int64_t kJumpUs = 100000;  // 100 ms: a larger jump of the sensor clock restarts the revolution
}  // namespace

RevolutionBuilder::RevolutionBuilder(const LidarParams& params)
    : decoder_(params),
      cut_deg_(static_cast<float>(params.cut_azimuth_deg)),
      publish_partial_(params.publish_partial_revolutions) {
  // The revolution buffers are not reserved here: they grow during the first revolutions to what the scene needs
  // (about 29,000 points outdoors at 10 Hz) and keep that capacity, being swapped rather than freed.
  scratch_.reserve(kMaxPointsPerPacket);
}

void RevolutionBuilder::keep_decoded_points(bool on) {
  keep_decoded_ = on;
}

void RevolutionBuilder::start_new(bool at_cut, std::int64_t origin_ns) {
  started_at_cut_ = at_cut;
  origin_ns_ = origin_ns;
  packets_ = 0;
  packet_counted_ = false;
}

bool RevolutionBuilder::finish(Boundary why, kart::PointCloud& out) {
  const bool complete = why == Boundary::cut && started_at_cut_;
  const bool publish = complete || (publish_partial_ && !points_.empty());
  if (!publish || emitted_this_call_) {
    if (!points_.empty()) ++rev_stats_.partial_dropped;
    points_.clear();
    decoded_.clear();
    return false;
  }
  out.points.swap(points_);
  const std::int64_t stamp_sensor_ns = call_end_sensor_ns_;
  const double shift_s = static_cast<double>(stamp_sensor_ns - origin_ns_) * 1e-9;
  for (PointXYZIRT& p : out.points) p.time = static_cast<float>(static_cast<double>(p.time) - shift_s);
  out.stamp_ns = call_host_ns_;
  out.sensor_stamp_ns = stamp_sensor_ns;
  out.seq = seq_++;
  out.frame_id = "lidar";
  if (keep_decoded_) {
    done_decoded_.swap(decoded_);
  }
  done_info_ = RevolutionInfo{complete, packets_, first_az_deg_, last_az_deg_};
  ++rev_stats_.revolutions;
  if (!complete) ++rev_stats_.partial_published;
  emitted_this_call_ = true;
  points_.clear();
  decoded_.clear();
  return true;
}

void RevolutionBuilder::visit(float azimuth_deg, kart::PointCloud& out) {
  float rel = azimuth_deg - cut_deg_;
  if (rel < 0.f) rel += 360.f;
  if (prev_rel_deg_ >= 0.f && prev_rel_deg_ - rel > 180.f) {
    if (emitted_this_call_) {
      ++rev_stats_.merged_cuts;
    } else {
      finish(Boundary::cut, out);
      start_new(true, call_start_sensor_ns_);
    }
  }
  prev_rel_deg_ = rel;
}

void RevolutionBuilder::anchor_utc(const PositionPacket& position) {
  if (rev_stats_.utc_anchored || !position.has_rmc || !position.rmc.valid) return;
  const std::int64_t ts_ns = static_cast<std::int64_t>(position.timestamp_us) * 1000;
  // The fix time minus the time past the hour is the top of the hour, up to the NMEA latency: round to the hour.
  const std::int64_t top_ns = ((position.rmc.utc_ns - ts_ns + kHourNs / 2) / kHourNs) * kHourNs;
  std::int64_t hour_index = 0;
  if (have_ts_) {
    const std::int64_t d = static_cast<std::int64_t>(position.timestamp_us) - last_ts_us_;
    hour_index = hours_ + (d < -kHalfHourUs ? 1 : d > kHalfHourUs ? -1 : 0);
  }
  const std::int64_t new_base = top_ns - hour_index * kHourNs;
  // Everything already on the sensor timeline moves with it: the revolution in progress and the last packet's
  // start and end, which stamp that revolution if a jump ends it.
  const std::int64_t shift_ns = new_base - hour_base_ns_;
  origin_ns_ += shift_ns;
  call_start_sensor_ns_ += shift_ns;
  call_end_sensor_ns_ += shift_ns;
  hour_base_ns_ = new_base;
  rev_stats_.utc_anchored = true;
  KART_LOG_INFO("lidar", "sensor clock anchored to UTC by a GPS RMC fix (PPS status %d)", position.pps_status);
}

bool RevolutionBuilder::add_packet(std::span<const std::uint8_t> payload, std::int64_t host_receive_ns,
                                   kart::PointCloud& out) {
  emitted_this_call_ = false;
  if (payload.size() == vlp16::kPositionPacketBytes) {
    if (decoder_.decode_position(payload, position_)) anchor_utc(position_);
    return false;
  }
  scratch_.clear();
  if (!decoder_.decode_data(payload, info_, scratch_)) return false;

  // Sensor clock: unwrap the hour, spot reordering and jumps.
  const std::uint32_t ts = info_.timestamp_us;
  bool restart = !have_ts_;
  if (have_ts_) {
    std::int64_t d = static_cast<std::int64_t>(ts) - last_ts_us_;
    std::int64_t hour_change = 0;
    if (d < -kHalfHourUs) {
      d += kHourUs;
      hour_change = 1;
    } else if (d > kHalfHourUs) {
      d -= kHourUs;
      hour_change = -1;
    }
    if (d <= 0 && d > -kJumpUs) {
      ++rev_stats_.out_of_order;
      KART_LOG_RATE_LIMITED(log::Level::warn, "lidar", "dropped a data packet whose timestamp is %lld us after the "
                            "previous one (reordered or duplicated)", static_cast<long long>(d));
      return false;
    }
    if (hour_change == 1 && d <= kJumpUs) ++rev_stats_.hour_rollovers;
    hours_ += hour_change;
    if (d > kJumpUs || d <= -kJumpUs) {
      restart = true;
      ++rev_stats_.restarts;
      KART_LOG_RATE_LIMITED(log::Level::warn, "lidar", "sensor clock jumped by %lld us: revolution restarted",
                            static_cast<long long>(d));
    }
  }
  have_ts_ = true;
  last_ts_us_ = ts;
  // A revolution ended by a jump is stamped with the last packet before the jump (the call_* values still hold it).
  if (restart) finish(Boundary::restart, out);
  const std::int64_t start_ns = hour_base_ns_ + hours_ * kHourNs + static_cast<std::int64_t>(ts) * 1000;
  // No turn lasts this long: the head stalled or its azimuths never pass the cut. What came so far goes out as
  // partial (stamped with the last packet, like a jump) and a new revolution starts with this packet.
  const bool stalled = !restart && start_ns - origin_ns_ > kMaxRevolutionNs;
  if (stalled && !points_.empty()) {
    ++rev_stats_.stall_cuts;
    KART_LOG_RATE_LIMITED(log::Level::warn, "lidar", "revolution cut after %.3f s without passing the cut azimuth "
                          "(head stalled?)", static_cast<double>(start_ns - origin_ns_) * 1e-9);
    finish(Boundary::stall, out);
  }
  call_host_ns_ = host_receive_ns;
  call_start_sensor_ns_ = start_ns;
  call_end_sensor_ns_ = call_start_sensor_ns_ + std::llround(info_.duration_us * 1000.0);
  if (restart || stalled) start_new(false, call_start_sensor_ns_);
  if (restart) prev_rel_deg_ = -1.f;  // after a stall the head is still where it was: its next cut counts

  packet_counted_ = false;
  std::int64_t packet_origin_ns = origin_ns_;
  double rel_s = static_cast<double>(call_start_sensor_ns_ - origin_ns_) * 1e-9;
  std::size_t i = 0;
  const std::size_t n = scratch_.size();
  for (int g = 0; g < info_.groups; ++g) {
    visit(info_.group_azimuth_deg[static_cast<std::size_t>(g)], out);
    for (; i < n && scratch_[i].group == g; ++i) {
      const DecodedPoint& pt = scratch_[i];
      visit(pt.azimuth_deg, out);
      if (points_.size() >= kMaxRevolutionPoints) {
        ++rev_stats_.overflow_cuts;
        if (emitted_this_call_) {
          ++rev_stats_.overflow_points_dropped;
          continue;
        }
        finish(Boundary::overflow, out);
        start_new(false, call_start_sensor_ns_);
      }
      if (origin_ns_ != packet_origin_ns) {  // a new revolution began within this packet
        packet_origin_ns = origin_ns_;
        rel_s = static_cast<double>(call_start_sensor_ns_ - origin_ns_) * 1e-9;
      }
      if (points_.empty()) first_az_deg_ = pt.azimuth_deg;
      last_az_deg_ = pt.azimuth_deg;
      if (!packet_counted_) {
        ++packets_;
        packet_counted_ = true;
      }
      PointXYZIRT q;
      q.x = pt.x_m;
      q.y = pt.y_m;
      q.z = pt.z_m;
      q.intensity = static_cast<float>(pt.intensity);
      q.ring = pt.ring;
      q.time = static_cast<float>(rel_s + static_cast<double>(pt.time_offset_us) * 1e-6);
      points_.push_back(q);
      if (keep_decoded_) decoded_.push_back(pt);
    }
  }
  return emitted_this_call_;
}

bool RevolutionBuilder::flush(kart::PointCloud& out) {
  if (points_.empty()) return false;
  emitted_this_call_ = false;
  const bool saved = publish_partial_;
  publish_partial_ = true;
  const bool done = finish(Boundary::restart, out);
  publish_partial_ = saved;
  start_new(false, origin_ns_);
  prev_rel_deg_ = -1.f;
  return done;
}

}  // namespace kart::lidar
