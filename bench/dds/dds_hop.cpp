// One DDS hop between two processes, measured by ping-pong: this process (ping) starts a copy of itself as the
// echo, sends a sample, the echo sends it back, and the next sample leaves as soon as the reply is in; one-way =
// round trip / 2, p50/p99/max over the samples after a warm-up. Paths, each with the QoS profiles
// large_sensor_writer/large_sensor_reader of the profiles file (so the transport is the file's):
//   raw          the floor: Fast DDS DataWriter/DataReader made here, an opaque type of exactly the bytes the
//                bounded message serializes to (one memcpy each way), echoed from the listener.
//   typed        the participant framework's Writer/ReaderHandle with the generated kart_bounded types,
//                echoed from the listener (serialize and deserialize of the bounded message).
//   participant  as the participants use it: the framework, the sample copied into a mailbox in the listener and
//                taken by a worker thread, from_msg into the core type, to_msg back and written (per hop:
//                to_msg, serialize, transport, deserialize, mailbox copy, hand-off, from_msg).
// Prints one line and writes a JSON object (--out) with the figures and the command.
//
//   bench_dds_hop --payload cloud --path typed --dds-profiles profiles/dds/single_host.xml --domain 80
//       --transport data-sharing --samples 2000 --out hop.json
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "dds_options.hpp"
#include "framework/convert.hpp"
#include "framework/topics.hpp"
#include "hop_payloads.hpp"
#include "kart/common/clock.hpp"
#include "kart/common/log.hpp"
#include "opaque_type.hpp"
#include "participant_command.hpp"

extern char** environ;

namespace kart::bench_dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

constexpr const char* kLog = "hop";
constexpr const char* kPingTopic = "rt/kart/bench/ping";
constexpr const char* kPongTopic = "rt/kart/bench/pong";

struct Options {
  std::string role = "ping";
  std::string payload = "cloud";
  std::string path = "typed";
  std::string transport;  ///< a label for the report ("data-sharing"); the profiles file decides
  int samples = 2000;
  int warmup = 200;
  double stall_s = 0.25;    ///< a reply not in after this is counted lost and the next sample sent
  double timeout_s = 120.0; ///< the whole run, either role
  std::string out;
  dds::DdsOptions dds;
};

using OnReply = std::function<void(std::uint64_t seq)>;

/// One side of the hop. The ping sends with send(); replies come back through OnReply. The echo sends back
/// what it receives.
class Path {
 public:
  virtual ~Path() = default;
  virtual void send(std::uint64_t seq) = 0;
  virtual bool matched() const = 0;
  /// Stops any worker thread (before the entities are deleted).
  virtual void stop() {}
  /// Serialized size of one sample, encapsulation included.
  virtual std::size_t serialized_bytes() const = 0;
};

// --- raw floor -----------------------------------------------------------------------------------------------

class RawPath final : public Path, private fdds::DataReaderListener {
 public:
  RawPath(dds::Participant& participant, std::vector<std::uint8_t> serialized, bool echo, OnReply on_reply)
      : echo_(echo), on_reply_(std::move(on_reply)) {
    // The body is the bounded message's own serialization after its header: the same bytes on the wire.
    sample_.body.assign(serialized.begin() + 4, serialized.end());
    bytes_ = serialized.size();
    auto* p = participant.raw();
    fdds::TypeSupport type(new OpaquePubSubType(static_cast<std::uint32_t>(sample_.body.size())));
    if (type.register_type(p) != ReturnCode_t::RETCODE_OK) throw dds::DdsError("cannot register the opaque type");
    publisher_ = p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    auto* out_topic = p->create_topic(echo ? kPongTopic : kPingTopic, OpaquePubSubType::kTypeName, fdds::TOPIC_QOS_DEFAULT);
    auto* in_topic = p->create_topic(echo ? kPingTopic : kPongTopic, OpaquePubSubType::kTypeName, fdds::TOPIC_QOS_DEFAULT);
    if (!publisher_ || !subscriber_ || !out_topic || !in_topic) throw dds::DdsError("cannot create the raw entities");
    fdds::DataWriterQos wq;
    fdds::DataReaderQos rq;
    if (publisher_->get_datawriter_qos_from_profile(dds::profile::kLargeWriter, wq) != ReturnCode_t::RETCODE_OK ||
        subscriber_->get_datareader_qos_from_profile(dds::profile::kLargeReader, rq) != ReturnCode_t::RETCODE_OK)
      throw dds::DdsError("the profiles file has no large_sensor_writer/large_sensor_reader profile");
    writer_ = publisher_->create_datawriter(out_topic, wq);
    reader_ = subscriber_->create_datareader(in_topic, rq, this);
    if (!writer_ || !reader_) throw dds::DdsError("cannot create the raw writer or reader");
  }
  void send(std::uint64_t seq) override {
    std::lock_guard<std::mutex> lock(send_mutex_);
    std::memcpy(sample_.body.data(), &seq, sizeof seq);
    writer_->write(&sample_);
  }
  bool matched() const override {
    fdds::PublicationMatchedStatus ws;
    fdds::SubscriptionMatchedStatus rs;
    writer_->get_publication_matched_status(ws);
    reader_->get_subscription_matched_status(rs);
    return ws.current_count > 0 && rs.current_count > 0;
  }
  std::size_t serialized_bytes() const override { return bytes_; }

