#include "participant.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <mutex>
#include <map>
#include <condition_variable>
#include <thread>
#include <set>

#include "kart/common/log.hpp"

namespace kart::dds {
namespace fs = std::filesystem;
using eprosima::fastdds::dds::DomainParticipantFactory;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
constexpr const char* kLog = "dds";

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return (v && *v) ? std::string(v) : fallback;
}

std::string self_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : exe.parent_path().string();
}

int resolve_domain(const DdsOptions& o) {
  if (o.domain_id >= 0) return o.domain_id;
  for (const char* var : {"KART_DOMAIN_ID", "ROS_DOMAIN_ID"}) {
    const char* v = std::getenv(var);
    if (v && *v) {
      char* end = nullptr;
      const long d = std::strtol(v, &end, 10);
      if (*end != '\0' || d < 0 || d > 232) throw DdsError(std::string(var) + "='" + v + "' is not a domain id 0..232");
      return static_cast<int>(d);
    }
  }
  return 0;
}

void replace_all(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t pos = text.find(from); pos != std::string::npos; pos = text.find(from, pos + to.size()))
    text.replace(pos, from.size(), to);
}

// Characters that cannot stand as they are in an XML text node (a security folder path goes into one).
std::string xml_escaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      default: out += c;
    }
  }
  return out;
}

// Identities name files in the security folder: keep them to plain file-name characters.
bool is_identity_name(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (const char c : s)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_' ||
          c == '-'))
      return false;
  return true;
}

std::string resolve_identity(const DdsOptions& o, const std::string& participant_name) {
  const std::string id = o.identity.empty() ? default_identity(participant_name) : o.identity;
  if (!is_identity_name(id))
    throw DdsError("--dds-identity '" + id + "' is not an identity name (lower-case letters, digits, '_' and '-')");
  return id;
}

// What each file-valued security property holds, for the message when it cannot be read.
const char* describe_security_file(const std::string& property) {
  static const std::pair<const char*, const char*> kNames[] = {
      {".identity_ca", "identity CA certificate"},   {".identity_certificate", "certificate"},
      {".private_key", "private key"},               {".permissions_ca", "permissions CA certificate"},
      {".governance", "signed governance document"}, {".permissions", "signed permissions document"},
  };
  for (const auto& [suffix, what] : kNames) {
    const std::string s(suffix);
    if (property.size() >= s.size() && property.compare(property.size() - s.size(), s.size(), s) == 0) return what;
  }
  return "security file";
}

const std::string* find_property(const eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& name) {
  for (const auto& p : qos.properties().properties())
    if (p.name() == name) return &p.value();
  return nullptr;
}

// Fast DDS reports an unreadable certificate only in its own log and then refuses the participant; checking the
// files first gives one line that names the file, the identity and what to do.
void check_security_files(const eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& identity) {
  for (const auto& p : qos.properties().properties()) {
    // Fast DDS reads only file:// URIs (file:///abs/path); anything else is its own business.
    if (p.name().rfind("dds.sec.", 0) != 0 || p.value().rfind("file://", 0) != 0) continue;
    const std::string path = p.value().substr(7);
    std::ifstream in(path);
    if (!in || in.peek() == std::ifstream::traits_type::eof())
      throw DdsError("DDS security: cannot read the " + std::string(describe_security_file(p.name())) +
                     " of identity '" + identity + "': " + path + " (" +
                     (in ? "empty or not a file" : std::strerror(errno)) +
                     "); make the files with scripts/make-security DIR");
  }
}

