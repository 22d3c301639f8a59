// `kart driver`: the driver participant, with two halves in one process, each optional.
//  LiDAR side: VLP-16 packets from UDP (or a pcap replay) -> revolutions -> rt/kart/lidar/points (frame `lidar`;
//    the extrinsic T_base_lidar is not applied here: it lives in the vehicle config that perception reads, so the
//    published cloud is what the sensor measured and a recorded cloud stays valid when the mount is re-measured).
//  Kart side: rt/kart/cmd, rt/kart/planning/path and rt/kart/driver/request -> drive::Supervisor -> setpoints on
//    CAN at a fixed rate (and at once when a command arrives); CAN feedback -> rt/kart/vehicle/state.
// The rules (the watchdog, the checks on a command's source, the brake of a commanded stop, the steering along the
// last path in a stop, the re-arm) are the supervisor's (kart/drive/supervisor.hpp, unit tested there); this file
// is the poll loop that feeds it and the conversions from and to the messages. Every rejection (of a packet or of
// a command) is counted by reason and reported every 5 s and at exit.
#include "driver.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <functional>
#include <mutex>
#include <system_error>
#include <thread>

#include "framework/convert.hpp"
#include "framework/topics.hpp"
#include "kart/can/bus.hpp"
#include "kart/can/codec.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/drive/supervisor.hpp"
#include "kart/lidar/params.hpp"
#include "kart/lidar/revolution.hpp"
#include "kart/lidar/sources.hpp"
#include "latency.hpp"

namespace kart::driver_participant {
namespace {
using eprosima::fastrtps::rtps::SampleIdentity;
constexpr const char* kLog = "driver";

void split_host_port(const std::string& s, std::string& host, int& port) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos) throw dds::OptionsError("expected ADDRESS:PORT, got '" + s + "'");
  host = s.substr(0, colon);
  try {
    port = std::stoi(s.substr(colon + 1));
  } catch (const std::exception&) {
    throw dds::OptionsError("bad port in '" + s + "'");
  }
  if (port <= 0 || port > 65535) throw dds::OptionsError("port out of range in '" + s + "'");
}

// --- LiDAR side ------------------------------------------------------------------------------------------

class LidarSide {
 public:
  LidarSide(const lidar::LidarParams& params, dds::Participant& participant, LatencyTracker& latency)
      : receiver_(params.udp_address, params.udp_port, params.rcvbuf_bytes),
        builder_(params),
        latency_(latency) {
    writer_ = participant.make_writer(dds::kPointsTopic);
    KART_LOG_INFO(kLog, "LiDAR: %s on %s:%d (receive buffer %d of %d bytes), cut at %.1f deg, range %.2f..%.1f m",
                  params.model.c_str(), params.udp_address.c_str(), receiver_.port(), receiver_.rcvbuf_granted_bytes(),
                  receiver_.rcvbuf_requested_bytes(), params.cut_azimuth_deg, params.min_range_m, params.max_range_m);
  }
  eprosima::fastrtps::rtps::GUID_t writer_guid() const { return writer_.guid(); }
  /// The sequence number of the newest cloud written (or being written): no command can derive from a later one.
  std::int64_t newest_cloud_seq() const { return newest_seq_.load(std::memory_order_acquire); }

  void run(const dds::StopToken& stop) {
    while (!stop.requested()) {
      auto d = receiver_.receive(std::chrono::milliseconds(100));
      // Every datagram goes to the builder: it counts and drops what is not a VLP-16 packet. The sensor sends its
      // position packets to their own port, so one the size of a position packet here is garbage (it could move
      // the UTC anchor of every stamp): counted as the wrong size, not parsed.
      if (d && d->size_bytes == lidar::vlp16::kPositionPacketBytes)
        builder_.count_bad(lidar::BadPacket::wrong_size, d->size_bytes);
      else if (d && builder_.add_packet(d->payload, d->host_receive_ns, cloud_))
        publish();
      // Reported on a timer, not per cloud: a sensor gone silent or drowned in garbage is what this line is for.
      const std::int64_t now = clock::mono_ns();
      if (now - last_report_ns_ > 5'000'000'000LL) {
        last_report_ns_ = now;
        log_stats("running");
      }
    }
    log_stats("stopping");
  }

