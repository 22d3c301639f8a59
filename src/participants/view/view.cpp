// `kart view`: the live viewer. It joins the domain read-only: one best-effort reader per topic (profile
// viewer_reader: keep last 1, volatile, no deadline) for the cost grid, the planned path and goal, the vehicle state
// and the command, and no writer at all, so it can neither command the kart nor make one of the kart's writers wait
// or resend for it. Each new grid is one frame, drawn by the core renderer (kart_viz) and shown in an OpenCV window,
// or with --headless written as numbered PNG files.
//
// The readers' callbacks run on Fast DDS's threads and only copy the sample into the latest-sample slot; drawing,
// the window and the files are on the main thread (highgui wants its calls there).
#include "view.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "framework/convert.hpp"
#include "framework/topics.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "kart/viz/render.hpp"

namespace kart::view {
namespace {
namespace fs = std::filesystem;
using eprosima::fastdds::dds::SampleInfo;
constexpr const char* kLog = "view";
constexpr const char* kWindow = "kart view";
using Json = nlohmann::ordered_json;

// One JSON line on stdout; bytes that are not UTF-8 (a file name may hold any) become U+FFFD.
void print_line(const Json& j) {
  std::printf("%s\n", j.dump(-1, ' ', false, Json::error_handler_t::replace).c_str());
  std::fflush(stdout);
}

// A grid's age to 0.1 ms; null while it is unknown.
Json age_value(double age_s) {
  if (!std::isfinite(age_s)) return nullptr;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", age_s);
  return std::strtod(buf, nullptr);
}

// The viewer's only QoS profile: every reader uses it, whatever the writer offers.
constexpr const char* kViewerReader = "viewer_reader";
// How long a frame waits for the path and goal the planner derives from its grid (a few ms after the grid on the kart).
constexpr auto kPathWait = std::chrono::milliseconds(50);

// The newest sample of each topic, as core types, with when it arrived.
struct Latest {
  std::mutex mutex;
  std::condition_variable changed;
  CostGrid grid;
  std::uint64_t grids = 0;  // grids received (valid or not)
  std::uint64_t malformed = 0;
  std::vector<control::PathPoint> path;  // as convert reads it; the renderer's points are made for each frame
  std::int64_t path_stamp_ns = -1;
  std::optional<viz::PointBase> goal;
  std::int64_t goal_stamp_ns = -1;
  std::optional<viz::KartState> state;
  std::int64_t state_mono_ns = 0;
  std::optional<viz::DriveCommand> command;
  std::int64_t command_mono_ns = 0;
};

// What one frame draws, copied out of Latest so the callbacks never wait on the drawing.
struct Frame {
  CostGrid grid;
  std::vector<viz::PointBase> path;
  std::optional<viz::PointBase> goal;
  std::optional<viz::KartState> state;
  std::optional<viz::DriveCommand> command;
};

// The path and goal belong to the frame only when the planner derived them from this very grid (same source
// stamp): a frame the planner answered with a stop has no path, and an older one would be misleading.
bool same_source(std::int64_t a_ns, std::int64_t b_ns) { return a_ns >= 0 && std::llabs(a_ns - b_ns) <= 1'000'000; }

// The renderer's point for a path or goal point as convert reads it (both in `base`).
viz::PointBase to_viz(const control::PathPoint& p) { return {p.x_m, p.y_m}; }

// Highgui (Qt here) aborts the process when it cannot reach a display; find out first and say so in one line.
std::optional<std::string> display_problem() {
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display)
    return std::string("no display: DISPLAY is not set (run kart view in a desktop session, or pass --headless --out DIR)");
  if (display[0] == ':') {
    // A local X server listens on /tmp/.X11-unix/X<n>.
    const std::string n(display + 1, display + 1 + std::strspn(display + 1, "0123456789"));
    const std::string socket_path = "/tmp/.X11-unix/X" + n;
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", socket_path.c_str());
    const bool ok = fd >= 0 && !n.empty() && ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    if (fd >= 0) ::close(fd);
    if (!ok)
      return "no display: no X server answers on DISPLAY=" + std::string(display) + " (" + socket_path +
             "); pass --headless --out DIR to write PNG files instead";
  }
  return std::nullopt;
}

void take_frame(Latest& latest, Frame& f) {
  f.grid.rows = latest.grid.rows;
  f.grid.cols = latest.grid.cols;
  f.grid.resolution_m = latest.grid.resolution_m;
  f.grid.origin_x_m = latest.grid.origin_x_m;
  f.grid.origin_y_m = latest.grid.origin_y_m;
  f.grid.cost.assign(latest.grid.cost.begin(), latest.grid.cost.end());  // keeps f's capacity
  f.grid.quality = latest.grid.quality;
  f.grid.stamp_ns = latest.grid.stamp_ns;
  f.grid.seq = latest.grid.seq;
  const bool path_matches = same_source(latest.path_stamp_ns, latest.grid.stamp_ns);
  f.path.clear();  // keeps f's capacity
  if (path_matches)
    for (const control::PathPoint& p : latest.path) f.path.push_back(to_viz(p));
  f.goal = same_source(latest.goal_stamp_ns, latest.grid.stamp_ns) ? latest.goal : std::nullopt;
  const std::int64_t now = clock::mono_ns();
  f.state = latest.state;
  if (f.state) f.state->age_s = (now - latest.state_mono_ns) * 1e-9;
  f.command = latest.command;
  if (f.command) f.command->age_s = (now - latest.command_mono_ns) * 1e-9;
}

}  // namespace

