#include "uav/dds.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "uav/paths.hpp"
#include "uav/security.hpp"

namespace uav::dds {

void Waker::notify() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++generation_;
  }
  cv_.notify_all();
}

void Waker::request_stop() {
  stop_.store(true);
  notify();
}

void Waker::fail(const std::string& why) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (failure_.empty()) failure_ = why;
  }
  request_stop();
}

std::string Waker::failure() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failure_;
}

bool Waker::wait_until(const std::function<bool()>& pred, std::chrono::duration<double> timeout) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout);
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    const std::uint64_t seen = generation_;
    lock.unlock();
    if (pred()) return true;
    if (stop_requested()) return false;
    lock.lock();
    if (std::chrono::steady_clock::now() >= deadline) {
      lock.unlock();
      return pred();
    }
    // Every event that can make pred() true notifies; the 50 ms bound is a safety net for one that
    // does not (a condition on something no listener reports).
    const auto wake =
        std::min(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(50));
    cv_.wait_until(lock, wake, [&] { return generation_ != seen || stop_requested(); });
  }
}

void LocalBus::Line::attach(void* reader, Deliver deliver, Waker* waker) {
  std::unique_lock<std::shared_mutex> lock(mutex_);
  sinks_.push_back({reader, deliver, waker});
  wake_all(lock);
}

void LocalBus::Line::detach(void* reader) {
  std::unique_lock<std::shared_mutex> lock(mutex_);
  sinks_.erase(std::remove_if(sinks_.begin(), sinks_.end(),
                              [reader](const Sink& s) { return s.reader == reader; }),
               sinks_.end());
  wake_all(lock);
}

void LocalBus::Line::add_writer(Waker* waker) {
  std::unique_lock<std::shared_mutex> lock(mutex_);
  writer_wakers_.push_back(waker);
  wake_all(lock);
}

void LocalBus::Line::remove_writer(Waker* waker) {
  std::unique_lock<std::shared_mutex> lock(mutex_);
  auto it = std::find(writer_wakers_.begin(), writer_wakers_.end(), waker);
  if (it != writer_wakers_.end()) writer_wakers_.erase(it);
  wake_all(lock);
}

int LocalBus::Line::readers() const {
  std::shared_lock<std::shared_mutex> lock(mutex_);
  return static_cast<int>(sinks_.size());
}

int LocalBus::Line::writers() const {
  std::shared_lock<std::shared_mutex> lock(mutex_);
  return static_cast<int>(writer_wakers_.size());
}

void LocalBus::Line::wake_all(std::unique_lock<std::shared_mutex>& lock) {
  std::vector<Waker*> wakers = writer_wakers_;
  for (const Sink& s : sinks_) wakers.push_back(s.waker);
  lock.unlock();
  for (Waker* w : wakers) w->notify();
}

LocalBus::LocalBus(const std::vector<std::string>& topics) {
  for (const std::string& t : topics) lines_.emplace(t, std::make_unique<Line>());
}

void log_qos_event(const std::string& service, const char* topic, const std::string& what) {
  std::fprintf(stderr, "%s: %s: %s\n", service.c_str(), topic, what.c_str());
}

void log_refusal(const std::string& service, const char* topic, std::uint64_t count,
                 const std::string& why) {
  std::fprintf(stderr, "%s: refused %llu sample(s) on %s: %s\n", service.c_str(),
               static_cast<unsigned long long>(count), topic, why.c_str());
}

namespace {

// What DDS Security refuses, in the log of the service that refuses it. Fast DDS 2.9.1 reports a
// participant that failed authentication (a certificate from another CA, a broken handshake) to
// the participant's listener; it has no listener hook for a remote writer or reader that access
// control refuses (its discovery callbacks come before that check and carry no verdict): those
// show only in Fast DDS's own log, as "Error checking create remote writer/reader GUID".
// Installed with an empty status mask, so every reader and writer keeps its own callbacks.
class SecurityLog final : public fdds::DomainParticipantListener {
 public:
  explicit SecurityLog(std::string service) : service_(std::move(service)) {}

  void onParticipantAuthentication(
      fdds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    if (info.status !=
        eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::UNAUTHORIZED_PARTICIPANT) {
      return;
    }
    std::ostringstream guid;
    guid << info.guid;
    {
      // Once per participant, however often it tries again.
      std::lock_guard<std::mutex> lock(mutex_);
      if (refused_.size() >= kMaxRemembered || !refused_.insert(guid.str()).second) return;
    }
    std::fprintf(stderr,
                 "%s: DDS Security: refused participant %s: authentication failed (its identity "
                 "is not signed by this run's CA, or its certificate or handshake is invalid)\n",
                 service_.c_str(), guid.str().c_str());
  }

 private:
  static constexpr std::size_t kMaxRemembered = 1024;  // bounds the memory a flood can take
  std::string service_;
  std::mutex mutex_;
  std::set<std::string> refused_;
};

}  // namespace

std::string default_qos_file() { return paths::data_dir() + "/qos/profiles.xml"; }

namespace {

// Fast DDS's syntax: `HOST[:PORT]` per server, separated by ';', an empty entry keeping a server
// id's position. Fast DDS takes a malformed value as no server, and such a participant would
// discover nobody: here it is refused, naming it.
void check_discovery_servers(const std::string& value) {
  const auto refuse = [&](const std::string& why) {
    throw DdsError(std::string(kDiscoveryServerEnv) + "=" + value + ": " + why +
                   " (expected ADDRESS:PORT, several separated by ';')");
  };
  std::size_t servers = 0;
  std::size_t begin = 0;
  while (begin <= value.size()) {
    std::size_t end = value.find(';', begin);
    if (end == std::string::npos) end = value.size();
    const std::string entry = value.substr(begin, end - begin);
    begin = end + 1;
    if (entry.empty()) continue;
    ++servers;
    if (entry.find_first_of(" \t") != std::string::npos) refuse("'" + entry + "' has a blank");
    const std::size_t colon = entry.rfind(':');
    if (colon == 0) refuse("'" + entry + "' names no address");
    if (colon != std::string::npos) {
      const std::string port = entry.substr(colon + 1);
      char* rest = nullptr;
      const long p = std::strtol(port.c_str(), &rest, 10);
      if (port.empty() || *rest != '\0' || p < 1 || p > 65535) {
        refuse("'" + port + "' is not a UDP port");
      }
    }
  }
  if (servers == 0) refuse("no server");
}

}  // namespace