 private:
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&received_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || received_.body.size() < sizeof(std::uint64_t)) continue;
      if (echo_) {
        writer_->write(&received_);
      } else {
        std::uint64_t seq = 0;
        std::memcpy(&seq, received_.body.data(), sizeof seq);
        on_reply_(seq);
      }
    }
  }

  bool echo_;
  OnReply on_reply_;
  std::size_t bytes_ = 0;
  std::mutex send_mutex_;
  OpaqueSample sample_, received_;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

// --- the framework with the bounded types ------------------------------------------------------------------------

template <typename Msg>
struct MsgOps;
template <>
struct MsgOps<kart_bounded::msg::PointCloud2> {
  using Traits = dds::CloudTraits;
  using Core = PointCloud;
  static constexpr const char* kTypeName = dds::type_name::kPointCloud2;
};
template <>
struct MsgOps<kart_bounded::msg::OccupancyGrid> {
  using Traits = dds::GridTraits;
  using Core = CostGrid;
  static constexpr const char* kTypeName = dds::type_name::kOccupancyGrid;
};

// The ping and pong topics of a bounded type, with the large topics' profiles (the cloud's and the grid's).
template <typename Msg>
dds::TopicSpec<typename MsgOps<Msg>::Traits> hop_topic(bool pong) {
  return {pong ? kPongTopic : kPingTopic, MsgOps<Msg>::kTypeName, dds::profile::kLargeWriter,
          dds::profile::kLargeReader};
}

// The sequence number travels in the header stamp (as nanoseconds), which the conversions carry through.
template <typename Msg>
std::uint64_t seq_of(const Msg& m) {
  return static_cast<std::uint64_t>(dds::from_time(m.header().stamp()));
}

template <typename Msg>
class TypedPath final : public Path {
 public:
  TypedPath(dds::Participant& participant, const Msg& prototype, bool echo, OnReply on_reply)
      : msg_(prototype), on_reply_(std::move(on_reply)) {
    bytes_ = serialize(msg_).bytes.size();
    writer_ = participant.make_writer(hop_topic<Msg>(echo));
    reader_ = participant.make_reader(hop_topic<Msg>(!echo), [this, echo](const Msg& m, const fdds::SampleInfo&) {
      if (echo) writer_.write(m);
      else on_reply_(seq_of(m));
    });
  }
  void send(std::uint64_t seq) override {
    std::lock_guard<std::mutex> lock(send_mutex_);
    msg_.header().stamp(dds::to_time(static_cast<std::int64_t>(seq)));
    writer_.write(msg_);
  }
  bool matched() const override { return writer_.matched() > 0 && reader_.matched() > 0; }
  std::size_t serialized_bytes() const override { return bytes_; }

 private:
  Msg msg_;
  OnReply on_reply_;
  std::size_t bytes_ = 0;
  std::mutex send_mutex_;
  dds::Writer<Msg> writer_;
  dds::ReaderHandle reader_;
};

// --- as the participants use it ----------------------------------------------------------------------------------

template <typename Msg>
class ParticipantPath final : public Path {
  using Core = typename MsgOps<Msg>::Core;

