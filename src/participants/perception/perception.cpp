// `kart perception`: the perception participant. Reads rt/kart/lidar/points, runs the core pipeline (ground
// removal, occupancy grid, cost blur) and writes rt/kart/perception/costmap, carrying the source cloud's stamp and
// sequence. It reads rt/kart/vehicle/state for the kart's odometry, which carries the obstacles that pass under the
// LiDAR's beams (the blind-zone memory, see MemoryParams). Only the newest cloud is processed: one that arrives
// while a frame is being processed replaces the waiting one (a late frame is dropped, not queued), unless it is
// stamped before the waiting one (then it is the late one). A cloud stamped more than --max-cloud-age-s from now is
// dropped on arrival: neither may take the place of a good cloud (a writer replaying old clouds would otherwise
// starve the planner of fresh ones).
#include "perception.hpp"

#include <atomic>
#include <cmath>
#include <mutex>

#include "framework/convert.hpp"
#include "framework/mailbox.hpp"
#include "framework/topics.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/perception/pipeline.hpp"

namespace kart::perception_participant {
namespace {
using eprosima::fastrtps::rtps::SampleIdentity;
constexpr const char* kLog = "perception";

// The odometry is used while its newest state is at most this old (the driver sends it at 50 Hz).
constexpr std::int64_t kMaxStateAgeNs = 500'000'000;
}  // namespace

int run(const Options& o, const dds::StopToken& stop) {
  const std::string dir = dds::profiles_dir() + "/kart/";
  const VehicleParams vehicle = load_vehicle_file(o.vehicle.empty() ? dir + "vehicle.yaml" : o.vehicle);
  perception::PerceptionParams params =
      perception::load_perception_file(o.config.empty() ? dir + "perception.yaml" : o.config);
  method::Method how;
  try {
    how = method::parse(o.mode.empty() ? perception::to_string(params.mode) : o.mode, o.with);
  } catch (const std::invalid_argument& e) {
    throw dds::OptionsError(e.what());
  }
  params.apply(how);
  params.validate();
  KART_LOG_INFO(kLog, "method: %s", method::describe(how).c_str());
  KART_LOG_INFO(kLog, "config: %s", perception::describe(params).c_str());
  perception::Pipeline pipeline(params, vehicle.T_base_lidar);

  dds::Participant participant(o.dds, "kart_perception");
  auto grid_writer = participant.make_writer(dds::kCostmapTopic);
  dds::Writer<kart_bounded::msg::PointCloud2> nonground_writer;
  if (o.publish_nonground) nonground_writer = participant.make_writer(dds::kPointsNonGroundTopic);
  // The kart's speed and yaw rate from the driver's state (measured on CAN), for the blind-zone memory.
  std::mutex state_mutex;
  perception::Odometry odometry;
  std::int64_t state_received_ns = 0;
  auto state_reader = participant.make_reader(
      dds::kVehicleStateTopic, [&](const kart_msgs::msg::VehicleState& m, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(state_mutex);
        dds::from_msg(m, vehicle.wheelbase_m, odometry);
        state_received_ns = clock::mono_ns();
      });

  // One waiting cloud, replaced by a newer one: the worker always takes the newest ("late": the ones dropped).
  dds::Mailbox<kart_bounded::msg::PointCloud2> box;
  std::atomic<std::uint64_t> too_old{0};
  // Outside the accepted age: counted as old, logged (rate-limited) by whichever thread saw it.
  const auto too_old_to_take = [&](std::int64_t stamp_ns, std::int64_t seq) {
    const double age_s = static_cast<double>(clock::wall_ns() - stamp_ns) * 1e-9;
    if (age_s <= o.max_cloud_age_s && age_s >= -o.max_cloud_age_s) return false;
    too_old.fetch_add(1, std::memory_order_relaxed);
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "cloud %lld dropped: stamped %.3f s from now (limit %.3f s)",
                          static_cast<long long>(seq), age_s, o.max_cloud_age_s);
    return true;
  };
  auto reader = participant.make_reader(
      dds::kPointsTopic,
      [&](const kart_bounded::msg::PointCloud2& msg, const eprosima::fastdds::dds::SampleInfo& info) {
        const std::int64_t stamp_ns = dds::from_time(msg.header().stamp());
        if (too_old_to_take(stamp_ns, info.sample_identity.sequence_number().to64long())) return;
        box.put(msg, info.sample_identity, stamp_ns);
      },
      [](kart_bounded::msg::PointCloud2& sample) { dds::reserve(sample); });

