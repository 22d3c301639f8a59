// `kart topic pub|echo`: publish deterministic test samples on a kart topic, or print what arrives, one JSON line
// per sample with a content digest. For checking a DDS setup by hand (two machines, a container, a ROS 2 laptop)
// and for the integration tests, which compare the digests of what was sent and what arrived.
// For fault tests on rt/kart/cmd: `echo --record FILE` writes every command (content, stamp and the cloud it was
// derived from) as a JSON line, and `pub --replay FILE` sends them again, with their old stamps or restamped
// (--stamp-offset-s) and with their source sequence shifted (--source-seq-offset), as a replay or a forgery would.
#include "topic.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "framework/convert.hpp"
#include "framework/topics.hpp"
#include "kart/common/clock.hpp"

namespace kart::dds {
namespace {

// FNV-1a over bytes: stable across processes and machines, good enough to detect any change in content.
struct Digest {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <typename T>
  void pod(T v) { bytes(&v, sizeof v); }
  template <typename S>  // std::string or Fast DDS's fixed_string (bounded IDL strings)
  void str(const S& s) {
    const std::string_view v(s.c_str(), s.size());
    pod<std::uint64_t>(v.size());
    bytes(v.data(), v.size());
  }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

template <typename H>
void header(Digest& d, const H& h) {
  d.pod(h.stamp().sec());
  d.pod(h.stamp().nanosec());
  d.str(h.frame_id());
}

template <typename C>
std::size_t digest_cloud(Digest& d, const C& m) {
  header(d, m.header());
  d.pod(m.height()); d.pod(m.width());
  for (const auto& f : m.fields()) { d.str(f.name()); d.pod(f.offset()); d.pod(f.datatype()); d.pod(f.count()); }
  d.pod(m.is_bigendian()); d.pod(m.point_step()); d.pod(m.row_step()); d.pod(m.is_dense());
  d.bytes(m.data().data(), m.data().size());
  return m.data().size();
}

template <typename G>
std::size_t digest_grid(Digest& d, const G& m) {
  header(d, m.header());
  const auto& i = m.info();
  d.pod(i.map_load_time().sec()); d.pod(i.map_load_time().nanosec());
  d.pod(i.resolution()); d.pod(i.width()); d.pod(i.height());
  d.pod(i.origin().position().x()); d.pod(i.origin().position().y()); d.pod(i.origin().position().z());
  d.pod(i.origin().orientation().x()); d.pod(i.origin().orientation().y());
  d.pod(i.origin().orientation().z()); d.pod(i.origin().orientation().w());
  d.bytes(m.data().data(), m.data().size());
  return m.data().size();
}

std::size_t digest_of(Digest& d, const nav_msgs::msg::Path& m) {
  header(d, m.header());
  for (const auto& p : m.poses()) {
    header(d, p.header());
    d.pod(p.pose().position().x()); d.pod(p.pose().position().y()); d.pod(p.pose().position().z());
    d.pod(p.pose().orientation().x()); d.pod(p.pose().orientation().y());
    d.pod(p.pose().orientation().z()); d.pod(p.pose().orientation().w());
  }
  return m.poses().size();
}
std::size_t digest_of(Digest& d, const geometry_msgs::msg::PointStamped& m) {
  header(d, m.header());
  d.pod(m.point().x()); d.pod(m.point().y()); d.pod(m.point().z());
  return 1;
}
std::size_t digest_of(Digest& d, const ackermann_msgs::msg::AckermannDriveStamped& m) {
  header(d, m.header());
  d.pod(m.drive().steering_angle()); d.pod(m.drive().steering_angle_velocity()); d.pod(m.drive().speed());
  d.pod(m.drive().acceleration()); d.pod(m.drive().jerk());
  return 1;
}
std::size_t digest_of(Digest& d, const kart_msgs::msg::VehicleState& m) {
  header(d, m.header());
  d.pod(m.speed_mps()); d.pod(m.steering_angle_rad()); d.pod(m.commanded_speed_mps());
  d.pod(m.commanded_steering_rad()); d.pod(m.mode()); d.pod(m.stop_state()); d.str(m.stop_cause());
  d.pod(m.trip_count()); d.pod(m.commands_received()); d.pod(m.commands_rejected()); d.pod(m.frames_sent());
  d.pod(m.feedback_received()); d.pod(m.source_seq());
  return 1;
}
std::size_t digest_of(Digest& d, const kart_msgs::msg::DriverRequest& m) {
  header(d, m.header());
  d.pod(m.kind()); d.pod(m.trip_count()); d.str(m.requested_by()); d.str(m.reason());
  return 1;
}
std::size_t digest_of(Digest& d, const kart_bounded::msg::PointCloud2& m) { return digest_cloud(d, m); }
std::size_t digest_of(Digest& d, const sensor_msgs::msg::PointCloud2& m) { return digest_cloud(d, m); }
std::size_t digest_of(Digest& d, const kart_bounded::msg::OccupancyGrid& m) { return digest_grid(d, m); }
std::size_t digest_of(Digest& d, const nav_msgs::msg::OccupancyGrid& m) { return digest_grid(d, m); }

// Deterministic test content for sample `i`; `size` is points (cloud), cells (grid) or poses (path).
std::uint32_t mix(std::uint64_t i, std::uint64_t k) {
  std::uint64_t x = (i + 1) * 0x9E3779B97F4A7C15ull ^ (k + 0x632BE59BD9B4E019ull);
  x ^= x >> 31; x *= 0xBF58476D1CE4E5B9ull; x ^= x >> 27;
  return static_cast<std::uint32_t>(x);
}
std::int64_t test_stamp(int i) { return 1'700'000'000'000'000'000LL + static_cast<std::int64_t>(i) * 100'000'000LL; }

void fill(kart_bounded::msg::PointCloud2& m, int i, std::size_t size) {
  PointCloud c;
  c.stamp_ns = test_stamp(i);
  c.points.resize(size);
  for (std::size_t k = 0; k < size; ++k) {
    auto& p = c.points[k];
    p.x = static_cast<float>(mix(i, k) % 20000) * 0.005f - 50.f;
    p.y = static_cast<float>(mix(i, k + 1) % 20000) * 0.005f - 50.f;
    p.z = static_cast<float>(mix(i, k + 2) % 2000) * 0.001f - 1.f;
    p.intensity = static_cast<float>(mix(i, k + 3) % 256);
    p.ring = static_cast<std::uint16_t>(k % 16);
    p.time = -0.1f + static_cast<float>(k) * 0.1f / static_cast<float>(size);
  }
  to_msg(c, m);
}
void fill(kart_bounded::msg::OccupancyGrid& m, int i, std::size_t size) {
  CostGrid g;
  g.rows = g.cols = 1;
  while (static_cast<std::size_t>(g.rows) * g.rows < size) ++g.rows;
  g.cols = g.rows;
  g.resolution_m = 0.1;
  g.origin_x_m = -g.rows * 0.05;
  g.origin_y_m = g.cols * 0.05;
  g.stamp_ns = test_stamp(i);
  g.cost.resize(static_cast<std::size_t>(g.rows) * g.cols);
  for (std::size_t k = 0; k < g.cost.size(); ++k) g.cost[k] = static_cast<std::int8_t>(mix(i, k) % 102) - 1;
  to_msg(g, m);
}
void fill(nav_msgs::msg::Path& m, int i, std::size_t size) {
  m.header().stamp(to_time(test_stamp(i)));
  m.header().frame_id("base");
  m.poses().resize(size);
  for (std::size_t k = 0; k < size; ++k) {
    m.poses()[k].header() = m.header();
    m.poses()[k].pose().position().x(0.1 * static_cast<double>(k));
    m.poses()[k].pose().position().y(1e-3 * static_cast<double>(mix(i, k) % 1000));
    m.poses()[k].pose().orientation().w(1.0);
  }
}
void fill(geometry_msgs::msg::PointStamped& m, int i, std::size_t) {
  m.header().stamp(to_time(test_stamp(i)));
  m.header().frame_id("base");
  m.point().x(5.0 + i);
  m.point().y(-0.25 * i);
}
void fill(ackermann_msgs::msg::AckermannDriveStamped& m, int i, std::size_t) {
  m.header().stamp(to_time(test_stamp(i)));
  m.header().frame_id("base");
  m.drive().steering_angle(0.01f * static_cast<float>(i));
  m.drive().speed(6.85f);
  m.drive().acceleration(-0.5f);
}
void fill(kart_msgs::msg::VehicleState& m, int i, std::size_t) {
  m.header().stamp(to_time(test_stamp(i)));
  m.header().frame_id("base");
  m.speed_mps(3.0f + static_cast<float>(i));
  m.stop_state(static_cast<std::uint8_t>(i % 3));
  m.stop_cause(i % 2 ? "no command within 0.150 s" : "");
  m.trip_count(static_cast<std::uint32_t>(i));
  m.source_seq(static_cast<std::uint32_t>(1000 + i));
}
void fill(kart_msgs::msg::DriverRequest& m, int i, std::size_t) {
  m.header().stamp(to_time(test_stamp(i)));
  m.kind(i % 2 == 0 ? kart_msgs::msg::DriverRequest_Constants::STOP : kart_msgs::msg::DriverRequest_Constants::REARM);
  m.trip_count(static_cast<std::uint32_t>(i));
  m.requested_by("kart topic pub");
  m.reason("test sample");
}

// One recorded command: what the planner sent and which cloud it named (its related sample identity).
struct RecordedCommand {
  ackermann_msgs::msg::AckermannDriveStamped msg;
  eprosima::fastrtps::rtps::SampleIdentity source;
};

using Json = nlohmann::ordered_json;

// One line of JSON; bytes that are not UTF-8 (a frame id may hold any) become U+FFFD.
std::string json_line(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

// A float as the number that prints with 9 significant digits, which reads back to the same float; null (read
// back as NaN) when it is not finite.
Json float_value(float v) {
  if (!std::isfinite(v)) return nullptr;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  return std::strtod(buf, nullptr);
}

std::string record_line(const ackermann_msgs::msg::AckermannDriveStamped& m,
                        const eprosima::fastrtps::rtps::SampleIdentity& source) {
  std::ostringstream guid;
  guid << source.writer_guid();
  Json j = Json::object();
  j["stamp_ns"] = static_cast<std::int64_t>(from_time(m.header().stamp()));
  j["frame_id"] = m.header().frame_id();
  j["steering_rad"] = float_value(m.drive().steering_angle());
  j["steering_velocity"] = float_value(m.drive().steering_angle_velocity());
  j["speed_mps"] = float_value(m.drive().speed());
  j["accel_mps2"] = float_value(m.drive().acceleration());
  j["jerk"] = float_value(m.drive().jerk());
  j["source"] = guid.str();
  j["source_seq"] = static_cast<std::uint64_t>(source.sequence_number().to64long());
  return json_line(j);
}

// One line of a recording, parsed; every complaint names the file and the line.
class RecordLine {
 public:
  RecordLine(const std::string& text, std::string where) : where_(std::move(where)) {
    try {
      j_ = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      throw OptionsError(where_ + "not JSON: " + e.what());
    }
    if (!j_.is_object()) throw OptionsError(where_ + "not a JSON object: " + clipped(j_));
  }

  const nlohmann::json& at(const char* key) const {
    const auto it = j_.find(key);
    if (it == j_.end()) throw OptionsError(where_ + "no \"" + key + "\" in the line");
    return *it;
  }
  bool has(const char* key) const { return j_.contains(key); }

  // A float field: a number, or null for one that was not finite.
  float real(const char* key) const {
    const auto& v = at(key);
    if (v.is_null()) return std::numeric_limits<float>::quiet_NaN();
    if (!v.is_number()) throw OptionsError(where_ + "\"" + key + "\" is not a number: " + clipped(v));
    return static_cast<float>(v.get<double>());
  }
  template <typename Int>
  Int integer(const char* key) const {
    const auto& v = at(key);
    if (!v.is_number_integer()) throw OptionsError(where_ + "\"" + key + "\" is not an integer: " + clipped(v));
    if (v.is_number_unsigned() ? v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<Int>::max())
                               : v.get<std::int64_t>() < static_cast<std::int64_t>(std::numeric_limits<Int>::min()))
      throw OptionsError(where_ + "\"" + key + "\" is out of range: " + clipped(v));
    return v.get<Int>();
  }
  std::string text(const char* key) const {
    const auto& v = at(key);
    if (!v.is_string()) throw OptionsError(where_ + "\"" + key + "\" is not a string: " + clipped(v));
    return v.get<std::string>();
  }

 private:
  static std::string clipped(const nlohmann::json& v) {
    std::string s = v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return s.size() > 80 ? s.substr(0, 77) + "..." : s;
  }
  std::string where_;
  nlohmann::json j_;
};

std::vector<RecordedCommand> load_recording(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw OptionsError("cannot read the recording '" + path + "'");
  std::vector<RecordedCommand> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const RecordLine rec(line, path + ":" + std::to_string(n) + ": ");
    const std::string guid = rec.text("source");
    std::istringstream g(guid);
    eprosima::fastrtps::rtps::GUID_t writer;
    g >> writer;
    if (g.fail() || writer == eprosima::fastrtps::rtps::c_Guid_Unknown)
      throw OptionsError(path + ":" + std::to_string(n) + ": \"source\" is not a GUID: '" + guid + "'");
    RecordedCommand r;
    r.source.writer_guid(writer);
    r.source.sequence_number(eprosima::fastrtps::rtps::SequenceNumber_t(rec.integer<std::uint64_t>("source_seq")));
    r.msg.header().stamp(to_time(rec.integer<std::int64_t>("stamp_ns")));
    r.msg.header().frame_id(rec.has("frame_id") ? rec.text("frame_id") : std::string("base"));
    r.msg.drive().steering_angle(rec.real("steering_rad"));
    r.msg.drive().steering_angle_velocity(rec.real("steering_velocity"));
    r.msg.drive().speed(rec.real("speed_mps"));
    r.msg.drive().acceleration(rec.real("accel_mps2"));
    r.msg.drive().jerk(rec.real("jerk"));
    out.push_back(std::move(r));
  }
  if (out.empty()) throw OptionsError("the recording '" + path + "' holds no command");
  return out;
}

void print_line(const char* event, const std::string& topic, int index, std::int64_t stamp_ns, std::size_t size,
                const std::string& digest) {
  const Json j = {{"event", event}, {"topic", topic}, {"index", index},
                  {"stamp_ns", stamp_ns}, {"size", size},   {"digest", digest}};
  std::printf("%s\n", json_line(j).c_str());
  std::fflush(stdout);
}

// {"event":"matched","topic":...,"readers"|"writers":n}
void print_matched(const std::string& topic, const char* endpoints, int n) {
  const Json j = {{"event", "matched"}, {"topic", topic}, {endpoints, n}};
  std::printf("%s\n", json_line(j).c_str());
  std::fflush(stdout);
}

template <typename Traits>
int publish(Participant& p, const TopicOptions& o, const TopicSpec<Traits>& spec, const StopToken& stop) {
  std::vector<RecordedCommand> recording;
  if constexpr (std::is_same_v<typename Traits::Type, ackermann_msgs::msg::AckermannDriveStamped>) {
    if (!o.replay.empty()) recording = load_recording(o.replay);
  }
  const int count = recording.empty() ? o.count
                    : o.count > 0     ? std::min(o.count, static_cast<int>(recording.size()))
                                      : static_cast<int>(recording.size());
  auto writer = p.make_writer(spec);
  if (o.wait_readers > 0 && !writer.wait_for_matched(o.wait_readers, std::chrono::milliseconds(
                                                                          static_cast<int>(o.timeout_s * 1000)))) {
    std::fprintf(stderr, "kart topic pub: no reader matched %s within %.1f s\n", o.topic.c_str(), o.timeout_s);
    return 3;
  }
  print_matched(o.topic, "readers", writer.matched());
  if (o.go_on_stdin) {
    std::string line;
    if (!std::getline(std::cin, line)) return 3;
  }
  typename Traits::Type msg;
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / o.rate_hz));
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; (count <= 0 || i < count) && !stop.requested(); ++i) {  // 0: until stopped
    fill(msg, i, o.size);
    bool ok;
    if constexpr (std::is_same_v<typename Traits::Type, ackermann_msgs::msg::AckermannDriveStamped>) {
      if (!recording.empty()) msg = recording[static_cast<std::size_t>(i)].msg;
    }
    if (o.stamp_offset_s)
      msg.header().stamp(to_time(clock::wall_ns() + static_cast<std::int64_t>(*o.stamp_offset_s * 1e9)));
    if (!recording.empty()) {
      // A replay names the cloud the recorded command named, with its sequence shifted as asked.
      eprosima::fastrtps::rtps::SampleIdentity source = recording[static_cast<std::size_t>(i)].source;
      source.sequence_number(eprosima::fastrtps::rtps::SequenceNumber_t(
          static_cast<std::uint64_t>(source.sequence_number().to64long() + o.source_seq_offset)));
      ok = writer.write(msg, source);
    } else if (o.live) {
      // As a live source would: stamped now, and naming a related sample with a rising sequence (a planner names
      // the cloud a command was computed from), so that a driver's age and sequence checks accept the samples.
      msg.header().stamp(to_time(clock::wall_ns()));
      eprosima::fastrtps::rtps::SampleIdentity related;
      related.writer_guid(writer.guid());
      related.sequence_number(eprosima::fastrtps::rtps::SequenceNumber_t(0, static_cast<std::uint32_t>(i + 1)));
      ok = writer.write(msg, related);
    } else {
      ok = writer.write(msg);
    }
    Digest d;
    const std::size_t n = digest_of(d, msg);
    if (!ok) {
      std::fprintf(stderr, "kart topic pub: write %d failed\n", i);
      return 1;
    }
    print_line("sent", o.topic, i, from_time(msg.header().stamp()), n, d.hex());
    next += period;
    stop.wait_for(next - std::chrono::steady_clock::now());
  }
  return 0;
}