 public:
  ParticipantPath(dds::Participant& participant, const Core& prototype, bool echo, OnReply on_reply)
      : core_(prototype), echo_(echo), on_reply_(std::move(on_reply)) {
    dds::to_msg(core_, out_);
    bytes_ = serialize(out_).bytes.size();
    writer_ = participant.make_writer(hop_topic<Msg>(echo));
    // The listener copies the sample into the mailbox and wakes the worker, as perception and the planner do.
    reader_ = participant.make_reader(hop_topic<Msg>(!echo), [this](const Msg& m, const fdds::SampleInfo&) {
      {
        std::lock_guard<std::mutex> lock(box_mutex_);
        pending_ = m;
        full_ = true;
      }
      box_cv_.notify_one();
    });
    worker_ = std::thread([this] { work(); });
  }
  ~ParticipantPath() override { stop(); }
  void send(std::uint64_t seq) override {
    std::lock_guard<std::mutex> lock(send_mutex_);
    core_.stamp_ns = static_cast<std::int64_t>(seq);
    dds::to_msg(core_, out_);
    writer_.write(out_);
  }
  bool matched() const override { return writer_.matched() > 0 && reader_.matched() > 0; }
  void stop() override {
    stop_ = true;
    box_cv_.notify_all();
    if (worker_.joinable()) worker_.join();
  }
  std::size_t serialized_bytes() const override { return bytes_; }

 private:
  void work() {
    Msg msg;
    Core received;
    const char* reason = "";
    while (!stop_) {
      {
        std::unique_lock<std::mutex> lock(box_mutex_);
        if (!box_cv_.wait_for(lock, std::chrono::milliseconds(100), [&] { return full_ || stop_.load(); })) continue;
        if (stop_) break;
        std::swap(msg, pending_);
        full_ = false;
      }
      if (!dds::from_msg(msg, received, &reason)) {
        KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "sample dropped: %s", reason);
        continue;
      }
      if (echo_) {
        std::lock_guard<std::mutex> lock(send_mutex_);
        dds::to_msg(received, out_);
        writer_.write(out_);
      } else {
        on_reply_(static_cast<std::uint64_t>(received.stamp_ns));
      }
    }
  }

  Core core_;
  bool echo_;
  OnReply on_reply_;
  std::size_t bytes_ = 0;
  Msg out_;
  std::mutex send_mutex_;
  std::mutex box_mutex_;
  std::condition_variable box_cv_;
  Msg pending_;
  bool full_ = false;
  std::atomic<bool> stop_{false};
  std::thread worker_;
  dds::Writer<Msg> writer_;
  dds::ReaderHandle reader_;
};

std::unique_ptr<Path> make_path(const Options& o, dds::Participant& participant, bool echo, OnReply on_reply) {
  const PayloadSpec& spec = payload_spec(o.payload);
  if (spec.kind == PayloadKind::cloud) {
    const PointCloud cloud = make_cloud();
    kart_bounded::msg::PointCloud2 msg;
    dds::to_msg(cloud, msg);
    if (o.path == "raw") return std::make_unique<RawPath>(participant, serialize(msg).bytes, echo, on_reply);
    if (o.path == "typed") return std::make_unique<TypedPath<kart_bounded::msg::PointCloud2>>(participant, msg, echo, on_reply);
    return std::make_unique<ParticipantPath<kart_bounded::msg::PointCloud2>>(participant, cloud, echo, on_reply);
  }
  const CostGrid grid = make_grid(spec.rows, spec.cols);
  kart_bounded::msg::OccupancyGrid msg;
  dds::to_msg(grid, msg);
  if (o.path == "raw") return std::make_unique<RawPath>(participant, serialize(msg).bytes, echo, on_reply);
  if (o.path == "typed") return std::make_unique<TypedPath<kart_bounded::msg::OccupancyGrid>>(participant, msg, echo, on_reply);
  return std::make_unique<ParticipantPath<kart_bounded::msg::OccupancyGrid>>(participant, grid, echo, on_reply);
}

// Deletes the DDS entities (so no listener runs any more) before the path that owns the listeners goes away.
void tear_down(std::unique_ptr<Path>& path, std::unique_ptr<dds::Participant>& participant) {
  if (path) path->stop();
  if (participant) participant->raw()->delete_contained_entities();
  path.reset();
  participant.reset();
}

// --- the echo ------------------------------------------------------------------------------------------------------

int run_echo(const Options& o, const dds::StopToken& stop) {
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the ping
  auto participant = std::make_unique<dds::Participant>(o.dds, "kart_bench_echo");
  auto path = make_path(o, *participant, true, nullptr);
  const std::int64_t deadline = clock::mono_ns() + static_cast<std::int64_t>(o.timeout_s * 1e9);
  while (!stop.wait_for(std::chrono::milliseconds(100)) && clock::mono_ns() < deadline) {
  }
  tear_down(path, participant);
  return 0;
}

