// The mappings between the core types and the messages (framework/convert.hpp), without DDS: every field against
// a value worked out by hand, round trips where both directions exist, and what each from_msg does with bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "framework/convert.hpp"
#include "kart/can/codec.hpp"

namespace kart::dds {
namespace {

namespace VS = kart_msgs::msg::VehicleState_Constants;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// 1,700,000,000.25 s: a wall-clock stamp whose seconds and nanoseconds are easy to check.
constexpr std::int64_t kStampNs = 1'700'000'000'250'000'000;
constexpr std::int32_t kStampSec = 1'700'000'000;
constexpr std::uint32_t kStampNanosec = 250'000'000;

template <typename H>  // std_msgs' header or the bounded types' twin of it
void expect_header(const H& h) {
  EXPECT_EQ(h.stamp().sec(), kStampSec);
  EXPECT_EQ(h.stamp().nanosec(), kStampNanosec);
  EXPECT_EQ(h.frame_id(), "base");
}

// --- Cloud ---------------------------------------------------------------------------------------------

TEST(ConvertCloudTest, FieldOffsetNearIntMaxIsBeyondThePoint) {
  PointCloud cloud;
  cloud.points.resize(1);
  kart_bounded::msg::PointCloud2 msg;
  to_msg(cloud, msg);
  // z at 2^31 - 2: adding its 4 bytes overflowed an int (undefined behaviour; UBSan in the fuzz build reports it).
  msg.fields()[2].offset(0x7FFFFFFE);
  const char* reason = nullptr;
  EXPECT_FALSE(from_msg(msg, cloud, &reason));
  ASSERT_NE(reason, nullptr);
  EXPECT_STREQ(reason, "a field lies beyond point_step");
  EXPECT_TRUE(cloud.points.empty());
}

// --- Cost grid -------------------------------------------------------------------------------------------

CostGrid sample_grid() {
  CostGrid g;
  g.rows = 3;
  g.cols = 2;
  g.resolution_m = 0.25;
  g.origin_x_m = -0.5;
  g.origin_y_m = 0.25;
  g.cost = {0, 50, 100, -1, 7, 99};
  g.quality = GridQuality::ok;
  g.stamp_ns = kStampNs;
  return g;
}

TEST(ConvertGridTest, RoundTripGivesTheGridBack) {
  kart_bounded::msg::OccupancyGrid msg;
  to_msg(sample_grid(), msg);
  expect_header(msg.header());
  EXPECT_EQ(msg.info().width(), 2u);
  EXPECT_EQ(msg.info().height(), 3u);
  CostGrid back;
  back.seq = 17;  // the sample's, set by the caller
  const char* reason = "";
  ASSERT_TRUE(from_msg(msg, back, &reason)) << reason;
  EXPECT_EQ(back.rows, 3);
  EXPECT_EQ(back.cols, 2);
  EXPECT_EQ(back.resolution_m, 0.25);
  EXPECT_EQ(back.origin_x_m, -0.5);
  EXPECT_EQ(back.origin_y_m, 0.25);
  EXPECT_EQ(back.cost, (std::vector<std::int8_t>{0, 50, 100, -1, 7, 99}));
  EXPECT_EQ(back.quality, GridQuality::ok);
  EXPECT_EQ(back.stamp_ns, kStampNs);
  EXPECT_EQ(back.seq, 17u);
}

TEST(ConvertGridTest, EveryCellUnknownIsAnEmptyGrid) {
  CostGrid g = sample_grid();
  g.cost.assign(g.cost.size(), -1);
  kart_bounded::msg::OccupancyGrid msg;
  to_msg(g, msg);
  CostGrid back;
  ASSERT_TRUE(from_msg(msg, back, nullptr));
  EXPECT_EQ(back.quality, GridQuality::empty);
}

TEST(ConvertGridTest, RefusedGridKeepsItsStatedSizeAndStampWithNoCells) {
  kart_bounded::msg::OccupancyGrid msg;
  to_msg(sample_grid(), msg);
  msg.data().pop_back();  // 5 costs for 3 x 2 cells
  CostGrid grid = sample_grid();
  grid.resolution_m = 0.5;
  grid.stamp_ns = 1;
  grid.seq = 17;
  const char* reason = nullptr;
  EXPECT_FALSE(from_msg(msg, grid, &reason));
  ASSERT_NE(reason, nullptr);
  EXPECT_STREQ(reason, "width * height != data length");
  EXPECT_EQ(grid.rows, 3);
  EXPECT_EQ(grid.cols, 2);
  EXPECT_TRUE(grid.cost.empty());
  EXPECT_EQ(grid.quality, GridQuality::empty);
  EXPECT_EQ(grid.stamp_ns, kStampNs);
  EXPECT_EQ(grid.resolution_m, 0.5);  // left as it was
  EXPECT_EQ(grid.seq, 17u);
  EXPECT_FALSE(from_msg(msg, grid, nullptr));  // no reason asked for: still refused
}

TEST(ConvertGridTest, ResolutionOrientationAndNoCellsAreRefusedWithAReason) {
  using Grid = kart_bounded::msg::OccupancyGrid;
  struct Case {
    const char* name;
    void (*spoil)(Grid&);
    const char* reason;
  };
  const Case cases[] = {
      {"zero resolution", [](Grid& m) { m.info().resolution(0.f); }, "resolution is not positive"},
      {"NaN resolution", [](Grid& m) { m.info().resolution(std::numeric_limits<float>::quiet_NaN()); },
       "resolution is not positive"},
      {"infinite resolution", [](Grid& m) { m.info().resolution(std::numeric_limits<float>::infinity()); },
       "resolution is not positive"},
      {"no rotation",
       [](Grid& m) {
         m.info().origin().orientation().z(0.0);
         m.info().origin().orientation().w(1.0);
       },
       "the origin is not rotated by -90 deg about z (rows must run forward)"},
      {"no cells",
       [](Grid& m) {
         m.info().width(0);
         m.info().height(0);
         m.data().clear();
       },
       "the grid has no cells"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    kart_bounded::msg::OccupancyGrid msg;
    to_msg(sample_grid(), msg);
    c.spoil(msg);
    CostGrid grid = sample_grid();
    const char* reason = nullptr;
    EXPECT_FALSE(from_msg(msg, grid, &reason));
    ASSERT_NE(reason, nullptr);
    EXPECT_STREQ(reason, c.reason);
    EXPECT_TRUE(grid.cost.empty());
    EXPECT_EQ(grid.quality, GridQuality::empty);
  }
}

// --- Command ---------------------------------------------------------------------------------------------

TEST(ConvertCommandTest, PlanOutputFillsEveryField) {
  planning::PlanOutput out;
  out.steering_rad = 0.25;
  out.speed_mps = 4.5;
  out.accel_mps2 = -1.5;
  ackermann_msgs::msg::AckermannDriveStamped msg;
  // Left over from an earlier command: each must be overwritten.
  msg.header().frame_id("lidar");
  msg.drive().steering_angle_velocity(9.f);
  msg.drive().jerk(9.f);
  to_msg(out, kStampNs, msg);
  expect_header(msg.header());
  EXPECT_EQ(msg.drive().steering_angle(), 0.25f);
  EXPECT_EQ(msg.drive().speed(), 4.5f);
  EXPECT_EQ(msg.drive().acceleration(), -1.5f);
  EXPECT_EQ(msg.drive().steering_angle_velocity(), 0.f);
  EXPECT_EQ(msg.drive().jerk(), 0.f);
}

TEST(ConvertCommandTest, DoublesAreRoundedToFloat) {
  planning::PlanOutput out;
  out.steering_rad = 0.1;
  ackermann_msgs::msg::AckermannDriveStamped msg;
  to_msg(out, kStampNs, msg);
  EXPECT_EQ(msg.drive().steering_angle(), 0.1f);
  drive::CommandIn c;
  from_msg(msg, c);
  EXPECT_EQ(c.steering_rad, 0.100000001490116119384765625);  // the float nearest 0.1
}

TEST(ConvertCommandTest, RoundTripKeepsValuesAndLeavesTheSampleFieldsAlone) {
  planning::PlanOutput out;
  out.steering_rad = -0.375;
  out.speed_mps = 6.25;
  out.accel_mps2 = 2.0;
  ackermann_msgs::msg::AckermannDriveStamped msg;
  to_msg(out, kStampNs, msg);
  drive::CommandIn c;
  c.sequence = 42;
  c.source.checked = true;
  from_msg(msg, c);
  EXPECT_EQ(c.steering_rad, -0.375);
  EXPECT_EQ(c.speed_mps, 6.25);
  EXPECT_EQ(c.acceleration_mps2, 2.0);
  EXPECT_EQ(c.stamp_wall_ns, kStampNs);
  EXPECT_EQ(c.sequence, 42);  // the sample's, set by the caller
  EXPECT_TRUE(c.source.checked);
}

TEST(ConvertCommandTest, NonFiniteValuesReachTheWatchdogWhichRefusesThem) {
  ackermann_msgs::msg::AckermannDriveStamped msg;
  msg.header().stamp(to_time(kStampNs));
  msg.drive().steering_angle(std::numeric_limits<float>::quiet_NaN());
  msg.drive().speed(std::numeric_limits<float>::infinity());
  msg.drive().acceleration(-std::numeric_limits<float>::infinity());
  drive::CommandIn c;
  from_msg(msg, c);
  EXPECT_TRUE(std::isnan(c.steering_rad));
  EXPECT_EQ(c.speed_mps, kInf);
  EXPECT_EQ(c.acceleration_mps2, -kInf);

  const std::string dbc = std::string(KART_SOURCE_DIR) + "/profiles/can/kart.dbc";
  drive::DriveParams params;
  params.watchdog.start_armed = true;
  drive::Supervisor sup(params, VehicleParams{}, can::make_codec(VehicleParams{}, dbc));
  c.sequence = 1;
  const drive::CommandResult r = sup.on_command(c, 1'000'000, kStampNs + 10'000'000);
  EXPECT_EQ(r.verdict, drive::CommandVerdict::rejected);
  EXPECT_EQ(r.rejection, drive::Rejection::not_finite);
}

// --- Path and goal ---------------------------------------------------------------------------------------

TEST(ConvertPathTest, PointsBecomePosesWithThePathsHeader) {
  const std::vector<control::PathPoint> path_base{{1.0, 0.0}, {2.0, 0.5}, {3.0, 1.25}};
  nav_msgs::msg::Path msg;
  // A longer path before, with junk in the fields the planner does not set: shortened and cleaned.
  msg.poses().resize(5);
  for (auto& p : msg.poses()) {
    p.pose().position().z(7.0);
    p.pose().orientation().x(3.0);
    p.pose().orientation().w(0.0);
  }
  to_msg(path_base, kStampNs, msg);
  expect_header(msg.header());
  ASSERT_EQ(msg.poses().size(), 3u);
  const double xs[] = {1.0, 2.0, 3.0}, ys[] = {0.0, 0.5, 1.25};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const auto& p = msg.poses()[i];
    expect_header(p.header());
    EXPECT_EQ(p.pose().position().x(), xs[i]);
    EXPECT_EQ(p.pose().position().y(), ys[i]);
    EXPECT_EQ(p.pose().position().z(), 0.0);
    EXPECT_EQ(p.pose().orientation().x(), 0.0);
    EXPECT_EQ(p.pose().orientation().y(), 0.0);
    EXPECT_EQ(p.pose().orientation().z(), 0.0);
    EXPECT_EQ(p.pose().orientation().w(), 1.0);
  }
}

TEST(ConvertPathTest, RoundTripReplacesThePreviousPoints) {
  const std::vector<control::PathPoint> path_base{{0.5, -0.25}, {1.5, -0.75}};
  nav_msgs::msg::Path msg;
  to_msg(path_base, kStampNs, msg);
  std::vector<control::PathPoint> points(10, control::PathPoint{9.0, 9.0});
  std::int64_t stamp_ns = 0;
  from_msg(msg, points, stamp_ns);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].x_m, 0.5);
  EXPECT_EQ(points[0].y_m, -0.25);
  EXPECT_EQ(points[1].x_m, 1.5);
  EXPECT_EQ(points[1].y_m, -0.75);
  EXPECT_EQ(stamp_ns, kStampNs);
}

