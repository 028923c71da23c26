#include "uav/dds.hpp"

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "uav/security.hpp"

namespace uav::dds {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_realtime{false};
std::mutex g_mutex;
std::condition_variable g_cv;
std::uint64_t g_generation = 0;

void on_signal(int) { g_stop.store(true); }

}  // namespace

void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool stop_requested() { return g_stop.load(); }

void request_stop() {
  g_stop.store(true);
  notify();
}

void notify() {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    ++g_generation;
  }
  g_cv.notify_all();
}

bool wait_until(const std::function<bool()>& pred, std::chrono::duration<double> timeout) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout);
  std::unique_lock<std::mutex> lock(g_mutex);
  while (true) {
    const std::uint64_t seen = g_generation;
    lock.unlock();
    if (pred()) return true;
    if (stop_requested()) return false;
    lock.lock();
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      lock.unlock();
      return pred();
    }
    // A signal cannot notify the condition variable, so wake at least every 50 ms to see it.
    const auto wake = std::min(deadline, now + std::chrono::milliseconds(50));
    g_cv.wait_until(lock, wake, [&] { return g_generation != seen; });
  }
}

void set_realtime(bool realtime) { g_realtime.store(realtime); }

std::string profile_for(const std::string& profile, const std::string& topic) {
  if (profile != "control" || !g_realtime.load()) return profile;
  for (const char* watched :
       {"target/state", "sensors/proximity", "avoidance/command", "control/motors"}) {
    if (topic == watched) return "watched";
  }
  return profile;
}

void log_qos_event(const std::string& service, const char* topic, const std::string& what) {
  std::fprintf(stderr, "%s: %s: %s\n", service.c_str(), topic, what.c_str());
}

void log_refusal(const std::string& service, const char* topic, std::uint64_t count,
                 const std::string& why) {
  std::fprintf(stderr, "%s: refused %llu sample(s) on %s: %s\n", service.c_str(),
               static_cast<unsigned long long>(count), topic, why.c_str());
}

std::string default_qos_file() { return std::string(UAV_SOURCE_DIR) + "/deploy/qos/profiles.xml"; }

Participant::Participant(int domain, const std::string& name, const std::string& qos_file)
    : name_(name) {
  static std::once_flag loaded;
  static std::string load_error;
  std::call_once(loaded, [&] {
    if (!std::ifstream(qos_file)) {
      load_error = qos_file + ": cannot open the QoS profiles file";
      return;
    }
    if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(qos_file) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      load_error = qos_file + ": not a valid Fast DDS XML profiles file";
    }
  });
  if (!load_error.empty()) throw DdsError(load_error);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile("uav_participant", qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw DdsError(qos_file + ": no participant profile named 'uav_participant'");
  }
  qos.name(name);
  // DDS Security (deploy/run.sh --secure): identity, permissions and encryption per service.
  const char* security_dir = std::getenv("UAV_SECURITY_DIR");
  const bool secure = security_dir != nullptr && *security_dir != '\0';
  if (secure) security::apply(qos, name, security_dir);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos);
  if (participant_ == nullptr) {
    // With security on, a refused certificate or a document whose signature does not verify
    // (tampered, or signed by another CA) is the usual cause; Fast DDS itself says no more.
    throw DdsError(name + ": cannot create a DDS participant on domain " + std::to_string(domain) +
                   (secure ? std::string(" (DDS Security refused the identity or permissions in "
                                         "UAV_SECURITY_DIR=") +
                                 security_dir + ")"
                           : std::string()));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    throw DdsError(name + ": cannot create a publisher or subscriber");
  }
}

Participant::~Participant() {
  if (participant_ != nullptr) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

}  // namespace uav::dds
