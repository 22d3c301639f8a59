#pragma once
// Complete VLP-16 revolutions of a recording (.pcap, or raw payloads) for the offline commands. Header-only: it
// is compiled only into commands that are built with the lidar module (KART_HAVE_LIDAR).
#include <cstdint>
#include <string>

#include "command.hpp"
#include "kart/common/types.hpp"
#include "kart/lidar/params.hpp"
#include "kart/lidar/revolution.hpp"
#include "kart/lidar/sources.hpp"

namespace kart::cli {

/// Calls on_cloud(cloud) for each complete revolution of the capture, in order, until it returns false; with
/// `with_tail`, then also for the revolution in progress at the end of the file (partial), if it has points.
/// A capture that cannot be read is a UsageError.
template <typename OnCloud>
void for_each_revolution(const std::string& path, const lidar::LidarParams& params, OnCloud&& on_cloud,
                         bool with_tail = false) {
  lidar::RevolutionBuilder builder{params};
  PointCloud cloud;
  bool go = true;
  auto feed = [&](const lidar::Datagram& d, std::int64_t host_ns) {
    if (d.size_bytes != d.payload.size()) return;
    if (builder.add_packet(d.payload, host_ns, cloud) && builder.last_info().complete) go = on_cloud(cloud);
  };
  try {
    if (lidar::is_pcap_file(path)) {
      lidar::PcapReader reader(path, static_cast<std::uint16_t>(params.udp_port));
      while (go) {
        auto d = reader.next();
        if (!d) break;
        feed(*d, d->host_receive_ns);
      }
    } else {
      lidar::RawPayloadReader reader(path);
      std::int64_t n = 0;
      while (go) {
        auto d = reader.next();
        if (!d) break;
        feed(*d, n++ * 1327104);
      }
    }
  } catch (const lidar::SourceError& e) {
    throw UsageError(e.what());
  }
  if (go && with_tail && builder.flush(cloud)) on_cloud(cloud);
}

}  // namespace kart::cli