template <typename Traits>
int echo(Participant& p, const TopicOptions& o, const TopicSpec<Traits>& spec, const StopToken& stop) {
  std::atomic<int> received{0};
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> record{nullptr, &std::fclose};
  if (!o.record.empty()) {
    record.reset(std::fopen(o.record.c_str(), "w"));
    if (!record) throw std::runtime_error("cannot write the recording '" + o.record + "'");
  }
  using SampleInfo = eprosima::fastdds::dds::SampleInfo;
  auto reader = p.make_reader(spec, [&](const typename Traits::Type& m, const SampleInfo& info) {
    if constexpr (std::is_same_v<typename Traits::Type, ackermann_msgs::msg::AckermannDriveStamped>) {
      if (record) {
        std::fprintf(record.get(), "%s\n", record_line(m, info.related_sample_identity).c_str());
        std::fflush(record.get());
      }
    }
    (void)info;
    Digest d;
    const std::size_t n = digest_of(d, m);
    const int i = received.fetch_add(1);
    if (i < o.count || o.count <= 0) print_line("received", o.topic, i, from_time(m.header().stamp()), n, d.hex());
    if (o.count > 0 && i + 1 >= o.count) stop.request();
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(o.timeout_s * 1000));
  bool announced = false;
  while (!stop.requested() && std::chrono::steady_clock::now() < deadline) {
    if (!announced && reader.matched() > 0) {
      print_matched(o.topic, "writers", reader.matched());
      announced = true;
    }
    stop.wait_for(std::chrono::milliseconds(announced ? 100 : 5));
  }
  if (o.count > 0 && received.load() < o.count) {
    std::fprintf(stderr, "kart topic echo: %d of %d samples on %s within %.1f s\n", received.load(), o.count,
                 o.topic.c_str(), o.timeout_s);
    return 3;
  }
  return 0;
}

}  // namespace