 private:
  void publish() {
    dds::to_msg(cloud_, msg_);
    // A writer numbers its samples 1, 2, 3...: the next one is known before the write, so a command derived from
    // it (perception and planner may answer before this thread runs again) is never taken for one from the future.
    newest_seq_.store(newest_seq_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    eprosima::fastrtps::rtps::SampleIdentity id;
    if (!writer_.write_get_identity(msg_, id)) {
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "point cloud write failed");
      return;
    }
    newest_seq_.store(std::max<std::int64_t>(newest_seq_.load(std::memory_order_relaxed),
                                             static_cast<std::int64_t>(id.sequence_number().to64long())),
                      std::memory_order_release);
    latency_.on_cloud(static_cast<std::uint32_t>(id.sequence_number().to64long()), cloud_.stamp_ns);
    ++published_;
  }
  void log_stats(const char* what) {
    const auto& s = builder_.stats();
    const auto& r = builder_.revolution_stats();
    const auto bad = [&](lidar::BadPacket b) { return static_cast<unsigned long long>(s.bad_count(b)); };
    KART_LOG_INFO(kLog, "LiDAR %s: %llu clouds published (last %zu points, %llu partial dropped); packets %llu ok, "
                  "%llu bad (truncated %llu, oversize %llu, wrong size %llu, bad flag %llu, bad azimuth %llu, "
                  "bad timestamp %llu), %llu out of order, %llu clock jumps, %llu position; UDP %llu datagrams, "
                  "%llu errors",
                  what, static_cast<unsigned long long>(published_), cloud_.points.size(),
                  static_cast<unsigned long long>(r.partial_dropped), static_cast<unsigned long long>(s.data_packets),
                  static_cast<unsigned long long>(s.bad_total()), bad(lidar::BadPacket::truncated),
                  bad(lidar::BadPacket::oversize), bad(lidar::BadPacket::wrong_size), bad(lidar::BadPacket::bad_flag),
                  bad(lidar::BadPacket::bad_azimuth), bad(lidar::BadPacket::bad_timestamp),
                  static_cast<unsigned long long>(r.out_of_order), static_cast<unsigned long long>(r.restarts),
                  static_cast<unsigned long long>(s.position_packets),
                  static_cast<unsigned long long>(receiver_.stats().datagrams),
                  static_cast<unsigned long long>(receiver_.stats().errors));
  }

  lidar::UdpReceiver receiver_;
  lidar::RevolutionBuilder builder_;
  LatencyTracker& latency_;
  dds::Writer<kart_bounded::msg::PointCloud2> writer_;
  PointCloud cloud_;
  kart_bounded::msg::PointCloud2 msg_;
  std::uint64_t published_ = 0;
  std::atomic<std::int64_t> newest_seq_{0};
  std::int64_t last_report_ns_ = clock::mono_ns();
};

// --- Kart side -------------------------------------------------------------------------------------------

/// The vehicle state goes out at least this often, fresh feedback or not.
constexpr std::int64_t kStatePeriodNs = 20'000'000;

/// Wakes the kart side's loop from a DDS callback: an eventfd it polls beside the CAN bus's descriptor.
class WakeEvent {
 public:
  WakeEvent() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
    if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
  }
  ~WakeEvent() { ::close(fd_); }
  WakeEvent(const WakeEvent&) = delete;
  WakeEvent& operator=(const WakeEvent&) = delete;
  int fd() const { return fd_; }
  void notify() {
    const std::uint64_t one = 1;
    // Only EAGAIN can fail here (the counter at its maximum): the loop is then woken already.
    [[maybe_unused]] const ssize_t n = ::write(fd_, &one, sizeof one);
  }
  void clear() {
    std::uint64_t count = 0;
    [[maybe_unused]] const ssize_t n = ::read(fd_, &count, sizeof count);
  }

 private:
  int fd_;
};

// The supervisor's request kinds are the message's constants.
static_assert(static_cast<std::uint8_t>(drive::RequestKind::stop) == kart_msgs::msg::DriverRequest_Constants::STOP);
static_assert(static_cast<std::uint8_t>(drive::RequestKind::rearm) == kart_msgs::msg::DriverRequest_Constants::REARM);

/// The kart side: the poll loop around drive::Supervisor (the rules) and the conversions from and to messages.
class KartSide {
 public:
  KartSide(const drive::DriveParams& params, const VehicleParams& vehicle, const std::string& dbc_path,
           dds::Participant& participant, LatencyTracker& latency)
      : bus_(can::open_bus(params.bus)),
        supervisor_(params, vehicle, can::make_codec(vehicle, dbc_path)),
        latency_(latency) {
    state_writer_ = participant.make_writer(dds::kVehicleStateTopic);
    KART_LOG_INFO(kLog, "CAN: %s, codec %s, %.0f Hz, watchdog %.3f s (commands older than %.3f s rejected), %s",
                  params.bus.c_str(), supervisor_.codec_name(), params.send_rate_hz, params.watchdog.timeout_s,
                  params.watchdog.max_command_age_s,
                  params.watchdog.start_armed ? "starts armed" : "starts latched: re-arm to drive");
  }