std::string describe_transports(const eprosima::fastdds::dds::DomainParticipantQos& qos) {
  std::ostringstream os;
  bool first = true;
  for (const auto& t : qos.transport().user_transports) {
    if (!first) os << " + ";
    first = false;
    if (auto shm = std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) {
      os << "SHM(segment " << shm->segment_size() / 1024 << " KiB)";
    } else if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      os << "UDPv4(";
      if (udp->interfaceWhiteList.empty()) os << "all interfaces";
      for (std::size_t i = 0; i < udp->interfaceWhiteList.size(); ++i)
        os << (i ? "," : "") << udp->interfaceWhiteList[i];
      os << ", max msg " << udp->maxMessageSize << ", rcvbuf " << udp->receiveBufferSize << ")";
    } else {
      os << "other";
    }
  }
  if (qos.transport().use_builtin_transports) os << (first ? "" : " + ") << "built-in transports";
  return os.str();
}
// What a participant learns of the others: who joined and left, and with a secure profile whether each one passed
// authentication. A remote participant that fails its handshake is never matched, so its topics stay silent; these
// lines are the only place that says so. Fast DDS 2.9 can also leave a handshake between two participants that
// start together unfinished for good (neither side reports success or failure; seen here in about 1 of 15 secure
// starts of the whole stack): a secure participant says so once when a discovered participant is still not
// authenticated after kStuckHandshake.
class ParticipantEvents final : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  static constexpr std::chrono::seconds kStuckHandshake{5};

  ParticipantEvents(std::string self, bool secure) : self_(std::move(self)) {
    if (secure) watcher_ = std::thread([this] { watch(); });
  }
  ~ParticipantEvents() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (!watcher_.joinable()) return;
    watcher_.join();
    // A run shorter than kStuckHandshake (a lockstep lap can take 3 s) would otherwise never say which handshake
    // did not finish; one of a participant discovered in the last second may simply not have had the time.
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [guid, p] : pending_)
      if (!p.reported && now - p.since >= std::chrono::seconds(1))
        KART_LOG_WARN(kLog, "%s: security handshake with participant '%s' (%s) unfinished at exit, after %.1f s",
                      self_.c_str(), p.name.c_str(), guid.c_str(),
                      std::chrono::duration<double>(now - p.since).count());
  }

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const std::string name = info.info.m_participantName.to_string();
    const std::string guid = prefix_of(info.info.m_guid.guidPrefix);
    switch (info.status) {
      case S::DISCOVERED_PARTICIPANT: {
        KART_LOG_INFO(kLog, "%s: participant '%s' (%s) discovered", self_.c_str(), name.c_str(), guid.c_str());
        std::lock_guard<std::mutex> lock(mutex_);
        if (!authenticated_.count(guid)) pending_.emplace(guid, Pending{name, std::chrono::steady_clock::now()});
        break;
      }
      case S::REMOVED_PARTICIPANT:
        KART_LOG_INFO(kLog, "%s: participant '%s' (%s) left", self_.c_str(), name.c_str(), guid.c_str());
        forget(guid);
        break;
      case S::DROPPED_PARTICIPANT:
        KART_LOG_WARN(kLog, "%s: participant '%s' (%s) dropped: its lease expired", self_.c_str(), name.c_str(),
                      guid.c_str());
        forget(guid);
        break;
      default:
        break;
    }
  }

  void onParticipantAuthentication(eprosima::fastdds::dds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    const std::string guid = prefix_of(info.guid.guidPrefix);
    if (info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      KART_LOG_INFO(kLog, "%s: participant %s authenticated", self_.c_str(), guid.c_str());
      std::lock_guard<std::mutex> lock(mutex_);
      pending_.erase(guid);
      authenticated_.insert(guid);
    } else {
      KART_LOG_WARN(kLog, "%s: participant %s failed authentication: nothing will be matched with it", self_.c_str(),
                    guid.c_str());
      forget(guid);
    }
  }

 private:
  struct Pending {
    std::string name;
    std::chrono::steady_clock::time_point since;
    bool reported = false;
  };

  static std::string prefix_of(const eprosima::fastrtps::rtps::GuidPrefix_t& p) {
    std::ostringstream os;
    os << p;
    return os.str();
  }
  void forget(const std::string& guid) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.erase(guid);
    authenticated_.erase(guid);
  }
  void watch() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!cv_.wait_for(lock, std::chrono::seconds(1), [this] { return stop_; })) {
      const auto now = std::chrono::steady_clock::now();
      for (auto& [guid, p] : pending_) {
        if (p.reported || now - p.since < kStuckHandshake) continue;
        p.reported = true;
        KART_LOG_WARN(kLog,
                      "%s: security handshake with participant '%s' (%s) unfinished after %lld s: nothing is matched "
                      "with it until it finishes (Fast DDS 2.9 can leave a handshake between participants that "
                      "start together stuck for good)",
                      self_.c_str(), p.name.c_str(), guid.c_str(), static_cast<long long>(kStuckHandshake.count()));
      }
    }
  }

  std::string self_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::map<std::string, Pending> pending_;
  std::set<std::string> authenticated_;
  std::thread watcher_;
};

}  // namespace

int domain_of(const DdsOptions& options) { return resolve_domain(options); }

std::string resolve_security_dir(const DdsOptions& o) {
  const std::string dir = o.security_dir.empty() ? env_or("KART_DDS_SECURITY", "") : o.security_dir;
  if (dir.empty()) return dir;
  std::error_code ec;
  const fs::path abs = fs::absolute(dir, ec);
  return ec ? dir : abs.lexically_normal().string();
}

