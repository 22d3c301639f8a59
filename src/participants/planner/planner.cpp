// `kart planner`: the planning/control participant. Reads the cost grid and the vehicle state, runs the core
// planner (expansion planner, pure pursuit, speed policy, dead-end safety) once per grid, and writes rt/kart/cmd
// (stamped with the source cloud's stamp, and naming the source cloud's sample so the driver can trace it), the
// path and the goal. It never derives a command from a grid it rejected (malformed, stale, untrusted): those frames
// are answered with a controlled stop. When it shuts down it asks the driver to stop. The grids reach its worker
// (this participant's main thread) through a newest-sample mailbox, as the clouds reach perception's.
#include "planner.hpp"

#include <cmath>
#include <mutex>

#include "framework/convert.hpp"
#include "framework/mailbox.hpp"
#include "framework/topics.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "kart/common/vehicle.hpp"
#include "kart/drive/supervisor.hpp"
#include "kart/planning/planner.hpp"

namespace kart::planner_participant {
namespace {
using eprosima::fastrtps::rtps::SampleIdentity;
constexpr const char* kLog = "planner";
}  // namespace

int run(const Options& o, const dds::StopToken& stop) {
  const std::string dir = dds::profiles_dir() + "/kart/";
  const VehicleParams vehicle = load_vehicle_file(o.vehicle.empty() ? dir + "vehicle.yaml" : o.vehicle);
  planning::PlannerParams params =
      planning::load_planner_file(o.config.empty() ? dir + "planner.yaml" : o.config, vehicle);
  // Paper mode is the paper's method throughout (row-by-row expansion, pursuit of its goal point, constant speed)
  // with only the additions --with names.
  method::Method how;
  try {
    how = method::parse(o.mode.empty() ? "fast" : o.mode, o.with);
  } catch (const std::invalid_argument& e) {
    throw dds::OptionsError(e.what());
  }
  if (!o.mode.empty()) params.apply(how);  // without --mode, the configuration as it is
  if (o.max_grid_age_s > 0) params.max_grid_age_s = o.max_grid_age_s;
  params.validate(vehicle);
  KART_LOG_INFO(kLog, "method: %s", method::describe(how).c_str());
  KART_LOG_INFO(kLog, "additions in use: turning expansion %s, lookahead %s, speed %s, dead-end stop %s, grid checks %s",
                params.expansion.follow_turns ? "on" : "off", control::to_string(params.pure_pursuit.mode),
                control::to_string(params.speed.mode), params.safety.dead_end_stop ? "on" : "off",
                params.safety.grid_checks ? "on" : "off");
  KART_LOG_INFO(kLog, "config: check_width %d cells, max_expansions %d, speed mode %s, max grid age %.3f s",
                params.expansion.check_width_cells, params.expansion.max_expansions,
                control::to_string(params.speed.mode), params.max_grid_age_s);
  planning::Planner planner(params, vehicle);

  dds::Participant participant(o.dds, "kart_planner");
  auto cmd_writer = participant.make_writer(dds::kCmdTopic);
  auto path_writer = participant.make_writer(dds::kPathTopic);
  auto goal_writer = participant.make_writer(dds::kGoalTopic);
  auto request_writer = participant.make_writer(dds::kDriverRequestTopic);

  std::mutex state_mutex;
  planning::VehicleStateInput state;
  state.speed_mps = std::nan("");  // no state yet: the planner stops until the driver reports one
  auto state_reader = participant.make_reader(
      dds::kVehicleStateTopic, [&](const kart_msgs::msg::VehicleState& m, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(state_mutex);
        dds::from_msg(m, state);
      });

  // The grids go through a mailbox to this thread (the newest waits; an older one is dropped as late): the
  // planner never runs on Fast DDS's thread, and a slow frame never holds up the reader.
  dds::Mailbox<kart_bounded::msg::OccupancyGrid> grids;
  auto grid_reader = participant.make_reader(
      dds::kCostmapTopic,
      [&](const kart_bounded::msg::OccupancyGrid& m, const eprosima::fastdds::dds::SampleInfo& info) {
        grids.put(m, info.related_sample_identity, dds::from_time(m.header().stamp()));
      });

  kart_bounded::msg::OccupancyGrid m;
  SampleIdentity source;
  CostGrid grid;
  ackermann_msgs::msg::AckermannDriveStamped cmd;
  nav_msgs::msg::Path path;
  geometry_msgs::msg::PointStamped goal;
  std::uint64_t frames = 0, malformed = 0, stops = 0, stale = 0;
  std::int64_t last_report_ns = clock::mono_ns();
  // One grid: the command, the path and the goal it gives.
  const auto plan = [&] {
    const char* reason = "";
    if (!dds::from_msg(m, grid, &reason)) {
      // A grid whose sizes or geometry are wrong: the planner gets an empty grid of no cells and stops.
      ++malformed;
      KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "grid rejected: %s", reason);
      grid.rows = grid.cols = 0;
      grid.cost.clear();
      grid.quality = GridQuality::empty;
      grid.stamp_ns = dds::from_time(m.header().stamp());
    }
    grid.seq = static_cast<std::uint32_t>(source.sequence_number().to64long());
    planning::VehicleStateInput s;
    {
      std::lock_guard<std::mutex> state_lock(state_mutex);
      s = state;
    }
    const std::int64_t now_ns = clock::wall_ns();
    const planning::PlanOutput& out = planner.step(grid, s, now_ns);
    ++frames;
    stops += out.stop ? 1 : 0;
    stale += out.stop_reason == planning::StopReason::grid_stale ? 1 : 0;
    dds::to_msg(out, grid.stamp_ns, cmd);  // the source cloud's stamp
    cmd_writer.write(cmd, source);
    if (out.stop)
      KART_LOG_RATE_LIMITED(log::Level::info, kLog, "frame %u: stopping: %s %s", grid.seq, out.stop_reason_text,
                            out.stop_detail.data());
    if (out.has_path) {
      dds::to_msg(out.path_base, grid.stamp_ns, path);
      path_writer.write(path, source);
      dds::to_msg(out.goal_base, grid.stamp_ns, goal);
      goal_writer.write(goal, source);
    }
    const std::int64_t mono = clock::mono_ns();
    if (mono - last_report_ns > 5'000'000'000LL) {
      last_report_ns = mono;
      KART_LOG_INFO(kLog, "%llu frames, %llu answered with a stop, %llu malformed; last: %.2f m/s, %.3f rad",
                    static_cast<unsigned long long>(frames), static_cast<unsigned long long>(stops),
                    static_cast<unsigned long long>(malformed), out.speed_mps, out.steering_rad);
    }
  };

