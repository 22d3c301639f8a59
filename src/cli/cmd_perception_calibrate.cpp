// `kart calibrate lidar`: the LiDAR's roll, pitch and height above the ground from the ground plane, from a
// recording (.pcap or raw VLP-16 payloads) or live from the sensor, with the kart standing or rolling slowly on
// level ground; prints the corrected T_base_lidar line for vehicle.yaml (x, y and yaw stay as configured: the
// ground cannot tell them).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/perception/mount.hpp"
#if KART_HAVE_LIDAR
#include "capture.hpp"
#include "kart/common/clock.hpp"
#endif

namespace {

using kart::cli::UsageError;
namespace kp = kart::perception;
constexpr double kDeg = 57.29577951308232;

struct CalibrateOptions {
  std::string input;
  bool live = false;
  std::string vehicle;
  std::string lidar_config;
  int revolutions = 20;
  double timeout_s = 10.0;
  bool quiet = false;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double spread(const std::vector<double>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

int run(const CalibrateOptions& o) {
  if (o.live == !o.input.empty()) throw UsageError("give a recording (INPUT) or --live, one of the two");
  if (o.revolutions < 1 || o.revolutions > 10000) throw UsageError("--revolutions must be in [1, 10000]");
  if (!(o.timeout_s > 0.0 && o.timeout_s <= 3600.0)) throw UsageError("--timeout must be in (0, 3600] s");
#if KART_HAVE_LIDAR
  // Built-in defaults (those of profiles/kart) unless files are given, as the other offline commands.
  const kart::VehicleParams vehicle = o.vehicle.empty() ? kart::VehicleParams{} : kart::load_vehicle_file(o.vehicle);
  const kart::lidar::LidarParams lidar =
      o.lidar_config.empty() ? kart::lidar::LidarParams{} : kart::lidar::load_lidar_file(o.lidar_config);
  std::vector<kp::MountEstimate> found;
  std::size_t tried = 0;
  std::vector<Eigen::Vector3f> pts;
  auto on_cloud = [&](const kart::PointCloud& cloud) {
    pts.clear();
    for (const auto& q : cloud.points) pts.emplace_back(q.x, q.y, q.z);
    const kp::MountEstimate e = kp::estimate_mount(pts, vehicle.T_base_lidar);
    ++tried;
    if (!o.quiet) {
      if (e.found)
        std::printf("revolution %4zu: %6zu points, height %.3f m, roll %6.2f deg, pitch %6.2f deg, %6zu ground "
                    "points, rms %.3f m\n",
                    tried, cloud.points.size(), e.height_m, e.roll_rad * kDeg, e.pitch_rad * kDeg, e.inliers, e.rms_m);
      else std::printf("revolution %4zu: %6zu points, no ground: %s\n", tried, cloud.points.size(), e.reason.c_str());
    }
    if (e.found) found.push_back(e);
    return tried < static_cast<std::size_t>(o.revolutions);
  };
  std::string source;
  if (!o.live) {
    if (!std::filesystem::exists(o.input)) throw UsageError(o.input + ": no such file");
    source = o.input;
    // A short recording (less than a turn) is measured on what it has.
    kart::cli::for_each_revolution(o.input, lidar, on_cloud, /*with_tail=*/true);
  } else {
    source = "live on " + lidar.udp_address + ":" + std::to_string(lidar.udp_port);
    std::unique_ptr<kart::lidar::UdpReceiver> rx;
    try {
      rx = std::make_unique<kart::lidar::UdpReceiver>(lidar.udp_address, lidar.udp_port, lidar.rcvbuf_bytes);
    } catch (const kart::lidar::SourceError& e) {
      throw UsageError(e.what());
    }
    std::printf("calibrate lidar: listening on %s:%d for up to %.1f s\n", lidar.udp_address.c_str(), lidar.udp_port,
                o.timeout_s);
    std::fflush(stdout);
    kart::lidar::RevolutionBuilder builder{lidar};
    kart::PointCloud cloud;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.timeout_s);
    bool go = true;
    while (go && std::chrono::steady_clock::now() < deadline) {
      auto d = rx->receive(std::chrono::milliseconds(100));
      if (!d || d->size_bytes != d->payload.size()) continue;
      if (builder.add_packet(d->payload, kart::clock::mono_ns(), cloud) && builder.last_info().complete)
        go = on_cloud(cloud);
    }
    if (tried == 0) {
      std::fprintf(stderr, "kart calibrate lidar: no complete revolution %s in %.1f s\n", source.c_str(), o.timeout_s);
      return 3;
    }
  }
  if (tried == 0) throw UsageError(source + ": no complete revolution in the recording");
  std::printf("\n%s: %zu revolution(s), the ground found in %zu\n", source.c_str(), tried, found.size());
  if (found.empty()) {
    std::printf("no ground plane: is the LiDAR within 15 deg of level and 0.15-4 m above open ground?\n");
    return 3;
  }
  std::vector<double> h, roll, pitch;
  for (const auto& e : found) {
    h.push_back(e.height_m);
    roll.push_back(e.roll_rad);
    pitch.push_back(e.pitch_rad);
  }
  const double mh = median(h), mr = median(roll), mp = median(pitch);
  std::printf("ground: the LiDAR %.3f m above it, roll %.2f deg, pitch %.2f deg (+ = nose down); median of %zu, "
              "spread %.3f m, %.2f deg, %.2f deg\n",
              mh, mr * kDeg, mp * kDeg, found.size(), spread(h), spread(roll) * kDeg, spread(pitch) * kDeg);
  const Eigen::Isometry3d& conf = vehicle.T_base_lidar;
  const Eigen::Vector3d rpy = kp::roll_pitch_yaw(conf.linear());
  std::printf("configured: height %.3f m, roll %.2f deg, pitch %.2f deg: off by %+.3f m, %+.2f deg, %+.2f deg\n",
              conf.translation().z(), rpy.x() * kDeg, rpy.y() * kDeg, mh - conf.translation().z(),
              (mr - rpy.x()) * kDeg, (mp - rpy.y()) * kDeg);
  const Eigen::Isometry3d corrected = Eigen::Translation3d(conf.translation().x(), conf.translation().y(), mh) *
                                      Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(mp, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(mr, Eigen::Vector3d::UnitX());
  std::printf("vehicle.yaml (x, y and yaw as configured):\n  %s\n", kp::format_T_base_lidar(corrected).c_str());
  return 0;
#else
  throw UsageError("kart calibrate lidar needs the lidar module: this kart was built without it");
#endif
}

KART_REGISTER_COMMAND(kart::cli::CommandSpec{
    "calibrate", "measure the LiDAR's mount (roll, pitch, height) from the ground it sees",
    [](CLI::App& sub) -> kart::cli::Runner {
      auto o = std::make_shared<CalibrateOptions>();
      sub.require_subcommand(1);
      CLI::App* l = sub.add_subcommand("lidar", "roll, pitch and height above the ground from the ground plane; "
                                                "prints the corrected T_base_lidar line");
      l->add_option("input", o->input, "a recording: .pcap or raw VLP-16 payloads");
      l->add_flag("--live", o->live, "read the sensor (lidar.yaml's address and port) instead");
      l->add_option("--vehicle", o->vehicle, "vehicle file with the configured T_base_lidar (default: built in)");
      l->add_option("--lidar-config", o->lidar_config, "lidar file: port, address, cut (default: built in)");
      l->add_option("--revolutions", o->revolutions, "revolutions to measure")->capture_default_str();
      l->add_option("--timeout", o->timeout_s, "--live: give up after this many seconds")->capture_default_str();
      l->add_flag("--quiet", o->quiet, "no line per revolution");
      return [o] { return run(*o); };
    }});

}  // namespace
