#include "kart/lidar/params.hpp"

#include <cmath>

namespace kart::lidar {

void LidarParams::validate() const {
  const std::string w = "lidar";
  config::require_that(model == "VLP-16", w, "model", "only 'VLP-16' is supported, got '" + model + "'");
  config::require_that(std::isfinite(min_range_m) && min_range_m >= 0.0, w, "min_range_m", "must be >= 0 m");
  config::require_that(std::isfinite(max_range_m) && max_range_m > min_range_m && max_range_m <= 200.0, w,
                       "max_range_m", "must be in (min_range_m, 200] m");
  config::require_that(std::isfinite(cut_azimuth_deg) && cut_azimuth_deg >= 0.0 && cut_azimuth_deg < 360.0, w,
                       "cut_azimuth_deg", "must be in [0, 360) deg");
  config::require_that(udp_port > 0 && udp_port <= 65535, w, "udp.port", "must be 1..65535");
  config::require_that(position_port >= 0 && position_port <= 65535, w, "udp.position_port",
                       "must be 0 (off) or 1..65535");
  config::require_that(!udp_address.empty(), w, "udp.address", "must not be empty");
  config::require_that(rcvbuf_bytes >= 65536 && rcvbuf_bytes <= 256 * 1024 * 1024, w, "udp.rcvbuf_bytes",
                       "must be in [64 KiB, 256 MiB]");
}

LidarParams load_lidar(config::Reader& r) {
  LidarParams p;
  r.get("model", p.model);
  r.get("min_range_m", p.min_range_m);
  r.get("max_range_m", p.max_range_m);
  r.get("cut_azimuth_deg", p.cut_azimuth_deg);
  r.get("publish_partial_revolutions", p.publish_partial_revolutions);
  config::Reader u = r.child("udp");  // an absent map reads as empty
  u.get("address", p.udp_address);
  u.get("port", p.udp_port);
  u.get("position_port", p.position_port);
  u.get("rcvbuf_bytes", p.rcvbuf_bytes);
  u.finish();
  r.finish();
  p.validate();
  return p;
}

LidarParams load_lidar_file(const std::string& path) {
  config::Reader root = config::Reader::from_file(path);
  config::Reader l = root.section("lidar");
  LidarParams p = load_lidar(l);
  root.finish();
  return p;
}

}  // namespace kart::lidar