std::string default_identity(const std::string& participant_name) {
  std::string role = participant_name;
  if (role.rfind("kart_", 0) == 0) role = role.substr(5);
  for (const char* own : {"driver", "perception", "planner", "sim"})
    if (role == own) return role;
  return "tools";
}

std::string profiles_dir() {
  if (const char* v = std::getenv("KART_PROFILES"); v && *v) return v;
  const fs::path beside = fs::path(self_dir()) / ".." / ".." / "profiles";
  if (fs::exists(beside / "dds")) return fs::weakly_canonical(beside).string();
  const fs::path share = fs::path(self_dir()) / ".." / "share" / "kart" / "profiles";
  if (fs::exists(share / "dds")) return fs::weakly_canonical(share).string();
  return "/usr/share/kart/profiles";
}

std::string resolve_profiles_file(const DdsOptions& o) {
  if (!o.profiles_file.empty()) return o.profiles_file;
  const std::string env = env_or("FASTRTPS_DEFAULT_PROFILES_FILE", "");
  if (!env.empty()) return env;
  if (!resolve_security_dir(o).empty()) return profiles_dir() + "/dds/secure_single_host.xml";
  return profiles_dir() + "/dds/single_host.xml";
}

std::string interface_ipv4(const std::string& name) {
  struct ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) throw DdsError("cannot list network interfaces");
  std::string found;
  for (auto* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET || name != a->ifa_name) continue;
    char buf[INET_ADDRSTRLEN];
    ::inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr, buf, sizeof buf);
    found = buf;
    break;
  }
  ::freeifaddrs(list);
  if (found.empty()) throw DdsError("network interface '" + name + "' does not exist or has no IPv4 address");
  return found;
}

std::string expand_placeholders(const std::string& xml, const DdsOptions& o, const std::string& file,
                                const std::string& identity) {
  std::string text = xml;
  replace_all(text, "@KART_DOMAIN_ID@", std::to_string(resolve_domain(o)));
  if (text.find("@KART_INTERFACE_ADDRESS@") != std::string::npos) {
    const std::string iface = o.interface_name.empty() ? env_or("KART_DDS_INTERFACE", "") : o.interface_name;
    if (iface.empty())
      throw DdsError(file + " needs a network interface: pass --dds-interface NAME or set KART_DDS_INTERFACE");
    replace_all(text, "@KART_INTERFACE_ADDRESS@", interface_ipv4(iface));
  }
  if (text.find("@KART_DISCOVERY_SERVER_") != std::string::npos) {
    const std::string server = o.discovery_server.empty() ? env_or("KART_DISCOVERY_SERVER", "") : o.discovery_server;
    const auto colon = server.rfind(':');
    if (server.empty() || colon == std::string::npos || colon == 0 || colon + 1 == server.size())
      throw DdsError(file + " needs a discovery server: pass --discovery-server HOST:PORT or set KART_DISCOVERY_SERVER");
    replace_all(text, "@KART_DISCOVERY_SERVER_ADDRESS@", server.substr(0, colon));
    replace_all(text, "@KART_DISCOVERY_SERVER_PORT@", server.substr(colon + 1));
  }
  if (text.find("@KART_SECURITY_DIR@") != std::string::npos) {
    const std::string dir = resolve_security_dir(o);
    if (dir.empty())
      throw DdsError(file + " is a secure profile: pass --dds-security DIR (made by scripts/make-security) or set "
                     "KART_DDS_SECURITY");
    replace_all(text, "@KART_SECURITY_DIR@", xml_escaped(dir));
  }
  if (text.find("@KART_IDENTITY@") != std::string::npos) {
    if (identity.empty()) throw DdsError(file + " needs a security identity: pass --dds-identity NAME");
    replace_all(text, "@KART_IDENTITY@", xml_escaped(identity));
  }
  std::smatch m;
  if (std::regex_search(text, m, std::regex("@KART_[A-Z_]+@")))
    throw DdsError(file + ": unknown placeholder " + m.str());
  return text;
}