TEST(ConvertPathTest, AnEmptyPathGivesNoPoints) {
  nav_msgs::msg::Path msg;
  msg.header().stamp(to_time(kStampNs));
  std::vector<control::PathPoint> points(3);
  std::int64_t stamp_ns = 0;
  from_msg(msg, points, stamp_ns);
  EXPECT_TRUE(points.empty());
  EXPECT_EQ(stamp_ns, kStampNs);
}

TEST(ConvertPathTest, NonFinitePointsAreCopiedForTheSupervisorToRefuse) {
  nav_msgs::msg::Path msg;
  msg.poses().resize(2);
  msg.poses()[0].pose().position().x(kNaN);
  msg.poses()[1].pose().position().y(-kInf);
  std::vector<control::PathPoint> points;
  std::int64_t stamp_ns = 0;
  from_msg(msg, points, stamp_ns);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_TRUE(std::isnan(points[0].x_m));
  EXPECT_EQ(points[1].y_m, -kInf);
}

TEST(ConvertGoalTest, GoalIsAPointInBase) {
  geometry_msgs::msg::PointStamped msg;
  msg.point().z(5.0);
  to_msg(control::PathPoint{4.0, -0.5}, kStampNs, msg);
  expect_header(msg.header());
  EXPECT_EQ(msg.point().x(), 4.0);
  EXPECT_EQ(msg.point().y(), -0.5);
  EXPECT_EQ(msg.point().z(), 0.0);
}