// --- the ping ------------------------------------------------------------------------------------------------------

struct Stats {
  double p50 = 0, p99 = 0, max = 0, min = 0, mean = 0;
};

Stats stats_of(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(p * double(v.size() - 1) + 0.5))]; };
  s.p50 = q(0.50);
  s.p99 = q(0.99);
  s.max = v.back();
  s.min = v.front();
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  return s;
}

pid_t start_echo(const Options& o) {
  std::vector<std::string> args = {std::filesystem::read_symlink("/proc/self/exe").string(), "--role", "echo",
                                   "--payload", o.payload, "--path", o.path, "--timeout-s",
                                   std::to_string(o.timeout_s + 10.0)};
  if (!o.dds.profiles_file.empty()) args.insert(args.end(), {"--dds-profiles", o.dds.profiles_file});
  if (o.dds.domain_id >= 0) args.insert(args.end(), {"--domain", std::to_string(o.dds.domain_id)});
  if (o.dds.participant_profile != "kart_participant")
    args.insert(args.end(), {"--dds-participant-profile", o.dds.participant_profile});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start the echo process " + args[0]);
  return pid;
}

void stop_echo(pid_t pid) {
  ::kill(pid, SIGTERM);
  for (int i = 0; i < 100; ++i) {  // up to 5 s for a clean exit
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // polling a child's exit: no event to wait on
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
}

class PingPong {
 public:
  PingPong(int warmup, int samples) : warmup_(warmup), samples_(samples) { rtt_us_.reserve(std::size_t(samples)); }
  void set_path(Path* p) { path_ = p; }

  /// A reply: records its round trip and sends the next sample at once.
  void on_reply(std::uint64_t seq) {
    const std::int64_t now = clock::mono_ns();
    std::uint64_t next = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (done_ || seq != expected_) return;  // a late reply to a sample already counted lost
      if (seq >= std::uint64_t(warmup_)) rtt_us_.push_back(double(now - sent_ns_) * 1e-3);
      if (rtt_us_.size() >= std::size_t(samples_)) {
        done_ = true;
        cv_.notify_all();
        return;
      }
      next = expected_ = seq + 1;
      sent_ns_ = clock::mono_ns();
    }
    path_->send(next);
  }

  /// Sends the first sample and waits; a sample whose reply is not in after `stall` is counted lost (after the
  /// warm-up) and the next one sent. False when `deadline` passed first.
  bool run(std::chrono::nanoseconds stall, std::int64_t deadline_ns, const dds::StopToken& stop) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      sent_ns_ = clock::mono_ns();
    }
    path_->send(0);
    std::unique_lock<std::mutex> lock(mutex_);
    while (!done_) {
      if (cv_.wait_for(lock, std::chrono::milliseconds(20), [&] { return done_; })) break;
      const std::int64_t now = clock::mono_ns();
      if (now > deadline_ns || stop.requested()) return false;
      if (now - sent_ns_ > stall.count()) {
        if (expected_ >= std::uint64_t(warmup_)) ++lost_;
        const std::uint64_t next = ++expected_;
        sent_ns_ = now;
        lock.unlock();
        path_->send(next);
        lock.lock();
      }
    }
    return true;
  }
  std::vector<double> rtt_us() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return rtt_us_;
  }
  std::uint64_t lost() const { return lost_; }

 private:
  const int warmup_, samples_;
  Path* path_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t expected_ = 0;
  std::int64_t sent_ns_ = 0;
  std::vector<double> rtt_us_;
  std::uint64_t lost_ = 0;
  bool done_ = false;
};

using Json = nlohmann::ordered_json;

// A figure in microseconds to 0.001 us; null when it is not finite.
Json micros(double us) {
  if (!std::isfinite(us)) return nullptr;
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3f", us);
  return std::strtod(buf, nullptr);
}

Json json_stats(const Stats& s) {
  return {{"p50", micros(s.p50)}, {"p99", micros(s.p99)}, {"max", micros(s.max)}, {"min", micros(s.min)},
          {"mean", micros(s.mean)}};
}

