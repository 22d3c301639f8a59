// libFuzzer target: every from_msg of framework/convert.hpp on a sample that the type's own PubSubType deserialised
// from the input (the CDR bytes a reader receives, encapsulation first), then the promises each one makes about
// what it accepted or rejected. The first input byte picks the message type. A CDR exception is the deserialiser's
// rejection, not a finding here.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <fastcdr/exceptions/Exception.h>

#include "framework/convert.hpp"
#include "kart/common/log.hpp"

namespace kart::dds {
namespace {

// A broken promise is a crash, so libFuzzer keeps the input.
void require(bool ok) {
  if (!ok) std::abort();
}

/// Equal, or both NaN: a NaN may lose its payload on the way through double.
bool same(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

template <typename PubSubType, typename Msg>
bool deserialise(const std::uint8_t* data, std::size_t size, Msg& msg) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  PubSubType type;
  try {
    return type.deserialize(&payload, &msg);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
}

void cloud(const std::uint8_t* d, std::size_t n) {
  kart_bounded::msg::PointCloud2 msg;
  if (!deserialise<kart_bounded::msg::PointCloud2PubSubType>(d, n, msg)) return;
  PointCloud c;
  const char* reason = nullptr;
  if (from_msg(msg, c, &reason))
    require(c.points.size() == std::uint64_t(msg.width()) * msg.height());
  else
    require(reason != nullptr && c.points.empty());
}

void grid(const std::uint8_t* d, std::size_t n) {
  kart_bounded::msg::OccupancyGrid msg;
  if (!deserialise<kart_bounded::msg::OccupancyGridPubSubType>(d, n, msg)) return;
  CostGrid g;
  const char* reason = nullptr;
  if (from_msg(msg, g, &reason))
    require(g.rows > 0 && g.cols > 0 && g.cost.size() == std::size_t(g.rows) * std::size_t(g.cols) &&
            g.resolution_m > 0.0);
  else
    require(reason != nullptr && g.cost.empty() && g.quality == GridQuality::empty &&
            g.stamp_ns == from_time(msg.header().stamp()));
}

void command(const std::uint8_t* d, std::size_t n) {
  ackermann_msgs::msg::AckermannDriveStamped msg;
  if (!deserialise<ackermann_msgs::msg::AckermannDriveStampedPubSubType>(d, n, msg)) return;
  drive::CommandIn c;
  from_msg(msg, c);
  require(same(static_cast<float>(c.steering_rad), msg.drive().steering_angle()));
  require(same(static_cast<float>(c.speed_mps), msg.drive().speed()));
  require(same(static_cast<float>(c.acceleration_mps2), msg.drive().acceleration()));
  require(c.stamp_wall_ns == from_time(msg.header().stamp()));
}

void path(const std::uint8_t* d, std::size_t n) {
  nav_msgs::msg::Path msg;
  if (!deserialise<nav_msgs::msg::PathPubSubType>(d, n, msg)) return;
  std::vector<control::PathPoint> points(3);
  std::int64_t stamp_ns = 0;
  from_msg(msg, points, stamp_ns);
  require(points.size() == msg.poses().size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = msg.poses()[i].pose().position();
    require((points[i].x_m == p.x() || std::isnan(p.x())) && (points[i].y_m == p.y() || std::isnan(p.y())));
  }
}

void goal(const std::uint8_t* d, std::size_t n) {
  geometry_msgs::msg::PointStamped msg;
  if (!deserialise<geometry_msgs::msg::PointStampedPubSubType>(d, n, msg)) return;
  control::PathPoint g;
  std::int64_t stamp_ns = 0;
  from_msg(msg, g, stamp_ns);
  require((g.x_m == msg.point().x() || std::isnan(msg.point().x())) &&
          (g.y_m == msg.point().y() || std::isnan(msg.point().y())));
  require(stamp_ns == from_time(msg.header().stamp()));
}

void state(const std::uint8_t* d, std::size_t n) {
  kart_msgs::msg::VehicleState msg;
  if (!deserialise<kart_msgs::msg::VehicleStatePubSubType>(d, n, msg)) return;
  namespace C = kart_msgs::msg::VehicleState_Constants;
  drive::VehicleStatus status;
  status.trip_count = 12345;
  const char* reason = nullptr;
  if (from_msg(msg, status, &reason)) {
    require(msg.mode() == C::MODE_MANUAL || msg.mode() == C::MODE_AUTONOMOUS);
    require(msg.stop_state() <= C::STOP_LATCHED);
    // What was accepted writes back the message it came from.
    kart_msgs::msg::VehicleState back;
    to_msg(status, msg.frames_sent(), 0, back);
    require(same(back.speed_mps(), msg.speed_mps()) && same(back.steering_angle_rad(), msg.steering_angle_rad()));
    require(same(back.commanded_speed_mps(), msg.commanded_speed_mps()));
    require(same(back.commanded_steering_rad(), msg.commanded_steering_rad()));
    require(back.mode() == msg.mode() && back.stop_state() == msg.stop_state());
    require(back.stop_cause() == msg.stop_cause() && back.trip_count() == msg.trip_count());
    require(back.commands_received() == msg.commands_received());
    require(back.commands_rejected() == msg.commands_rejected());
    require(back.feedback_received() == msg.feedback_received() && back.source_seq() == msg.source_seq());
  } else {
    require(reason != nullptr && status.trip_count == 12345);
  }
  planning::VehicleStateInput input;
  from_msg(msg, input);
  require(input.stamp_ns == from_time(msg.header().stamp()));
  perception::Odometry odometry;
  from_msg(msg, 1.05, odometry);
  require(odometry.known == (std::isfinite(msg.speed_mps()) && std::isfinite(msg.steering_angle_rad())));
}
}  // namespace
}  // namespace kart::dds

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  kart::log::set_level(kart::log::Level::error);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t* d = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % 6) {
    case 0: kart::dds::cloud(d, n); break;
    case 1: kart::dds::grid(d, n); break;
    case 2: kart::dds::command(d, n); break;
    case 3: kart::dds::path(d, n); break;
    case 4: kart::dds::state(d, n); break;
    case 5: kart::dds::goal(d, n); break;
  }
  return 0;
}
