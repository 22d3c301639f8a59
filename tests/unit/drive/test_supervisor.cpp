// The driver's kart side without DDS: each safety rule of the README's "Safety and reliability" on the supervisor,
// with injected time and the kart's own DBC codec, the frames read back as the kart's controller reads them.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "kart/can/codec.hpp"
#include "kart/drive/supervisor.hpp"

namespace kart::drive {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPeriod = 20 * kMs;  // the driver's 50 Hz grid
// Wall clock at the start of each test (messages carry wall-clock stamps); the monotonic clock starts at 0.
constexpr std::int64_t kWall0 = 1'700'000'000'000'000'000;

std::string dbc_path() { return std::string(KART_SOURCE_DIR) + "/profiles/can/kart.dbc"; }

DriveParams params(bool start_armed) {
  DriveParams p;
  p.watchdog.start_armed = start_armed;
  return p;
}

/// A supervisor and the kart's end of the bus: the codec that reads its frames and writes the feedback.
struct Rig {
  explicit Rig(bool start_armed = true)
      : sup(params(start_armed), VehicleParams{}, can::make_codec(VehicleParams{}, dbc_path())),
        kart(can::load_dbc_file(dbc_path())) {}

  /// Ticks at mono time t and decodes the first frame as the kart does.
  TickOutput tick(std::int64_t t) {
    TickOutput out = sup.tick(t, kWall0 + t);
    EXPECT_GT(out.frames.count, 0u);
    can::CommandCheck check;
    last_on_bus = can::DriveCommand{};
    EXPECT_TRUE(kart.decode_command(out.frames.frames[0], last_on_bus, check));
    return out;
  }
  /// A command answering cloud `seq`, stamped `age_ms` before it arrives at mono time t.
  CommandResult command(std::int64_t t, std::uint32_t seq, double speed = 5.0, double steering = 0.1,
                        double accel = 0.0, double age_ms = 20.0) {
    CommandIn c;
    c.speed_mps = speed;
    c.steering_rad = steering;
    c.acceleration_mps2 = accel;
    c.sequence = seq;
    c.stamp_wall_ns = kWall0 + t - static_cast<std::int64_t>(age_ms * kMs);
    return sup.on_command(c, t, kWall0 + t);
  }
  /// The kart reports its speed (and steering) at mono time t.
  bool feedback(std::int64_t t, double speed, double steering = 0.0) {
    can::VehicleFeedback fb;
    fb.speed_mps = speed;
    fb.steering_rad = steering;
    fb.has_steering = true;
    fb.state = can::ControllerState::active;
    bool fresh = false;
    for (const can::CanFrame& f : kart.encode_feedback(fb)) fresh = sup.on_frame(f, t, kWall0 + t) || fresh;
    return fresh;
  }
  /// Commands every 20 ms from t0, each followed by a tick; returns the next sequence.
  std::uint32_t drive(std::int64_t t0, int count, std::uint32_t seq) {
    for (int i = 0; i < count; ++i) {
      EXPECT_EQ(command(t0 + i * kPeriod, seq).verdict, CommandVerdict::accepted) << "command " << seq;
      ++seq;
      EXPECT_EQ(tick(t0 + i * kPeriod + kMs).state, WatchdogState::armed);
    }
    return seq;
  }