TEST(ConvertGoalTest, RoundTripGivesThePointAndStampBack) {
  geometry_msgs::msg::PointStamped msg;
  to_msg(control::PathPoint{6.5, 0.75}, kStampNs, msg);
  control::PathPoint goal{9.0, 9.0};
  std::int64_t stamp_ns = 0;
  from_msg(msg, goal, stamp_ns);
  EXPECT_EQ(goal.x_m, 6.5);
  EXPECT_EQ(goal.y_m, 0.75);
  EXPECT_EQ(stamp_ns, kStampNs);
}

TEST(ConvertGoalTest, ZIsIgnoredAndNonFiniteValuesAreCopiedForTheViewerNotToDraw) {
  geometry_msgs::msg::PointStamped msg;
  msg.header().stamp(to_time(kStampNs));
  msg.point().x(kNaN);
  msg.point().y(-kInf);
  msg.point().z(3.0);  // the goal is a point on the ground
  control::PathPoint goal;
  std::int64_t stamp_ns = 0;
  from_msg(msg, goal, stamp_ns);
  EXPECT_TRUE(std::isnan(goal.x_m));
  EXPECT_EQ(goal.y_m, -kInf);
  EXPECT_EQ(stamp_ns, kStampNs);
}

// --- Vehicle state ---------------------------------------------------------------------------------------