Participant::Participant(const DdsOptions& options, const std::string& name) : name_(name) {
  const std::string file = resolve_profiles_file(options);
  // Fast DDS would load this file (and ./DEFAULT_FASTRTPS_PROFILES.xml) on its own, before placeholders are
  // filled in; we load it ourselves, once.
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  ::setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  std::ifstream in(file);
  if (!in) throw DdsError("cannot open DDS profiles file '" + file + "'");
  std::stringstream buf;
  buf << in.rdbuf();
  const bool want_security = !resolve_security_dir(options).empty();
  const std::string identity = resolve_identity(options, name);
  const std::string xml = expand_placeholders(buf.str(), options, file, identity);

  auto* factory = DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_string(xml.c_str(), xml.size()) != ReturnCode_t::RETCODE_OK)
    throw DdsError(file + ": Fast DDS could not parse the XML profiles (not well-formed or invalid tags)");
  eprosima::fastdds::dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.participant_profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError(file + ": no participant profile named '" + options.participant_profile + "'");
  qos.name(name);
  const std::string* auth_plugin = find_property(qos, "dds.sec.auth.plugin");
  const bool secure = auth_plugin != nullptr;
  if (want_security && !secure)
    throw DdsError("--dds-security is set but " + file + " (profile '" + options.participant_profile +
                   "') has no security properties: use profiles/dds/secure_single_host.xml");
  if (secure) check_security_files(qos, identity);
  const int domain = resolve_domain(options);
  events_ = std::make_unique<ParticipantEvents>(name, secure);
  // No status bits: the readers and writers have listeners of their own; discovery and authentication reach this
  // listener whatever the mask.
  participant_ = factory->create_participant(domain, qos, events_.get(), eprosima::fastdds::dds::StatusMask::none());
  if (!participant_ && secure)
    throw DdsError("could not create the secure DDS participant (identity '" + identity + "', profile '" +
                   options.participant_profile + "' in " + file +
                   "): Fast DDS refused its security files (a certificate or key that is not valid PEM, not signed "
                   "by the CA or does not match, or governance/permissions not signed by the permissions CA; its "
                   "log above says which)");
  if (!participant_)
    throw DdsError("could not create the DDS participant from profile '" + options.participant_profile + "' in " + file);
  publisher_ = participant_->create_publisher(eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    factory->delete_participant(participant_);
    throw DdsError("could not create the DDS publisher/subscriber");
  }
  const auto& pq = participant_->get_qos();
  const auto protocol = pq.wire_protocol().builtin.discovery_config.discoveryProtocol;
  std::ostringstream os;
  os << "profile '" << options.participant_profile << "' from " << file << ": domain " << domain
     << ", transports " << describe_transports(pq) << ", discovery "
     << (protocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT ? "client of a discovery server"
                                                                           : "simple (multicast)");
  if (secure) {
    security_identity_ = identity;
    const std::string* access = find_property(qos, "dds.sec.access.plugin");
    const std::string* crypto = find_property(qos, "dds.sec.crypto.plugin");
    os << ", security: identity '" << identity << "' (" << *auth_plugin << ", "
       << (access ? *access : std::string("no access control")) << ", "
       << (crypto ? *crypto : std::string("no crypto")) << ")";
  }
  description_ = os.str();
  KART_LOG_INFO(kLog, "%s: %s", name.c_str(), description_.c_str());
}

Participant::~Participant() {
  if (!participant_) return;
  // Readers and writers first (their listeners stay alive until after), then topics, then the participant.
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
}

eprosima::fastdds::dds::Topic* Participant::topic_for(const std::string& topic, const std::string& type_name,
                                                      eprosima::fastdds::dds::TypeSupport type) {
  if (auto it = topics_.find(topic); it != topics_.end()) {
    if (it->second->get_type_name() != type_name)
      throw DdsError("topic " + topic + " already exists with type " + it->second->get_type_name());
    return it->second;
  }
  type->setName(type_name.c_str());
  const auto rc = participant_->register_type(type, type_name);
  if (rc != ReturnCode_t::RETCODE_OK && rc != ReturnCode_t::RETCODE_PRECONDITION_NOT_MET)
    throw DdsError("could not register type " + type_name);
  auto* t = participant_->create_topic(topic, type_name, eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError("could not create topic " + topic + " of type " + type_name);
  topics_[topic] = t;
  return t;
}

namespace {
class WriterListener final : public eprosima::fastdds::dds::DataWriterListener {
 public:
  WriterListener(std::string topic, std::shared_ptr<std::atomic<int>> matched)
      : topic_(std::move(topic)), matched_(std::move(matched)) {}
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
    matched_->store(s.current_count);
    // Said on every change, so that a participant restarted after a crash shows whether it found its peers.
    KART_LOG_INFO(kLog, "%s: %d reader(s) matched (%+d)", topic_.c_str(), s.current_count, s.current_count_change);
    detail::wait_counter(nullptr, 0, std::chrono::milliseconds(0));  // wake waiters
  }
  void on_offered_incompatible_qos(eprosima::fastdds::dds::DataWriter*,
                                   const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& s) override {
    KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "%s: a reader requested incompatible QoS (policy id %u)",
                          topic_.c_str(), static_cast<unsigned>(s.last_policy_id));
  }

 private:
  std::string topic_;
  std::shared_ptr<std::atomic<int>> matched_;
};