  /// Only commands derived from this driver's own clouds, and from clouds it has already sent, are accepted when
  /// the LiDAR side runs here.
  void expect_source(const eprosima::fastrtps::rtps::GUID_t& cloud_writer,
                     std::function<std::int64_t()> newest_cloud_seq) {
    expect_source_ = true;
    cloud_writer_ = cloud_writer;
    newest_cloud_seq_ = std::move(newest_cloud_seq);
  }

  void on_command(const ackermann_msgs::msg::AckermannDriveStamped& m, const SampleIdentity& source) {
    drive::CommandIn c;
    dds::from_msg(m, c);
    c.sequence = static_cast<std::int64_t>(source.sequence_number().to64long());
    if (expect_source_) {
      c.source.checked = true;
      c.source.from_own_clouds = source.writer_guid() == cloud_writer_;
      c.source.newest_cloud_seq = newest_cloud_seq_();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const std::int64_t now_mono = clock::mono_ns();
    if (supervisor_.on_command(c, now_mono, clock::wall_ns()).verdict != drive::CommandVerdict::accepted) return;
    pending_send_ = true;
    pending_command_ns_ = now_mono;
    wake_.notify();
  }

  /// The planner's newest path (in `base` at the time of the cloud it came from): what a stop steers along.
  void on_path(const nav_msgs::msg::Path& m) {
    std::vector<control::PathPoint> points;
    std::int64_t stamp_ns = 0;
    dds::from_msg(m, points, stamp_ns);
    std::lock_guard<std::mutex> lock(mutex_);
    supervisor_.on_path(points, stamp_ns);
  }

  void on_request(const kart_msgs::msg::DriverRequest& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    const drive::RequestResult r = supervisor_.on_request(m.kind(), m.trip_count(), clock::mono_ns());
    switch (r.verdict) {
      case drive::RequestVerdict::stopped:
        KART_LOG_WARN(kLog, "stop requested by %s: %s", m.requested_by().c_str(), m.reason().c_str());
        break;
      case drive::RequestVerdict::rearm_answered:
        KART_LOG_INFO(kLog, "re-arm from %s: %s", m.requested_by().c_str(), drive::to_string(r.rearm));
        break;
      case drive::RequestVerdict::wrong_trip_count:
        KART_LOG_WARN(kLog, "re-arm from %s refused: it names trip %u, the driver has counted %llu",
                      m.requested_by().c_str(), m.trip_count(),
                      static_cast<unsigned long long>(supervisor_.watchdog_stats().trips));
        return;
      case drive::RequestVerdict::unknown_kind:
        KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "unknown driver request kind %u ignored", m.kind());
        break;
    }
    pending_send_ = true;
    wake_.notify();
  }