drive::VehicleStatus sample_status() {
  drive::VehicleStatus v;
  v.speed_mps = 3.5;
  v.steering_rad = -0.125;
  v.commanded_speed_mps = 4.0;
  v.commanded_steering_rad = 0.0625;
  v.armed = true;
  v.stop_state = 0;
  v.stop_cause = "";
  v.trip_count = 3;
  v.commands_received = 1000;
  v.commands_rejected = 7;
  v.feedback_received = 900;
  v.source_seq = 998;
  return v;
}

TEST(ConvertVehicleStateTest, StatusFillsEveryField) {
  kart_msgs::msg::VehicleState msg;
  to_msg(sample_status(), 12345, kStampNs, msg);
  expect_header(msg.header());
  EXPECT_EQ(msg.speed_mps(), 3.5f);
  EXPECT_EQ(msg.steering_angle_rad(), -0.125f);
  EXPECT_EQ(msg.commanded_speed_mps(), 4.0f);
  EXPECT_EQ(msg.commanded_steering_rad(), 0.0625f);
  EXPECT_EQ(msg.mode(), 1);  // MODE_AUTONOMOUS
  EXPECT_EQ(msg.stop_state(), 0);
  EXPECT_EQ(msg.stop_cause(), "");
  EXPECT_EQ(msg.trip_count(), 3u);
  EXPECT_EQ(msg.commands_received(), 1000u);
  EXPECT_EQ(msg.commands_rejected(), 7u);
  EXPECT_EQ(msg.frames_sent(), 12345u);
  EXPECT_EQ(msg.feedback_received(), 900u);
  EXPECT_EQ(msg.source_seq(), 998u);
}