int run_ping(const Options& o, const std::string& command, const dds::StopToken& stop) {
  const pid_t echo = start_echo(o);
  PingPong pp(o.warmup, o.samples);
  auto participant = std::make_unique<dds::Participant>(o.dds, "kart_bench_ping");
  auto path = make_path(o, *participant, false, [&pp](std::uint64_t seq) { pp.on_reply(seq); });
  pp.set_path(path.get());
  const std::int64_t deadline = clock::mono_ns() + static_cast<std::int64_t>(o.timeout_s * 1e9);
  while (!path->matched() && clock::mono_ns() < deadline && !stop.requested()) {
    int status = 0;
    if (::waitpid(echo, &status, WNOHANG) == echo) {
      tear_down(path, participant);
      std::fprintf(stderr, "bench_dds_hop: the echo process exited before matching (status %d)\n", status);
      return 1;
    }
    stop.wait_for(std::chrono::milliseconds(20));
  }
  const bool matched = path->matched();
  const bool ok =
      matched && pp.run(std::chrono::nanoseconds(static_cast<std::int64_t>(o.stall_s * 1e9)), deadline, stop);
  const std::size_t bytes = path->serialized_bytes();
  tear_down(path, participant);
  stop_echo(echo);
  if (!ok) {
    std::fprintf(stderr, "bench_dds_hop: %s within %.0f s\n", matched ? "the samples were not all in" : "no match",
                 o.timeout_s);
    return 1;
  }
  std::vector<double> one_way = pp.rtt_us();
  for (double& v : one_way) v *= 0.5;
  const Stats s = stats_of(one_way);
  std::printf("hop %s %s %s: %zu bytes, %zu samples (%d warm-up), %llu lost: one-way p50 %.1f us, p99 %.1f us, "
              "max %.1f us\n",
              o.payload.c_str(), o.path.c_str(), o.transport.c_str(), bytes, one_way.size(), o.warmup,
              static_cast<unsigned long long>(pp.lost()), s.p50, s.p99, s.max);
  if (!o.out.empty()) {
    std::ofstream f(o.out);
    const Json figures = {{"payload", o.payload},
                          {"path", o.path},
                          {"transport", o.transport},
                          {"profiles", dds::resolve_profiles_file(o.dds)},
                          {"serialized_bytes", bytes},
                          {"samples", one_way.size()},
                          {"warmup", o.warmup},
                          {"lost", pp.lost()},
                          {"one_way_us", json_stats(s)},
                          {"command", command}};
    f << figures.dump(-1, ' ', false, Json::error_handler_t::replace) << "\n";
    if (!f) throw std::runtime_error("cannot write " + o.out);
  }
  return 0;
}

}  // namespace
}  // namespace kart::bench_dds

int main(int argc, char** argv) {
  using namespace kart::bench_dds;
  Options o;
  CLI::App app{"One DDS hop between two processes by ping-pong (raw floor, framework, participant path)"};
  app.add_option("--role", o.role, "ping (starts the echo itself) or echo")->check(CLI::IsMember({"ping", "echo"}));
  std::vector<std::string> payloads;
  for (const auto& s : payload_specs()) payloads.push_back(s.name);
  app.add_option("--payload", o.payload, "what to send")->check(CLI::IsMember(payloads))->capture_default_str();
  app.add_option("--path", o.path, "raw, typed or participant")
      ->check(CLI::IsMember({"raw", "typed", "participant"}))
      ->capture_default_str();
  app.add_option("--transport", o.transport, "label of the transport in the report (the profiles file decides it)");
  app.add_option("--samples", o.samples, "round trips measured after the warm-up")->check(CLI::Range(10, 10000000));
  app.add_option("--warmup", o.warmup, "round trips not measured")->check(CLI::Range(0, 1000000));
  app.add_option("--stall-s", o.stall_s, "a reply later than this counts as lost")->check(CLI::Range(0.001, 10.0));
  app.add_option("--timeout-s", o.timeout_s, "bound on the whole run")->check(CLI::Range(1.0, 3600.0));
  app.add_option("--out", o.out, "write the figures here (JSON)");
  kart::cli::add_dds_options(app, o.dds);
  CLI11_PARSE(app, argc, argv);
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  try {
    const kart::dds::StopToken stop = kart::cli::process_stop();
    return o.role == "echo" ? run_echo(o, stop) : run_ping(o, command, stop);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dds_hop (%s): %s\n", o.role.c_str(), e.what());
    return 1;
  }
}
