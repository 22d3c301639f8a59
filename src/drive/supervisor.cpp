#include "kart/drive/supervisor.hpp"

#include <algorithm>
#include <utility>

#include "kart/common/log.hpp"

namespace kart::drive {
namespace {
constexpr const char* kLog = "driver";

std::uint8_t stop_state_of(WatchdogState s) {
  switch (s) {
    case WatchdogState::armed: return 0;
    case WatchdogState::tripped: return 1;
    case WatchdogState::latched: return 2;
  }
  return 2;
}
}  // namespace

const char* to_string(StopSteering s) {
  switch (s) {
    case StopSteering::none: return "none";
    case StopSteering::along_path: return "steering along the last planned path";
    case StopSteering::held_no_path: return "no fresh planned path, steering held";
    case StopSteering::held_planner_stop: return "the planner asked for the stop, steering held";
  }
  return "?";
}

void DriveParams::validate() const {
  config::require_that(!bus.empty(), "can", "bus", "must not be empty");
  config::require_that(!dbc.empty(), "can", "dbc", "must not be empty");
  config::require_that(send_rate_hz >= 1.0 && send_rate_hz <= 1000.0, "can", "send_rate_hz", "must be in [1, 1000] Hz");
  config::require_that(1.0 / send_rate_hz < watchdog.timeout_s, "can", "send_rate_hz",
                       "the send period must be shorter than watchdog.timeout_s");
  watchdog.validate();
  stop_path.validate();
}

DriveParams load_drive_params(config::Reader& r) {
  DriveParams p;
  r.get("bus", p.bus);
  r.get("dbc", p.dbc);
  r.get("send_rate_hz", p.send_rate_hz);
  if (r.has("watchdog")) {
    config::Reader w = r.child("watchdog");
    p.watchdog = load_watchdog_params(w);
  }
  if (r.has("stop_path")) {
    config::Reader s = r.child("stop_path");
    p.stop_path = control::load_stop_path_params(s);
  }
  r.finish();
  p.validate();
  return p;
}

Supervisor::Supervisor(const DriveParams& params, const VehicleParams& vehicle,
                       std::unique_ptr<can::VehicleCodec> codec)
    : params_(params),
      vehicle_(vehicle),
      codec_(std::move(codec)),
      watchdog_(params.watchdog, vehicle),
      stop_path_(vehicle, params.stop_path) {
  if (!codec_) throw std::invalid_argument("drive supervisor: no vehicle codec");
}

CommandResult Supervisor::on_command(const CommandIn& c, std::int64_t now_mono_ns, std::int64_t now_wall_ns) {
  CommandResult result;
  ++stats_.commands_received;
  result.age_s = static_cast<double>(now_wall_ns - c.stamp_wall_ns) * 1e-9;
  if (c.source.checked && !c.source.from_own_clouds) {
    ++stats_.commands_rejected;
    ++stats_.rejected_foreign;
    result.verdict = CommandVerdict::foreign;
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "command rejected: not derived from this driver's clouds");
    return result;
  }
  // A command naming a cloud not sent yet is forged or corrupt; taken as new, it would also make every real
  // command after it look old (and so stop the kart) until the clouds caught up with its number.
  if (c.source.checked && c.sequence > c.source.newest_cloud_seq) {
    ++stats_.commands_rejected;
    ++stats_.rejected_ahead;
    result.verdict = CommandVerdict::ahead_of_clouds;
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "command rejected: it names cloud %lld, the newest sent is %lld",
                          static_cast<long long>(c.sequence),
                          static_cast<long long>(c.source.newest_cloud_seq));
    return result;
  }
  CommandArrival a;
  a.arrival_ns = now_mono_ns;
  a.command.steering_rad = c.steering_rad;
  a.command.speed_mps = c.speed_mps;
  // A stop the planner commands (speed 0 with a deceleration) brakes in proportion to the deceleration.
  a.command.brake_fraction = (c.speed_mps <= 0.0 && c.acceleration_mps2 < 0.0)
                                 ? std::min(1.0, -c.acceleration_mps2 / vehicle_.max_decel_mps2)
                                 : 0.0;
  a.command.mode = can::DriveMode::autonomous;
  a.command.stop_request = false;
  const auto seq = static_cast<std::uint32_t>(c.sequence);  // the watchdog's sequences are 32-bit
  a.command.source_seq = static_cast<std::uint8_t>(seq & 0xFF);
  a.sequence = seq;
  a.source_age_s = result.age_s;
  result.rejection = watchdog_.on_command(a);
  if (result.rejection != Rejection::none) {
    ++stats_.commands_rejected;
    result.verdict = CommandVerdict::rejected;
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "command %u rejected: %s (age %.3f s)", seq,
                          to_string(result.rejection), result.age_s);
    return result;
  }
  last_seq_ = seq;
  have_seq_ = true;
  return result;
}

