#pragma once
// The participant framework every kart participant uses: a DomainParticipant made from a named XML profile,
// typed writers and readers made from named QoS profiles, every create_* checked with a clear message, and
// every entity owned here (deleted in the right order when the Participant goes away).
//
// Profiles file: --dds-profiles FILE, else FASTRTPS_DEFAULT_PROFILES_FILE, else profiles/dds/single_host.xml.
// Placeholders @KART_...@ in the file are filled in before Fast DDS reads it (see expand_placeholders).
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace kart::dds {

/// A DDS setup problem (profile missing, XML that does not parse, entity creation failed).
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Options a participant cannot run with (a bad value, flags that do not go together): the user's to fix. The
/// command line reports it as one of its own usage errors.
class OptionsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DdsOptions {
  std::string profiles_file;                 ///< empty: FASTRTPS_DEFAULT_PROFILES_FILE or single_host.xml
  std::string participant_profile = "kart_participant";
  int domain_id = -1;                        ///< -1: KART_DOMAIN_ID, else ROS_DOMAIN_ID, else 0
  std::string interface_name;                ///< for @KART_INTERFACE_ADDRESS@ (else KART_DDS_INTERFACE)
  std::string discovery_server;              ///< HOST:PORT for @KART_DISCOVERY_SERVER_*@ (else KART_DISCOVERY_SERVER)
  std::string security_dir;                  ///< DDS Security files (scripts/make-security); else KART_DDS_SECURITY
  std::string identity;                      ///< security identity; empty: the participant's role (default_identity)
};

/// (The command-line flags that fill these are src/cli/dds_options.hpp's.)

/// The DDS domain the options select (--domain, else KART_DOMAIN_ID, else ROS_DOMAIN_ID, else 0).
int domain_of(const DdsOptions& options);
/// The security folder the options select (--dds-security, else KART_DDS_SECURITY), absolute; empty: none.
std::string resolve_security_dir(const DdsOptions& options);
/// The identity a participant named `participant_name` ("kart_planner") uses when --dds-identity is not given:
/// its role (driver, perception, planner, sim); the operator's tools (request, topic) are "tools".
std::string default_identity(const std::string& participant_name);

/// Where the project's profiles folder is: KART_PROFILES, else next to the program (<bin>/../../profiles), else
/// /usr/share/kart/profiles.
std::string profiles_dir();
/// The XML file the options select (with security and no file named: profiles/dds/secure_single_host.xml).
std::string resolve_profiles_file(const DdsOptions& options);
/// Replaces @KART_DOMAIN_ID@, @KART_INTERFACE_ADDRESS@, @KART_DISCOVERY_SERVER_ADDRESS@,
/// @KART_DISCOVERY_SERVER_PORT@, @KART_SECURITY_DIR@ and @KART_IDENTITY@ (`identity`: the participant's security
/// identity); throws DdsError naming any placeholder it cannot fill.
std::string expand_placeholders(const std::string& xml, const DdsOptions& options, const std::string& file,
                                const std::string& identity = "");
/// IPv4 address of a network interface by name; throws DdsError when it has none.
std::string interface_ipv4(const std::string& name);

/// Static description of one topic type: the IDL class, its PubSubType and the DDS type name to register.
template <typename T, typename P>
struct TypeTraits {
  using Type = T;
  using PubSub = P;
};

/// One topic as the participants use it: its type, its DDS name, the type name registered for it, and the QoS
/// profiles its writers and its readers are made from. The kart's topics are in topics.hpp.
template <typename TraitsT>
struct TopicSpec {
  using Traits = TraitsT;
  const char* name;
  const char* type_name;
  const char* writer_profile;
  const char* reader_profile;
  /// The same topic, read with another QoS profile.
  constexpr TopicSpec read_with(const char* profile) const { return {name, type_name, writer_profile, profile}; }
};

class Participant;

/// Typed DataWriter handle. Owned by its Participant; must not outlive it.
template <typename T>
class Writer {
 public:
  Writer() = default;
  explicit operator bool() const { return writer_ != nullptr; }
  /// Writes a sample; false (and a rate-limited log) if Fast DDS refused it.
  bool write(const T& sample) {
    return writer_->write(const_cast<T*>(&sample));
  }
  /// Writes a sample that names the sample it was derived from (the source cloud), so readers downstream can
  /// trace it through SampleInfo::related_sample_identity.
  bool write(const T& sample, const eprosima::fastrtps::rtps::SampleIdentity& related) {
    eprosima::fastrtps::rtps::WriteParams params;
    params.related_sample_identity(related);
    return writer_->write(const_cast<T*>(&sample), params);
  }
  /// Writes a sample and reports the identity Fast DDS gave it (writer GUID and sequence number), which samples
  /// derived from it downstream name as their related sample identity.
  bool write_get_identity(const T& sample, eprosima::fastrtps::rtps::SampleIdentity& identity) {
    eprosima::fastrtps::rtps::WriteParams params;
    const bool ok = writer_->write(const_cast<T*>(&sample), params);
    identity = params.sample_identity();
    return ok;
  }
  /// Readers currently matched.
  int matched() const { return matched_ ? matched_->load() : 0; }
  /// Waits until at least `n` readers matched; false on timeout.
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const;
  /// Reliable writers: waits until every matched reader has acknowledged what was written; false on timeout. A
  /// program that writes once and exits must wait: a sample lost on the way (or sent before the reader had
  /// matched this writer) is repaired only while the writer lives.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
    const auto ms = timeout.count();
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
               static_cast<std::int32_t>(ms / 1000), static_cast<std::uint32_t>((ms % 1000) * 1000000))) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  eprosima::fastdds::dds::DataWriter* raw() const { return writer_; }
  const eprosima::fastrtps::rtps::GUID_t guid() const { return writer_->guid(); }

 private:
  friend class Participant;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::shared_ptr<std::atomic<int>> matched_;
};

