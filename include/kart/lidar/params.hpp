#pragma once
// Parameters of the lidar module (profiles/kart/lidar.yaml, top-level `lidar:` map).
#include <cstdint>
#include <string>

#include "kart/common/config.hpp"

namespace kart::lidar {

struct LidarParams {
  /// Sensor model. Only "VLP-16" is supported. It is taken from here, never from the packet's product byte:
  /// older firmware writes a wrong product byte (0x21) or none, which is counted and reported, not trusted.
  std::string model = "VLP-16";
  /// Returns closer than this are dropped, metres. 0.3 m removes the sensor's own housing echoes and the
  /// near-field returns the manual calls unreliable; it is also the value the reference counts were made with.
  double min_range_m = 0.3;
  /// Returns farther than this are dropped, metres. 100 m is the VLP-16's rated range; beyond it the
  /// returns are sparse and noisy and a kart planner looks at most ~30 m ahead.
  double max_range_m = 100.0;
  /// Azimuth at which a revolution ends and the next begins, degrees in the sensor's own convention
  /// (clockwise seen from above, 0 = forward = +x of the lidar frame, 90 = right = -y). Kept in degrees,
  /// like the packet's 0.01 deg azimuth field, because all the cut arithmetic is done in that unit.
  /// Default 90 (the right side): see revolution.hpp for why this makes the forward sector freshest.
  double cut_azimuth_deg = 90.0;
  /// A revolution that did not start at the cut (the first one after start-up, after a long gap in the sensor
  /// clock, or one cut short at the point limit) covers less than 360 deg. false drops it (counted) so that
  /// every published cloud is a full scan; offline tools set true to keep every point.
  bool publish_partial_revolutions = false;
  /// UDP address to bind for data packets. 0.0.0.0: every interface (the sensor broadcasts to 255.255.255.255).
  std::string udp_address = "0.0.0.0";
  /// UDP port of data packets: the sensor's factory default.
  int udp_port = 2368;
  /// UDP port of position packets (factory default); 0 disables the position socket.
  int position_port = 8308;
  /// Receive buffer requested for the data socket, bytes. 4 MiB holds about 3 s of packets (754/s of 1206 B,
  /// with kernel overhead per datagram about 1 s), enough to ride out a scheduling hiccup of the participant.
  int rcvbuf_bytes = 4 * 1024 * 1024;

  /// Throws config::ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// Reads the `lidar:` map (unknown keys rejected); angles are degrees in the file.
LidarParams load_lidar(config::Reader& reader);
/// Reads a file whose top level holds a `lidar:` map.
LidarParams load_lidar_file(const std::string& path);

}  // namespace kart::lidar
