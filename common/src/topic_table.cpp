#include "uav/topic_table.hpp"

#include <algorithm>
#include <stdexcept>

#include "uav/roles.hpp"

namespace uav::table {

const std::vector<TopicRow>& topics() {
  // The rows of no role (every service's hello, the observers' acks), then each role's, in
  // start order (uav/roles.hpp). Each ack topic is one role's: the permissions of DDS Security let
  // a role write only its own, so no role can answer in another's name.
  static const std::vector<TopicRow> rows = [] {
    std::vector<TopicRow> out = {
        {"sim/hello", "uav::msg::ServiceHello", "lifecycle", "lifecycle", "lifecycle", true,
         "a service's ports and type hashes; at the end, its sample counts"},
        roles::ack_row("sim/ack/observer",
                       "the observers' readiness answers (tick -1), each naming its observer"),
    };
    for (const roles::Role& r : roles::all()) {
      for (const TopicRow& t : r.topics) {
        for (const TopicRow& seen : out) {
          if (seen.name == t.name) {
            throw std::logic_error("role " + std::string(r.name) + ": topic " +
                                   std::string(t.name) + " is in the table already");
          }
        }
        out.push_back(t);
      }
    }
    return out;
  }();
  return rows;
}

const TopicRow& topic(std::string_view name) {
  for (const auto& r : topics()) {
    if (r.name == name) return r;
  }
  throw std::out_of_range("no topic '" + std::string(name) + "' in the topic table");
}

std::string ack_topic(std::string_view service) {
  return "sim/ack/" + std::string(is_observer(service) ? "observer" : service);
}

std::vector<std::string> ack_topics() {
  std::vector<std::string> out;
  for (const auto& r : topics()) {
    if (r.type == kAckType) out.emplace_back(r.name);
  }
  return out;
}

std::vector<std::string> in_process_topics() {
  std::vector<std::string> out;
  for (const auto& r : topics()) {
    if (!r.latched && (r.lockstep == "control" || r.lockstep == "telemetry")) {
      out.emplace_back(r.name);
    }
  }
  return out;
}

std::string_view profile(const TopicRow& row, bool realtime) {
  return realtime ? row.realtime : row.lockstep;
}

std::string_view view_profile(const TopicRow& row) {
  if (row.name == "sim/hello") return row.lockstep;
  return row.latched ? "latched" : "view";
}

const std::vector<RoleRow>& roles() {
  static const std::vector<RoleRow> rows = [] {
    std::vector<RoleRow> out;
    for (const roles::Role& r : roles::all()) {
      out.push_back({r.name, r.executables.front(), r.required, r.answers_ticks, r.meaning});
    }
    return out;
  }();
  return rows;
}

const RoleRow* role(std::string_view name) {
  for (const auto& r : roles()) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

bool is_our_executable(std::string_view role, std::string_view exe) {
  const roles::Role* r = roles::find(role);
  if (r == nullptr || exe.empty()) return false;
  return std::find(r->executables.begin(), r->executables.end(), exe) != r->executables.end();
}

std::string executables_of(std::string_view role) {
  const roles::Role* r = roles::find(role);
  std::string s;
  if (r == nullptr) return s;
  for (std::string_view e : r->executables) s += (s.empty() ? "" : ", ") + std::string(e);
  return s;
}

std::string role_list() {
  std::string s;
  for (const auto& r : roles()) s += (s.empty() ? "" : ", ") + std::string(r.name);
  return s;
}

bool per_vehicle(std::string_view topic) {
  return topic != "sim/clock" && topic != "sim/end" && topic != "sim/hello" &&
         topic.substr(0, 6) != "world/";
}

bool is_observer(std::string_view service) { return service.substr(0, 8) == "observer"; }

}  // namespace uav::table