std::string participant_profile(bool lockstep) {
  const char* servers = std::getenv(kDiscoveryServerEnv);
  if (servers != nullptr && *servers != '\0') {
    check_discovery_servers(servers);
    return kHostsParticipantProfile;
  }
  return lockstep ? "uav_participant_lockstep" : "uav_participant";
}

std::vector<std::string> run_partitions(const std::string& run_id, bool every_run) {
  if (!run_id.empty()) return {"uav/" + run_id};
  if (every_run) return {"", "uav/*"};
  return {};
}

Participant::Participant(int domain, const std::string& name, const std::string& qos_file,
                         const std::string& profile, const std::vector<std::string>& partitions,
                         LocalBus* local)
    : name_(name), local_(local) {
  {
    // The factory is Fast DDS's own process-wide singleton: a profiles file is loaded into it
    // once, whichever service of the process comes first.
    static std::mutex mutex;
    static std::map<std::string, std::string> loaded;  // file -> error ("" when loaded)
    std::lock_guard<std::mutex> lock(mutex);
    auto it = loaded.find(qos_file);
    if (it == loaded.end()) {
      std::string error;
      if (!std::ifstream(qos_file)) {
        error = qos_file + ": cannot open the QoS profiles file";
      } else if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(qos_file) !=
                 eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        error = qos_file + ": not a valid Fast DDS XML profiles file";
      }
      it = loaded.emplace(qos_file, error).first;
    }
    if (!it->second.empty()) throw DdsError(it->second);
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(profile, qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw DdsError(qos_file + ": no participant profile named '" + profile + "'");
  }
  qos.name(name);
  if (profile == kHostsParticipantProfile) variant_ = "_hosts";
  // DDS Security (deploy/run.sh --secure): identity, permissions and encryption per service.
  const char* security_dir = std::getenv("UAV_SECURITY_DIR");
  const bool secure = security_dir != nullptr && *security_dir != '\0';
  if (secure) security::apply(qos, name, security_dir);
  listener_ = std::make_unique<SecurityLog>(name);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos,
                                             listener_.get(), fdds::StatusMask::none());
  if (participant_ == nullptr) {
    // With security on, a refused certificate or a document whose signature does not verify
    // (tampered, or signed by another CA) is the usual cause; Fast DDS itself says no more.
    throw DdsError(name + ": cannot create a DDS participant on domain " + std::to_string(domain) +
                   (secure ? std::string(" (DDS Security refused the identity or permissions in "
                                         "UAV_SECURITY_DIR=") +
                                 security_dir + ")"
                           : std::string()));
  }
  fdds::PublisherQos pub_qos = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  for (const auto& p : partitions) {
    pub_qos.partition().push_back(p.c_str());
    sub_qos.partition().push_back(p.c_str());
  }
  publisher_ = participant_->create_publisher(pub_qos);
  subscriber_ = participant_->create_subscriber(sub_qos);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    close();  // no destructor runs for a constructor that throws
    throw DdsError(name + ": cannot create a publisher or subscriber");
  }
}

Participant::~Participant() { close(); }

std::string Participant::writer_profile(const std::string& name) const {
  fdds::DataWriterQos qos;
  if (!variant_.empty() && publisher_->get_datawriter_qos_from_profile(name + variant_, qos) ==
                               eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    return name + variant_;
  }
  return name;
}

std::string Participant::reader_profile(const std::string& name) const {
  fdds::DataReaderQos qos;
  if (!variant_.empty() && subscriber_->get_datareader_qos_from_profile(name + variant_, qos) ==
                               eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    return name + variant_;
  }
  return name;
}

Origin origin_of(const fdds::SampleInfo& info) {
  Origin o{};
  const auto& prefix = info.sample_identity.writer_guid().guidPrefix.value;
  std::copy(std::begin(prefix), std::end(prefix), o.begin());
  return o;
}

std::string to_string(const Origin& origin) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < origin.size(); ++i) {
    if (i > 0) out += '.';
    out += kHex[origin[i] >> 4];
    out += kHex[origin[i] & 0x0f];
  }
  return out;
}

namespace {
thread_local Origin t_callback_origin{};
}  // namespace

const Origin& callback_origin() { return t_callback_origin; }

// Nested (a callback whose work calls another reader's callback in this thread, as DDS does in
// one process): the outer origin comes back after the inner call.
CallbackOrigin::CallbackOrigin(const Origin& origin) : previous_(t_callback_origin) {
  t_callback_origin = origin;
}

CallbackOrigin::~CallbackOrigin() { t_callback_origin = previous_; }

Origin Participant::origin() const {
  Origin o{};
  const auto& prefix = participant_->guid().guidPrefix.value;
  std::copy(std::begin(prefix), std::end(prefix), o.begin());
  return o;
}

void Participant::close() {
  if (participant_ == nullptr) return;
  // The listener first: this waits for a running callback, and none comes after it, so the
  // listener can go with this object.
  participant_->set_listener(nullptr, fdds::StatusMask::none());
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
}

}  // namespace uav::dds
