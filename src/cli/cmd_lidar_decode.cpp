// `kart decode INPUT --output OUT.csv|OUT.pcd [--per-revolution DIR]`: offline decoding of a VLP-16 pcap or raw
// payload file into points, one revolution after another (the same RevolutionBuilder the driver uses).
//
// CSV columns (stable; docs/decode-csv.md), one row per point, header line first:
//   revolution   revolution number (the cloud's seq), from 0
//   x,y,z        metres, lidar frame (x forward, y left, z up)
//   intensity    calibrated reflectivity 0..255
//   ring         laser by elevation, 0 = lowest (-15 deg) .. 15 = highest (+15 deg)
//   azimuth_deg  interpolated firing azimuth [0, 360), Velodyne convention: clockwise from above, 0 = +x
//   time_s       firing time relative to the revolution's stamp (<= 0)
//   return       strongest, last, or both (dual return: last and strongest identical, emitted once)
// PCD (binary): fields x y z intensity ring time, all revolutions in one file.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "kart/lidar/params.hpp"
#include "kart/lidar/revolution.hpp"
#include "kart/lidar/sources.hpp"

namespace {

using kart::lidar::DecodedPoint;

enum class Format { csv, pcd };

Format format_of(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".csv") return Format::csv;
  if (ext == ".pcd") return Format::pcd;
  throw kart::cli::UsageError("--output " + path + ": the extension must be .csv or .pcd");
}

// Writes one revolution after another into a CSV or a binary PCD. PCD needs the point count in its header, so
// the binary body goes to a side file that is appended after the header at close().
class CloudWriter {
 public:
  CloudWriter(const std::string& path, Format format) : path_(path), format_(format) {
    body_path_ = format == Format::pcd ? path + ".body.tmp" : path;
    file_ = std::fopen(body_path_.c_str(), "wb");
    if (!file_) throw kart::cli::UsageError(path + ": cannot write");
    if (format == Format::csv) std::fputs("revolution,x,y,z,intensity,ring,azimuth_deg,time_s,return\n", file_);
  }
  ~CloudWriter() {
    if (file_) std::fclose(file_);
  }
  void write(const kart::PointCloud& cloud, const std::vector<DecodedPoint>& decoded) {
    for (std::size_t i = 0; i < cloud.points.size(); ++i) {
      const kart::PointXYZIRT& p = cloud.points[i];
      if (format_ == Format::csv) {
        const DecodedPoint& d = decoded[i];
        std::fprintf(file_, "%u,%.4f,%.4f,%.4f,%.0f,%u,%.3f,%.7f,%s\n", cloud.seq, p.x, p.y, p.z, p.intensity,
                     static_cast<unsigned>(p.ring), d.azimuth_deg, p.time,
                     kart::lidar::return_type_name(d.return_type).data());
      } else {
        unsigned char rec[22];
        std::memcpy(rec + 0, &p.x, 4);
        std::memcpy(rec + 4, &p.y, 4);
        std::memcpy(rec + 8, &p.z, 4);
        std::memcpy(rec + 12, &p.intensity, 4);
        std::memcpy(rec + 16, &p.ring, 2);
        std::memcpy(rec + 18, &p.time, 4);
        std::fwrite(rec, 1, sizeof rec, file_);
      }
    }
    points_ += cloud.points.size();
  }
  void close() {
    const bool ok = std::ferror(file_) == 0;
    std::fclose(file_);
    file_ = nullptr;
    if (!ok) throw kart::cli::UsageError(path_ + ": write failed");
    if (format_ != Format::pcd) return;
    std::FILE* out = std::fopen(path_.c_str(), "wb");
    if (!out) throw kart::cli::UsageError(path_ + ": cannot write");
    std::fprintf(out,
                 "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity ring time\n"
                 "SIZE 4 4 4 4 2 4\nTYPE F F F F U F\nCOUNT 1 1 1 1 1 1\nWIDTH %zu\nHEIGHT 1\n"
                 "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %zu\nDATA binary\n",
                 points_, points_);
    std::FILE* body = std::fopen(body_path_.c_str(), "rb");
    if (!body) {
      std::fclose(out);
      throw kart::cli::UsageError(body_path_ + ": cannot read back");
    }
    std::vector<char> chunk(1 << 16);
    std::size_t n = 0;
    while ((n = std::fread(chunk.data(), 1, chunk.size(), body)) > 0) std::fwrite(chunk.data(), 1, n, out);
    std::fclose(body);
    const bool out_ok = std::ferror(out) == 0;
    std::fclose(out);
    std::filesystem::remove(body_path_);
    if (!out_ok) throw kart::cli::UsageError(path_ + ": write failed");
  }

