// The command watchdog with injected time: trips, the controlled stop, the latch and the re-arm rule.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "kart/can/codec.hpp"
#include "kart/drive/supervisor.hpp"

namespace kart::drive {
namespace {
using can::CanFrame;
using can::CommandCheck;
using can::FrameVerdict;
using can::DriveCommand;
using can::DriveMode;
using can::KartDbcCodec;
using can::load_dbc_file;

constexpr std::int64_t kMs = 1000000;
constexpr std::int64_t kPeriod = 20 * kMs;  // the driver's 50 Hz tick

WatchdogParams armed_params() {
  WatchdogParams p;
  p.start_armed = true;
  return p;
}

CommandArrival arrival(std::int64_t t_ns, std::uint32_t seq, double speed_mps = 5.0, double steering_rad = 0.1) {
  CommandArrival a;
  a.arrival_ns = t_ns;
  a.sequence = seq;
  a.source_age_s = 0.02;
  a.command.speed_mps = speed_mps;
  a.command.steering_rad = steering_rad;
  a.command.mode = DriveMode::autonomous;
  return a;
}

/// Feeds commands every 20 ms from t0 for `count` commands, ticking in between; returns the next sequence.
std::uint32_t drive(Watchdog& wd, std::int64_t t0, int count, std::uint32_t seq = 1) {
  for (int i = 0; i < count; ++i) {
    wd.on_command(arrival(t0 + i * kPeriod, seq++));
    const WatchdogOutput o = wd.tick(t0 + i * kPeriod + kMs);
    EXPECT_EQ(o.state, WatchdogState::armed) << "tick " << i;
  }
  return seq;
}

/// The first tick time (on the 20 ms grid after `from`) at which the watchdog is no longer armed.
std::int64_t first_brake_tick(Watchdog& wd, std::int64_t from, std::int64_t until) {
  for (std::int64_t t = from; t <= until; t += kPeriod) {
    const WatchdogOutput o = wd.tick(t);
    if (o.state != WatchdogState::armed) {
      EXPECT_NE(o.setpoint.mode, DriveMode::autonomous);
      return t;
    }
  }
  return -1;
}

TEST(WatchdogTest, StartsLatchedAndHoldsTheBrake) {
  Watchdog wd(WatchdogParams{}, VehicleParams{});
  const WatchdogOutput o = wd.tick(0);
  EXPECT_EQ(o.state, WatchdogState::latched);
  EXPECT_EQ(o.cause, TripCause::startup);
  EXPECT_EQ(o.setpoint.speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(o.setpoint.brake_fraction, 0.3);
  EXPECT_EQ(o.setpoint.mode, DriveMode::controlled_stop);
  wd.on_command(arrival(kMs, 1));  // commands alone do not arm it
  EXPECT_EQ(wd.tick(2 * kMs).state, WatchdogState::latched);
}

TEST(WatchdogTest, NoCommandsTripsAfterTheTimeout) {
  Watchdog wd(armed_params(), VehicleParams{});
  EXPECT_EQ(wd.tick(0).state, WatchdogState::armed);
  EXPECT_EQ(wd.tick(140 * kMs).state, WatchdogState::armed);
  const WatchdogOutput o = wd.tick(160 * kMs);
  EXPECT_EQ(o.state, WatchdogState::latched);  // it was at standstill: the ramp is already complete
  EXPECT_EQ(o.cause, TripCause::no_command);
  EXPECT_EQ(wd.stats().trips, 1u);
}

TEST(WatchdogTest, StoppedStreamBrakesWithinTimeoutPlusOnePeriod) {
  Watchdog wd(armed_params(), VehicleParams{});
  drive(wd, 0, 50);
  const std::int64_t last_command = 49 * kPeriod;
  const std::int64_t t = first_brake_tick(wd, last_command + kPeriod, last_command + 1000 * kMs);
  ASSERT_GT(t, 0);
  EXPECT_GT(t - last_command, 150 * kMs);
  EXPECT_LE(t - last_command, 150 * kMs + kPeriod);
  EXPECT_EQ(wd.cause(), TripCause::no_command);
}

TEST(WatchdogTest, LateCommandsAreRejectedAndTripIt) {
  Watchdog wd(armed_params(), VehicleParams{});
  drive(wd, 0, 10);
  const std::int64_t last_good = 9 * kPeriod;
  std::uint32_t seq = 100;
  std::int64_t brake = -1;
  for (std::int64_t t = last_good + kPeriod; t < last_good + 500 * kMs; t += kPeriod) {
    CommandArrival a = arrival(t, seq++);
    a.source_age_s = 0.30;  // older than max_command_age_s (0.25)
    EXPECT_EQ(wd.on_command(a), Rejection::too_old);
    if (wd.tick(t + kMs).state != WatchdogState::armed) {
      brake = t + kMs;
      break;
    }
  }
  ASSERT_GT(brake, 0);
  EXPECT_LE(brake - last_good, 150 * kMs + kPeriod);
  EXPECT_EQ(wd.cause(), TripCause::no_command);
  EXPECT_GT(wd.stats().rejected_too_old, 0u);
}

TEST(WatchdogTest, RepeatedSequenceIsRejectedAndTripsIt) {
  Watchdog wd(armed_params(), VehicleParams{});
  const std::uint32_t seq = drive(wd, 0, 10);
  const std::int64_t last_good = 9 * kPeriod;
  std::int64_t brake = -1;
  for (std::int64_t t = last_good + kPeriod; t < last_good + 500 * kMs; t += kPeriod) {
    EXPECT_EQ(wd.on_command(arrival(t, seq - 1)), Rejection::repeated_sequence);  // a frozen sender
    if (wd.tick(t + kMs).state != WatchdogState::armed) {
      brake = t + kMs;
      break;
    }
  }
  ASSERT_GT(brake, 0);
  EXPECT_LE(brake - last_good, 150 * kMs + kPeriod);
  EXPECT_GT(wd.stats().rejected_repeated, 0u);
  EXPECT_EQ(wd.on_command(arrival(brake, seq - 5)), Rejection::old_sequence);
}

TEST(WatchdogTest, RollingCounterWrapsModulo16) {
  WatchdogParams p = armed_params();
  p.sequence_modulus = 16;
  Watchdog wd(p, VehicleParams{});
  EXPECT_EQ(wd.on_command(arrival(0, 14)), Rejection::none);
  EXPECT_EQ(wd.on_command(arrival(kPeriod, 15)), Rejection::none);
  EXPECT_EQ(wd.on_command(arrival(2 * kPeriod, 0)), Rejection::none);   // wrapped
  EXPECT_EQ(wd.on_command(arrival(3 * kPeriod, 0)), Rejection::repeated_sequence);
  EXPECT_EQ(wd.on_command(arrival(4 * kPeriod, 13)), Rejection::old_sequence);  // three behind
  EXPECT_EQ(wd.on_command(arrival(5 * kPeriod, 3)), Rejection::none);   // two frames lost
}

TEST(WatchdogTest, BadCrcFramesNeverFeedItSoItBrakesInTime) {
  // The simulator-side decode drops frames with a bad CRC; what reaches the watchdog is only the valid ones.
  VehicleParams v;
  KartDbcCodec tx(load_dbc_file(std::string(KART_SOURCE_DIR) + "/profiles/can/kart.dbc"));
  KartDbcCodec rx(tx.database());
  WatchdogParams p = armed_params();
  p.sequence_modulus = 16;
  Watchdog wd(p, v);
  std::int64_t last_good = -1, brake = -1;
  for (int i = 0; i < 60 && brake < 0; ++i) {
    const std::int64_t t = i * kPeriod;
    DriveCommand c;
    c.speed_mps = 4.0;
    c.mode = DriveMode::autonomous;
    CanFrame f = tx.encode_command(c).frames[0];
    if (i >= 20) f.data[3] ^= 0x10;  // from frame 20 on, the frames are corrupted on the wire
    DriveCommand got;
    CommandCheck check;
    if (rx.decode_command(f, got, check)) {
      CommandArrival a;
      a.command = got;
      a.arrival_ns = t;
      a.sequence = check.counter;
      EXPECT_EQ(wd.on_command(a), Rejection::none);
      last_good = t;
    } else {
      EXPECT_EQ(check.verdict, FrameVerdict::bad_crc);
    }
    if (wd.tick(t + kMs).state != WatchdogState::armed) brake = t + kMs;
  }
  ASSERT_EQ(last_good, 19 * kPeriod);
  ASSERT_GT(brake, 0);
  EXPECT_LE(brake - last_good, 150 * kMs + kPeriod);
  EXPECT_EQ(rx.stats().bad_crc, static_cast<std::uint64_t>((brake - kMs) / kPeriod - 19));
}

TEST(WatchdogTest, StopRequestBrakesAtTheNextTickWithAControlledRamp) {
  VehicleParams v;  // max_decel_mps2 6
  Watchdog wd(armed_params(), v);
  drive(wd, 0, 10);  // 5 m/s, steering 0.1 rad
  CommandArrival a = arrival(10 * kPeriod, 11);
  a.command.stop_request = true;
  wd.on_command(a);
  WatchdogOutput o = wd.tick(10 * kPeriod + kMs);
  EXPECT_EQ(o.state, WatchdogState::tripped);
  EXPECT_EQ(o.cause, TripCause::stop_requested);
  EXPECT_EQ(o.setpoint.mode, DriveMode::controlled_stop);
  EXPECT_TRUE(o.setpoint.stop_request);
  EXPECT_NEAR(o.setpoint.speed_mps, 5.0 - 6.0 * 0.001, 1e-9);
  EXPECT_DOUBLE_EQ(o.setpoint.steering_rad, 0.1);  // held
  // 0.5 s after the trip: 5 - 6 * 0.5 = 2 m/s.
  o = wd.tick(10 * kPeriod + 500 * kMs);
  EXPECT_NEAR(o.setpoint.speed_mps, 2.0, 1e-9);
  EXPECT_EQ(o.state, WatchdogState::tripped);
  // 5/6 s after the trip the ramp is at zero: latched with the holding brake.
  o = wd.tick(10 * kPeriod + 840 * kMs);
  EXPECT_EQ(o.state, WatchdogState::latched);
  EXPECT_EQ(o.setpoint.speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(o.setpoint.brake_fraction, 0.3);
  // Commands keep coming: it stays latched.
  for (int i = 0; i < 10; ++i) {
    wd.on_command(arrival(2000 * kMs + i * kPeriod, 100 + i));
    EXPECT_EQ(wd.tick(2000 * kMs + i * kPeriod + kMs).state, WatchdogState::latched);
  }
}

TEST(WatchdogTest, RampStartsFromTheMeasuredSpeedWhenFresh) {
  Watchdog wd(armed_params(), VehicleParams{});
  drive(wd, 0, 5);
  wd.on_feedback(7.0, 4 * kPeriod);  // the kart goes faster than commanded (downhill)
  wd.estop(4 * kPeriod + 2 * kMs);
  const WatchdogOutput o = wd.tick(4 * kPeriod + 2 * kMs);
  EXPECT_EQ(o.cause, TripCause::estop);
  EXPECT_EQ(o.setpoint.mode, DriveMode::estop);
  EXPECT_NEAR(o.setpoint.speed_mps, 7.0, 1e-9);
}

TEST(WatchdogTest, TheStopRampBrakesAtItsOwnDeceleration) {
  // A speed setpoint alone is followed with the drive's lag; the brake makes the ramp's deceleration real at once.
  Watchdog wd(armed_params(), VehicleParams{});
  drive(wd, 0, 5);
  wd.on_feedback(5.0, 4 * kPeriod);
  const std::int64_t last_command = 4 * kPeriod;
  const std::int64_t t = first_brake_tick(wd, last_command + kPeriod, last_command + 1000 * kMs);
  ASSERT_GT(t, 0);
  WatchdogOutput o = wd.tick(t + kPeriod);
  EXPECT_EQ(o.state, WatchdogState::tripped);
  EXPECT_DOUBLE_EQ(o.setpoint.brake_fraction, 1.0);  // 1 = max_decel_mps2, the ramp's rate
  EXPECT_LT(o.setpoint.speed_mps, 5.0);
}

TEST(WatchdogTest, LatchedWhileTheKartStillMovesKeepsBrakingFully) {
  Watchdog wd(armed_params(), VehicleParams{});
  drive(wd, 0, 5);
  wd.on_feedback(3.0, 4 * kPeriod);
  wd.estop(4 * kPeriod);
  // The ramp from 3 m/s ends after 0.5 s; the kart still reports 1 m/s: full brake, then the holding brake.
  wd.on_feedback(1.0, 4 * kPeriod + 600 * kMs);
  WatchdogOutput o = wd.tick(4 * kPeriod + 600 * kMs);
  EXPECT_EQ(o.state, WatchdogState::latched);
  EXPECT_DOUBLE_EQ(o.setpoint.brake_fraction, 1.0);
  wd.on_feedback(0.0, 4 * kPeriod + 900 * kMs);
  o = wd.tick(4 * kPeriod + 900 * kMs);
  EXPECT_DOUBLE_EQ(o.setpoint.brake_fraction, 0.3);
}

TEST(WatchdogTest, NonFiniteCommandTripsImmediately) {
  Watchdog wd(armed_params(), VehicleParams{});
  drive(wd, 0, 5);
  CommandArrival a = arrival(5 * kPeriod, 6);
  a.command.steering_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(wd.on_command(a), Rejection::not_finite);
  const WatchdogOutput o = wd.tick(5 * kPeriod + kMs);
  EXPECT_EQ(o.state, WatchdogState::tripped);
  EXPECT_EQ(o.cause, TripCause::bad_command);
  EXPECT_TRUE(std::isfinite(o.setpoint.steering_rad));
  EXPECT_DOUBLE_EQ(o.setpoint.steering_rad, 0.1);
}

TEST(WatchdogTest, AbsurdSetpointsAreClampedToTheVehicleLimits) {
  VehicleParams v;  // 0.4363 rad, 15 m/s
  Watchdog wd(armed_params(), v);
  wd.on_command(arrival(0, 1, 40.0, -2.0));
  WatchdogOutput o = wd.tick(kMs);
  EXPECT_TRUE(o.clamped);
  EXPECT_DOUBLE_EQ(o.setpoint.speed_mps, 15.0);
  EXPECT_DOUBLE_EQ(o.setpoint.steering_rad, -0.4363);
  wd.on_command(arrival(kPeriod, 2, -3.0, 0.2));  // reverse is not a thing here
  o = wd.tick(kPeriod + kMs);
  EXPECT_DOUBLE_EQ(o.setpoint.speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(o.setpoint.steering_rad, 0.2);
  wd.on_command(arrival(2 * kPeriod, 3, 6.0, 0.2));
  o = wd.tick(2 * kPeriod + kMs);
  EXPECT_FALSE(o.clamped);
  EXPECT_EQ(wd.stats().clamped, 2u);
}

TEST(WatchdogTest, RearmNeedsLatchStandstillAndAFreshStream) {
  Watchdog wd(armed_params(), VehicleParams{});
  drive(wd, 0, 10);  // 5 m/s
  std::int64_t t = 10 * kPeriod;
  CommandArrival stop = arrival(t, 11);
  stop.command.stop_request = true;
  wd.on_command(stop);
  wd.tick(t);
  EXPECT_EQ(wd.state(), WatchdogState::tripped);
  EXPECT_EQ(wd.request_rearm(t + kMs), RearmResult::still_braking);
  t += 900 * kMs;
  EXPECT_EQ(wd.tick(t).state, WatchdogState::latched);
  EXPECT_EQ(wd.request_rearm(t), RearmResult::not_at_standstill);  // no feedback: standstill unproven
  wd.on_feedback(0.4, t);
  EXPECT_EQ(wd.request_rearm(t), RearmResult::not_at_standstill);  // still rolling
  wd.on_feedback(0.01, t);
  EXPECT_EQ(wd.request_rearm(t), RearmResult::no_fresh_commands);
  std::uint32_t seq = 12;
  wd.on_command(arrival(t + kPeriod, seq++));
  wd.on_command(arrival(t + 2 * kPeriod, seq++));
  EXPECT_EQ(wd.request_rearm(t + 2 * kPeriod), RearmResult::no_fresh_commands);  // two of three
  wd.on_command(arrival(t + 3 * kPeriod, seq - 1));                               // a repeat resets the count
  wd.on_command(arrival(t + 4 * kPeriod, seq++));
  EXPECT_EQ(wd.request_rearm(t + 4 * kPeriod), RearmResult::no_fresh_commands);
  wd.on_command(arrival(t + 5 * kPeriod, seq++));
  wd.on_command(arrival(t + 6 * kPeriod, seq++));
  // Three in a row now, but the feedback is 0.6 s old: standstill is no longer proven.
  EXPECT_EQ(wd.request_rearm(t + 600 * kMs), RearmResult::not_at_standstill);
  wd.on_feedback(0.0, t + 6 * kPeriod);
  // Fresh feedback, but the last command is now older than the timeout.
  EXPECT_EQ(wd.request_rearm(t + 6 * kPeriod + 200 * kMs), RearmResult::no_fresh_commands);
  EXPECT_EQ(wd.request_rearm(t + 6 * kPeriod + kMs), RearmResult::accepted);
  const WatchdogOutput o = wd.tick(t + 6 * kPeriod + 2 * kMs);
  EXPECT_EQ(o.state, WatchdogState::armed);
  EXPECT_EQ(o.setpoint.mode, DriveMode::autonomous);
  EXPECT_DOUBLE_EQ(o.setpoint.speed_mps, 5.0);
  EXPECT_EQ(wd.request_rearm(t + 6 * kPeriod + 3 * kMs), RearmResult::already_armed);
  EXPECT_EQ(wd.stats().rearms, 1u);
  EXPECT_EQ(wd.stats().rearms_refused, 8u);
}

TEST(WatchdogParamsTest, LoadsTheShippedProfileAndRejectsUnknownKeys) {
  auto r = config::Reader::from_file(std::string(KART_SOURCE_DIR) + "/profiles/kart/can.yaml");
  config::Reader c = r.child("can");
  const DriveParams p = load_drive_params(c);
  r.finish();
  EXPECT_DOUBLE_EQ(p.watchdog.timeout_s, 0.15);
  EXPECT_DOUBLE_EQ(p.send_rate_hz, 50.0);
  EXPECT_FALSE(p.watchdog.start_armed);
  auto bad = config::Reader::from_string("timeout_s: 0.1\ntimeout_ms: 100\n");
  EXPECT_THROW(load_watchdog_params(bad), config::ConfigError);
  auto neg = config::Reader::from_string("timeout_s: -1\n");
  EXPECT_THROW(load_watchdog_params(neg), config::ConfigError);
  // The stop's steering along the planned path: loaded from the same file, checked the same way.
  EXPECT_DOUBLE_EQ(p.stop_path.max_path_age_s, 0.5);
  EXPECT_DOUBLE_EQ(p.stop_path.max_lookahead_m, 6.0);
  auto short_lookahead = config::Reader::from_string("stop_path:\n  min_lookahead_m: 3.0\n  max_lookahead_m: 2.0\n");
  EXPECT_THROW(load_drive_params(short_lookahead), config::ConfigError);
  auto typo = config::Reader::from_string("stop_path:\n  max_path_age: 0.5\n");
  EXPECT_THROW(load_drive_params(typo), config::ConfigError);
}

}  // namespace
}  // namespace kart::drive

namespace kart::drive {
namespace {
TEST(WatchdogTest, TripDeadlineIsTheLastCommandPlusTheTimeout) {
  Watchdog wd(armed_params(), VehicleParams{});
  wd.tick(0);
  EXPECT_EQ(wd.trip_deadline_ns(), 150 * kMs);
  wd.on_command(arrival(30 * kMs, 1));
  EXPECT_EQ(wd.trip_deadline_ns(), 180 * kMs);
  EXPECT_EQ(wd.tick(180 * kMs).state, WatchdogState::armed);
  EXPECT_NE(wd.tick(180 * kMs + 1).state, WatchdogState::armed);  // off the 20 ms grid
  EXPECT_EQ(wd.cause(), TripCause::no_command);
  EXPECT_EQ(wd.trip_deadline_ns(), INT64_MAX);
}
}  // namespace
}  // namespace kart::drive
