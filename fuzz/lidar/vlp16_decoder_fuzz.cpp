// libFuzzer target: arbitrary bytes into the VLP-16 decoder, the position-packet parser and RevolutionBuilder.
// The input is cut into datagrams by a leading size prefix so that sequences of packets (and so the cut, the
// hour roll-over and the gap logic) are exercised, and each datagram is also padded or cut to the exact data and
// position sizes so that the deep paths are reached. Long run, from a fuzz build (see fuzz/CMakeLists.txt):
//   build-fuzz-lidar/bin/vlp16_decoder_fuzz -max_total_time=3600 -max_len=16384 CORPUS_DIR
#include <algorithm>
#include <cstddef>
#include <memory>
#include <cstdint>
#include <string_view>
#include <vector>

#include "kart/common/log.hpp"
#include "kart/lidar/revolution.hpp"
#include "kart/lidar/vlp16_decoder.hpp"

namespace {

struct Harness {
  Harness() {
    kart::log::set_level(kart::log::Level::error);  // bad packets are the point here; keep the output short
    kart::lidar::LidarParams p;
    p.publish_partial_revolutions = true;
    decoder = std::make_unique<kart::lidar::Vlp16Decoder>(p);
    p.cut_azimuth_deg = 0.0;
    p.publish_partial_revolutions = false;
    p.min_range_m = 0.0;
    builder_full = std::make_unique<kart::lidar::RevolutionBuilder>(kart::lidar::LidarParams{});
    builder_zero = std::make_unique<kart::lidar::RevolutionBuilder>(p);
    points.reserve(kart::lidar::kMaxPointsPerPacket);
  }
  std::unique_ptr<kart::lidar::Vlp16Decoder> decoder;
  std::unique_ptr<kart::lidar::RevolutionBuilder> builder_full;
  std::unique_ptr<kart::lidar::RevolutionBuilder> builder_zero;
  std::vector<kart::lidar::DecodedPoint> points;
  kart::PointCloud cloud;
};

void check_cloud(const kart::PointCloud& cloud) {
  for (const auto& pt : cloud.points) {
    // Invariants: no NaN coordinates, times not after the stamp.
    if (!(pt.x == pt.x) || !(pt.y == pt.y) || !(pt.z == pt.z) || pt.ring > 15) __builtin_trap();
    if (pt.time > 1e-6f) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Harness h;
  // A fresh builder state each input keeps runs reproducible; the decoder's state is only statistics.
  kart::lidar::LidarParams p;
  p.publish_partial_revolutions = (size % 2) == 0;
  p.cut_azimuth_deg = size > 0 ? (data[0] % 36) * 10.0 : 90.0;
  kart::lidar::RevolutionBuilder builder(p);
  builder.keep_decoded_points(size % 3 == 0);

  std::vector<std::uint8_t> padded(kart::lidar::vlp16::kDataPacketBytes);
  std::size_t off = 0;
  std::int64_t host_ns = 0;
  while (off < size) {
    // Two prefix bytes give the datagram length (mod 2048), so one input holds many packets.
    std::size_t len = size - off;
    if (size - off >= 2) {
      len = (static_cast<std::size_t>(data[off]) | (static_cast<std::size_t>(data[off + 1]) << 8)) % 2048;
      off += 2;
      if (len > size - off) len = size - off;
    }
    const std::span<const std::uint8_t> raw(data + off, len);
    off += len;
    host_ns += 1327104;

    kart::lidar::PacketInfo info;
    h.points.clear();
    if (h.decoder->decode_data(raw, info, h.points) && h.points.size() > kart::lidar::kMaxPointsPerPacket)
      __builtin_trap();
    kart::lidar::PositionPacket pos;
    h.decoder->decode_position(raw, pos);
    kart::lidar::RmcFix fix;
    kart::lidar::parse_rmc(std::string_view(reinterpret_cast<const char*>(raw.data()), raw.size()), fix);

    // The same bytes at the exact data-packet size, with valid flags half of the time.
    std::fill(padded.begin(), padded.end(), 0);
    std::copy(raw.begin(), raw.begin() + std::min(raw.size(), padded.size()), padded.begin());
    if (len % 2 == 0) {
      for (int b = 0; b < 12; ++b) {
        padded[static_cast<std::size_t>(b) * 100] = 0xFF;
        padded[static_cast<std::size_t>(b) * 100 + 1] = 0xEE;
        padded[static_cast<std::size_t>(b) * 100 + 3] %= 0x8C;  // azimuth below 35840 (mostly valid)
      }
      padded[1203] %= 0xD6;  // timestamp below 3.6e9 us
    }
    if (builder.add_packet(raw, host_ns, h.cloud)) check_cloud(h.cloud);
    if (builder.add_packet(padded, host_ns, h.cloud)) check_cloud(h.cloud);
    if (h.builder_zero->add_packet(padded, host_ns, h.cloud)) check_cloud(h.cloud);
    if (raw.size() >= 512) h.builder_full->add_packet(raw.subspan(0, 512), host_ns, h.cloud);
  }
  if (builder.flush(h.cloud)) check_cloud(h.cloud);
  return 0;
}