 private:
  std::string path_;
  std::string body_path_;
  Format format_;
  std::FILE* file_ = nullptr;
  std::size_t points_ = 0;
};

struct DecodeOptions {
  std::string input;
  std::string output;
  std::string per_revolution_dir;
  std::string config_path;
  double cut_azimuth_deg = -1.0;
  bool complete_only = false;
};

int run_decode(const DecodeOptions& o) {
  kart::lidar::LidarParams params;
  if (!o.config_path.empty()) params = kart::lidar::load_lidar_file(o.config_path);
  if (o.cut_azimuth_deg >= 0.0) params.cut_azimuth_deg = o.cut_azimuth_deg;
  params.publish_partial_revolutions = !o.complete_only;
  params.validate();
  const Format format = format_of(o.output);
  if (!std::filesystem::exists(o.input)) throw kart::cli::UsageError(o.input + ": no such file");

  kart::lidar::RevolutionBuilder builder(params);
  builder.keep_decoded_points(true);
  CloudWriter writer(o.output, format);
  if (!o.per_revolution_dir.empty()) std::filesystem::create_directories(o.per_revolution_dir);

  std::uint64_t complete = 0;
  std::uint64_t partial = 0;
  std::uint64_t points = 0;
  kart::PointCloud cloud;
  auto emit = [&] {
    writer.write(cloud, builder.decoded_points());
    points += cloud.points.size();
    (builder.last_info().complete ? complete : partial) += 1;
    if (!o.per_revolution_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "rev_%06u%s", cloud.seq, format == Format::csv ? ".csv" : ".pcd");
      CloudWriter one((std::filesystem::path(o.per_revolution_dir) / name).string(), format);
      one.write(cloud, builder.decoded_points());
      one.close();
    }
  };

  const bool pcap = kart::lidar::is_pcap_file(o.input);
  std::unique_ptr<kart::lidar::PcapReader> pcap_reader;
  std::unique_ptr<kart::lidar::RawPayloadReader> raw_reader;
  kart::lidar::ReplayPacer pacer(kart::lidar::ReplayPacer::Speed::as_fast_as_possible);
  auto sink = [&](const kart::lidar::Datagram& d) {
    if (d.size_bytes != d.payload.size()) {  // cut by the capture's snap length: judge it by its real size
      builder.count_bad(d.size_bytes > kart::lidar::vlp16::kDataPacketBytes ? kart::lidar::BadPacket::oversize
                                                                             : kart::lidar::BadPacket::truncated,
                        d.size_bytes);
      return;
    }
    if (builder.add_packet(d.payload, d.host_receive_ns, cloud)) emit();
  };
  std::uint64_t payloads = 0;
  if (pcap) {
    try {
      pcap_reader = std::make_unique<kart::lidar::PcapReader>(o.input);
    } catch (const kart::lidar::SourceError& e) {
      throw kart::cli::UsageError(e.what());
    }
    payloads = kart::lidar::replay(*pcap_reader, pacer, sink);
  } else {
    raw_reader = std::make_unique<kart::lidar::RawPayloadReader>(o.input);
    std::uint64_t n = 0;
    // Raw payloads have no capture time: stamp them on a synthetic host clock at the sensor's packet period.
    while (auto d = raw_reader->next()) {
      const std::int64_t host_ns = static_cast<std::int64_t>(n++) * 1327104;
      if (builder.add_packet(d->payload, host_ns, cloud)) emit();
    }
    payloads = n;
  }
  if (!o.complete_only && builder.flush(cloud)) emit();
  writer.close();

  const kart::lidar::DecodeStats& s = builder.stats();
  const kart::lidar::RevolutionStats& r = builder.revolution_stats();
  std::printf("input: %s (%s), %llu payloads\n", o.input.c_str(), pcap ? "pcap" : "raw payloads",
              static_cast<unsigned long long>(payloads));
  if (pcap_reader) {
    const auto& ps = pcap_reader->stats();
    std::printf("pcap: %llu records, %llu other traffic, %llu malformed, %llu snapped, %llu truncated records%s%s\n",
                static_cast<unsigned long long>(ps.records), static_cast<unsigned long long>(ps.other_traffic),
                static_cast<unsigned long long>(ps.malformed), static_cast<unsigned long long>(ps.snapped),
                static_cast<unsigned long long>(ps.truncated_records),
                pcap_reader->end_error().empty() ? "" : ": ", pcap_reader->end_error().c_str());
  }
  if (raw_reader && raw_reader->truncated() > 0)
    std::printf("raw: trailing partial payload of %zu bytes ignored\n", raw_reader->truncated_bytes());
  std::printf("packets: %llu data, %llu position, %llu bad", static_cast<unsigned long long>(s.data_packets),
              static_cast<unsigned long long>(s.position_packets), static_cast<unsigned long long>(s.bad_total()));
  for (std::size_t i = 0; i < kart::lidar::kBadPacketReasons; ++i) {
    if (s.bad[i] > 0)
      std::printf(" %s=%llu", kart::lidar::bad_packet_name(static_cast<kart::lidar::BadPacket>(i)).data(),
                  static_cast<unsigned long long>(s.bad[i]));
  }
  std::printf("; %llu reordered/duplicated\n", static_cast<unsigned long long>(r.out_of_order));
  if (s.product_byte_seen)
    std::printf("product byte: 0x%02x (%llu packets differ from the VLP-16's 0x22; decoded as %s)\n",
                s.last_product_byte, static_cast<unsigned long long>(s.product_mismatch), params.model.c_str());
  std::printf("revolutions: %llu (%llu complete, %llu partial), cut at %.2f deg\n",
              static_cast<unsigned long long>(complete + partial), static_cast<unsigned long long>(complete),
              static_cast<unsigned long long>(partial), params.cut_azimuth_deg);
  std::printf("points: %llu (%llu no return, %llu out of [%.2f, %.2f] m, %llu dual pairs merged)\n",
              static_cast<unsigned long long>(points), static_cast<unsigned long long>(s.no_return),
              static_cast<unsigned long long>(s.out_of_range), params.min_range_m, params.max_range_m,
              static_cast<unsigned long long>(s.dual_identical));
  std::printf("wrote: %s\n", o.output.c_str());
  return 0;
}

}  // namespace

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "decode", "decode a VLP-16 pcap or raw payload file to CSV or PCD", [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<DecodeOptions>();
      sub.add_option("input", o->input, "pcap/pcapng capture (detected by its magic) or raw 1206-byte payloads")
          ->required();
      sub.add_option("--output,-o", o->output, "OUT.csv or OUT.pcd")->required();
      sub.add_option("--per-revolution", o->per_revolution_dir, "also write one file per revolution into DIR");
      sub.add_option("--config", o->config_path, "lidar parameters (a YAML file with a `lidar:` map)");
      sub.add_option("--cut-azimuth-deg", o->cut_azimuth_deg, "revolution cut azimuth, overrides the config")
          ->check(CLI::Range(0.0, 359.99));
      sub.add_flag("--complete-only", o->complete_only, "write only full revolutions (drop the partial first/last)");
      return [o] { return run_decode(*o); };
    }});