  void run(const dds::StopToken& stop) {
    const std::int64_t period_ns = static_cast<std::int64_t>(1e9 / supervisor_.params().send_rate_hz);
    std::int64_t next = clock::mono_ns();
    std::int64_t last_state_ns = 0;
    while (!stop.requested()) {
      // Wake at the next period, when a command or request arrives, when the watchdog is due to trip (a trip must
      // not wait for the 20 ms grid), or when the kart's feedback arrives (its state goes out at once, so a cloud
      // sent right after it is planned with the speed the kart has now, not one up to a period old).
      std::int64_t wake_ns = next;
      bool send_now = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        wake_ns = std::min(wake_ns, supervisor_.trip_deadline_ns());
        send_now = pending_send_;
      }
      if (!send_now) wait_for_event(wake_ns);
      wake_.clear();
      const bool fresh_feedback = drain_feedback();
      std::int64_t now = clock::mono_ns();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const bool periodic = now >= next;
        if (periodic) next += period_ns;
        if (now > next + 5 * period_ns) next = now + period_ns;
        if (periodic || pending_send_ || now >= supervisor_.trip_deadline_ns()) {
          pending_send_ = false;
          send_setpoint_locked();
        }
      }
      now = clock::mono_ns();
      // On every batch of fresh feedback, and at least at 50 Hz (a kart that stops answering is still reported).
      if (fresh_feedback || now - last_state_ns >= kStatePeriodNs) {
        last_state_ns = now;
        publish_state();
      }
      if (now - last_report_ns_ > 5'000'000'000LL) {
        last_report_ns_ = now;
        std::lock_guard<std::mutex> lock(mutex_);
        log_stats_locked("running");
      }
    }
    // Leave the kart braking: the last frames on the bus are a stop, whatever the VESC's own timeout does.
    std::lock_guard<std::mutex> lock(mutex_);
    supervisor_.estop(clock::mono_ns());
    for (int i = 0; i < 3; ++i) send_setpoint_locked();
    log_stats_locked("stopping");
  }

 private:
  void log_stats_locked(const char* what) {
    const drive::WatchdogStats& w = supervisor_.watchdog_stats();
    const drive::SupervisorStats& s = supervisor_.stats();
    const auto n = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    KART_LOG_INFO(kLog, "CAN %s: %llu frames sent, %llu commands received, %llu rejected (too old %llu, repeated %llu, "
                  "old sequence %llu, not from this driver's clouds %llu, ahead of the newest cloud %llu, "
                  "non-finite %llu), %llu clamped, %llu trips, %llu re-arms (%llu refused), %llu paths not placed",
                  what, n(bus_->stats().sent), n(s.commands_received), n(s.commands_rejected), n(w.rejected_too_old),
                  n(w.rejected_repeated), n(w.rejected_old_sequence), n(s.rejected_foreign), n(s.rejected_ahead),
                  n(w.bad_commands), n(w.clamped), n(w.trips), n(w.rearms), n(w.rearms_refused), n(s.paths_unplaced));
  }

  void send_setpoint_locked() {
    const drive::TickOutput out = supervisor_.tick(clock::mono_ns(), clock::wall_ns());
    if (out.changed) {
      if (out.state != drive::WatchdogState::armed)
        KART_LOG_WARN(kLog, "watchdog %s: %s", drive::to_string(out.state), drive::to_string(out.cause));
      else
        KART_LOG_INFO(kLog, "watchdog armed");
    }
    if (out.stop_began && out.cause != drive::TripCause::startup)
      KART_LOG_INFO(kLog, "stopping: %s", drive::to_string(out.steering));
    bool ok = true;
    for (const auto& f : out.frames) ok = bus_->send(f) && ok;
    if (!ok) KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "CAN send failed (%s)", bus_->uri().c_str());
    if (ok && pending_command_ns_ > 0) {
      command_to_frame_.add(static_cast<double>(clock::mono_ns() - pending_command_ns_) * 1e-3);
      pending_command_ns_ = 0;
    }
    if (ok && supervisor_.has_command() && supervisor_.last_sequence() != last_latency_seq_) {
      latency_.on_frame(supervisor_.last_sequence());
      last_latency_seq_ = supervisor_.last_sequence();
    }
  }

  /// Waits until `until_ns` (monotonic), a wake-up from a DDS callback, or a frame on the bus, whichever is first;
  /// returns at least every 100 ms so a shutdown is noticed.
  void wait_for_event(std::int64_t until_ns) {
    const std::int64_t now = clock::mono_ns();
    const std::int64_t wait_ns = std::clamp<std::int64_t>(until_ns - now, 0, 100'000'000);
    if (wait_ns == 0) return;
    std::array<pollfd, 2> fds{pollfd{bus_->fd(), POLLIN, 0}, pollfd{wake_.fd(), POLLIN, 0}};
    const timespec ts{static_cast<time_t>(wait_ns / 1'000'000'000), static_cast<long>(wait_ns % 1'000'000'000)};
    if (::ppoll(fds.data(), fds.size(), &ts, nullptr) < 0 && errno != EINTR)
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "waiting on the CAN bus failed: %s", std::strerror(errno));
  }

  /// Reads what the bus holds now; true when it held fresh feedback.
  bool drain_feedback() {
    bool fresh = false;
    for (int i = 0; i < 64; ++i) {
      auto f = bus_->receive(std::chrono::nanoseconds(0));
      if (!f) break;
      if (f->error) {
        KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "CAN error frame: %s", can::describe_error_frame(*f).c_str());
        continue;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (supervisor_.on_frame(*f, clock::mono_ns(), clock::wall_ns())) fresh = true;
    }
    return fresh;
  }

  void publish_state() {
    kart_msgs::msg::VehicleState s;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const drive::VehicleStatus v = supervisor_.status();
      dds::to_msg(v, static_cast<std::uint32_t>(bus_->stats().sent), clock::wall_ns(), s);
    }
    state_writer_.write(s);
  }

  std::unique_ptr<can::Bus> bus_;
  drive::Supervisor supervisor_;
  LatencyTracker& latency_;
  dds::Writer<kart_msgs::msg::VehicleState> state_writer_;
  std::mutex mutex_;
  WakeEvent wake_;
  bool pending_send_ = false;
  bool expect_source_ = false;
  eprosima::fastrtps::rtps::GUID_t cloud_writer_;
  std::function<std::int64_t()> newest_cloud_seq_;
  std::uint32_t last_latency_seq_ = 0xFFFFFFFF;
  std::int64_t last_report_ns_ = clock::mono_ns();
  std::int64_t pending_command_ns_ = 0;  ///< arrival of the newest accepted command not yet on the bus
  LatencySamples command_to_frame_{"command sample in -> CAN frame written"};

 public:
  void log_latency() { command_to_frame_.log_summary(); }
};

}  // namespace