std::mutex g_wait_mutex;
std::condition_variable g_wait_cv;
}  // namespace

eprosima::fastdds::dds::DataWriter* Participant::create_writer(eprosima::fastdds::dds::Topic* topic,
                                                               const std::string& profile,
                                                               std::shared_ptr<std::atomic<int>> matched) {
  eprosima::fastdds::dds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError("no data_writer profile named '" + profile + "' (for " + topic->get_name() + ")");
  auto listener = std::make_unique<WriterListener>(topic->get_name(), std::move(matched));
  auto* w = publisher_->create_datawriter(topic, qos, listener.get(), eprosima::fastdds::dds::StatusMask::all());
  if (!w && !security_identity_.empty())
    throw DdsError("could not create the writer of " + topic->get_name() + ": the permissions of identity '" +
                   security_identity_ + "' do not allow publishing it (DDS Security; or profile '" + profile +
                   "' asks for data-sharing, which protected topics cannot use)");
  if (!w)
    throw DdsError("could not create the writer of " + topic->get_name() + " with profile '" + profile +
                   "' (with data-sharing ON this means the type or the host cannot use it)");
  writer_listeners_.push_back(std::move(listener));
  return w;
}

eprosima::fastdds::dds::DataReader* Participant::create_reader(
    eprosima::fastdds::dds::Topic* topic, const std::string& profile,
    std::unique_ptr<eprosima::fastdds::dds::DataReaderListener> listener) {
  eprosima::fastdds::dds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError("no data_reader profile named '" + profile + "' (for " + topic->get_name() + ")");
  auto* r = subscriber_->create_datareader(topic, qos, listener.get(), eprosima::fastdds::dds::StatusMask::all());
  if (!r && !security_identity_.empty())
    throw DdsError("could not create the reader of " + topic->get_name() + ": the permissions of identity '" +
                   security_identity_ + "' do not allow subscribing to it (DDS Security; or profile '" + profile +
                   "' asks for data-sharing, which protected topics cannot use)");
  if (!r)
    throw DdsError("could not create the reader of " + topic->get_name() + " with profile '" + profile + "'");
  reader_listeners_.push_back(std::move(listener));
  return r;
}

bool ReaderHandle::wait_for_matched(int n, std::chrono::milliseconds timeout) const {
  return detail::wait_counter(matched_, n, timeout);
}

namespace detail {
bool wait_counter(const std::shared_ptr<std::atomic<int>>& counter, int n, std::chrono::milliseconds timeout) {
  if (!counter) {
    std::lock_guard<std::mutex> lock(g_wait_mutex);
    g_wait_cv.notify_all();
    return true;
  }
  std::unique_lock<std::mutex> lock(g_wait_mutex);
  return g_wait_cv.wait_for(lock, timeout, [&] { return counter->load() >= n; });
}

void log_take_failure(const char* topic, int code) {
  KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "%s: take failed with code %d", topic, code);
}

void ReaderListenerBase::on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                                 const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) {
  matched->store(s.current_count);
  KART_LOG_INFO(kLog, "%s: %d writer(s) matched (%+d)", topic_.c_str(), s.current_count, s.current_count_change);
  wait_counter(nullptr, 0, std::chrono::milliseconds(0));
}
void ReaderListenerBase::on_requested_incompatible_qos(eprosima::fastdds::dds::DataReader*,
                                                       const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& s) {
  KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "%s: a writer offers incompatible QoS (policy id %u)", topic_.c_str(),
                        static_cast<unsigned>(s.last_policy_id));
}
void ReaderListenerBase::on_sample_lost(eprosima::fastdds::dds::DataReader*,
                                        const eprosima::fastdds::dds::SampleLostStatus& s) {
  lost->store(static_cast<std::uint64_t>(s.total_count));
}
void ReaderListenerBase::on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                                      const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) {
  KART_LOG_RATE_LIMITED(log::Level::warn, kLog, "%s: deadline missed (%d in total)", topic_.c_str(), s.total_count);
}
}  // namespace detail

}  // namespace kart::dds