bool Supervisor::on_path(const std::vector<control::PathPoint>& points_base, std::int64_t stamp_wall_ns) {
  const bool placed = stop_path_.on_path(points_base, stamp_wall_ns);
  if (!placed) ++stats_.paths_unplaced;
  return placed;
}

RequestResult Supervisor::on_request(std::uint8_t kind, std::uint32_t trip_count, std::int64_t now_mono_ns) {
  RequestResult r;
  if (kind == static_cast<std::uint8_t>(RequestKind::stop)) {
    watchdog_.estop(now_mono_ns);
    r.verdict = RequestVerdict::stopped;
  } else if (kind == static_cast<std::uint8_t>(RequestKind::rearm)) {
    // A re-arm answers one trip: an operator who has not seen the latest one cannot release the kart from it.
    if (trip_count != watchdog_.stats().trips) {
      r.verdict = RequestVerdict::wrong_trip_count;
    } else {
      r.rearm = watchdog_.request_rearm(now_mono_ns);
      r.verdict = RequestVerdict::rearm_answered;
    }
  }
  return r;
}

bool Supervisor::on_frame(const can::CanFrame& frame, std::int64_t now_mono_ns, std::int64_t now_wall_ns) {
  if (frame.error) return false;
  can::VehicleFeedback fb = feedback_;
  if (!codec_->decode_feedback(frame, fb)) return false;
  feedback_ = fb;
  ++stats_.feedback_received;
  watchdog_.on_feedback(fb.speed_mps, now_mono_ns);
  stop_path_.on_odometry(fb.speed_mps, fb.has_steering ? fb.steering_rad : last_setpoint_.steering_rad, now_wall_ns);
  return true;
}

void Supervisor::estop(std::int64_t now_mono_ns) { watchdog_.estop(now_mono_ns); }

TickOutput Supervisor::tick(std::int64_t now_mono_ns, std::int64_t now_wall_ns) {
  TickOutput t;
  const WatchdogOutput out = watchdog_.tick(now_mono_ns);
  t.state = out.state;
  t.cause = out.cause;
  t.changed = out.state != last_state_ || out.cause != last_cause_;
  last_state_ = out.state;
  last_cause_ = out.cause;
  can::DriveCommand sp = out.setpoint;
  if (out.state == WatchdogState::armed) {
    stop_path_.end_stop();
    steering_ = StopSteering::none;
  } else {
    if (!stop_path_.stopping()) {
      // Along the path when the commands stopped coming (or the operator stopped the kart); not when the planner
      // itself asked for the stop: its last path then led to what made it stop (a dead end, a wall).
      const bool follow = out.cause == TripCause::no_command || out.cause == TripCause::estop;
      stop_path_.begin_stop(now_wall_ns, follow);
      steering_ = stop_path_.following() ? StopSteering::along_path
                  : follow               ? StopSteering::held_no_path
                                         : StopSteering::held_planner_stop;
      t.stop_began = true;
    }
    // (Within the vehicle's steering range: the follower clamps as pure pursuit does.)
    if (const auto steer = stop_path_.steering()) sp.steering_rad = *steer;
  }
  t.steering = steering_;
  // The frame names the newest command received, also while braking, so a peer can trace and pace on it.
  if (have_seq_) sp.source_seq = static_cast<std::uint8_t>(last_seq_ & 0xFF);
  t.setpoint = sp;
  t.frames = codec_->encode_command(sp);
  last_setpoint_ = sp;
  return t;
}

VehicleStatus Supervisor::status() const {
  VehicleStatus s;
  s.speed_mps = feedback_.speed_mps;
  s.steering_rad = feedback_.has_steering ? feedback_.steering_rad : last_setpoint_.steering_rad;
  s.commanded_speed_mps = last_setpoint_.speed_mps;
  s.commanded_steering_rad = last_setpoint_.steering_rad;
  s.armed = last_state_ == WatchdogState::armed;
  s.stop_state = stop_state_of(last_state_);
  s.stop_cause = last_state_ == WatchdogState::armed ? "" : to_string(last_cause_);
  s.trip_count = static_cast<std::uint32_t>(watchdog_.stats().trips);
  s.commands_received = static_cast<std::uint32_t>(stats_.commands_received);
  s.commands_rejected = static_cast<std::uint32_t>(stats_.commands_rejected);
  s.feedback_received = static_cast<std::uint32_t>(stats_.feedback_received);
  s.source_seq = last_seq_;
  return s;
}

}  // namespace kart::drive
