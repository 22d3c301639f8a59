// kart-can-probe: exercises the kart's CAN stack on a real bus, standalone (it links kart_can only, so that it
// runs inside a minimal VM next to can-utils). Modes:
//   open           --bus URI                       open the bus and report (a clear error when it cannot)
//   send-commands  --bus URI --count N --rate-hz R  send N KART_CMD frames at R Hz, then stop
//   print-commands --count N                        print KART_CMD frames in cansend format (for scripted peers)
//   watchdog       --bus URI [--out-bus URI]        read KART_CMD frames, run the watchdog, send its setpoints
//   check-log      --log FILE                       check a candump -L log of send-commands against the DBC
//   check-trip     --log FILE --in-if IF --out-if IF  check that the watchdog's brake frames came in time
//   print-feedback --count N                        print KART_FEEDBACK frames (the kart's side, for canplayer)
//   check-driver   --log FILE --if IF               check the driver participant's frames: latched, driving the
//                                                   commanded setpoints after a re-arm, then braking when they stop
// Every mode prints one summary line starting with its name in capitals; exit code 0 = success.
#include <CLI/CLI.hpp>

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kart/can/bus.hpp"
#include "kart/can/codec.hpp"
#include "kart/drive/watchdog.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"

namespace {
using namespace kart::can;
using namespace kart::drive;

struct CommandOptions {
  double speed_mps = 4.5;
  double steering_rad = -0.12;
  double brake_fraction = 0.0;
  int source_seq = 0;
};

DriveCommand make_command(const CommandOptions& o, int i) {
  DriveCommand c;
  c.steering_rad = o.steering_rad;
  c.speed_mps = o.speed_mps;
  c.brake_fraction = o.brake_fraction;
  c.mode = DriveMode::autonomous;
  c.source_seq = static_cast<std::uint8_t>(o.source_seq + i);
  return c;
}

void sleep_until_ns(std::int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1000000000), static_cast<long>(t_ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

struct LogLine {
  double t_s = 0;
  std::string iface;
  CanFrame frame;
};
/// Parses "(1700000000.123456) vcan0 100#0011..." (candump -L).
std::optional<LogLine> parse_candump_line(const std::string& line) {
  if (line.size() < 4 || line[0] != '(') return std::nullopt;
  const auto close = line.find(')');
  if (close == std::string::npos) return std::nullopt;
  LogLine l;
  try {
    l.t_s = std::stod(line.substr(1, close - 1));
  } catch (...) {
    return std::nullopt;
  }
  const auto sp1 = line.find_first_not_of(' ', close + 1);
  if (sp1 == std::string::npos) return std::nullopt;
  const auto sp2 = line.find(' ', sp1);
  if (sp2 == std::string::npos) return std::nullopt;
  l.iface = line.substr(sp1, sp2 - sp1);
  std::string text = line.substr(sp2 + 1);
  while (!text.empty() && (text.back() == '\r' || text.back() == ' ')) text.pop_back();
  const auto f = parse_cansend_string(text);
  if (!f) return std::nullopt;
  l.frame = *f;
  return l;
}

int cmd_open(const std::string& uri) {
  auto bus = open_bus(uri);
  std::printf("OPEN OK %s fd=%d\n", uri.c_str(), bus->fd());
  return 0;
}

int cmd_send(const std::string& uri, const std::string& dbc, int count, double rate_hz, const CommandOptions& o) {
  auto bus = open_bus(uri);
  KartDbcCodec codec(load_dbc_file(dbc));
  const std::int64_t period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  std::int64_t next = kart::clock::mono_ns();
  int errors = 0;
  for (int i = 0; i < count; ++i) {
    sleep_until_ns(next);
    next += period_ns;
    for (const CanFrame& f : codec.encode_command(make_command(o, i)))
      if (!bus->send(f)) ++errors;
  }
  std::printf("SEND-COMMANDS sent=%llu errors=%d bus_off=%d\n",
              static_cast<unsigned long long>(bus->stats().sent), errors, bus->stats().bus_off ? 1 : 0);
  return errors == 0 ? 0 : 1;
}

/// Prints frames in cansend format, or as a candump -L log (timestamps period_ms apart) for canplayer.
int cmd_print(const std::string& dbc, int count, int first_counter, const CommandOptions& o,
              const std::string& log_iface, double period_ms) {
  KartDbcCodec codec(load_dbc_file(dbc));
  for (int i = 0; i < count; ++i) {
    const std::string f = to_cansend_string(
        codec.encode_command_frame(make_command(o, i), static_cast<std::uint8_t>((first_counter + i) & 15)));
    if (log_iface.empty()) std::printf("%s\n", f.c_str());
    else std::printf("(%.6f) %s %s\n", 1.0 + i * period_ms * 1e-3, log_iface.c_str(), f.c_str());
  }
  return 0;
}

/// Prints KART_FEEDBACK frames as the kart's controller sends them (standing still by default), in cansend format
/// or as a candump -L log for canplayer.
int cmd_print_feedback(const std::string& dbc, int count, double speed_mps, double steering_rad,
                       const std::string& log_iface, double period_ms) {
  KartDbcCodec codec(load_dbc_file(dbc));
  VehicleFeedback fb;
  fb.speed_mps = speed_mps;
  fb.steering_rad = steering_rad;
  fb.has_steering = true;
  fb.state = ControllerState::ready;
  for (int i = 0; i < count; ++i) {
    const std::string f = to_cansend_string(codec.encode_feedback_frame(fb, static_cast<std::uint8_t>(i & 15)));
    if (log_iface.empty()) std::printf("%s\n", f.c_str());
    else std::printf("(%.6f) %s %s\n", 1.0 + i * period_ms * 1e-3, log_iface.c_str(), f.c_str());
  }
  return 0;
}

int cmd_watchdog(const std::string& in_uri, std::string out_uri, const std::string& dbc, double timeout_ms,
                 double rate_hz, double duration_s, bool start_armed, bool arm_on_first) {
  if (out_uri.empty()) out_uri = in_uri;
  auto in = open_bus(in_uri);
  std::unique_ptr<Bus> out_owned;
  Bus* out = in.get();
  if (out_uri != in_uri) {
    out_owned = open_bus(out_uri);
    out = out_owned.get();
  }
  KartDbcCodec rx_codec(load_dbc_file(dbc));
  KartDbcCodec tx_codec(rx_codec.database());
  WatchdogParams wp;
  wp.timeout_s = timeout_ms * 1e-3;
  wp.sequence_modulus = 16;
  wp.start_armed = start_armed || arm_on_first;
  kart::VehicleParams vehicle;
  // With --arm-on-first-command the watchdog (armed) starts with the first valid command; nothing is sent before.
  std::optional<Watchdog> wd;
  if (!arm_on_first) wd.emplace(wp, vehicle);
  std::uint64_t by_verdict[6] = {};
  std::uint64_t rx = 0, brake_frames = 0;
  const std::int64_t period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  const std::int64_t t0 = kart::clock::mono_ns();
  const std::int64_t end = t0 + static_cast<std::int64_t>(duration_s * 1e9);
  std::int64_t next_tick = t0;
  WatchdogState last_state = wd ? wd->state() : WatchdogState::latched;
  std::printf("WATCHDOG-START state=%s timeout_ms=%.0f period_ms=%.1f\n",
              wd ? to_string(last_state) : "waiting-for-first-command", timeout_ms, period_ns * 1e-6);
  std::fflush(stdout);
  while (true) {
    std::int64_t now = kart::clock::mono_ns();
    if (now >= end) break;
    // Tick on the grid, and also right after the watchdog's deadline so that the first brake frame is not held
    // back until the next grid tick.
    const bool deadline_passed = wd && now > wd->trip_deadline_ns();
    if ((now >= next_tick || deadline_passed) && wd) {
      const WatchdogOutput o = wd->tick(now);
      if (o.state != last_state) {
        std::printf("WATCHDOG-STATE t_ms=%.1f %s -> %s cause=%s\n", (now - t0) * 1e-6, to_string(last_state),
                    to_string(o.state), to_string(o.cause));
        std::fflush(stdout);
        last_state = o.state;
      }
      for (const CanFrame& f : tx_codec.encode_command(o.setpoint)) out->send(f);
      if (o.state != WatchdogState::armed) ++brake_frames;
      if (now >= next_tick) next_tick += period_ns;
      if (next_tick < now) next_tick = now + period_ns;  // never try to catch up a backlog of ticks
      continue;
    }
    if (now >= next_tick) next_tick = now + period_ns;  // not started yet
    std::int64_t wake = std::min(next_tick, end);
    if (wd && wd->trip_deadline_ns() < wake) wake = wd->trip_deadline_ns() + 1;
    const auto f = in->receive(std::chrono::nanoseconds(std::max<std::int64_t>(0, wake - now)));
    if (!f) continue;
    ++rx;
    DriveCommand c;
    CommandCheck check;
    if (!rx_codec.decode_command(*f, c, check)) {
      ++by_verdict[static_cast<int>(check.verdict)];
      std::printf("REJECTED %s %s\n", to_cansend_string(*f).c_str(), to_string(check.verdict));
      std::fflush(stdout);
      continue;
    }
    ++by_verdict[0];
    CommandArrival a;
    a.command = c;
    a.arrival_ns = kart::clock::mono_ns();
    a.sequence = check.counter;
    if (!wd) {
      wd.emplace(wp, vehicle);
      last_state = wd->state();
      next_tick = a.arrival_ns;
      std::printf("WATCHDOG-STATE t_ms=%.1f first command: armed\n", (a.arrival_ns - t0) * 1e-6);
      std::fflush(stdout);
    }
    wd->on_command(a);
  }
  const auto& s = rx_codec.stats();
  std::printf("WATCHDOG rx=%llu valid=%llu unknown_id=%llu bad_length=%llu bad_crc=%llu repeated_counter=%llu "
              "bad_value=%llu trips=%llu brake_frames=%llu final_state=%s cause=%s bus_errors=%llu\n",
              static_cast<unsigned long long>(rx), static_cast<unsigned long long>(by_verdict[0]),
              static_cast<unsigned long long>(s.unknown_id), static_cast<unsigned long long>(s.bad_length),
              static_cast<unsigned long long>(s.bad_crc), static_cast<unsigned long long>(s.repeated_counter),
              static_cast<unsigned long long>(s.bad_value), static_cast<unsigned long long>(wd ? wd->stats().trips : 0),
              static_cast<unsigned long long>(brake_frames), wd ? to_string(wd->state()) : "never-armed",
              wd ? to_string(wd->cause()) : "none",
              static_cast<unsigned long long>(in->stats().send_errors + out->stats().send_errors +
                                              in->stats().error_frames));
  return 0;
}

int cmd_check_log(const std::string& dbc, const std::string& path, int expect_count, const CommandOptions& o) {
  KartDbcCodec codec(load_dbc_file(dbc));
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  int frames = 0, ok = 0, bad = 0, out_of_sequence = 0;
  int expected_seq = o.source_seq;
  const double speed_tol = 0.0005 + 1e-9, steer_tol = 0.00005 + 1e-9;
  while (std::getline(in, line)) {
    const auto l = parse_candump_line(line);
    if (!l) continue;
    ++frames;
    DriveCommand c;
    CommandCheck check;
    const bool decoded = codec.decode_command(l->frame, c, check);
    const bool values = decoded && std::fabs(c.speed_mps - o.speed_mps) <= speed_tol &&
                        std::fabs(c.steering_rad - o.steering_rad) <= steer_tol && c.mode == DriveMode::autonomous &&
                        !c.stop_request && c.source_seq == static_cast<std::uint8_t>(expected_seq);
    if (decoded && !check.counter_in_sequence) ++out_of_sequence;
    if (values) {
      ++ok;
    } else {
      ++bad;
      std::printf("BAD-FRAME %s verdict=%s speed=%.4f steering=%.5f seq=%u\n", to_cansend_string(l->frame).c_str(),
                  to_string(check.verdict), c.speed_mps, c.steering_rad, c.source_seq);
    }
    ++expected_seq;
  }
  const bool pass = bad == 0 && out_of_sequence == 0 && ok == expect_count;
  std::printf("CHECK-LOG frames=%d ok=%d bad=%d out_of_sequence=%d expected=%d %s\n", frames, ok, bad,
              out_of_sequence, expect_count, pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

int cmd_check_trip(const std::string& dbc, const std::string& path, const std::string& in_if,
                   const std::string& out_if, double timeout_ms, double period_ms, double slack_ms) {
  KartDbcCodec in_codec(load_dbc_file(dbc));
  KartDbcCodec out_codec(in_codec.database());
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  // The stream "stops" at the first valid command followed by a gap longer than the timeout (or the last one):
  // the watchdog must brake after that command, within timeout + one period, and not before.
  std::vector<double> commands_s;
  std::vector<std::pair<double, DriveMode>> out_frames;
  std::string line;
  while (std::getline(in, line)) {
    const auto l = parse_candump_line(line);
    if (!l) continue;
    DriveCommand c;
    CommandCheck check;
    if (l->iface == in_if) {
      if (in_codec.decode_command(l->frame, c, check)) commands_s.push_back(l->t_s);
    } else if (l->iface == out_if && out_codec.decode_command(l->frame, c, check)) {
      out_frames.emplace_back(l->t_s, c.mode);
    }
  }
  std::optional<double> stop_s, first_brake_s;
  double max_gap_ms = 0.0;
  for (std::size_t i = 0; i < commands_s.size(); ++i) {
    const double gap_ms = i + 1 < commands_s.size() ? (commands_s[i + 1] - commands_s[i]) * 1e3 : 1e9;
    if (gap_ms > timeout_ms) {
      stop_s = commands_s[i];
      break;
    }
    max_gap_ms = std::max(max_gap_ms, gap_ms);
  }
  int armed_out = 0, brake_out = 0, early_brakes = 0;
  for (const auto& [t, mode] : out_frames) {
    if (mode == DriveMode::autonomous) {
      ++armed_out;
    } else if (mode == DriveMode::controlled_stop) {
      if (stop_s && t > *stop_s) {
        ++brake_out;
        if (!first_brake_s) first_brake_s = t;
      } else {
        ++early_brakes;
      }
    }
  }
  const double limit_ms = timeout_ms + period_ms + slack_ms;
  const double delta_ms = (stop_s && first_brake_s) ? (*first_brake_s - *stop_s) * 1e3 : -1.0;
  const bool pass = !commands_s.empty() && armed_out > 0 && brake_out > 0 && early_brakes == 0 &&
                    delta_ms > timeout_ms && delta_ms <= limit_ms;
  std::printf("CHECK-TRIP commands=%zu largest_gap_ms=%.1f armed_frames=%d brake_frames=%d early_brakes=%d "
              "last_command_to_brake_ms=%.1f window_ms=(%.0f, %.0f] %s\n", commands_s.size(), max_gap_ms, armed_out,
              brake_out, early_brakes, delta_ms, timeout_ms, limit_ms, pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

/// Checks the driver participant's KART_CMD frames on one interface (candump -L): every frame decodes (CRC, length,
/// values) with its rolling counter in sequence; the run starts latched (controlled stop, brake held); after the
/// re-arm it drives (autonomous frames with the commanded speed); when the commands stop it brakes (controlled
/// stop) within one period plus slack of its last autonomous frame and stays braking to the end of the log (an
/// e-stop as it exits). Frames with other ids (the kart's feedback) are counted and left out.
int cmd_check_driver(const std::string& dbc, const std::string& path, const std::string& iface, double speed_mps,
                     double period_ms, double slack_ms) {
  KartDbcCodec codec(load_dbc_file(dbc));
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  struct Out {
    double t_s;
    DriveCommand c;
  };
  std::vector<Out> frames;
  int bad = 0, out_of_sequence = 0, others = 0;
  std::string line;
  while (std::getline(in, line)) {
    const auto l = parse_candump_line(line);
    if (!l || l->iface != iface) continue;
    DriveCommand c;
    CommandCheck check;
    if (!codec.decode_command(l->frame, c, check)) {
      if (check.verdict == FrameVerdict::unknown_id) {  // another node's frame (the kart's feedback)
        ++others;
        continue;
      }
      ++bad;
      std::printf("BAD-FRAME %s verdict=%s\n", to_cansend_string(l->frame).c_str(), to_string(check.verdict));
      continue;
    }
    if (!frames.empty() && !check.counter_in_sequence) ++out_of_sequence;
    frames.push_back({l->t_s, c});
  }
  // Phases: latched (controlled stop, brake on) until the first autonomous frame; driving; braking after the last.
  std::size_t first_drive = frames.size(), last_drive = frames.size();
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].c.mode == DriveMode::autonomous) {
      if (first_drive == frames.size()) first_drive = i;
      last_drive = i;
    }
  int latched_ok = 0, latched_bad = 0, drive_ok = 0, drive_bad = 0, brake_ok = 0, brake_bad = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const DriveCommand& c = frames[i].c;
    // Braking: a controlled stop, or the e-stop the driver sends as it exits.
    const bool braking = (c.mode == DriveMode::controlled_stop || c.mode == DriveMode::estop) &&
                         c.brake_fraction > 0.0 && c.speed_mps == 0.0;
    if (i < first_drive) {
      (braking ? latched_ok : latched_bad)++;
    } else if (i <= last_drive) {
      const bool driving = c.mode == DriveMode::autonomous && std::fabs(c.speed_mps - speed_mps) <= 0.0015 &&
                           c.brake_fraction == 0.0 && !c.stop_request;
      (driving ? drive_ok : drive_bad)++;
    } else {
      (braking ? brake_ok : brake_bad)++;
    }
  }
  const double gap_ms = last_drive + 1 < frames.size() ? (frames[last_drive + 1].t_s - frames[last_drive].t_s) * 1e3
                                                       : -1.0;
  const double drive_s = first_drive < frames.size() ? frames[last_drive].t_s - frames[first_drive].t_s : 0.0;
  const bool pass = bad == 0 && out_of_sequence == 0 && latched_ok > 0 && latched_bad == 0 && drive_ok > 0 &&
                    drive_bad == 0 && brake_ok > 0 && brake_bad == 0 && gap_ms > 0.0 &&
                    gap_ms <= period_ms + slack_ms;
  std::printf("CHECK-DRIVER frames=%zu other_ids=%d bad=%d out_of_sequence=%d latched=%d/%d driving=%d/%d (%.2f s) braking=%d/%d "
              "last_drive_to_brake_ms=%.1f limit_ms=%.0f %s\n",
              frames.size(), others, bad, out_of_sequence, latched_ok, latched_ok + latched_bad, drive_ok,
              drive_ok + drive_bad, drive_s, brake_ok, brake_ok + brake_bad, gap_ms, period_ms + slack_ms,
              pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"kart-can-probe: exercise the kart's CAN codecs, watchdog and bus backends on a real bus"};
  app.require_subcommand(1);
  std::string log_iface;
  std::string bus, out_bus, dbc = "kart.dbc", log_path, in_if = "vcan0", out_if = "vcan1", level = "warn";
  int count = 10, first_counter = 0;
  double rate_hz = 50.0, timeout_ms = 150.0, duration_s = 3.0, period_ms = 20.0, slack_ms = 0.0;
  bool start_armed = false, arm_on_first = false;
  CommandOptions co;
  app.add_option("--log-level", level, "debug, info, warn or error")->capture_default_str();
  auto add_cmd = [&](CLI::App* s) {
    s->add_option("--speed-mps", co.speed_mps)->capture_default_str();
    s->add_option("--steering-rad", co.steering_rad)->capture_default_str();
    s->add_option("--source-seq", co.source_seq, "source tag of the first frame (then +1 per frame)")
        ->capture_default_str();
  };
  auto* open = app.add_subcommand("open", "open a bus and report");
  open->add_option("--bus", bus)->required();
  auto* send = app.add_subcommand("send-commands", "send KART_CMD frames at a fixed rate, then stop");
  send->add_option("--bus", bus)->required();
  send->add_option("--dbc", dbc)->capture_default_str();
  send->add_option("--count", count)->capture_default_str();
  send->add_option("--rate-hz", rate_hz)->capture_default_str()->check(CLI::Range(1.0, 1000.0));
  add_cmd(send);
  auto* print = app.add_subcommand("print-commands", "print KART_CMD frames in cansend format");
  print->add_option("--dbc", dbc)->capture_default_str();
  print->add_option("--count", count)->capture_default_str();
  print->add_option("--first-counter", first_counter)->capture_default_str();
  print->add_option("--log-interface", log_iface, "print a candump -L log on this interface (for canplayer)");
  print->add_option("--period-ms", period_ms, "timestamp spacing of the log")->capture_default_str();
  add_cmd(print);
  auto* wdog = app.add_subcommand("watchdog", "read commands, run the watchdog, send its setpoints");
  wdog->add_option("--bus", bus, "where the commands come from")->required();
  wdog->add_option("--out-bus", out_bus, "where the setpoints go (default: --bus)");
  wdog->add_option("--dbc", dbc)->capture_default_str();
  wdog->add_option("--timeout-ms", timeout_ms)->capture_default_str()->check(CLI::Range(1.0, 5000.0));
  wdog->add_option("--rate-hz", rate_hz)->capture_default_str()->check(CLI::Range(1.0, 1000.0));
  wdog->add_option("--duration-s", duration_s)->capture_default_str();
  wdog->add_flag("--start-armed", start_armed, "start armed instead of latched");
  wdog->add_flag("--arm-on-first-command", arm_on_first, "start the watchdog, armed, at the first valid command");
  auto* check = app.add_subcommand("check-log", "check a candump -L log of send-commands against the DBC");
  check->add_option("--dbc", dbc)->capture_default_str();
  check->add_option("--log", log_path)->required();
  check->add_option("--expect-count", count)->capture_default_str();
  add_cmd(check);
  auto* trip = app.add_subcommand("check-trip", "check the watchdog's brake frames in a candump -L log");
  trip->add_option("--dbc", dbc)->capture_default_str();
  trip->add_option("--log", log_path)->required();
  trip->add_option("--in-if", in_if)->capture_default_str();
  trip->add_option("--out-if", out_if)->capture_default_str();
  trip->add_option("--timeout-ms", timeout_ms)->capture_default_str();
  trip->add_option("--period-ms", period_ms)->capture_default_str();
  trip->add_option("--slack-ms", slack_ms, "scheduling allowance added to timeout + period")->capture_default_str();
  double fb_speed_mps = 0.0, fb_steering_rad = 0.0, drive_speed_mps = 6.85;
  std::string iface = "vcan0";
  auto* printfb = app.add_subcommand("print-feedback", "print KART_FEEDBACK frames in cansend format");
  printfb->add_option("--dbc", dbc)->capture_default_str();
  printfb->add_option("--count", count)->capture_default_str();
  printfb->add_option("--speed-mps", fb_speed_mps, "measured speed")->capture_default_str();
  printfb->add_option("--steering-rad", fb_steering_rad, "measured steering angle")->capture_default_str();
  printfb->add_option("--log-interface", log_iface, "print a candump -L log on this interface (for canplayer)");
  printfb->add_option("--period-ms", period_ms, "timestamp spacing of the log")->capture_default_str();
  auto* drv = app.add_subcommand("check-driver", "check the driver participant's frames in a candump -L log");
  drv->add_option("--dbc", dbc)->capture_default_str();
  drv->add_option("--log", log_path)->required();
  drv->add_option("--if", iface, "the driver's interface")->capture_default_str();
  drv->add_option("--speed-mps", drive_speed_mps, "the commanded speed")->capture_default_str();
  drv->add_option("--period-ms", period_ms, "the driver's frame period")->capture_default_str();
  drv->add_option("--slack-ms", slack_ms, "scheduling allowance added to one period")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    kart::log::set_level(kart::log::parse_level(level.c_str()));
    if (*open) return cmd_open(bus);
    if (*send) return cmd_send(bus, dbc, count, rate_hz, co);
    if (*print) return cmd_print(dbc, count, first_counter, co, log_iface, period_ms);
    if (*wdog) return cmd_watchdog(bus, out_bus, dbc, timeout_ms, rate_hz, duration_s, start_armed, arm_on_first);
    if (*check) return cmd_check_log(dbc, log_path, count, co);
    if (*trip) return cmd_check_trip(dbc, log_path, in_if, out_if, timeout_ms, period_ms, slack_ms);
    if (*printfb) return cmd_print_feedback(dbc, count, fb_speed_mps, fb_steering_rad, log_iface, period_ms);
    if (*drv) return cmd_check_driver(dbc, log_path, iface, drive_speed_mps, period_ms, slack_ms);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ERROR: %s\n", e.what());
    return 2;
  }
  return 1;
}
