// `kart sim`: the simulator participant. It plays the VLP-16 (real 1206-byte packets over UDP to the driver) and
// the kart (real CAN frames over the UDP CAN backend), drives laps of a track, and writes a report and a picture.
// On DDS it only does what an operator would: it reads the vehicle state and arms the kart (a re-arm request)
// when it stands latched at a standstill.
#include "sim.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

#include "framework/convert.hpp"
#include "framework/topics.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "kart/drive/supervisor.hpp"
#include "kart/lidar/params.hpp"
#include "kart/sim/pcap_writer.hpp"
#include "kart/sim/plot.hpp"
#include "kart/sim/track_generator.hpp"
#include "kart/sim/track_loaders.hpp"
#include "kart/sim/world.hpp"
#include "sim_session.hpp"

namespace kart::simulation {
namespace {
constexpr const char* kLog = "sim";

struct SimConfig {
  SessionParams session;
  std::string cone_shape = "auto";
  bool auto_arm = true;
  sim::TrackGeneratorParams generator = sim::track_family_defaults(sim::TrackFamily::kart);
  sim::TrackGeneratorParams generator_fs = sim::track_family_defaults(sim::TrackFamily::formula_student);
  sim::TrackLoadOptions track;
  double hill_at_m = std::numeric_limits<double>::quiet_NaN();  // the hill's arc length along the track, if given
  sim::ObstacleSpec obstacle;
};

SimConfig load_sim_config(const std::string& path, const std::vector<std::string>& sets) {
  config::Reader root = config::Reader::from_file(path, sets);
  config::Reader r = root.section("sim");
  SimConfig c;
  auto& s = c.session;
  r.get("lockstep_latency_s", s.lockstep_latency_s);
  r.get("lockstep_wait_s", s.lockstep_wait_s);
  r.get("startup_wait_s", s.startup_wait_s);
  r.get("feedback_period_s", s.feedback_period_s);
  r.get("step_s", s.step_s);
  r.get("max_sim_time_s", s.max_sim_time_s);
  r.get("standstill_end_s", s.standstill_end_s);
  r.get("open_track_end_margin_m", s.open_track_end_margin_m);
  r.get("cone_shape", c.cone_shape);
  r.get("auto_arm", c.auto_arm);
  if (c.cone_shape != "auto" && c.cone_shape != "kart" && c.cone_shape != "fs")
    r.fail("cone_shape", "must be auto, kart or fs");
  if (r.has("lidar")) {
    auto l = r.child("lidar");
    s.lidar = sim::load_lidar_sim_params(l);
  }
  if (r.has("model")) {
    auto m = r.child("model");
    s.model = sim::load_kart_model_params(m);
  }
  if (r.has("ground")) {
    auto g = r.child("ground");
    s.ground = sim::load_ground(g, c.hill_at_m);
  }
  sim::load_obstacle(r, c.obstacle);
  if (r.has("lap")) {
    auto l = r.child("lap");
    l.get("off_track_tolerance_m", s.lap.off_track_tolerance_m);
    l.get("lap_fraction", s.lap.lap_fraction);
    l.finish();
  }
  if (r.has("generator")) {
    auto g = r.child("generator");
    c.generator = sim::load_track_generator_params(g, c.generator);
  }
  if (r.has("generator_fs")) {
    auto g = r.child("generator_fs");
    c.generator_fs = sim::load_track_generator_params(g, c.generator_fs);
  }
  if (r.has("track")) {
    auto t = r.child("track");
    t.get("max_cone_gap_m", c.track.max_cone_gap_m);
    t.get("scale", c.track.scale);
    t.get("cone_spacing_m", c.track.cone_spacing_m);
    t.finish();
    c.track.validate();
  }
  sim::load_world_params(r, s.world);
  r.finish();
  root.finish();
  config::require_that(s.step_s > 0 && s.step_s <= 0.02, path, "sim.step_s", "must be in (0, 0.02] s");
  config::require_that(s.standstill_end_s >= 0, path, "sim.standstill_end_s", "must be >= 0 s (0: never end)");
  config::require_that(s.lockstep_latency_s >= 0 && s.lockstep_latency_s < 0.5, path, "sim.lockstep_latency_s",
                       "must be in [0, 0.5) s");
  return c;
}

sim::Track load_track(const std::string& spec, const SimConfig& c, bool& kart_cones) {
  if (spec.empty()) {
    kart_cones = true;
    return sim::builtin_track();
  }
  for (const bool fs : {false, true}) {
    const std::string prefix = fs ? "generated-fs:" : "generated:";
    if (spec.rfind(prefix, 0) != 0) continue;
    kart_cones = !fs;  // the Formula Student family has the rules' small cones
    const std::string digits = spec.substr(prefix.size());
    std::uint64_t seed = 0;
    std::size_t used = 0;
    try {
      seed = std::stoull(digits, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (digits.empty() || used != digits.size() || digits[0] == '-' || digits[0] == '+')
      throw dds::OptionsError("--track " + prefix + "SEED needs a whole number, got '" + spec + "'");
    sim::Track t = sim::generate_track(fs ? c.generator_fs : c.generator, seed);
    t.name = spec;
    return t;
  }
  kart_cones = false;  // the shared layouts are Formula Student tracks with small cones
  sim::Track t = sim::load_track_file(spec, c.track);
  if (t.name.empty()) t.name = std::filesystem::path(spec).filename().string();
  return t;
}

class UdpSender {
 public:
  explicit UdpSender(const std::string& host_port) {
    const auto colon = host_port.rfind(':');
    if (colon == std::string::npos) throw dds::OptionsError("--lidar-to needs HOST:PORT, got '" + host_port + "'");
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(std::stoi(host_port.substr(colon + 1))));
    if (::inet_pton(AF_INET, host_port.substr(0, colon).c_str(), &to_.sin_addr) != 1)
      throw dds::OptionsError("--lidar-to: '" + host_port.substr(0, colon) + "' is not an IPv4 address");
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("cannot open a UDP socket");
    int buf = 4 * 1024 * 1024;
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &buf, sizeof buf);
  }
  ~UdpSender() { ::close(fd_); }
  void send(const std::uint8_t* data, std::size_t size) {
    if (::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_) < 0) ++errors_;
    else ++sent_;
  }
  std::uint64_t sent() const { return sent_; }
  std::uint64_t errors() const { return errors_; }