TEST(ConvertVehicleStateTest, LatchedStatusIsManualMode) {
  drive::VehicleStatus v = sample_status();
  v.armed = false;
  v.stop_state = 2;
  v.stop_cause = "command_timeout";
  kart_msgs::msg::VehicleState msg;
  to_msg(v, 0, kStampNs, msg);
  EXPECT_EQ(msg.mode(), 0);  // MODE_MANUAL
  EXPECT_EQ(msg.stop_state(), 2);  // STOP_LATCHED
  EXPECT_EQ(msg.stop_cause(), "command_timeout");
}

TEST(ConvertVehicleStateTest, RoundTripGivesTheStatusBack) {
  drive::VehicleStatus v = sample_status();
  v.speed_mps = 0.1;  // not a float: comes back as the nearest one
  v.armed = false;
  v.stop_state = 1;
  v.stop_cause = "bad_command";
  kart_msgs::msg::VehicleState msg;
  to_msg(v, 77, kStampNs, msg);
  drive::VehicleStatus back;
  const char* reason = "";
  ASSERT_TRUE(from_msg(msg, back, &reason)) << reason;
  EXPECT_EQ(back.speed_mps, 0.100000001490116119384765625);
  EXPECT_EQ(back.steering_rad, -0.125);
  EXPECT_EQ(back.commanded_speed_mps, 4.0);
  EXPECT_EQ(back.commanded_steering_rad, 0.0625);
  EXPECT_FALSE(back.armed);
  EXPECT_EQ(back.stop_state, 1);
  EXPECT_EQ(back.stop_cause, "bad_command");
  EXPECT_EQ(back.trip_count, 3u);
  EXPECT_EQ(back.commands_received, 1000u);
  EXPECT_EQ(back.commands_rejected, 7u);
  EXPECT_EQ(back.feedback_received, 900u);
  EXPECT_EQ(back.source_seq, 998u);

  msg.mode(VS::MODE_AUTONOMOUS);
  ASSERT_TRUE(from_msg(msg, back, nullptr));
  EXPECT_TRUE(back.armed);
}

TEST(ConvertVehicleStateTest, ModeOutsideTheConstantsIsRejectedAndLeavesTheStatus) {
  kart_msgs::msg::VehicleState msg;
  to_msg(sample_status(), 0, kStampNs, msg);
  for (std::uint8_t mode : {std::uint8_t{2}, std::uint8_t{255}}) {
    SCOPED_TRACE(int(mode));
    msg.mode(mode);
    drive::VehicleStatus status;
    status.speed_mps = -9.0;
    status.trip_count = 99;
    const char* reason = nullptr;
    EXPECT_FALSE(from_msg(msg, status, &reason));
    ASSERT_NE(reason, nullptr);
    EXPECT_NE(std::string(reason).find("mode"), std::string::npos) << reason;
    EXPECT_EQ(status.speed_mps, -9.0);
    EXPECT_EQ(status.trip_count, 99u);
    EXPECT_FALSE(from_msg(msg, status, nullptr));  // no reason asked for: still rejected
  }
}