  // The counters once every 10 s, also when no grid comes (a long run reads its drop counts from these lines).
  std::int64_t last_counters_ns = clock::mono_ns();
  while (!stop.requested()) {
    if (grids.take(std::chrono::milliseconds(200), m, source)) plan();
    const std::int64_t mono = clock::mono_ns();
    if (mono - last_counters_ns < 10'000'000'000LL) continue;
    last_counters_ns = mono;
    KART_LOG_INFO(kLog, "counters: %llu grids, %llu answered with a stop; dropped: %llu stale, %llu malformed, "
                  "%llu grids and %llu states lost in DDS, %llu late",
                  static_cast<unsigned long long>(frames), static_cast<unsigned long long>(stops),
                  static_cast<unsigned long long>(stale), static_cast<unsigned long long>(malformed),
                  static_cast<unsigned long long>(grid_reader.samples_lost()),
                  static_cast<unsigned long long>(state_reader.samples_lost()),
                  static_cast<unsigned long long>(grids.dropped()));
  }
  // Going away: tell the driver to brake now rather than let its watchdog notice the silence.
  kart_msgs::msg::DriverRequest stop_request;
  dds::to_msg(drive::Request{drive::RequestKind::stop, 0, "kart_planner", "planner shutting down"}, clock::wall_ns(),
              stop_request);
  request_writer.write(stop_request);
  KART_LOG_INFO(kLog, "stopping after %llu frames; asked the driver to stop", static_cast<unsigned long long>(frames));
  (void)grid_reader;
  (void)state_reader;
  return 0;
}

}  // namespace kart::planner_participant