 private:
  int fd_ = -1;
  sockaddr_in to_{};
  std::uint64_t sent_ = 0, errors_ = 0;
};

// The hill and the obstacle given by their distance along the track: placed on its centreline.
void place_on_track(const sim::Track& track, SimConfig& cfg) {
  auto& s = cfg.session;
  if (std::isfinite(cfg.hill_at_m)) {
    const Pose2 p = track.pose_at(cfg.hill_at_m);
    s.ground.hill_x_m = p.x_m;
    s.ground.hill_y_m = p.y_m;
  }
  if (s.ground.hill_height_m != 0.0)
    KART_LOG_INFO(kLog, "ground: a %s %.2f m %s, %.0f m across, centred at (%.1f, %.1f)",
                  s.ground.hill_height_m > 0 ? "crest" : "dip", std::abs(s.ground.hill_height_m),
                  s.ground.hill_height_m > 0 ? "high" : "deep", s.ground.hill_diameter_m, s.ground.hill_x_m,
                  s.ground.hill_y_m);
  const auto& ob = cfg.obstacle;
  if (ob.none()) return;
  const sim::BoxShape box = sim::place_obstacle(track, ob);
  s.obstacles.push_back(box);
  KART_LOG_INFO(kLog, "obstacle: a %.2f m box, %.2f m high, at (%.2f, %.2f): %.0f m along the track, %.2f m %s",
                ob.size_m, ob.height_m, box.x_m, box.y_m, ob.at_m, std::abs(ob.offset_m),
                ob.offset_m >= 0 ? "left of the centreline" : "right of the centreline");
}

}  // namespace