/// Called for each sample taken, on Fast DDS's receive thread: keep it short (copy out, hand off).
template <typename T>
using SampleCallback = std::function<void(const T& sample, const eprosima::fastdds::dds::SampleInfo& info)>;

namespace detail {
/// Lets a reader's callback run only while its handle lives. Fast DDS may be inside a callback on its own thread
/// when a participant returns from its run function; the callback uses what the participant declared before the
/// handle (its state, its writers' samples), which is destroyed right after the handle. Closing the gate waits for
/// the callback in progress and turns later ones away.
struct CallbackGate {
  std::mutex mutex;
  bool open = true;
};
}  // namespace detail

/// Typed DataReader handle. The reader itself belongs to its Participant and must not outlive it; the handle owns
/// the right of the callback to run: once the handle is destroyed (or closed), the callback never runs again.
class ReaderHandle {
 public:
  ReaderHandle() = default;
  ReaderHandle(ReaderHandle&& o) noexcept { *this = std::move(o); }
  ReaderHandle& operator=(ReaderHandle&& o) noexcept {
    if (this != &o) {
      close();
      reader_ = o.reader_;
      matched_ = std::move(o.matched_);
      lost_ = std::move(o.lost_);
      gate_ = std::move(o.gate_);
      o.reader_ = nullptr;
    }
    return *this;
  }
  ReaderHandle(const ReaderHandle&) = delete;
  ReaderHandle& operator=(const ReaderHandle&) = delete;
  ~ReaderHandle() { close(); }
  /// Waits for a callback in progress to return; no callback runs after this. Samples that arrive later stay in
  /// the reader until the participant deletes it.
  void close() {
    if (!gate_) return;
    std::lock_guard<std::mutex> lock(gate_->mutex);
    gate_->open = false;
  }
  explicit operator bool() const { return reader_ != nullptr; }
  int matched() const { return matched_ ? matched_->load() : 0; }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const;
  eprosima::fastdds::dds::DataReader* raw() const { return reader_; }
  /// Samples the middleware reported lost, and deadlines missed.
  std::uint64_t samples_lost() const { return lost_ ? lost_->load() : 0; }

 private:
  friend class Participant;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::shared_ptr<std::atomic<int>> matched_;
  std::shared_ptr<std::atomic<std::uint64_t>> lost_;
  std::shared_ptr<detail::CallbackGate> gate_;
};