int run_topic(const TopicOptions& o, bool pub, const StopToken& stop) {
  Participant p(o.dds, pub ? "kart_topic_pub" : "kart_topic_echo");
  const std::string& t = o.topic;
  if ((!o.record.empty() || !o.replay.empty()) && t != topic::kCmd)
    throw OptionsError(std::string("--record and --replay are for ") + topic::kCmd + " only");
  if (o.source_seq_offset != 0 && o.replay.empty())
    throw OptionsError("--source-seq-offset shifts the sources of a --replay");
  if (!o.replay.empty() && o.live) throw OptionsError("--replay and --live do not go together");
  int code = 0;
  // A ROS 2 tool reads the large topics with the unbounded types.
  if (o.ros_types && !pub && with_topic(kRosTopics, t, [&](const auto& spec) { code = echo(p, o, spec, stop); }))
    return code;
  if (with_topic(kKartTopics, t,
                 [&](const auto& spec) { code = pub ? publish(p, o, spec, stop) : echo(p, o, spec, stop); }))
    return code;
  throw OptionsError("unknown topic '" + t + "' (kart topic list shows the topics)");
}

std::map<std::string, std::string> topic_list() {
  std::map<std::string, std::string> out;
  for_each_topic(kKartTopics, [&](const auto& spec) { out.emplace(spec.name, spec.type_name); });
  return out;
}

}  // namespace kart::dds