int run(const Options& o, const dds::StopToken& stop) {
  if (o.no_lidar && o.no_can) throw dds::OptionsError("--no-lidar and --no-can together leave nothing to run");
  const std::string dir = dds::profiles_dir() + "/kart/";
  const VehicleParams vehicle = load_vehicle_file(o.vehicle.empty() ? dir + "vehicle.yaml" : o.vehicle);
  lidar::LidarParams lidar_params;
  if (!o.no_lidar) {
    lidar_params = lidar::load_lidar_file(o.lidar_config.empty() ? dir + "lidar.yaml" : o.lidar_config);
    if (!o.lidar_bind.empty()) split_host_port(o.lidar_bind, lidar_params.udp_address, lidar_params.udp_port);
    lidar_params.validate();
  }
  drive::DriveParams can_params;
  std::string dbc_path;
  if (!o.no_can) {
    const std::string file = o.can_config.empty() ? dir + "can.yaml" : o.can_config;
    config::Reader root = config::Reader::from_file(file);
    config::Reader c = root.section("can");
    can_params = drive::load_drive_params(c);
    root.finish();
    if (!o.can_uri.empty()) can_params.bus = o.can_uri;
    if (o.watchdog_timeout_s > 0) can_params.watchdog.timeout_s = o.watchdog_timeout_s;
    if (o.max_command_age_s > 0) can_params.watchdog.max_command_age_s = o.max_command_age_s;
    can_params.validate();
    dbc_path = can_params.dbc.empty() || can_params.dbc[0] == '/' ? can_params.dbc : dds::profiles_dir() + "/" + can_params.dbc;
  }

  dds::Participant participant(o.dds, "kart_driver");
  LatencyTracker latency;
  std::unique_ptr<LidarSide> lidar_side;
  std::unique_ptr<KartSide> kart_side;
  if (!o.no_lidar) lidar_side = std::make_unique<LidarSide>(lidar_params, participant, latency);
  if (!o.no_can) {
    kart_side = std::make_unique<KartSide>(can_params, vehicle, dbc_path, participant, latency);
    if (lidar_side)
      kart_side->expect_source(lidar_side->writer_guid(), [l = lidar_side.get()] { return l->newest_cloud_seq(); });
  }
  dds::ReaderHandle cmd_reader, request_reader, path_reader;
  if (kart_side) {
    cmd_reader = participant.make_reader(
        dds::kCmdTopic,
        [&](const ackermann_msgs::msg::AckermannDriveStamped& m, const eprosima::fastdds::dds::SampleInfo& info) {
          kart_side->on_command(m, info.related_sample_identity);
        });
    request_reader = participant.make_reader(
        dds::kDriverRequestTopic,
        [&](const kart_msgs::msg::DriverRequest& m, const eprosima::fastdds::dds::SampleInfo&) {
          kart_side->on_request(m);
        });
    path_reader = participant.make_reader(
        dds::kPathTopic,
        [&](const nav_msgs::msg::Path& m, const eprosima::fastdds::dds::SampleInfo&) { kart_side->on_path(m); });
  }
  std::thread lidar_thread;
  if (lidar_side) lidar_thread = std::thread([&] { lidar_side->run(stop); });
  if (kart_side) kart_side->run(stop);
  else
    while (!stop.wait_for(std::chrono::milliseconds(200))) {
    }
  if (lidar_thread.joinable()) lidar_thread.join();
  latency.log_summary();
  if (kart_side) kart_side->log_latency();
  return 0;
}

}  // namespace kart::driver_participant