TEST(ConvertVehicleStateTest, StopStateOutsideTheConstantsIsRejected) {
  kart_msgs::msg::VehicleState msg;
  to_msg(sample_status(), 0, kStampNs, msg);
  for (std::uint8_t stop_state : {std::uint8_t{3}, std::uint8_t{255}}) {
    SCOPED_TRACE(int(stop_state));
    msg.stop_state(stop_state);
    drive::VehicleStatus status;
    const char* reason = nullptr;
    EXPECT_FALSE(from_msg(msg, status, &reason));
    ASSERT_NE(reason, nullptr);
    EXPECT_NE(std::string(reason).find("stop_state"), std::string::npos) << reason;
    EXPECT_EQ(status.stop_state, 2);  // the default, untouched
  }
  msg.stop_state(VS::STOP_LATCHED);
  drive::VehicleStatus status;
  EXPECT_TRUE(from_msg(msg, status, nullptr));
}

TEST(ConvertVehicleStateTest, NonFiniteSpeedIsCopiedIntoTheStatus) {
  kart_msgs::msg::VehicleState msg;
  msg.speed_mps(std::numeric_limits<float>::quiet_NaN());
  msg.steering_angle_rad(std::numeric_limits<float>::infinity());
  drive::VehicleStatus status;
  ASSERT_TRUE(from_msg(msg, status, nullptr));
  EXPECT_TRUE(std::isnan(status.speed_mps));
  EXPECT_EQ(status.steering_rad, kInf);
}