int run(const Options& o, const dds::StopToken& stop) {
  const std::string dir = dds::profiles_dir() + "/kart/";
  // The simulator is the real kart: it uses the plant's parameters (grip, lags, delay, mount, CAN protocol); the
  // stack's vehicle file is only the default for them.
  const std::string vehicle_file = o.vehicle.empty() ? dir + "vehicle.yaml" : o.vehicle;
  const VehicleParams vehicle = load_vehicle_file(o.plant.empty() ? vehicle_file : o.plant, o.plant_sets);
  if (!o.plant.empty()) KART_LOG_INFO(kLog, "plant: %s (the stack's vehicle file is not used)", o.plant.c_str());
  SimConfig cfg = load_sim_config(o.config.empty() ? dir + "sim.yaml" : o.config, o.sets);
  const lidar::LidarParams lidar_params =
      lidar::load_lidar_file(o.lidar_config.empty() ? dir + "lidar.yaml" : o.lidar_config);
  cfg.session.lockstep = o.lockstep;
  cfg.session.laps = o.laps;
  cfg.session.timeout_wall_s = o.timeout_s;
  if (o.max_sim_time_s > 0) cfg.session.max_sim_time_s = o.max_sim_time_s;
  if (o.no_auto_arm) cfg.auto_arm = false;
  if (o.standstill_end_s >= 0) cfg.session.standstill_end_s = o.standstill_end_s;
  cfg.session.trace_path = o.trace;

  bool kart_cones = true;
  const sim::Track track = load_track(o.track, cfg, kart_cones);
  cfg.session.use_tall_cones = cfg.cone_shape == "auto" ? kart_cones : cfg.cone_shape == "kart";
  // The kart must fit everywhere it is meant to drive; the closed end of an open track (a dead end) is exempt.
  double narrowest_m = 1e9;
  for (const auto& c : track.centreline) {
    if (!track.has_lap && c.s_m > track.length_m - 6.0) continue;
    narrowest_m = std::min(narrowest_m, c.width_left_m + c.width_right_m);
  }
  if (narrowest_m < vehicle.width_m + 0.4) {
    char msg[256];
    std::snprintf(msg, sizeof msg, "track '%s' is %.2f m wide at its narrowest: a kart %.2f m wide does not fit",
                  track.name.c_str(), narrowest_m, vehicle.width_m);
    throw dds::OptionsError(msg);
  }
  place_on_track(track, cfg);
  KART_LOG_INFO(kLog, "track %s: %.1f m, %s, %zu cones, width %.2f..%.2f m; %s, %d lap(s), mode %s",
                track.name.c_str(), track.length_m, track.has_lap ? "closed" : "open (no lap)", track.cones.size(),
                track.min_width_m(), track.max_width_m(), o.lockstep ? "lockstep" : "real time", o.laps, o.mode.c_str());

  // CAN: the simulator end of the UDP backend; it answers whoever sent the last command (the driver).
  const std::string can_uri = "udp://127.0.0.1:0?listen=" + o.can_bind;
  auto bus = can::open_bus(can_uri);
  config::Reader can_root = config::Reader::from_file(o.can_config.empty() ? dir + "can.yaml" : o.can_config);
  config::Reader can_reader = can_root.section("can");
  const drive::DriveParams can_params = drive::load_drive_params(can_reader);
  can_root.finish();
  const std::string dbc = can_params.dbc[0] == '/' ? can_params.dbc : dds::profiles_dir() + "/" + can_params.dbc;
  auto codec = can::make_codec(vehicle, dbc);

  UdpSender udp(o.lidar_to);
  std::unique_ptr<sim::PcapWriter> pcap;
  if (!o.pcap.empty()) pcap = std::make_unique<sim::PcapWriter>(o.pcap);
  auto packets = [&](const std::uint8_t* data, std::size_t size, double stamp_s) {
    udp.send(data, size);
    if (pcap) pcap->write_udp(std::span<const std::uint8_t>(data, size), stamp_s);
  };

  // The operator's part on DDS: arm the kart when it stands latched.
  dds::Participant participant(o.dds, "kart_sim");
  auto request_writer = participant.make_writer(dds::kDriverRequestTopic);
  std::atomic<std::int64_t> last_rearm_ns{0};
  auto state_reader = participant.make_reader(
      dds::kVehicleStateTopic, [&](const kart_msgs::msg::VehicleState& m, const eprosima::fastdds::dds::SampleInfo&) {
        if (!cfg.auto_arm) return;
        drive::VehicleStatus status;
        const char* reason = "";
        if (!dds::from_msg(m, status, &reason)) {
          KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "vehicle state ignored: %s", reason);
          return;
        }
        namespace C = kart_msgs::msg::VehicleState_Constants;
        if (status.stop_state != C::STOP_LATCHED || std::abs(status.speed_mps) > 0.05) return;
        const std::int64_t now = clock::mono_ns();
        if (now - last_rearm_ns.load() < 300'000'000LL) return;  // one request per 0.3 s while it stays latched
        last_rearm_ns.store(now);
        kart_msgs::msg::DriverRequest req;
        dds::to_msg(drive::Request{drive::RequestKind::rearm, status.trip_count, "kart_sim",
                                   "simulated operator: the kart stands latched"},
                    clock::wall_ns(), req);
        request_writer.write(req);
      });

  Session session(cfg.session, vehicle, track, lidar_params.cut_azimuth_deg, std::move(bus), std::move(codec), packets);
  sim::RunReport report = session.run([&stop] { return stop.requested(); },
                                      [](const std::string& line) { std::printf("%s\n", line.c_str()); std::fflush(stdout); });
  report.track = track.name;
  report.mode = o.mode;
  if (pcap) pcap->flush();

  if (!o.report.empty()) sim::write_report_json(report, o.report);
  if (!o.plot.empty()) {
    sim::PlotOptions po;
    po.title = track.name + " - " + o.mode + " mode, " + (o.lockstep ? "lockstep" : "real time");
    po.limit_lap_s = report.centreline_limit_lap_s;
    po.limit_flying_lap_s = report.centreline_limit_flying_lap_s;
    for (const auto& b : cfg.session.obstacles) po.obstacles.push_back({b.x_m, b.y_m, b.half_width_m});
    po.obstacle_hit = report.obstacle_hits > 0;
    sim::write_lap_plot(track, session.summary(), o.plot, po);
  }
  std::printf("result: %s\n", report.result.c_str());
  std::printf("laps: %d of %d", report.laps_completed, o.laps);
  for (double t : report.lap_times_s) std::printf(" %.2fs", t);
  std::printf("\navg speed %.2f m/s, distance %.1f m, cone hits %d, off track %s, cross-track rms %.2f m (max %.2f m)",
              report.avg_speed_mps, report.distance_m, report.cone_hits, report.off_track ? "yes" : "no",
              report.cross_track_rms_m, report.cross_track_max_m);
  if (!cfg.session.obstacles.empty()) std::printf(", obstacle hits %d", report.obstacle_hits);
  std::printf("\n");
  std::printf("track %.1f m, %.1f-%.1f m wide, cones %.1f m apart; centreline limit %.2f s from standstill, %.2f s "
              "flying",
              report.track_length_m, report.track_width_min_m, report.track_width_max_m, report.cone_spacing_m,
              report.centreline_limit_lap_s, report.centreline_limit_flying_lap_s);
  for (std::size_t i = 0; i < report.limit_fractions.size(); ++i)
    std::printf("%s %.0f%%", i ? "," : "; laps at", 100.0 * report.limit_fractions[i]);
  std::printf("\n");
  std::printf("latency sensor->command p50 %.2f ms, p99 %.2f ms over %zu frames; %lld frames, %lld dropped; "
              "sim %.1f s in %.1f s wall\n",
              report.latency.p50_ms, report.latency.p99_ms, report.latency.samples, report.frames,
              report.frames_dropped, report.sim_time_s, report.wall_time_s);
  std::fflush(stdout);
  (void)state_reader;
  const sim::RunExit code = sim::run_exit(report);
  if (code != sim::RunExit::ok)
    std::fprintf(stderr, "kart sim: exit %d (%s%s%s)\n", static_cast<int>(code), report.result.c_str(),
                 report.off_track ? ", off track" : "", report.cone_hits > 0 ? ", cone hits" : "");
  return static_cast<int>(code);
}

}  // namespace kart::simulation