class Participant {
 public:
  /// Loads the profiles file, creates the participant from options.participant_profile and prints the effective
  /// profile. `name` is the participant's name in discovery ("kart_driver"); it also gives the default security
  /// identity (default_identity). With a secure profile, the security files are checked before Fast DDS reads them.
  Participant(const DdsOptions& options, const std::string& name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// Registers `Traits::PubSub` under the spec's type name (once), creates/reuses the topic and a writer from the
  /// spec's writer profile.
  template <typename Traits>
  Writer<typename Traits::Type> make_writer(const TopicSpec<Traits>& spec);
  /// A reader from the spec's reader profile. `prepare` (optional) is applied once to the sample the listener
  /// takes into, e.g. to reserve its buffers.
  template <typename Traits>
  ReaderHandle make_reader(const TopicSpec<Traits>& spec, SampleCallback<typename Traits::Type> callback,
                           const std::function<void(typename Traits::Type&)>& prepare = {});

  /// One line: the file, the participant profile, the transports, the domain.
  const std::string& description() const { return description_; }
  eprosima::fastdds::dds::DomainParticipant* raw() const { return participant_; }

 private:
  eprosima::fastdds::dds::Topic* topic_for(const std::string& topic, const std::string& type_name,
                                           eprosima::fastdds::dds::TypeSupport type);
  eprosima::fastdds::dds::DataWriter* create_writer(eprosima::fastdds::dds::Topic* topic, const std::string& profile,
                                                    std::shared_ptr<std::atomic<int>> matched);
  eprosima::fastdds::dds::DataReader* create_reader(eprosima::fastdds::dds::Topic* topic, const std::string& profile,
                                                    std::unique_ptr<eprosima::fastdds::dds::DataReaderListener> l);

  // Logs other participants joining, leaving and (secure profiles) passing or failing authentication.
  std::unique_ptr<eprosima::fastdds::dds::DomainParticipantListener> events_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::vector<std::unique_ptr<eprosima::fastdds::dds::DataWriterListener>> writer_listeners_;
  std::vector<std::unique_ptr<eprosima::fastdds::dds::DataReaderListener>> reader_listeners_;
  std::string description_;
  std::string name_;
  std::string security_identity_;  ///< empty: the participant is not secure
};

// ---------------------------------------------------------------------------------------------------------

namespace detail {
bool wait_counter(const std::shared_ptr<std::atomic<int>>& counter, int n, std::chrono::milliseconds timeout);
void log_take_failure(const char* topic, int code);

class ReaderListenerBase : public eprosima::fastdds::dds::DataReaderListener {
 public:
  explicit ReaderListenerBase(std::string topic) : topic_(std::move(topic)) {}
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override;
  void on_requested_incompatible_qos(eprosima::fastdds::dds::DataReader*,
                                     const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& s) override;
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override;
  std::shared_ptr<std::atomic<int>> matched = std::make_shared<std::atomic<int>>(0);
  std::shared_ptr<std::atomic<std::uint64_t>> lost = std::make_shared<std::atomic<std::uint64_t>>(0);
  std::shared_ptr<CallbackGate> gate = std::make_shared<CallbackGate>();

 protected:
  std::string topic_;
};

template <typename T>
class ReaderListener final : public ReaderListenerBase {
 public:
  ReaderListener(std::string topic, SampleCallback<T> cb, const std::function<void(T&)>& prepare)
      : ReaderListenerBase(std::move(topic)), cb_(std::move(cb)) {
    if (prepare) prepare(sample_);
  }
  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    std::lock_guard<std::mutex> lock(gate->mutex);
    if (!gate->open) return;
    eprosima::fastdds::dds::SampleInfo info;
    for (;;) {
      const auto rc = reader->take_next_sample(&sample_, &info);
      if (rc == eprosima::fastrtps::types::ReturnCode_t::RETCODE_NO_DATA) break;
      if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        log_take_failure(topic_.c_str(), static_cast<int>(rc()));
        break;
      }
      if (info.valid_data) cb_(sample_, info);
    }
  }

 private:
  SampleCallback<T> cb_;
  T sample_;  // reused: no allocation per sample once its buffers have grown
};
}  // namespace detail

template <typename T>
bool Writer<T>::wait_for_matched(int n, std::chrono::milliseconds timeout) const {
  return detail::wait_counter(matched_, n, timeout);
}

template <typename Traits>
Writer<typename Traits::Type> Participant::make_writer(const TopicSpec<Traits>& spec) {
  eprosima::fastdds::dds::TypeSupport type(new typename Traits::PubSub());
  Writer<typename Traits::Type> w;
  w.matched_ = std::make_shared<std::atomic<int>>(0);
  w.writer_ = create_writer(topic_for(spec.name, spec.type_name, type), spec.writer_profile, w.matched_);
  return w;
}

template <typename Traits>
ReaderHandle Participant::make_reader(const TopicSpec<Traits>& spec, SampleCallback<typename Traits::Type> callback,
                                      const std::function<void(typename Traits::Type&)>& prepare) {
  eprosima::fastdds::dds::TypeSupport type(new typename Traits::PubSub());
  auto listener =
      std::make_unique<detail::ReaderListener<typename Traits::Type>>(spec.name, std::move(callback), prepare);
  ReaderHandle r;
  r.matched_ = listener->matched;
  r.lost_ = listener->lost;
  r.gate_ = listener->gate;
  r.reader_ = create_reader(topic_for(spec.name, spec.type_name, type), spec.reader_profile, std::move(listener));
  return r;
}

}  // namespace kart::dds
