#include "convert.hpp"

#include <cmath>
#include <cstring>

namespace kart::dds {
namespace {
constexpr std::uint32_t kPointStep = 24;
constexpr std::uint8_t kFloat32 = 7;
constexpr std::uint8_t kUint16 = 4;

void set_field(kart_bounded::msg::PointField& f, const char* name, std::uint32_t offset, std::uint8_t type) {
  f.name(name);
  f.offset(offset);
  f.datatype(type);
  f.count(1);
}
}  // namespace

builtin_interfaces::msg::Time to_time(std::int64_t stamp_ns) {
  builtin_interfaces::msg::Time t;
  std::int64_t sec = stamp_ns / 1000000000;
  std::int64_t nsec = stamp_ns % 1000000000;
  if (nsec < 0) {
    nsec += 1000000000;
    --sec;
  }
  t.sec(static_cast<std::int32_t>(sec));
  t.nanosec(static_cast<std::uint32_t>(nsec));
  return t;
}

std::int64_t from_time(const builtin_interfaces::msg::Time& t) {
  return static_cast<std::int64_t>(t.sec()) * 1000000000 + t.nanosec();
}

void to_msg(const PointCloud& cloud, kart_bounded::msg::PointCloud2& msg) {
  msg.header().stamp(to_time(cloud.stamp_ns));
  msg.header().frame_id(cloud.frame_id);
  msg.height(1);
  msg.width(static_cast<std::uint32_t>(cloud.points.size()));
  auto& fields = msg.fields();
  if (fields.size() != 6) {
    fields.resize(6);
    set_field(fields[0], "x", 0, kFloat32);
    set_field(fields[1], "y", 4, kFloat32);
    set_field(fields[2], "z", 8, kFloat32);
    set_field(fields[3], "intensity", 12, kFloat32);
    set_field(fields[4], "ring", 16, kUint16);
    set_field(fields[5], "time", 20, kFloat32);
  }
  msg.is_bigendian(false);
  msg.point_step(kPointStep);
  msg.row_step(kPointStep * msg.width());
  auto& data = msg.data();
  data.resize(static_cast<std::size_t>(kPointStep) * cloud.points.size());
  std::uint8_t* out = data.data();
  bool dense = true;
  for (const auto& p : cloud.points) {
    std::memcpy(out + 0, &p.x, 4);
    std::memcpy(out + 4, &p.y, 4);
    std::memcpy(out + 8, &p.z, 4);
    std::memcpy(out + 12, &p.intensity, 4);
    std::memcpy(out + 16, &p.ring, 2);
    out[18] = out[19] = 0;
    std::memcpy(out + 20, &p.time, 4);
    dense = dense && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
    out += kPointStep;
  }
  msg.is_dense(dense);
}

void reserve(kart_bounded::msg::PointCloud2& msg, std::size_t points) {
  msg.data().reserve(static_cast<std::size_t>(kPointStep) * points);
}

void reserve(PointCloud& cloud, std::size_t points) { cloud.points.reserve(points); }

bool from_msg(const kart_bounded::msg::PointCloud2& msg, PointCloud& cloud, const char** reason) {
  cloud.points.clear();
  cloud.stamp_ns = from_time(msg.header().stamp());
  cloud.frame_id = msg.header().frame_id();
  int off[6] = {-1, -1, -1, -1, -1, -1};
  static const char* names[6] = {"x", "y", "z", "intensity", "ring", "time"};
  for (const auto& f : msg.fields()) {
    for (int i = 0; i < 6; ++i) {
      if (f.name() != names[i]) continue;
      const bool ok = (i == 4) ? f.datatype() == kUint16 : f.datatype() == kFloat32;
      if (ok) off[i] = static_cast<int>(f.offset());
    }
  }
  auto fail = [&](const char* why) {
    if (reason) *reason = why;
    cloud.points.clear();
    return false;
  };
  if (off[0] < 0 || off[1] < 0 || off[2] < 0) return fail("the layout has no float32 x, y and z fields");
  if (msg.is_bigendian()) return fail("big-endian clouds are not supported");
  const std::uint64_t n = static_cast<std::uint64_t>(msg.width()) * msg.height();
  const std::uint32_t step = msg.point_step();
  for (int i = 0; i < 6; ++i) {
    const int size = (i == 4) ? 2 : 4;
    // In 64 bits: an offset near INT_MAX plus the field's size does not fit an int.
    if (off[i] >= 0 && static_cast<std::uint64_t>(off[i]) + size > step) return fail("a field lies beyond point_step");
  }
  if (step == 0 || n * step != msg.data().size()) return fail("width * height * point_step != data length");
  cloud.points.resize(n);
  const std::uint8_t* in = msg.data().data();
  for (std::uint64_t k = 0; k < n; ++k, in += step) {
    auto& p = cloud.points[k];
    std::memcpy(&p.x, in + off[0], 4);
    std::memcpy(&p.y, in + off[1], 4);
    std::memcpy(&p.z, in + off[2], 4);
    p.intensity = 0.f;
    p.ring = 0;
    p.time = 0.f;
    if (off[3] >= 0) std::memcpy(&p.intensity, in + off[3], 4);
    if (off[4] >= 0) std::memcpy(&p.ring, in + off[4], 2);
    if (off[5] >= 0) std::memcpy(&p.time, in + off[5], 4);
  }
  return true;
}

void to_msg(const CostGrid& grid, kart_bounded::msg::OccupancyGrid& msg) {
  msg.header().stamp(to_time(grid.stamp_ns));
  msg.header().frame_id("base");
  auto& info = msg.info();
  info.map_load_time(to_time(grid.stamp_ns));
  info.resolution(static_cast<float>(grid.resolution_m));
  info.width(static_cast<std::uint32_t>(grid.cols));
  info.height(static_cast<std::uint32_t>(grid.rows));
  info.origin().position().x(grid.origin_x_m);
  info.origin().position().y(grid.origin_y_m);
  info.origin().position().z(0.0);
  // yaw -90 deg about +z: the grid's x axis (columns) points along -y_base, its y axis (rows) along +x_base.
  info.origin().orientation().x(0.0);
  info.origin().orientation().y(0.0);
  info.origin().orientation().z(-std::sqrt(0.5));
  info.origin().orientation().w(std::sqrt(0.5));
  msg.data().assign(grid.cost.begin(), grid.cost.end());
}

bool from_msg(const kart_bounded::msg::OccupancyGrid& msg, CostGrid& grid, const char** reason) {
  const auto& info = msg.info();
  auto fail = [&](const char* why) {
    if (reason) *reason = why;
    grid.rows = static_cast<int>(info.height());
    grid.cols = static_cast<int>(info.width());
    grid.cost.clear();
    grid.quality = GridQuality::empty;
    grid.stamp_ns = from_time(msg.header().stamp());
    return false;
  };
  if (!(info.resolution() > 0.f) || !std::isfinite(info.resolution())) return fail("resolution is not positive");
  if (static_cast<std::uint64_t>(info.width()) * info.height() != msg.data().size())
    return fail("width * height != data length");
  if (info.width() == 0 || info.height() == 0) return fail("the grid has no cells");
  const auto& q = info.origin().orientation();
  if (std::abs(q.z() + std::sqrt(0.5)) > 1e-3 || std::abs(q.w() - std::sqrt(0.5)) > 1e-3 || std::abs(q.x()) > 1e-3 ||
      std::abs(q.y()) > 1e-3)
    return fail("the origin is not rotated by -90 deg about z (rows must run forward)");
  grid.rows = static_cast<int>(info.height());
  grid.cols = static_cast<int>(info.width());
  grid.resolution_m = info.resolution();
  grid.origin_x_m = info.origin().position().x();
  grid.origin_y_m = info.origin().position().y();
  grid.cost.assign(msg.data().begin(), msg.data().end());
  grid.stamp_ns = from_time(msg.header().stamp());
  // Perception publishes a grid it must not be trusted on with every cell unknown (see CostGrid).
  bool any_known = false;
  for (std::int8_t c : grid.cost) any_known = any_known || c >= 0;
  grid.quality = any_known ? GridQuality::ok : GridQuality::empty;
  return true;
}

void to_msg(const planning::PlanOutput& out, std::int64_t stamp_ns, ackermann_msgs::msg::AckermannDriveStamped& msg) {
  msg.header().stamp(to_time(stamp_ns));
  msg.header().frame_id("base");
  msg.drive().steering_angle(static_cast<float>(out.steering_rad));
  msg.drive().speed(static_cast<float>(out.speed_mps));
  msg.drive().acceleration(static_cast<float>(out.accel_mps2));
  msg.drive().steering_angle_velocity(0.f);
  msg.drive().jerk(0.f);
}

void from_msg(const ackermann_msgs::msg::AckermannDriveStamped& msg, drive::CommandIn& command) {
  command.steering_rad = msg.drive().steering_angle();
  command.speed_mps = msg.drive().speed();
  command.acceleration_mps2 = msg.drive().acceleration();
  command.stamp_wall_ns = from_time(msg.header().stamp());
}

void to_msg(std::span<const control::PathPoint> path_base, std::int64_t stamp_ns, nav_msgs::msg::Path& msg) {
  msg.header().stamp(to_time(stamp_ns));
  msg.header().frame_id("base");
  msg.poses().resize(path_base.size());
  for (std::size_t i = 0; i < path_base.size(); ++i) {
    auto& p = msg.poses()[i];
    p.header() = msg.header();
    p.pose().position().x(path_base[i].x_m);
    p.pose().position().y(path_base[i].y_m);
    p.pose().position().z(0.0);
    p.pose().orientation().x(0.0);
    p.pose().orientation().y(0.0);
    p.pose().orientation().z(0.0);
    p.pose().orientation().w(1.0);
  }
}

void from_msg(const nav_msgs::msg::Path& msg, std::vector<control::PathPoint>& points_base, std::int64_t& stamp_ns) {
  points_base.clear();
  points_base.reserve(msg.poses().size());
  for (const auto& p : msg.poses()) points_base.push_back({p.pose().position().x(), p.pose().position().y()});
  stamp_ns = from_time(msg.header().stamp());
}

void to_msg(const control::PathPoint& goal_base, std::int64_t stamp_ns, geometry_msgs::msg::PointStamped& msg) {
  msg.header().stamp(to_time(stamp_ns));
  msg.header().frame_id("base");
  msg.point().x(goal_base.x_m);
  msg.point().y(goal_base.y_m);
  msg.point().z(0.0);
}

void from_msg(const geometry_msgs::msg::PointStamped& msg, control::PathPoint& goal_base, std::int64_t& stamp_ns) {
  goal_base = {msg.point().x(), msg.point().y()};
  stamp_ns = from_time(msg.header().stamp());
}

// The supervisor's stop states are the message's.
static_assert(kart_msgs::msg::VehicleState_Constants::STOP_NONE == 0 &&
              kart_msgs::msg::VehicleState_Constants::STOP_BRAKING == 1 &&
              kart_msgs::msg::VehicleState_Constants::STOP_LATCHED == 2);

void to_msg(const drive::VehicleStatus& status, std::uint32_t frames_sent, std::int64_t stamp_ns,
            kart_msgs::msg::VehicleState& msg) {
  msg.header().stamp(to_time(stamp_ns));
  msg.header().frame_id("base");
  msg.speed_mps(static_cast<float>(status.speed_mps));
  msg.steering_angle_rad(static_cast<float>(status.steering_rad));
  msg.commanded_speed_mps(static_cast<float>(status.commanded_speed_mps));
  msg.commanded_steering_rad(static_cast<float>(status.commanded_steering_rad));
  msg.mode(status.armed ? kart_msgs::msg::VehicleState_Constants::MODE_AUTONOMOUS
                        : kart_msgs::msg::VehicleState_Constants::MODE_MANUAL);
  msg.stop_state(status.stop_state);
  msg.stop_cause(status.stop_cause);
  msg.trip_count(status.trip_count);
  msg.commands_received(status.commands_received);
  msg.commands_rejected(status.commands_rejected);
  msg.frames_sent(frames_sent);
  msg.feedback_received(status.feedback_received);
  msg.source_seq(status.source_seq);
}

bool from_msg(const kart_msgs::msg::VehicleState& msg, drive::VehicleStatus& status, const char** reason) {
  auto fail = [&](const char* why) {
    if (reason) *reason = why;
    return false;
  };
  namespace C = kart_msgs::msg::VehicleState_Constants;
  if (msg.mode() != C::MODE_MANUAL && msg.mode() != C::MODE_AUTONOMOUS) return fail("mode is not MANUAL or AUTONOMOUS");
  if (msg.stop_state() > C::STOP_LATCHED) return fail("stop_state is not NONE, BRAKING or LATCHED");
  status.speed_mps = msg.speed_mps();
  status.steering_rad = msg.steering_angle_rad();
  status.commanded_speed_mps = msg.commanded_speed_mps();
  status.commanded_steering_rad = msg.commanded_steering_rad();
  status.armed = msg.mode() == C::MODE_AUTONOMOUS;
  status.stop_state = msg.stop_state();
  status.stop_cause = msg.stop_cause();
  status.trip_count = msg.trip_count();
  status.commands_received = msg.commands_received();
  status.commands_rejected = msg.commands_rejected();
  status.feedback_received = msg.feedback_received();
  status.source_seq = msg.source_seq();
  return true;
}

void from_msg(const kart_msgs::msg::VehicleState& msg, planning::VehicleStateInput& state) {
  state.speed_mps = msg.speed_mps();
  state.steering_rad = msg.steering_angle_rad();
  state.stamp_ns = from_time(msg.header().stamp());
}

void from_msg(const kart_msgs::msg::VehicleState& msg, double wheelbase_m, perception::Odometry& odometry) {
  const double v = msg.speed_mps(), delta = msg.steering_angle_rad();
  odometry.known = std::isfinite(v) && std::isfinite(delta);
  odometry.speed_mps = v;
  odometry.yaw_rate_radps = v * std::tan(delta) / wheelbase_m;
}

// The supervisor's request kinds are the message's.
static_assert(static_cast<std::uint8_t>(drive::RequestKind::stop) == kart_msgs::msg::DriverRequest_Constants::STOP &&
              static_cast<std::uint8_t>(drive::RequestKind::rearm) == kart_msgs::msg::DriverRequest_Constants::REARM);

void to_msg(const drive::Request& request, std::int64_t stamp_ns, kart_msgs::msg::DriverRequest& msg) {
  msg.header().stamp(to_time(stamp_ns));
  msg.header().frame_id("");
  msg.kind(static_cast<std::uint8_t>(request.kind));
  msg.trip_count(request.trip_count);
  msg.requested_by(request.requested_by);
  msg.reason(request.reason);
}

}  // namespace kart::dds
