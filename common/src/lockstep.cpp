#include "uav/lockstep.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace uav::lockstep {
namespace {

struct TopicRoles {
  std::string writer;
  std::vector<std::string> readers;
};

// DESIGN.md's table: who writes and who reads each non-latched topic.
const std::map<std::string, TopicRoles>& topology() {
  static const std::map<std::string, TopicRoles> t = {
      {"sim/clock", {"dynamics", {"recorder", "sensors", "target", "avoidance", "controller"}}},
      {"vehicle/state", {"dynamics", {"recorder", "sensors", "avoidance", "controller"}}},
      {"sim/events", {"dynamics", {"recorder"}}},
      {"sim/ack", {"", {"dynamics"}}},
      {"sensors/proximity", {"sensors", {"recorder", "avoidance"}}},
      {"target/state", {"target", {"recorder", "avoidance", "controller"}}},
      {"avoidance/command", {"avoidance", {"recorder", "controller"}}},
      {"control/motors", {"controller", {"recorder", "dynamics"}}},
      {"control/debug", {"controller", {"recorder"}}},
      {"control/status", {"controller", {"recorder"}}},
  };
  return t;
}

}  // namespace

bool answers_ticks(const std::string& role) {
  return role == "target" || role == "sensors" || role == "avoidance" || role == "controller";
}

int expected_readers(const std::string& topic, const ServicesConfig& services) {
  const auto it = topology().find(topic);
  if (it == topology().end()) return 0;
  int n = 0;
  for (const auto& r : it->second.readers) n += services.has(r) ? 1 : 0;
  return n;
}

bool topic_written(const std::string& topic, const ServicesConfig& services) {
  const auto it = topology().find(topic);
  if (it == topology().end()) return false;
  return it->second.writer.empty() || services.has(it->second.writer);
}

void write_counts(const std::string& out_dir, const std::string& role,
                  const std::vector<std::pair<std::string, std::uint64_t>>& counts) {
  std::error_code ignored;
  std::filesystem::create_directories(out_dir + "/counts", ignored);
  std::ofstream f(out_dir + "/counts/" + role + ".txt", std::ios::app);
  for (const auto& [topic, n] : counts) f << topic << " " << n << "\n";
}

void Readiness::add(const std::string& what, int expected, std::function<int()> matched) {
  conditions_.push_back({what, expected, std::move(matched)});
}

void Readiness::wait(double timeout_s) const {
  const auto all_matched = [this] {
    for (const auto& c : conditions_) {
      if (c.matched() < c.expected) return false;
    }
    return true;
  };
  if (dds::wait_until(all_matched, std::chrono::duration<double>(timeout_s))) return;
  if (dds::stop_requested()) throw dds::DdsError(service_ + ": stopped before the run started");
  std::ostringstream s;
  s << service_ << ": not ready after " << timeout_s << " s:";
  for (const auto& c : conditions_) {
    const int m = c.matched();
    if (m < c.expected) s << " " << c.what << " matched " << m << " of " << c.expected << ";";
  }
  throw dds::DdsError(s.str());
}

Acknowledger::Acknowledger(dds::Participant& p, const std::string& role, std::uint32_t vehicle_id)
    : role_(role), vehicle_id_(vehicle_id), writer_(p, "handshake") {}

void Acknowledger::send(std::int64_t tick) {
  msg::LockstepAck ack;
  ack.vehicle_id(vehicle_id_);
  ack.service(role_);
  ack.tick(tick);
  writer_.write(ack);
}

}  // namespace uav::lockstep