TEST(ConvertVehicleStateTest, PlannerInputTakesSpeedSteeringAndStamp) {
  kart_msgs::msg::VehicleState msg;
  msg.header().stamp().sec(1'700'000'000);
  msg.header().stamp().nanosec(5);
  msg.speed_mps(2.5f);
  msg.steering_angle_rad(-0.25f);
  planning::VehicleStateInput s;
  from_msg(msg, s);
  EXPECT_EQ(s.speed_mps, 2.5);
  EXPECT_EQ(s.steering_rad, -0.25);
  EXPECT_EQ(s.stamp_ns, 1'700'000'000'000'000'005);
}

TEST(ConvertVehicleStateTest, PlannerInputKeepsNonFiniteValuesForThePlannerToStopOn) {
  kart_msgs::msg::VehicleState msg;
  msg.speed_mps(std::numeric_limits<float>::quiet_NaN());
  msg.steering_angle_rad(-std::numeric_limits<float>::infinity());
  planning::VehicleStateInput s;
  from_msg(msg, s);
  EXPECT_TRUE(std::isnan(s.speed_mps));
  EXPECT_EQ(s.steering_rad, -kInf);
}

TEST(ConvertVehicleStateTest, OdometryYawRateIsTheKinematicBicycles) {
  kart_msgs::msg::VehicleState msg;
  msg.speed_mps(2.0f);
  msg.steering_angle_rad(0.5f);
  perception::Odometry odo;
  from_msg(msg, 1.05, odo);
  EXPECT_TRUE(odo.known);
  EXPECT_EQ(odo.speed_mps, 2.0);
  // 2 m/s * tan(0.5) / 1.05 m = 2 * 0.54630248984379 / 1.05
  EXPECT_NEAR(odo.yaw_rate_radps, 1.04057617113103, 1e-12);
  msg.steering_angle_rad(-0.5f);  // turning right
  from_msg(msg, 1.05, odo);
  EXPECT_NEAR(odo.yaw_rate_radps, -1.04057617113103, 1e-12);
  msg.steering_angle_rad(0.f);
  from_msg(msg, 1.05, odo);
  EXPECT_EQ(odo.yaw_rate_radps, 0.0);
}

TEST(ConvertVehicleStateTest, OdometryIsUnknownWhenSpeedOrSteeringIsNotFinite) {
  kart_msgs::msg::VehicleState msg;
  perception::Odometry odo;
  msg.speed_mps(std::numeric_limits<float>::quiet_NaN());
  msg.steering_angle_rad(0.1f);
  from_msg(msg, 1.05, odo);
  EXPECT_FALSE(odo.known);
  msg.speed_mps(1.0f);
  msg.steering_angle_rad(std::numeric_limits<float>::infinity());
  from_msg(msg, 1.05, odo);
  EXPECT_FALSE(odo.known);
  msg.steering_angle_rad(0.1f);
  from_msg(msg, 1.05, odo);
  EXPECT_TRUE(odo.known);
}

// --- Driver request --------------------------------------------------------------------------------------

namespace DR = kart_msgs::msg::DriverRequest_Constants;

TEST(ConvertRequestTest, StopFillsEveryField) {
  drive::Request request;
  request.kind = drive::RequestKind::stop;
  request.trip_count = 4;
  request.requested_by = "kart request";
  request.reason = "cone on the track";
  kart_msgs::msg::DriverRequest msg;
  // Left over from an earlier request: each must be overwritten.
  msg.header().frame_id("base");
  msg.kind(DR::REARM);
  msg.trip_count(99);
  msg.requested_by("someone else");
  msg.reason("an older reason");
  to_msg(request, kStampNs, msg);
  EXPECT_EQ(msg.header().stamp().sec(), kStampSec);
  EXPECT_EQ(msg.header().stamp().nanosec(), kStampNanosec);
  EXPECT_EQ(msg.header().frame_id(), "");  // a request is of no frame
  EXPECT_EQ(msg.kind(), DR::STOP);
  EXPECT_EQ(msg.trip_count(), 4u);
  EXPECT_EQ(msg.requested_by(), "kart request");
  EXPECT_EQ(msg.reason(), "cone on the track");
}

TEST(ConvertRequestTest, RearmIsTheMessagesConstant) {
  drive::Request request;
  request.kind = drive::RequestKind::rearm;
  request.trip_count = 7;
  kart_msgs::msg::DriverRequest msg;
  to_msg(request, kStampNs, msg);
  EXPECT_EQ(msg.kind(), DR::REARM);
  EXPECT_EQ(msg.trip_count(), 7u);
  EXPECT_EQ(msg.requested_by(), "");
  EXPECT_EQ(msg.reason(), "");
}

TEST(ConvertRequestTest, TheDriverAnswersWhatWasSentAndAKindOutsideTheConstantsAsUnknown) {
  const std::string dbc = std::string(KART_SOURCE_DIR) + "/profiles/can/kart.dbc";
  drive::DriveParams params;
  params.watchdog.start_armed = true;
  drive::Supervisor sup(params, VehicleParams{}, can::make_codec(VehicleParams{}, dbc));
  kart_msgs::msg::DriverRequest msg;
  drive::Request request;

  request.kind = drive::RequestKind::stop;
  to_msg(request, kStampNs, msg);
  EXPECT_EQ(sup.on_request(msg.kind(), msg.trip_count(), 1'000'000).verdict, drive::RequestVerdict::stopped);

  request.kind = drive::RequestKind::rearm;
  request.trip_count = static_cast<std::uint32_t>(sup.watchdog_stats().trips) + 1;  // a trip the driver has not had
  to_msg(request, kStampNs, msg);
  EXPECT_EQ(sup.on_request(msg.kind(), msg.trip_count(), 2'000'000).verdict, drive::RequestVerdict::wrong_trip_count);
  request.trip_count = static_cast<std::uint32_t>(sup.watchdog_stats().trips);
  to_msg(request, kStampNs, msg);
  EXPECT_EQ(sup.on_request(msg.kind(), msg.trip_count(), 3'000'000).verdict, drive::RequestVerdict::rearm_answered);

  // Not a kind of the enum: copied as its value, and the driver answers it as unknown rather than acting on it.
  request.kind = static_cast<drive::RequestKind>(7);
  to_msg(request, kStampNs, msg);
  EXPECT_EQ(msg.kind(), 7);
  EXPECT_EQ(sup.on_request(msg.kind(), msg.trip_count(), 4'000'000).verdict, drive::RequestVerdict::unknown_kind);
}

}  // namespace
}  // namespace kart::dds