int run(const Options& o, const dds::StopToken& stop) {
  if (o.headless && o.out_dir.empty())
    throw dds::OptionsError("kart view --headless needs --out DIR for the PNG frames");
  if (!o.headless && !o.out_dir.empty())
    throw dds::OptionsError("kart view --out writes files only with --headless (the window shows the frames)");
  if (!o.headless) {
    if (auto why = display_problem()) throw dds::OptionsError(*why);
  } else {
    std::error_code ec;
    fs::create_directories(o.out_dir, ec);
    if (ec || !fs::is_directory(o.out_dir))
      throw dds::OptionsError("cannot create the output folder '" + o.out_dir + "'");
  }
  viz::RenderOptions ropt;
  ropt.scale = o.scale;
  viz::Renderer renderer(ropt);

  Latest latest;
  dds::Participant participant(o.dds, "kart_view");
  auto grid_reader = participant.make_reader(
      dds::kCostmapTopic.read_with(kViewerReader), [&](const kart_bounded::msg::OccupancyGrid& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(latest.mutex);
        const char* reason = "";
        if (!dds::from_msg(m, latest.grid, &reason)) {
          // Shown as a malformed grid (the panel says so) rather than the last good one: a refused grid keeps the
          // size and stamp the message states, with no cells.
          ++latest.malformed;
          KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "grid rejected: %s", reason);
        }
        ++latest.grids;
        latest.changed.notify_all();
      });
  auto path_reader = participant.make_reader(
      dds::kPathTopic.read_with(kViewerReader), [&](const nav_msgs::msg::Path& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(latest.mutex);
        dds::from_msg(m, latest.path, latest.path_stamp_ns);
      });
  auto goal_reader = participant.make_reader(
      dds::kGoalTopic.read_with(kViewerReader), [&](const geometry_msgs::msg::PointStamped& m, const SampleInfo&) {
        control::PathPoint goal;
        std::lock_guard<std::mutex> lock(latest.mutex);
        dds::from_msg(m, goal, latest.goal_stamp_ns);
        latest.goal = to_viz(goal);
        latest.changed.notify_all();
      });
  auto state_reader = participant.make_reader(
      dds::kVehicleStateTopic.read_with(kViewerReader), [&](const kart_msgs::msg::VehicleState& m, const SampleInfo&) {
        // Read here rather than with convert's from_msg into drive::VehicleStatus, which refuses a mode or
        // stop_state outside the IDL's constants: the viewer shows such a state, with its stop state unknown.
        std::lock_guard<std::mutex> lock(latest.mutex);
        if (!latest.state) latest.state.emplace();
        viz::KartState& s = *latest.state;
        s.speed_mps = m.speed_mps();
        s.steering_rad = m.steering_angle_rad();
        s.autonomous = m.mode() == kart_msgs::msg::VehicleState_Constants::MODE_AUTONOMOUS;
        s.stop_state = m.stop_state() <= kart_msgs::msg::VehicleState_Constants::STOP_LATCHED
                           ? std::optional<viz::StopState>(static_cast<viz::StopState>(m.stop_state()))
                           : std::nullopt;
        s.stop_cause.assign(m.stop_cause());
        s.trip_count = m.trip_count();
        latest.state_mono_ns = clock::mono_ns();
      });
  auto cmd_reader = participant.make_reader(
      dds::kCmdTopic.read_with(kViewerReader),
      [&](const ackermann_msgs::msg::AckermannDriveStamped& m, const SampleInfo&) {
        drive::CommandIn c;
        dds::from_msg(m, c);
        std::lock_guard<std::mutex> lock(latest.mutex);
        latest.command = viz::DriveCommand{c.speed_mps, c.steering_rad, c.acceleration_mps2, NAN};
        latest.command_mono_ns = clock::mono_ns();
      });
  KART_LOG_INFO(kLog, "reading %s, %s, %s, %s and %s with profile '%s'; no writers", dds::topic::kCostmap,
                dds::topic::kPath, dds::topic::kGoal, dds::topic::kVehicleState, dds::topic::kCmd, kViewerReader);
  if (o.headless)
    KART_LOG_INFO(kLog, "writing one frame in %d to %s, stopping after %d (0: never)", o.every, o.out_dir.c_str(),
                  o.max_frames);

  const std::vector<int> png_params = {cv::IMWRITE_PNG_COMPRESSION, 1};  // fast: frames come at sensor rate
  Frame frame;
  std::uint64_t frames = 0, written = 0, seen_grids = 0;
  const std::int64_t start_ns = clock::mono_ns();
  bool window_open = false;
  int code = 0;
  while (!stop.requested()) {
    if (o.timeout_s > 0 && clock::mono_ns() - start_ns > static_cast<std::int64_t>(o.timeout_s * 1e9)) {
      if (o.max_frames > 0) {
        std::fprintf(stderr, "kart view: %llu of %d frames within %.1f s\n", static_cast<unsigned long long>(written),
                     o.max_frames, o.timeout_s);
        code = 3;
      }
      break;
    }
    bool fresh = false;
    bool have_grid = false;
    {
      std::unique_lock<std::mutex> lock(latest.mutex);
      // The window is redrawn a few times a second even without grids (ages, state), and polled for keys.
      fresh = latest.changed.wait_for(lock, std::chrono::milliseconds(o.headless ? 200 : 30),
                                      [&] { return latest.grids != seen_grids; });
      if (fresh) {
        latest.changed.wait_for(lock, kPathWait, [&] {
          // The planner writes the path, then the goal.
          return latest.goal_stamp_ns >= latest.grid.stamp_ns || latest.grids != seen_grids + 1;
        });
        seen_grids = latest.grids;
      }
      have_grid = latest.grids > 0;
      take_frame(latest, frame);
    }
    if (o.headless && !fresh) continue;
    viz::Scene scene;
    scene.grid = have_grid ? &frame.grid : nullptr;
    if (have_grid) scene.grid_age_s = (clock::wall_ns() - frame.grid.stamp_ns) * 1e-9;
    scene.path_base = frame.path;
    scene.goal_base = frame.goal;
    scene.state = frame.state;
    scene.command = frame.command;
    if (fresh) ++frames;
    scene.frame = frames;
    const cv::Mat& img = renderer.render(scene);

    if (o.headless) {
      if ((frames - 1) % static_cast<std::uint64_t>(o.every) != 0) continue;
      char name[64];
      std::snprintf(name, sizeof name, "frame_%06llu.png", static_cast<unsigned long long>(frames));
      const std::string file = (fs::path(o.out_dir) / name).string();
      bool ok = false;
      try {
        ok = cv::imwrite(file, img, png_params);
      } catch (const cv::Exception& e) {
        KART_LOG_WARN(kLog, "%s: %s", file.c_str(), e.what());
      }
      if (!ok) throw std::runtime_error("kart view: cannot write " + file);
      ++written;
      print_line({{"event", "frame"},
                  {"index", frames},
                  {"file", file},
                  {"grid_age_s", age_value(scene.grid_age_s)},
                  {"path_points", frame.path.size()}});
      if (o.max_frames > 0 && written >= static_cast<std::uint64_t>(o.max_frames)) break;
    } else {
      if (!window_open) {
        cv::namedWindow(kWindow, cv::WINDOW_AUTOSIZE);
        window_open = true;
      }
      cv::imshow(kWindow, img);
      const int key = cv::waitKey(1);
      if (key == 'q' || key == 27) break;
      if (cv::getWindowProperty(kWindow, cv::WND_PROP_VISIBLE) < 1.0) break;  // closed by the user
      if (fresh) ++written;
      if (o.max_frames > 0 && written >= static_cast<std::uint64_t>(o.max_frames)) break;
    }
  }
  if (window_open) cv::destroyAllWindows();
  std::uint64_t grids = 0, malformed = 0;
  {
    std::lock_guard<std::mutex> lock(latest.mutex);
    grids = latest.grids;
    malformed = latest.malformed;
  }
  print_line({{"event", "done"},
              {"frames", frames},
              {o.headless ? "written" : "shown", written},
              {"grids_received", grids},
              {"grids_malformed", malformed}});
  (void)grid_reader;
  (void)path_reader;
  (void)goal_reader;
  (void)state_reader;
  (void)cmd_reader;
  return code;
}

}  // namespace kart::view
