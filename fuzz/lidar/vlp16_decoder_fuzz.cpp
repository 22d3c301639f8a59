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
    points.reserve(kart::lidar::kMaxPointsPerPacket);
  }
  std::unique_ptr<kart::lidar::Vlp16Decoder> decoder;  // its state is only statistics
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
  // Every builder starts afresh with each input, so that an input found by the fuzzer reproduces on its own.
  kart::lidar::LidarParams p;
  p.publish_partial_revolutions = (size % 2) == 0;
  p.cut_azimuth_deg = size > 0 ? (data[0] % 36) * 10.0 : 90.0;
  kart::lidar::RevolutionBuilder builder(p);
  builder.keep_decoded_points(size % 3 == 0);
  kart::lidar::LidarParams zero;
  zero.cut_azimuth_deg = 0.0;
  zero.publish_partial_revolutions = false;
  zero.min_range_m = 0.0;
  kart::lidar::RevolutionBuilder builder_zero(zero);
  kart::lidar::RevolutionBuilder builder_full{kart::lidar::LidarParams{}};

  std::vector<std::uint8_t> padded(kart::lidar::vlp16::kDataPacketBytes);
  std::size_t off = 0;
  std::int64_t host_ns = 0;
  while (off < size) {
    // Two prefix bytes: the low 11 bits give the datagram length (mod 2048), so one input holds many packets;
    // the top 5 bits repeat the padded packet up to 31 more times, its timestamp stepped by up to 63 ms each
    // time, so that long streams (a stalled head, a slow clock) fit in a short input.
    std::size_t len = size - off;
    std::size_t repeats = 0;
    if (size - off >= 2) {
      const std::size_t prefix = static_cast<std::size_t>(data[off]) | (static_cast<std::size_t>(data[off + 1]) << 8);
      len = prefix % 2048;
      repeats = prefix >> 11;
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
    const std::uint32_t step_us = (static_cast<std::uint32_t>(padded[1202]) & 0x3F) * 1000u + 1327u;
    for (std::size_t r = 0; r <= repeats; ++r) {
      if (builder.add_packet(padded, host_ns, h.cloud)) check_cloud(h.cloud);
      if (builder_zero.add_packet(padded, host_ns, h.cloud)) check_cloud(h.cloud);
      std::uint32_t ts = static_cast<std::uint32_t>(padded[1200]) | (static_cast<std::uint32_t>(padded[1201]) << 8) |
                         (static_cast<std::uint32_t>(padded[1202]) << 16) |
                         (static_cast<std::uint32_t>(padded[1203]) << 24);
      ts = (ts + step_us) % 3'600'000'000u;
      for (int b = 0; b < 4; ++b) padded[1200 + static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(ts >> (8 * b));
      host_ns += 1327104;
    }
    if (raw.size() >= 512 && builder_full.add_packet(raw.subspan(0, 512), host_ns, h.cloud)) check_cloud(h.cloud);
  }
  if (builder.flush(h.cloud)) check_cloud(h.cloud);
  if (builder_zero.flush(h.cloud)) check_cloud(h.cloud);
  return 0;
}