  Supervisor sup;
  can::KartDbcCodec kart;
  can::DriveCommand last_on_bus;
};

TEST(Supervisor, StartsLatchedAndSendsTheBrakeUntilReArmed) {
  Rig rig(false);
  const TickOutput out = rig.tick(0);
  EXPECT_EQ(out.state, WatchdogState::latched);
  EXPECT_EQ(out.cause, TripCause::startup);
  EXPECT_DOUBLE_EQ(rig.last_on_bus.speed_mps, 0.0);
  EXPECT_GT(rig.last_on_bus.brake_fraction, 0.0);
  // Commands alone do not drive it.
  std::uint32_t seq = 1;
  for (int i = 0; i < 5; ++i, ++seq) {
    rig.command(i * kPeriod, seq);
    EXPECT_NE(rig.tick(i * kPeriod + kMs).state, WatchdogState::armed);
  }
  EXPECT_FALSE(rig.sup.status().armed);
  EXPECT_EQ(rig.sup.status().stop_state, 2);
  EXPECT_EQ(rig.sup.status().stop_cause, "startup");
}

TEST(Supervisor, CommandsNotAnsweringThisDriversCloudsAreRefusedAndNeverKeepTheKartDriving) {
  Rig rig;
  std::uint32_t seq = rig.drive(0, 3, 1);
  const std::int64_t t_last = 2 * kPeriod;  // the last valid command
  // From here every command is refused before the watchdog: one from another writer's cloud, one naming a cloud
  // this driver has not sent (the newest sent is seq - 1).
  CommandIn foreign;
  foreign.speed_mps = 5.0;
  foreign.sequence = seq;
  foreign.source = CommandSource{true, false, seq};
  CommandIn ahead = foreign;
  ahead.sequence = seq + 5;
  ahead.source = CommandSource{true, true, seq - 1};
  for (int i = 1; i <= 10; ++i) {
    const std::int64_t t = t_last + i * kPeriod;
    foreign.stamp_wall_ns = ahead.stamp_wall_ns = kWall0 + t - 20 * kMs;
    EXPECT_EQ(rig.sup.on_command(foreign, t, kWall0 + t).verdict, CommandVerdict::foreign);
    EXPECT_EQ(rig.sup.on_command(ahead, t, kWall0 + t).verdict, CommandVerdict::ahead_of_clouds);
  }
  EXPECT_EQ(rig.sup.stats().rejected_foreign, 10u);
  EXPECT_EQ(rig.sup.stats().rejected_ahead, 10u);
  EXPECT_EQ(rig.sup.stats().commands_rejected, 20u);
  EXPECT_EQ(rig.sup.status().commands_received, 23u);
  // The watchdog saw none of them: it trips the timeout after the last valid command.
  EXPECT_EQ(rig.sup.trip_deadline_ns(), t_last + 150 * kMs);
  EXPECT_EQ(rig.tick(t_last + 150 * kMs).state, WatchdogState::armed);
  const TickOutput out = rig.tick(t_last + 150 * kMs + 1);
  EXPECT_EQ(out.state, WatchdogState::tripped);
  EXPECT_EQ(out.cause, TripCause::no_command);
  EXPECT_TRUE(out.changed);
  // A command from its own clouds, already sent, passes the same checks.
  CommandIn own = foreign;
  own.source = CommandSource{true, true, seq};
  EXPECT_NE(rig.sup.on_command(own, t_last + 200 * kMs, kWall0 + t_last + 200 * kMs).verdict, CommandVerdict::foreign);
}

TEST(Supervisor, AStaleCommandIsRefusedAndCounted) {
  Rig rig;
  std::uint32_t seq = rig.drive(0, 2, 1);
  const CommandResult r = rig.command(3 * kPeriod, seq, 5.0, 0.1, 0.0, 400.0);  // 0.4 s old: more than 0.25 s
  EXPECT_EQ(r.verdict, CommandVerdict::rejected);
  EXPECT_EQ(r.rejection, Rejection::too_old);
  EXPECT_NEAR(r.age_s, 0.4, 1e-9);
  EXPECT_EQ(rig.sup.stats().commands_rejected, 1u);
  EXPECT_EQ(rig.sup.last_sequence(), seq - 1);
}

TEST(Supervisor, NoValidCommandWithinTheTimeoutBrakesToAStandstillAndLatches) {
  Rig rig;
  rig.feedback(0, 5.0);
  rig.drive(0, 5, 1);
  const std::int64_t last = 4 * kPeriod;
  // Tick on the grid until latched, the kart reporting the speed the ramp commands.
  WatchdogState state = WatchdogState::armed;
  std::int64_t t = last + kPeriod;
  double previous_speed = 5.0;
  for (; t < last + 3000 * kMs && state != WatchdogState::latched; t += kPeriod) {
    const TickOutput out = rig.tick(t);
    state = out.state;
    if (state == WatchdogState::tripped) {
      EXPECT_EQ(out.cause, TripCause::no_command);
      EXPECT_LE(rig.last_on_bus.speed_mps, previous_speed + 1e-6) << "the ramp goes down";
      EXPECT_GT(rig.last_on_bus.brake_fraction, 0.0);
    }
    previous_speed = rig.last_on_bus.speed_mps;
    rig.feedback(t, previous_speed);
  }
  ASSERT_EQ(state, WatchdogState::latched);
  // 5 m/s at 6 m/s2: about 0.83 s after a trip 0.15 s after the last command.
  EXPECT_NEAR(static_cast<double>(t - last) * 1e-9, 0.15 + 5.0 / 6.0, 0.1);
  EXPECT_DOUBLE_EQ(rig.last_on_bus.speed_mps, 0.0);
  EXPECT_EQ(rig.sup.status().stop_state, 2);
  EXPECT_EQ(rig.sup.status().trip_count, 1u);
}

TEST(Supervisor, APlannerStopBrakesInProportionToItsDeceleration) {
  Rig rig;
  std::uint32_t seq = rig.drive(0, 2, 1);
  ASSERT_EQ(rig.command(2 * kPeriod, seq++, 0.0, 0.05, -3.0).verdict, CommandVerdict::accepted);
  TickOutput out = rig.tick(2 * kPeriod + kMs);
  EXPECT_EQ(out.state, WatchdogState::armed);  // a commanded stop is a command, not a trip
  EXPECT_NEAR(out.setpoint.brake_fraction, 3.0 / 6.0, 1e-9);
  EXPECT_NEAR(rig.last_on_bus.brake_fraction, 0.5, 0.01);
  // Harder than the vehicle can brake: full brake, no more.
  ASSERT_EQ(rig.command(3 * kPeriod, seq++, 0.0, 0.05, -20.0).verdict, CommandVerdict::accepted);
  out = rig.tick(3 * kPeriod + kMs);
  EXPECT_DOUBLE_EQ(out.setpoint.brake_fraction, 1.0);
  // Slowing down at speed (speed above 0) is the speed controller's, not the brake's.
  ASSERT_EQ(rig.command(4 * kPeriod, seq++, 2.0, 0.05, -3.0).verdict, CommandVerdict::accepted);
  EXPECT_DOUBLE_EQ(rig.tick(4 * kPeriod + kMs).setpoint.brake_fraction, 0.0);
}

TEST(Supervisor, AStopRequestTripsAtOnceAndAReArmNeedsTheTripCountAStandstillAndFreshCommands) {
  Rig rig;
  rig.feedback(0, 4.0);
  std::uint32_t seq = rig.drive(0, 3, 1);
  std::int64_t t = 3 * kPeriod;
  EXPECT_EQ(rig.sup.on_request(static_cast<std::uint8_t>(RequestKind::stop), 0, t).verdict, RequestVerdict::stopped);
  TickOutput out = rig.tick(t + kMs);
  EXPECT_EQ(out.state, WatchdogState::tripped);
  EXPECT_EQ(out.cause, TripCause::estop);
  const std::uint32_t trips = rig.sup.status().trip_count;
  EXPECT_EQ(trips, 1u);
  // While it brakes: refused by the watchdog, whatever the count.
  RequestResult r = rig.sup.on_request(static_cast<std::uint8_t>(RequestKind::rearm), trips, t + 2 * kMs);
  EXPECT_EQ(r.verdict, RequestVerdict::rearm_answered);
  EXPECT_EQ(r.rearm, RearmResult::still_braking);
  // Brake to a standstill with the kart reporting its speed falling, and commands flowing again.
  double v = 4.0;
  for (t += kPeriod; out.state != WatchdogState::latched; t += kPeriod) {
    v = std::max(0.0, v - 6.0 * 0.02);
    rig.feedback(t, v);
    rig.command(t, seq++);
    out = rig.tick(t + kMs);
    ASSERT_LT(t, 3000 * kMs);
  }
  // Latched, but the kart still rolls: refused.
  rig.feedback(t, 0.5);
  rig.command(t, seq++);
  r = rig.sup.on_request(static_cast<std::uint8_t>(RequestKind::rearm), trips, t + kMs);
  EXPECT_EQ(r.rearm, RearmResult::not_at_standstill);
  // At a standstill: a re-arm naming another trip is refused before the watchdog, the right one is accepted.
  t += kPeriod;
  rig.feedback(t, 0.0);
  rig.command(t, seq++);
  EXPECT_EQ(rig.sup.on_request(static_cast<std::uint8_t>(RequestKind::rearm), trips + 1, t + kMs).verdict,
            RequestVerdict::wrong_trip_count);
  EXPECT_NE(rig.tick(t + 2 * kMs).state, WatchdogState::armed);
  r = rig.sup.on_request(static_cast<std::uint8_t>(RequestKind::rearm), trips, t + 3 * kMs);
  EXPECT_EQ(r.rearm, RearmResult::accepted);
  out = rig.tick(t + 4 * kMs);
  EXPECT_EQ(out.state, WatchdogState::armed);
  EXPECT_TRUE(out.changed);
  EXPECT_TRUE(rig.sup.status().armed);
  EXPECT_EQ(rig.sup.status().stop_cause, "");
}

TEST(Supervisor, AnUnknownRequestKindChangesNothing) {
  Rig rig;
  rig.drive(0, 3, 1);
  EXPECT_EQ(rig.sup.on_request(7, 0, 3 * kPeriod).verdict, RequestVerdict::unknown_kind);
  EXPECT_EQ(rig.tick(3 * kPeriod + kMs).state, WatchdogState::armed);
  EXPECT_EQ(rig.sup.status().trip_count, 0u);
}

/// A stop at 6 m/s after odometry along a straight, with the newest path (from a cloud 60 ms before) turning
/// left: the steering of the first braking tick, and how the supervisor says it steers.
struct StopSteer {
  double steering_rad = 0.0;
  StopSteering how = StopSteering::none;
};
StopSteer stop_with_path(bool give_path, bool by_operator) {
  Rig rig;
  std::uint32_t seq = 1;
  std::int64_t t = 0;
  for (int i = 0; i < 20; ++i, t += kPeriod) {
    rig.feedback(t, 6.0, 0.0);
    rig.command(t, seq++, 6.0, 0.0);
    rig.tick(t + kMs);
  }
  if (give_path) {
    // A left turn of 12 m radius from the kart's position at the cloud, in `base` then.
    std::vector<control::PathPoint> path;
    for (double s = 0.0; s <= 15.0; s += 0.5) path.push_back({12.0 * std::sin(s / 12.0), 12.0 * (1.0 - std::cos(s / 12.0))});
    EXPECT_TRUE(rig.sup.on_path(path, kWall0 + t - 60 * kMs));
  }
  if (by_operator) rig.sup.on_request(static_cast<std::uint8_t>(RequestKind::stop), 0, t);
  // No command from here on: a trip for lack of commands at t - period + 150 ms, or the operator's at once.
  StopSteer r;
  for (std::int64_t k = 0; k < 20; ++k, t += kPeriod) {
    rig.feedback(t, 6.0, 0.0);
    const TickOutput out = rig.tick(t);
    if (out.state != WatchdogState::armed) {
      EXPECT_TRUE(out.stop_began);
      EXPECT_EQ(out.cause, by_operator ? TripCause::estop : TripCause::no_command);
      r.steering_rad = rig.last_on_bus.steering_rad;
      r.how = out.steering;
      return r;
    }
  }
  ADD_FAILURE() << "no stop";
  return r;
}

TEST(Supervisor, WhileItBrakesTheSteeringFollowsTheNewestPathOrIsHeld) {
  const StopSteer along = stop_with_path(true, false);
  EXPECT_EQ(along.how, StopSteering::along_path);
  EXPECT_GT(along.steering_rad, 0.03) << "the path turns left";
  const StopSteer by_operator = stop_with_path(true, true);
  EXPECT_EQ(by_operator.how, StopSteering::along_path);
  EXPECT_GT(by_operator.steering_rad, 0.03);
  const StopSteer held = stop_with_path(false, false);
  EXPECT_EQ(held.how, StopSteering::held_no_path);
  EXPECT_NEAR(held.steering_rad, 0.0, 0.01) << "held at the last setpoint (straight)";
}

TEST(Supervisor, EverySetpointNamesTheNewestCommandAcceptedAlsoWhileBraking) {
  Rig rig;
  rig.drive(0, 7, 1);  // sequences 1..7
  EXPECT_EQ(rig.sup.last_sequence(), 7u);
  // A stale command (refused) does not move it.
  rig.command(7 * kPeriod, 8, 5.0, 0.1, 0.0, 400.0);
  const TickOutput out = rig.tick(7 * kPeriod + 200 * kMs);  // tripped: no valid command for 0.15 s
  EXPECT_NE(out.state, WatchdogState::armed);
  EXPECT_EQ(out.setpoint.source_seq, 7);
  EXPECT_EQ(rig.last_on_bus.source_seq, 7);
  EXPECT_EQ(rig.sup.status().source_seq, 7u);
}

TEST(Supervisor, TheStatusReportsTheKartsFeedbackAndTheCounts) {
  Rig rig;
  EXPECT_TRUE(rig.feedback(0, 3.25, -0.05));
  can::CanFrame not_feedback;
  not_feedback.id = 0x7FF;
  EXPECT_FALSE(rig.sup.on_frame(not_feedback, kMs, kWall0 + kMs));
  rig.drive(0, 2, 1);
  const VehicleStatus s = rig.sup.status();
  EXPECT_DOUBLE_EQ(s.speed_mps, 3.25);
  EXPECT_DOUBLE_EQ(s.steering_rad, -0.05);
  EXPECT_NEAR(s.commanded_speed_mps, 5.0, 1e-9);
  EXPECT_TRUE(s.armed);
  EXPECT_EQ(s.stop_state, 0);
  EXPECT_EQ(s.feedback_received, 1u);
  EXPECT_EQ(s.commands_received, 2u);
  EXPECT_EQ(s.commands_rejected, 0u);
}

TEST(Supervisor, ConfigurationIsLoadedAndChecked) {
  auto r = config::Reader::from_string("bus: socketcan:can0\nsend_rate_hz: 5\n");
  EXPECT_THROW(load_drive_params(r), config::ConfigError) << "a 200 ms period is longer than the 150 ms timeout";
  auto ok = config::Reader::from_string("bus: socketcan:can0\nwatchdog:\n  timeout_s: 0.2\n");
  const DriveParams p = load_drive_params(ok);
  EXPECT_EQ(p.bus, "socketcan:can0");
  EXPECT_DOUBLE_EQ(p.watchdog.timeout_s, 0.2);
  EXPECT_THROW(Supervisor(p, VehicleParams{}, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace kart::drive
