#include "kart/drive/watchdog.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "kart/common/log.hpp"

namespace kart::drive {

const char* to_string(WatchdogState s) {
  switch (s) {
    case WatchdogState::armed: return "armed";
    case WatchdogState::tripped: return "tripped";
    case WatchdogState::latched: return "latched";
  }
  return "?";
}
const char* to_string(TripCause c) {
  switch (c) {
    case TripCause::none: return "none";
    case TripCause::startup: return "startup";
    case TripCause::no_command: return "no_command";
    case TripCause::bad_command: return "bad_command";
    case TripCause::stop_requested: return "stop_requested";
    case TripCause::estop: return "estop";
  }
  return "?";
}
const char* to_string(Rejection r) {
  switch (r) {
    case Rejection::none: return "none";
    case Rejection::too_old: return "too_old";
    case Rejection::repeated_sequence: return "repeated_sequence";
    case Rejection::old_sequence: return "old_sequence";
    case Rejection::not_finite: return "not_finite";
  }
  return "?";
}
const char* to_string(RearmResult r) {
  switch (r) {
    case RearmResult::accepted: return "accepted";
    case RearmResult::already_armed: return "already_armed";
    case RearmResult::still_braking: return "still_braking";
    case RearmResult::not_at_standstill: return "not_at_standstill";
    case RearmResult::no_fresh_commands: return "no_fresh_commands";
  }
  return "?";
}

// --- params ----------------------------------------------------------------------------------------
void WatchdogParams::validate() const {
  const std::string w = "can.watchdog";
  config::require_that(timeout_s > 0.0 && timeout_s <= 5.0, w, "timeout_s", "must be in (0, 5] s");
  config::require_that(max_command_age_s > 0.0 && max_command_age_s <= 10.0, w, "max_command_age_s",
                       "must be in (0, 10] s");
  config::require_that(standstill_speed_mps >= 0.0 && standstill_speed_mps <= 1.0, w, "standstill_speed_mps",
                       "must be in [0, 1] m/s");
  config::require_that(feedback_timeout_s > 0.0, w, "feedback_timeout_s", "must be positive");
  config::require_that(rearm_min_commands >= 1 && rearm_min_commands <= 1000, w, "rearm_min_commands",
                       "must be in 1..1000");
  config::require_that(hold_brake_fraction >= 0.0 && hold_brake_fraction <= 1.0, w, "hold_brake_fraction",
                       "must be in [0, 1]");
  config::require_that(sequence_modulus == 0 || sequence_modulus >= 4, w, "sequence_modulus",
                       "must be 0 (32-bit sequences) or at least 4");
}

WatchdogParams load_watchdog_params(config::Reader& r) {
  WatchdogParams p;
  r.get("timeout_s", p.timeout_s);
  r.get("max_command_age_s", p.max_command_age_s);
  r.get("standstill_speed_mps", p.standstill_speed_mps);
  r.get("feedback_timeout_s", p.feedback_timeout_s);
  r.get("rearm_min_commands", p.rearm_min_commands);
  r.get("hold_brake_fraction", p.hold_brake_fraction);
  r.get("sequence_modulus", p.sequence_modulus);
  r.get("start_armed", p.start_armed);
  r.finish();
  p.validate();
  return p;
}

// --- watchdog --------------------------------------------------------------------------------------
namespace {
double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
bool finite(const can::DriveCommand& c) {
  return std::isfinite(c.steering_rad) && std::isfinite(c.speed_mps) && std::isfinite(c.brake_fraction);
}
}  // namespace

Watchdog::Watchdog(const WatchdogParams& params, const VehicleParams& vehicle) : p_(params), v_(vehicle) {
  p_.validate();
  if (p_.start_armed) {
    state_ = WatchdogState::armed;
    cause_ = TripCause::none;
  }
  last_output_.mode = can::DriveMode::controlled_stop;
  last_output_.brake_fraction = p_.hold_brake_fraction;
}

can::DriveCommand Watchdog::clamp(const can::DriveCommand& in, bool& clamped) const {
  can::DriveCommand c = in;
  c.steering_rad = std::clamp(in.steering_rad, -v_.max_steering_rad, v_.max_steering_rad);
  c.speed_mps = std::clamp(in.speed_mps, 0.0, v_.max_speed_mps);
  c.brake_fraction = std::clamp(in.brake_fraction, 0.0, 1.0);
  clamped = c.steering_rad != in.steering_rad || c.speed_mps != in.speed_mps || c.brake_fraction != in.brake_fraction;
  return c;
}

bool Watchdog::sequence_is_new(std::uint32_t seq, Rejection& why) const {
  if (!have_sequence_) return true;
  std::int64_t diff = 0;
  if (p_.sequence_modulus == 0) {
    diff = static_cast<std::int32_t>(seq - last_sequence_);
  } else {
    const std::uint32_t m = p_.sequence_modulus;
    const std::uint32_t d = ((seq % m) + m - (last_sequence_ % m)) % m;
    diff = d > m / 2 ? static_cast<std::int64_t>(d) - m : d;
  }
  if (diff == 0) why = Rejection::repeated_sequence;
  else if (diff < 0) why = Rejection::old_sequence;
  else return true;
  return false;
}

Rejection Watchdog::on_command(const CommandArrival& a) {
  Rejection why = Rejection::none;
  if (!finite(a.command)) {
    ++stats_.bad_commands;
    valid_since_trip_ = 0;
    last_rejection_ = Rejection::not_finite;
    KART_LOG_RATE_LIMITED(log::Level::error, "watchdog",
                          "command with a non-finite value dropped (steering %f rad, speed %f m/s, brake %f)",
                          a.command.steering_rad, a.command.speed_mps, a.command.brake_fraction);
    trip(TripCause::bad_command, a.arrival_ns, "a command with a NaN or infinite value");
    return Rejection::not_finite;
  }
  if (a.source_age_s && (!std::isfinite(*a.source_age_s) || *a.source_age_s > p_.max_command_age_s ||
                         *a.source_age_s < -p_.max_command_age_s)) {
    why = Rejection::too_old;
    ++stats_.rejected_too_old;
    KART_LOG_RATE_LIMITED(log::Level::warn, "watchdog",
                          "command dropped: its source stamp is %.3f s old (limit %.3f s; a negative age is a clock "
                          "skew)", *a.source_age_s, p_.max_command_age_s);
  } else if (!sequence_is_new(a.sequence, why)) {
    if (why == Rejection::repeated_sequence) ++stats_.rejected_repeated;
    else ++stats_.rejected_old_sequence;
    KART_LOG_RATE_LIMITED(log::Level::warn, "watchdog", "command dropped: %s sequence %u (last accepted %u)",
                          to_string(why), a.sequence, last_sequence_);
  }
  if (why != Rejection::none) {
    last_rejection_ = why;
    valid_since_trip_ = 0;
    return why;
  }
  have_sequence_ = true;
  last_sequence_ = a.sequence;
  bool clamped = false;
  last_command_ = clamp(a.command, clamped);
  last_clamped_ = clamped;
  if (clamped) {
    ++stats_.clamped;
    KART_LOG_RATE_LIMITED(log::Level::warn, "watchdog",
                          "setpoint clamped to the vehicle's limits: steering %.4f -> %.4f rad, speed %.3f -> %.3f m/s, "
                          "brake %.3f -> %.3f", a.command.steering_rad, last_command_.steering_rad, a.command.speed_mps,
                          last_command_.speed_mps, a.command.brake_fraction, last_command_.brake_fraction);
  }
  have_command_ = true;
  last_command_ns_ = a.arrival_ns;
  last_rejection_ = Rejection::none;
  ++stats_.accepted;
  const bool stop = a.command.stop_request || a.command.mode == can::DriveMode::controlled_stop ||
                    a.command.mode == can::DriveMode::estop;
  if (stop) {
    valid_since_trip_ = 0;
    trip(TripCause::stop_requested, a.arrival_ns, "the planner requested a stop");
  } else if (state_ != WatchdogState::armed) {
    ++valid_since_trip_;
  }
  return Rejection::none;
}

void Watchdog::on_feedback(double speed_mps, std::int64_t now_ns) {
  if (!std::isfinite(speed_mps)) {
    KART_LOG_RATE_LIMITED(log::Level::warn, "watchdog", "non-finite measured speed ignored");
    return;
  }
  have_feedback_ = true;
  feedback_speed_mps_ = speed_mps;
  feedback_ns_ = now_ns;
}

void Watchdog::estop(std::int64_t now_ns) { trip(TripCause::estop, now_ns, "explicit e-stop"); }

void Watchdog::trip(TripCause cause, std::int64_t now_ns, const char* detail) {
  valid_since_trip_ = 0;
  if (state_ != WatchdogState::armed) {
    // Already stopping: an e-stop still escalates the mode; other causes keep the first one.
    if (cause == TripCause::estop && cause_ != TripCause::estop) {
      cause_ = TripCause::estop;
      KART_LOG_WARN("watchdog", "e-stop while %s: mode escalated to ESTOP", to_string(state_));
    }
    return;
  }
  const bool fresh_fb = have_feedback_ && seconds(now_ns - feedback_ns_) <= p_.feedback_timeout_s;
  state_ = WatchdogState::tripped;
  cause_ = cause;
  trip_ns_ = now_ns;
  trip_speed_mps_ = std::max(0.0, fresh_fb ? feedback_speed_mps_ : last_output_.speed_mps);
  held_steering_rad_ = last_output_.steering_rad;
  ++stats_.trips;
  KART_LOG_WARN("watchdog", "TRIPPED: %s (%s); braking from %.2f m/s at %.2f m/s2, steering held at %.4f rad",
                to_string(cause), detail, trip_speed_mps_, v_.max_decel_mps2, held_steering_rad_);
}

RearmResult Watchdog::request_rearm(std::int64_t now_ns) {
  RearmResult r = RearmResult::accepted;
  const bool fresh_fb = have_feedback_ && seconds(now_ns - feedback_ns_) <= p_.feedback_timeout_s;
  if (state_ == WatchdogState::armed) return RearmResult::already_armed;
  if (state_ == WatchdogState::tripped) r = RearmResult::still_braking;
  else if (!fresh_fb || std::fabs(feedback_speed_mps_) > p_.standstill_speed_mps) r = RearmResult::not_at_standstill;
  else if (valid_since_trip_ < p_.rearm_min_commands || !have_command_ ||
           seconds(now_ns - last_command_ns_) > p_.timeout_s || last_command_.stop_request)
    r = RearmResult::no_fresh_commands;
  if (r != RearmResult::accepted) {
    ++stats_.rearms_refused;
    KART_LOG_WARN("watchdog", "re-arm refused: %s (state %s, cause %s, %d fresh commands, measured speed %s)",
                  to_string(r), to_string(state_), to_string(cause_), valid_since_trip_,
                  fresh_fb ? std::to_string(feedback_speed_mps_).c_str() : "unknown");
    return r;
  }
  KART_LOG_INFO("watchdog", "re-armed (was latched by %s)", to_string(cause_));
  state_ = WatchdogState::armed;
  cause_ = TripCause::none;
  armed_ns_ = now_ns;
  have_tick_ = true;
  ++stats_.rearms;
  return r;
}

std::int64_t Watchdog::trip_deadline_ns() const {
  if (state_ != WatchdogState::armed || !have_tick_) return INT64_MAX;
  const std::int64_t ref_ns = have_command_ ? std::max(last_command_ns_, armed_ns_) : armed_ns_;
  return ref_ns + static_cast<std::int64_t>(std::llround(p_.timeout_s * 1e9));
}

WatchdogOutput Watchdog::tick(std::int64_t now_ns) {
  if (!have_tick_) {
    have_tick_ = true;
    armed_ns_ = now_ns;
  }
  if (state_ == WatchdogState::armed) {
    const std::int64_t ref_ns = have_command_ ? std::max(last_command_ns_, armed_ns_) : armed_ns_;
    if (now_ns - ref_ns > static_cast<std::int64_t>(std::llround(p_.timeout_s * 1e9))) {
      char detail[160];
      if (last_rejection_ != Rejection::none)
        std::snprintf(detail, sizeof detail, "no valid command for %.0f ms; the last ones were rejected: %s",
                      seconds(now_ns - ref_ns) * 1e3, to_string(last_rejection_));
      else if (have_command_)
        std::snprintf(detail, sizeof detail, "no command for %.0f ms (timeout %.0f ms)",
                      seconds(now_ns - ref_ns) * 1e3, p_.timeout_s * 1e3);
      else
        std::snprintf(detail, sizeof detail, "no command since armed %.0f ms ago", seconds(now_ns - ref_ns) * 1e3);
      trip(TripCause::no_command, now_ns, detail);
    }
  }
  WatchdogOutput out;
  out.state = state_;
  out.cause = cause_;
  can::DriveCommand& sp = out.setpoint;
  if (state_ == WatchdogState::armed) {
    sp = last_command_;
    sp.mode = can::DriveMode::autonomous;
    sp.stop_request = false;
    out.clamped = last_clamped_;
  } else {
    sp.source_seq = last_command_.source_seq;
    sp.stop_request = cause_ == TripCause::stop_requested;
    sp.mode = cause_ == TripCause::estop ? can::DriveMode::estop : can::DriveMode::controlled_stop;
    if (state_ == WatchdogState::tripped) {
      const double v = trip_speed_mps_ - v_.max_decel_mps2 * std::max(0.0, seconds(now_ns - trip_ns_));
      sp.steering_rad = held_steering_rad_;
      sp.speed_mps = std::max(0.0, v);
      // The brake at the ramp's own deceleration (brake_fraction 1 is max_decel_mps2): a drive that follows a
      // falling speed setpoint only with its lag (vehicle speed_lag_s) would stop about speed * lag metres later.
      sp.brake_fraction = 1.0;
      if (v <= 0.0) {
        state_ = WatchdogState::latched;
        out.state = state_;
        KART_LOG_WARN("watchdog", "controlled stop complete after %.2f s: LATCHED (%s) until re-armed",
                      seconds(now_ns - trip_ns_), to_string(cause_));
      }
    } else {
      sp.steering_rad = cause_ == TripCause::startup ? 0.0 : held_steering_rad_;
    }
    if (state_ == WatchdogState::latched) {
      sp.speed_mps = 0.0;
      // The ramp can end before the kart stands (a brake slower than the ramp, a trip speed measured low): while
      // the feedback says it still moves, the stop goes on at full brake; the holding brake once it stands.
      const bool moving = have_feedback_ && seconds(now_ns - feedback_ns_) <= p_.feedback_timeout_s &&
                          std::fabs(feedback_speed_mps_) > p_.standstill_speed_mps;
      sp.brake_fraction = moving ? 1.0 : p_.hold_brake_fraction;
    }
  }
  last_output_ = sp;
  return out;
}

}  // namespace kart::drive