  // Every cloud-sized buffer reserved for the largest revolution once: none moves as the clouds vary.
  kart_bounded::msg::PointCloud2 msg;
  dds::reserve(msg);
  box.prepare([](kart_bounded::msg::PointCloud2& pending) { dds::reserve(pending); });
  SampleIdentity id;
  PointCloud cloud;
  dds::reserve(cloud);
  CostGrid grid;
  perception::FrameStats stats;
  kart_bounded::msg::OccupancyGrid grid_msg;
  kart_bounded::msg::PointCloud2 nonground_msg;
  std::uint64_t frames = 0, bad_layout = 0, degraded = 0, remembered_total = 0, memory_resets = 0;
  std::int64_t last_report_ns = clock::mono_ns(), last_frame_ns = last_report_ns, last_silence_log_ns = 0;
  while (!stop.requested()) {
    if (!box.take(std::chrono::milliseconds(100), msg, id)) {
      // "No data this cycle" is not an error; the loop re-checks for shutdown. A long silence is said (every
      // 5 s), with what the reader is matched to, so that a perception without grids shows whether clouds come.
      const std::int64_t now = clock::mono_ns();
      if (now - last_frame_ns > 2'000'000'000LL && now - last_silence_log_ns > 5'000'000'000LL) {
        last_silence_log_ns = now;
        KART_LOG_WARN(kLog, "no cloud processed for %.1f s (%d cloud writer(s) matched; %llu dropped as old, %llu lost in DDS)",
                      static_cast<double>(now - last_frame_ns) * 1e-9, reader.matched(),
                      static_cast<unsigned long long>(too_old.load()),
                      static_cast<unsigned long long>(reader.samples_lost()));
      }
      continue;
    }
    const char* reason = "";
    if (!dds::from_msg(msg, cloud, &reason)) {
      ++bad_layout;
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "cloud %lld dropped: %s",
                            static_cast<long long>(id.sequence_number().to64long()), reason);
      continue;
    }
    // Checked again: it may have waited (a slow frame before it).
    if (too_old_to_take(cloud.stamp_ns, id.sequence_number().to64long())) continue;
    cloud.seq = static_cast<std::uint32_t>(id.sequence_number().to64long());
    perception::Odometry odo;
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      odo = odometry;
      if (clock::mono_ns() - state_received_ns > kMaxStateAgeNs) odo.known = false;
    }
    pipeline.process(cloud, odo, grid, stats);
    remembered_total += stats.remembered_cells;
    memory_resets += stats.memory_reset ? 1 : 0;
    grid.stamp_ns = cloud.stamp_ns;
    grid.seq = cloud.seq;
    if (grid.quality != GridQuality::ok) {
      // A grid the planner must not trust is sent with every cell unknown: the planner stops on it.
      ++degraded;
      std::fill(grid.cost.begin(), grid.cost.end(), static_cast<std::int8_t>(-1));
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "cloud %u: grid %s: %s", cloud.seq,
                            grid.quality == GridQuality::empty ? "empty" : "degraded", stats.reason);
    }
    dds::to_msg(grid, grid_msg);
    grid_writer.write(grid_msg, id);
    if (nonground_writer) {
      dds::to_msg(pipeline.non_ground_base(), nonground_msg);
      nonground_writer.write(nonground_msg, id);
    }
    ++frames;
    const std::int64_t now = clock::mono_ns();
    last_frame_ns = now;
    if (now - last_report_ns > 5'000'000'000LL) {
      last_report_ns = now;
      const std::uint64_t late = box.dropped();
      KART_LOG_INFO(kLog,
                    "%llu frames, last %.2f ms (ground %.2f, blur %.2f), %zu points, sigma %.2f/%.2f m; dropped: "
                    "%llu late, %llu old, %llu bad layout, %llu lost in DDS; %llu degraded; memory: %zu cells "
                    "now within %.2f m, %llu carried in all, %llu restarts",
                    static_cast<unsigned long long>(frames), stats.total_ns * 1e-6, stats.ground_ns * 1e-6,
                    stats.blur_ns * 1e-6, stats.input_points, stats.sigma_along_m, stats.sigma_across_m,
                    static_cast<unsigned long long>(late), static_cast<unsigned long long>(too_old.load()),
                    static_cast<unsigned long long>(bad_layout), static_cast<unsigned long long>(reader.samples_lost()),
                    static_cast<unsigned long long>(degraded), stats.remembered_cells, stats.memory_radius_m,
                    static_cast<unsigned long long>(remembered_total),
                    static_cast<unsigned long long>(memory_resets));
    }
  }
  KART_LOG_INFO(kLog, "stopping after %llu frames (%llu late frames dropped)", static_cast<unsigned long long>(frames),
                static_cast<unsigned long long>(box.dropped()));
  (void)reader;
  (void)state_reader;
  return 0;
}

}  // namespace kart::perception_participant
